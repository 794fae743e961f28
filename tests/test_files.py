"""Atomic files (jumpsim.files) and input checks (jumpsim.checks): the plumbing every writer and
entry point shares."""
import os
import stat

import numpy as np
import pytest

from jumpsim.checks import integer_in, number_in, one_of
from jumpsim.files import atomic_write, atomic_write_json


def test_an_atomic_file_gets_the_mode_of_a_new_file_under_the_umask(tmp_path):
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    written = atomic_write_json(tmp_path / "doc.json", {"a": 1})
    assert stat.S_IMODE(os.stat(written).st_mode) == stat.S_IMODE(os.stat(plain).st_mode)
    assert written.read_text() == '{\n  "a": 1\n}\n'


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "keep.txt"
    path.write_text("old")

    def broken(tmp):
        tmp.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(path, broken)
    assert path.read_text() == "old" and os.listdir(tmp_path) == ["keep.txt"]


def test_the_temporary_file_keeps_the_suffix_writers_choose_formats_by(tmp_path):
    seen = []
    atomic_write(tmp_path / "jump.mp4", lambda tmp: (seen.append(tmp.suffix), tmp.write_bytes(b"\0")))
    assert seen == [".mp4"]


@pytest.mark.parametrize("value, message", [
    (79, r"squat = 79: out of range, allowed \[80, 130\] %"), ("95", r"squat = '95': must be a number"),
    (float("nan"), r"squat = nan: must be a number"), (True, r"squat = True: must be a number")])
def test_a_bad_number_is_named_with_its_value_and_range(value, message):
    with pytest.raises(ValueError, match=message):
        number_in("squat", value, 80, 130, " %")


def test_checks_accept_what_they_allow_and_name_what_they_refuse():
    assert number_in("x", np.float32(0.5), 0, 1) == 0.5 and number_in("x", 1, 0, 1, lo_open=True) == 1.0
    with pytest.raises(ValueError, match=r"x = 0: out of range, allowed \(0, 1\]"):
        number_in("x", 0, 0, 1, lo_open=True)
    assert integer_in("n", np.int64(3), 1) == 3
    for bad in (0, 2.0, True):
        with pytest.raises(ValueError, match="must be a positive integer"):
            integer_in("n", bad, 1)
    with pytest.raises(ValueError, match=r"must be an integer in \[0, 9\]"):
        integer_in("n", 10, 0, 9)
    assert one_of("k", "cma", ("cma", "bremermann")) == "cma"
    with pytest.raises(KeyError, match=r"k = 'x': allowed cma \| bremermann"):
        one_of("k", "x", ("cma", "bremermann"), error=KeyError)
