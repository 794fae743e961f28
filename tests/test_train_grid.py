"""The training grid (jumpsim.train): cells as optimizations with their provenance, the store, local
processes and a real Dask LocalCluster giving the same results bit for bit, and nothing lost when a
worker or the whole run is killed. A tiny grid (2 squats x 2 heights) with small budgets."""
import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from jumpsim.pattern import Pattern
from jumpsim.shipped import shipped_grid
from jumpsim.train import GridSpec, GridStore, GridStoreError, build_grid, cell_name
from jumpsim.train.executors import LocalExecutor, make_executor
from jumpsim.train.spec import parse_range
from jumpsim.train.build import run_task
from jumpsim.train.tasks import grid_tasks, retry_of

distributed = pytest.importorskip("distributed")

TINY = GridSpec(squats=(100.0, 105.0), heights=(90.0, 100.0), origin_seeds=(0, 1), origin_budget=24,
                maximal_budget=24, lower_budget=16, checkpoint_every=4)
TINY_ARGS = ["--squats", "100,105", "--heights", "90,100", "--origin-seeds", "0,1", "--origin-budget", "24",
             "--budget", "24", "--lower-budget", "16", "--checkpoint-every", "4"]


def cell_bytes(store: Path) -> dict[str, bytes]:
    return {f.name: f.read_bytes() for f in sorted((store / "cells").glob("*.json"))}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny grid built once, uninterrupted, on two local worker processes."""
    store = tmp_path_factory.mktemp("grid") / "reference"
    build_grid(store, TINY, LocalExecutor(2), progress=False)
    return store


def test_every_cell_is_an_optimization_with_its_provenance(reference):
    cells = GridStore.open(reference).cells()
    assert sorted(cells) == sorted(cell_name(s, h) for s, h in TINY.cells())
    assert not any((reference / "work").iterdir())  # nothing in progress is left once it is stored
    origin, outer = cells[cell_name(100, 100)], cells[cell_name(105, 100)]
    assert origin["provenance"]["procedure"].startswith("the best of the origin runs origin_seed0, origin_seed1")
    assert outer["provenance"]["start"] == cell_name(100, 100)  # continued from its inner neighbour
    assert outer["provenance"]["pull"] == {"anchor": cell_name(100, 100), "weight_m": TINY.pull_m}
    # every maximal optimization keeps its flight rotation inside the limit by the spec's margin
    assert origin["provenance"]["rotation_margin_deg"] == outer["provenance"]["rotation_margin_deg"] == 1.0
    assert "rotation_margin_deg" not in cells[cell_name(100, 90)]["provenance"]
    for squat in TINY.squats:
        maximal, lower = (Pattern.from_dict(cells[cell_name(squat, h)]) for h in (100, 90))
        prov = cells[cell_name(squat, 90)]["provenance"]
        assert prov["objective"] == "target_height" and prov["start"].startswith(cell_name(squat, 100))
        assert prov["target_flight_height_m"] == pytest.approx(
            0.9 * cells[cell_name(squat, 100)]["provenance"]["flight_height_m"])
        # a lower cell keeps its squat's maximal timing, with lower amplitudes
        assert np.array_equal(lower.onset, maximal.onset) and np.array_equal(lower.offset, maximal.offset)
        assert np.all(lower.magnitude <= maximal.magnitude)


def test_the_grid_is_the_same_bit_for_bit_on_a_dask_local_cluster(reference, tmp_path):
    executor = make_executor(dask_local=2)
    try:
        assert len(executor.client.scheduler_info()["workers"]) == 2
        build_grid(tmp_path / "dask", TINY, executor, progress=False)
    finally:
        executor.close()
    assert cell_bytes(tmp_path / "dask") == cell_bytes(reference)


def test_a_rerun_skips_finished_cells_and_another_grid_is_refused(reference):
    before = {f: f.stat().st_mtime_ns for f in (reference / "cells").glob("*.json")}
    cells = build_grid(reference, TINY, LocalExecutor(1), progress=False)
    assert len(cells) == 4 and {f: f.stat().st_mtime_ns for f in (reference / "cells").glob("*.json")} == before
    other = GridSpec(squats=(100.0, 105.0), heights=(90.0, 100.0), lower_budget=17)
    with pytest.raises(GridStoreError, match="another grid"):
        build_grid(reference, other, LocalExecutor(1), progress=False)


def _wait_for(predicate, timeout=300.0, every=0.05):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(every)
    return False


def _midcell(store: Path) -> bool:
    """An optimization has written a checkpoint and not yet finished."""
    return any((store / "work").glob("*.checkpoint.pkl")) if (store / "work").exists() else False


def test_killing_the_whole_run_and_rerunning_finishes_with_every_earlier_result_intact(reference, tmp_path):
    store = tmp_path / "killed"
    cmd = [sys.executable, "-m", "jumpsim.cli", "train-grid", "--store", str(store), "--workers", "2",
           "--no-progress", *TINY_ARGS]
    run = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: len(list((store / "cells").glob("*.json"))) >= 1 and _midcell(store))
    finally:
        os.killpg(run.pid, signal.SIGKILL)  # the client and its workers at once
        run.wait()
    earlier = cell_bytes(store)
    assert 1 <= len(earlier) < 4
    finished = subprocess.run(cmd, capture_output=True, text=True)
    assert finished.returncode == 0, finished.stderr
    now = cell_bytes(store)
    assert all(now[name] == data for name, data in earlier.items())  # nothing earlier rewritten
    assert now == cell_bytes(reference)  # and resumed to the uninterrupted results


def _busy_dask_worker(executor) -> int:
    busy = [addr for addr, keys in executor.client.processing().items() if keys]
    return executor.client.run(os.getpid, workers=busy[:1])[busy[0]]


def _busy_local_worker(executor) -> int:
    return next(iter(executor._pool._processes))


@pytest.mark.parametrize("where", ["dask", "local"])
def test_a_worker_killed_mid_cell_loses_nothing(where, reference, tmp_path):
    """kill -9 of a worker while an optimization runs there: Dask's nanny restarts it and the
    scheduler reruns its task, a broken local pool is replaced and its tasks submitted again; either
    way the cell resumes from its checkpoint and the grid ends as the uninterrupted one, bit for bit."""
    store = tmp_path / where
    executor = make_executor(dask_local=2) if where == "dask" else LocalExecutor(2)
    find = _busy_dask_worker if where == "dask" else _busy_local_worker
    killed = []

    def kill():
        if _wait_for(lambda: _midcell(store)):
            pid = find(executor)
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    killer = threading.Thread(target=kill)
    killer.start()
    try:
        build_grid(store, TINY, executor, progress=False)
    finally:
        killer.join()
        executor.close()
    assert killed and cell_bytes(store) == cell_bytes(reference)


@pytest.mark.parametrize("args, words", [
    (["--squats", "70:130:5"], ["squats", "70", "[80, 130]"]),
    (["--squats", "80:x:5"], ["squats", "FIRST:LAST:STEP"]),
    (["--heights", "50:90:10"], ["heights", "100"]),
    (["--budget", "0"], ["maximal_budget", "0", "positive integer"]),
    (["--dask-local", "0"], ["--dask-local", "0"]),
    (["--rotation-margin", "-1"], ["rotation_margin_deg", "-1", "[0, 5] deg"]),
])
def test_bad_grid_options_exit_2_naming_the_field(tmp_path, args, words):
    res = subprocess.run([sys.executable, "-m", "jumpsim.cli", "train-grid", "--store", str(tmp_path / "s"),
                          "--no-progress", *args], capture_output=True, text=True)
    assert res.returncode == 2 and all(w in res.stderr for w in words), res.stderr


@pytest.mark.parametrize("args, words", [
    (["--folds", "1"], ["folds", "1", "[2, 121]"]),
    (["--folds", "500"], ["folds", "500", "[2, 121]"]),
    (["--seed", "-1"], ["seed", "-1", ">= 0"]),
    (["--hidden", "0"], ["--hidden", "0"]),
])
def test_bad_network_options_exit_2_naming_the_field(tmp_path, args, words):
    res = subprocess.run([sys.executable, "-m", "jumpsim.cli", "train-network", "--store",
                          str(shipped_grid().path), "--out", str(tmp_path / "n.json"), *args],
                         capture_output=True, text=True)
    assert res.returncode == 2 and all(w in res.stderr for w in words), res.stderr
    assert not (tmp_path / "n.json").exists()


def test_the_grid_command_states_the_librarys_defaults():
    res = subprocess.run([sys.executable, "-m", "jumpsim.cli", "train-grid", "--help"], capture_output=True, text=True)
    options = " ".join(res.stdout.split("options:")[1].split())
    spec = GridSpec()
    for option, value in (("--budget", spec.maximal_budget), ("--origin-budget", spec.origin_budget),
                          ("--lower-budget", spec.lower_budget), ("--checkpoint-every", spec.checkpoint_every)):
        assert f"(default {value})" in options.split(f" {option} ")[1].split(" --")[0], option


def test_a_range_reads_as_first_last_step_or_a_list():
    assert parse_range("squats", "80:130:5", 80, 130) == tuple(float(s) for s in range(80, 131, 5))
    assert parse_range("heights", "100,50,75", 50, 100) == (50.0, 75.0, 100.0)
    assert len(GridSpec().cells()) == 121 and GridSpec().origin == 100.0


def test_the_tasks_continue_the_maximal_family_outwards_from_the_typical_squat():
    spec = GridSpec(squats=(80.0, 90.0, 100.0, 110.0), heights=(50.0, 100.0))
    tasks = grid_tasks(spec)
    assert tasks[cell_name(90, 100)].deps == (cell_name(100, 100),)
    assert tasks[cell_name(80, 100)].deps == (cell_name(90, 100),)
    assert tasks[cell_name(110, 100)].deps == (cell_name(100, 100),)
    assert tasks[cell_name(80, 50)].deps == (cell_name(80, 100),)  # the next higher height is the maximal
    spec = GridSpec(squats=(100.0,), heights=(50.0, 75.0, 100.0))
    assert grid_tasks(spec)[cell_name(100, 50)].deps == (cell_name(100, 100), cell_name(100, 75))
    assert {n for n, t in tasks.items() if not t.is_cell} == {"origin_seed0", "origin_seed1", "origin_seed2"}


def test_with_a_naive_maximal_start_every_maximal_cell_is_a_search_of_its_own(tmp_path):
    """maximal_start "naive": no maximal cell waits for its neighbour; each starts from the naive jump
    (restarting when it stalls), unpulled; the default spec's fields, and so its digest, are as before."""
    spec = GridSpec(squats=(100.0, 105.0), heights=(90.0, 100.0), origin_seeds=(0,), origin_budget=16,
                    maximal_budget=16, lower_budget=12, checkpoint_every=4, maximal_start="naive")
    assert grid_tasks(spec)[cell_name(105, 100)].deps == ()
    assert spec.to_dict()["maximal_start"] == "naive" and "maximal_start" not in GridSpec().to_dict()
    build_grid(tmp_path / "naive", spec, LocalExecutor(2), progress=False)
    outer = GridStore.open(tmp_path / "naive").cells()[cell_name(105, 100)]["provenance"]
    assert outer["start"] == "naive squat jump" and "pull" not in outer
    with pytest.raises(ValueError, match="maximal_start = 'inner'"):
        GridSpec(maximal_start="inner")


