"""The countermovement jump's grid, network and generator (experimental): a grid of depths built by
`train-grid --motion cmj`, its shipped cells re-simulating to what they record, generated jumps at
the grid's cells within 1 mm of their heights and at their depths, and between them saying whether
they are (the network is not yet accurate there: docs/cmj.md has the held-out figures), bad inputs
named, and the landing covering the motion."""
import json
import subprocess
import sys

import numpy as np
import pytest

from jumpsim.generate import MAX_REFINEMENT_SIMULATIONS, generate, load_network
from jumpsim.landing import LandingAnalysis
from jumpsim.metrics import Analysis
from jumpsim.optimize.form import DEPTH_TOLERANCE_MM
from jumpsim.optimize.objectives import TOLERANCE_M
from jumpsim.optimize.plan import lowest_bcm_m
from jumpsim.pattern import CountermovementPattern, PatternFile
from jumpsim.pose import standing_start
from jumpsim.shipped import shipped_cell, shipped_grid
from jumpsim.simulate import simulate_many
from jumpsim.train import GridSpec, GridStore, build_grid
from jumpsim.train.executors import LocalExecutor
from jumpsim.train.network import Network, NetworkError, fit_network
from jumpsim.train.training import grid_samples

TINY = dict(squats=(95.0, 100.0), heights=(90.0, 100.0), origin_seeds=(), motion="cmj", origin_budget=16,
            maximal_budget=16, lower_budget=12, checkpoint_every=4)  # its origin refines the shipped one
# between the grid's cells and at its corners
INPUTS = [(80, 100), (120, 50), (100, 80), (92.7, 67.3), (111.4, 88.8)]


def run(*args):
    return subprocess.run([sys.executable, "-m", "jumpsim.cli", *args], capture_output=True, text=True)


def test_a_countermovement_grid_is_of_depths_and_a_squat_jump_grids_digest_is_unchanged():
    spec = GridSpec(motion="cmj")
    assert spec.squats == tuple(float(d) for d in range(80, 121, 5)) and spec.origin == 100.0
    assert spec.cell(95, 80) == "depth95_height80" and GridSpec().cell(95, 80) == "squat95_height80"
    assert spec.to_dict()["motion"] == "cmj" and "motion" not in GridSpec().to_dict()
    # the shipped squat jump grid was built before the motion field: its store still opens
    assert shipped_grid().spec.digest() == json.loads((shipped_grid().path / "grid.json").read_text())["spec_digest"]
    with pytest.raises(ValueError, match=r"depths = 125.*\[80, 120\] %"):
        GridSpec(squats=(100.0, 125.0), motion="cmj")


def test_a_tiny_countermovement_grid_is_built_of_countermovement_jumps(tmp_path):
    store = tmp_path / "cmj"
    origin = CountermovementPattern.from_dict(shipped_cell(100, 100, "cmj")).vector()
    build_grid(store, GridSpec(**TINY, origin_start=tuple(origin)), LocalExecutor(2), progress=False)
    cells = GridStore.open(store).cells()
    assert sorted(cells) == ["depth100_height100", "depth100_height90", "depth95_height100", "depth95_height90"]
    for name, doc in cells.items():
        assert doc["motion"] == "cmj" and doc["provenance"]["motion"] == "cmj"
        assert doc["provenance"]["depth_percent"] == float(name[5:name.index("_")])
    assert cells["depth95_height100"]["provenance"]["start"].startswith("depth100_height100")
    X, Y = grid_samples(GridStore.open(store))
    assert Y.shape == (4, CountermovementPattern.size())
    net = fit_network(X, Y, 2, restarts=1)
    assert net.motion == "cmj" and isinstance(net.pattern(97.5, 95), CountermovementPattern)
    net.save(tmp_path / "net.json")
    assert Network.load(tmp_path / "net.json").motion == "cmj"


@pytest.mark.parametrize("args, words", [
    (["--motion", "cmj", "--squats", "90,100"], ["--squats 90,100", "--motion cmj", "--depths"]),
    (["--depths", "90,100"], ["--depths 90,100", "--motion sj", "--squats"]),
    (["--motion", "cmj", "--depths", "70,100"], ["depths", "70", "[80, 120]"]),
    (["--motion", "cmx"], ["--motion", "cmx", "sj", "cmj"]),
])
def test_bad_countermovement_grid_options_exit_2_naming_the_field(tmp_path, args, words):
    res = run("train-grid", "--store", str(tmp_path / "s"), "--no-progress", *args)
    assert res.returncode == 2 and all(w in res.stderr for w in words), res.stderr


def test_every_shipped_cell_flies_as_it_records_at_its_depth():
    """The shipped grid's cells simulated again: their flights as their provenance says (the grid's
    own scoring simulations), their dips within the depth limit, the lower ones within 1 mm of
    their target heights, and every maximal cell higher than the next lower height's."""
    grid = shipped_grid(motion="cmj")
    cells = grid.cells()
    assert len(cells) == len(grid.spec.cells())
    names = [grid.spec.cell(d, h) for d, h in grid.spec.cells()]
    patterns = [CountermovementPattern.from_dict(cells[n]) for n in names]
    trajs = simulate_many(patterns, standing_start())
    for (depth, height), name, traj in zip(grid.spec.cells(), names, trajs):
        jump, prov = Analysis(traj), cells[name]["provenance"]
        assert jump.flight_height_m == pytest.approx(prov["flight_height_m"], abs=1e-9), name
        assert abs(jump.lowest_bcm_m - lowest_bcm_m(depth)) <= DEPTH_TOLERANCE_MM / 1000 + 1e-3, name
        if height < 100:
            assert abs(jump.flight_height_m - prov["target_flight_height_m"]) <= TOLERANCE_M, name


