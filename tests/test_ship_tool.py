"""The shipping procedure of tools/ship_optimal_patterns.py, with its optimizations replaced by a fake
that records each run and a table of scores: which runs a warm reshipping makes, in which order,
and which of them ship."""
import json
import sys
from importlib import resources
from pathlib import Path

import pytest

from jumpsim.optimize.objectives import DEFAULT_EFFORT
from jumpsim.pattern import Pattern

SQUATS = (80, 90, 100, 110, 120, 130)
# maximal-jump scores (-apex, m) of the warm runs: the 90% squat is a dip, lower than both neighbours
WARM = {80: -1.470, 90: -1.460, 100: -1.469, 110: -1.408, 120: -1.324, 130: -1.208}


@pytest.fixture()
def tool(load_script):
    return load_script("tools/ship_optimal_patterns.py")


def reship(tool, tmp_path, monkeypatch, scores: dict[str, float]):
    """Runs the tool's warm procedure; returns the run tags in order, the optimize calls' keywords by
    tag, and the data folder. A run's score is scores[tag], else its squat's WARM score."""
    warm = tmp_path / "shipped-old"
    warm.mkdir()
    for s in SQUATS:
        name = f"max_height_squat{s}.json"
        (warm / name).write_text(resources.files("jumpsim.data").joinpath(name).read_text())
    calls = {}

    def fake_optimize(out, progress, restarts, squat_percent, seed, budget, x0, x0_label, **kw):
        tag = Path(out).stem
        calls[tag] = dict(restarts=restarts, squat=squat_percent, seed=seed, budget=budget, start=x0_label, **kw)
        doc = {"description": f"fake {tag}", **x0.to_dict(),
               "provenance": {"flight_height_m": 0.4, "squat_percent": squat_percent}}
        Path(out).write_text(json.dumps(doc))

    def fake_score(squat, run_file):
        return scores.get(Path(run_file).stem, WARM[squat])

    monkeypatch.setattr(tool, "optimize", fake_optimize)
    monkeypatch.setattr(tool, "score_from", fake_score)
    data = tmp_path / "data"
    monkeypatch.setattr(sys, "argv", ["ship", "--seeds", "0", "--sweep-rounds", "1", "--warm", str(warm),
                                      "--work", str(tmp_path / "work"), "--data", str(data)])
    tool.main()
    return list(calls), calls, data


def test_a_warm_reshipping_gives_the_dips_their_second_looks_and_not_the_ends(tool, tmp_path, monkeypatch):
    tags, calls, data = reship(tool, tmp_path, monkeypatch, {})
    assert [t for t in tags if "_dip_" in t] == ["max90_dip_from100_s2", "max90_dip_from80_s3", "max90_dip_naive_s4"]
    assert calls["max90_dip_naive_s4"]["start"] == "naive squat jump" and calls["max90_dip_naive_s4"]["budget"] == 10000
    assert all(not c["restarts"] for c in calls.values())  # one run each: the procedure restarts by itself
    # nothing improved: no second sweep, every squat ships its warm run
    assert not any("sweep2" in t for t in tags)
    for s in SQUATS:
        shipped = json.loads((data / f"max_height_squat{s}.json").read_text())
        assert shipped["description"] == f"fake max{s}_warm"
        assert shipped["provenance"]["procedure"].endswith("--warm shipped-old")


def test_a_better_second_look_is_carried_to_its_neighbours_and_ships(tool, tmp_path, monkeypatch):
    tags, calls, data = reship(tool, tmp_path, monkeypatch, {"max90_dip_naive_s4": -1.466,
                                                             "max80_sweep2_from90": -1.473})
    assert tags.index("max80_sweep2_from90") > tags.index("max90_dip_naive_s4")
    assert {"max80_sweep2_from90", "max100_sweep2_from90"} <= set(tags)
    assert json.loads((data / "max_height_squat90.json").read_text())["description"] == "fake max90_dip_naive_s4"
    assert json.loads((data / "max_height_squat80.json").read_text())["description"] == "fake max80_sweep2_from90"
    # 80% improved, so 90% is searched again from it in the same sweep
    assert "max90_sweep2_from80" in tags


def test_sub_maximal_runs_are_named_after_the_maximal_run_they_scale(tool, tmp_path, monkeypatch):
    tags, calls, data = reship(tool, tmp_path, monkeypatch, {"max100_sweep1_from90": -1.475})
    subs = [t for t in tags if t.startswith("sub100")]
    assert subs == [f"sub100_h{h}_{DEFAULT_EFFORT}_program_max100_sweep1_from90" for h in (50, 75)]
    assert all(calls[t]["height_percent"] in (50, 75) and calls[t]["start"] == "max_height_squat100.json"
               for t in subs)
    scaled = Pattern.from_json((tmp_path / "work" / "max100_sweep1_from90.json").read_text())
    shipped = Pattern.from_json((data / "target_height_squat100_height50.json").read_text())
    assert shipped.vector().tolist() == scaled.vector().tolist()  # the fake returns its start