def test_a_lower_cell_that_misses_its_height_is_searched_again_from_its_programs_own_start(reference, tmp_path):
    """A lower cell continued from the next higher height's gains can end where the jump never takes
    off (the CMJ grid's 110/50 cell did: 7 mm of flight for 177); its task then searches again from
    the maximal program's own start (its work file beside the first's), and the better result is
    kept with the first one's score. Cells on their height, and cells with nothing to continue from,
    are not searched again."""
    spec = replace(TINY, heights=(80.0, 90.0, 100.0))
    done = GridStore.open(reference).cells()
    tasks = grid_tasks(spec)
    assert retry_of(tasks[cell_name(105, 100)].request(done)) is None
    assert retry_of(tasks[cell_name(100, 90)].request(done)) is None  # continued from the maximal cell itself
    first = tasks[cell_name(100, 80)].request(done)
    retry = retry_of(first)
    assert first.start_gains is not None and retry.start_gains is None and retry.budget == first.budget
    hopeless = replace(first, start_gains=(0.05, 0.05), budget=8)  # far too weak to reach 80 %
    doc = run_task(hopeless, str(tmp_path / "weak.json"), retry)
    prov = doc["provenance"]
    assert prov["first_search_score"] > prov["score"] and "from gains" not in prov["start"]
    assert (tmp_path / "weak.retry.json").exists()
    on_height = run_task(replace(first, budget=300), str(tmp_path / "cell.json"), retry)["provenance"]
    assert abs(on_height["flight_height_m"] - on_height["target_flight_height_m"]) <= 1e-3
    assert "first_search_score" not in on_height and not (tmp_path / "cell.retry.json").exists()