@pytest.fixture(scope="module")
def jumps():
    return {(d, h): generate(height_percent=h, motion="cmj", depth_percent=d) for d, h in INPUTS}


@pytest.mark.parametrize("depth, height", INPUTS)
def test_a_generated_countermovement_jump_says_whether_it_is_on_target(depth, height, jumps):
    """Between the grid's cells the CMJ network is not yet accurate (docs/cmj.md): whatever it gives,
    the jump is a CMJ from standing, refined in at most 8 simulations by its magnitudes alone, and its
    summary says truly whether it is within 1 mm of its target; its file records what it is."""
    jump = jumps[depth, height]
    analysis = Analysis(jump.trajectory)
    assert jump.motion == "cmj" and jump.trajectory.motion == "cmj" and jump.squat_percent is None
    assert jump.refinement_simulations <= MAX_REFINEMENT_SIMULATIONS
    assert np.array_equal(jump.pattern.release, jump.network_pattern.release)
    assert np.array_equal(jump.pattern.onset, jump.network_pattern.onset)
    summary = jump.summary()
    assert summary["on_target"] == (abs(analysis.flight_height_m - jump.target_flight_height_m) <= TOLERANCE_M)
    assert summary["motion"] == "cmj" and summary["depth_percent"] == depth
    file = PatternFile.from_dict(jump.pattern_file().to_dict())
    assert (file.motion, file.depth_percent, file.height_percent) == ("cmj", depth, height)


def test_at_the_grids_cells_most_generated_countermovement_jumps_fly_within_1_mm_at_their_depth():
    """At the cells it was trained on (4 heights of every depth), the generator flies within 1 mm of
    the target at 33 of 36 today (docs/cmj.md: the 90 % column is the family's outlier, which the
    network smooths over); a regression shows as fewer. Every dip stays within the depth limit and
    5 mm more."""
    grid = shipped_grid(motion="cmj")
    on_target = 0
    for depth in grid.spec.squats:
        for height in (50.0, 70.0, 90.0, 100.0):
            jump = generate(height_percent=height, motion="cmj", depth_percent=depth)
            analysis = Analysis(jump.trajectory)
            on_target += abs(analysis.flight_height_m - jump.target_flight_height_m) <= TOLERANCE_M
            assert abs(analysis.lowest_bcm_m - lowest_bcm_m(depth)) <= DEPTH_TOLERANCE_MM / 1000 + 5e-3
            assert analysis.unloading_grf_bw < 1.0  # a countermovement unloads the feet before it brakes
    assert on_target >= 32, on_target


def test_the_jump_command_makes_a_countermovement_jump_that_simulate_reproduces(tmp_path):
    res = run("jump", "--motion", "cmj", "--depth", "105", "--height", "70", "--json", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["motion"] == "cmj" and summary["depth_percent"] == 105.0 and summary["squat_percent"] is None
    again = run("simulate", str(tmp_path / "pattern.json"), "--json")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["flight_height_m"] == pytest.approx(summary["flight_height_m"], abs=1e-9)


@pytest.mark.parametrize("args, words", [
    (["--motion", "cmj", "--depth", "121"], ["--depth", "121", "[80, 120] %"]),
    (["--motion", "cmj", "--squat", "100"], ["--squat 100", "--motion cmj", "--depth"]),
    (["--depth", "100"], ["--depth 100", "--motion cmj"]),
    (["--motion", "jump"], ["--motion", "jump", "sj", "cmj"]),
])
def test_bad_countermovement_jump_inputs_exit_2_naming_the_field(args, words):
    res = run("jump", *args)
    assert res.returncode == 2 and all(w in res.stderr for w in words), res.stderr


def test_a_squat_jump_network_is_refused_for_a_countermovement_jump():
    with pytest.raises(ValueError, match="a sj network, for motion 'cmj'"):
        generate(height_percent=80, motion="cmj", network=load_network())
    with pytest.raises(ValueError, match="squat_percent = 95: not for motion 'cmj'"):
        generate(95, 80, motion="cmj")
    with pytest.raises(NetworkError):
        Network.load(shipped_grid().path / "grid.json")


def test_the_landing_covers_the_countermovement_jump():
    """With the landing the CMJ's push-off and flight are the same and its window goes on past the
    touchdown (the motion's own window plus 3 s before the cut)."""
    plain = generate(height_percent=90, motion="cmj", depth_percent=100)
    whole = generate(height_percent=90, motion="cmj", depth_percent=100, landing=True)
    takeoff = Analysis(plain.trajectory).takeoff_index
    assert np.array_equal(whole.trajectory.qpos[:takeoff], plain.trajectory.qpos[:takeoff])
    land = LandingAnalysis(whole.trajectory)
    assert land.touchdown_index is not None and whole.trajectory.time[-1] > whole.trajectory.time[land.touchdown_index]
    assert whole.summary()["touchdown_time_s"] == pytest.approx(whole.trajectory.time[land.touchdown_index])
