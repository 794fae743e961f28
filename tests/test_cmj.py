"""The countermovement jump (experimental, --motion cmj): its standing start, its pattern and file
format, a dip that rises, its objective's depth limit, and its command-line errors."""
import json
import subprocess
import sys

import numpy as np
import pytest

from jumpsim.metrics import Analysis, metrics
from jumpsim.model import GROUPS, PATTERN_GROUPS
from jumpsim.pattern import CountermovementPattern, Pattern, PatternError, PatternFile
from jumpsim.pose import STANDING_KNEE_FLEXION_DEG, solve_standing_start, standing_start
from jumpsim.simulate import CMJ_DURATION_S, TOUCHDOWN_GRF_FRACTION, simulate


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "jumpsim.cli", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def standing(model):
    return standing_start(model)


@pytest.fixture(scope="module")
def naive(example_pattern):
    """A naive countermovement jump: the hip's groups let go at once, the knee's and ankle's 0.1 s
    later, the typical squat's maximal pattern switched on at 0.4 s."""
    from jumpsim.optimize.starts import naive_cmj
    return naive_cmj(example_pattern, 0.4, 0.1)


@pytest.fixture(scope="module")
def naive_jump(naive, model):
    return simulate(naive, model=model)


def test_the_standing_start_is_in_static_equilibrium_and_holds_still_for_0_5_s(standing, squat, model):
    assert standing.residual_nm < 1e-3 and len(standing.holding) == len(GROUPS)
    assert standing.knee_flexion_deg == STANDING_KNEE_FLEXION_DEG
    assert standing.joint_angles_deg(model)["knee_angle_r"] == pytest.approx(-STANDING_KNEE_FLEXION_DEG)
    assert standing.bcm[2] > 1.3 * squat.bcm[2]  # standing: far above the squats' scale
    traj = simulate(CountermovementPattern.holding(), standing, duration=0.5, model=model)
    assert np.linalg.norm(traj.bcm_pos - traj.bcm_pos[0], axis=1).max() < 0.002
    fz = traj.grf[0, :, 2].sum()
    cop_x = (traj.grf[0, :, 2] @ traj.cop[0, :, 0]) / fz
    assert fz == pytest.approx(traj.body_weight_n, rel=1e-6)
    assert traj.bcm_pos[0, 0] == pytest.approx(cop_x, abs=1e-4)  # the BCM over the feet's centre of pressure


def test_the_shipped_standing_start_is_the_solvers_for_this_model(standing):
    solved = solve_standing_start()
    for name, value in standing.to_dict().items():
        np.testing.assert_array_equal(value, solved.to_dict()[name], err_msg=name)


def test_a_countermovement_pattern_is_the_squat_jumps_with_release_times(example_pattern):
    p = example_pattern
    same = CountermovementPattern(release=p.onset, onset=p.onset, offset=p.offset, magnitude=p.magnitude)
    t, holding = np.arange(2000) * 0.0005, np.linspace(0.01, 0.1, len(GROUPS))
    np.testing.assert_array_equal(same.excitation(t, holding), p.excitation(t, holding))
    assert CountermovementPattern.size() == 4 * len(PATTERN_GROUPS) == 52 and Pattern.size() == 39
    lo, hi = CountermovementPattern.bounds()
    assert lo.min() == 0.0 and hi[:3 * len(PATTERN_GROUPS)].max() == CountermovementPattern.TIME_RANGE_S[1] == 1.5
    assert hi[3 * len(PATTERN_GROUPS):].max() == 1.0  # the magnitudes
    x = np.random.default_rng(1).uniform(lo, hi)
    assert np.array_equal(CountermovementPattern.from_vector(x).vector(), x)
    # released at 0.1 s, on from 0.3 to 0.4 s: holding, nothing, the magnitude, nothing
    n = len(PATTERN_GROUPS)
    one = CountermovementPattern(release=np.full(n, 0.1), onset=np.full(n, 0.3), offset=np.full(n, 0.4),
                                 magnitude=np.full(n, 0.7))
    u = one.excitation(np.array([0.0, 0.2, 0.35, 0.5]), holding)
    np.testing.assert_array_equal(u[:, 0], [holding[0], 0.0, 0.7, 0.0])
    np.testing.assert_array_equal(u[:, n], holding[n] * np.ones(4))  # an antagonist holds throughout


def test_a_countermovement_pattern_file_says_its_motion_and_depth(naive):
    doc = naive.to_dict()
    assert doc["motion"] == "cmj" and set(doc["muscles"]["VASTI"]) == {"release_s", "onset_s", "offset_s", "magnitude"}
    file = PatternFile.from_dict({**doc, "provenance": {"depth_percent": 95, "height_percent": 100}})
    assert isinstance(file.pattern, CountermovementPattern) and file.motion == "cmj" and file.depth_percent == 95
    assert PatternFile.from_dict(file.to_dict()).to_dict() == file.to_dict()
    assert np.array_equal(Pattern.from_dict(doc).vector(), naive.vector())


@pytest.mark.parametrize("change, words", [
    (lambda d: d.update(motion="hop"), "motion = 'hop': allowed sj | cmj"),
    (lambda d: d["muscles"]["VASTI"].pop("release_s"), "muscles.VASTI.release_s: missing"),
    (lambda d: d["muscles"]["SOLEU"].update(onset_s=1.6), r"muscles.SOLEU.onset_s = 1.6: out of range, allowed \[0, 1.5\] s"),
    (lambda d: d.update(provenance={"depth_percent": 70}), r"provenance.depth_percent = 70: out of range, allowed \[80, 120\]"),
    (lambda d: d.update(provenance={"squat_percent": 100}), "provenance.squat_percent = 100: a cmj pattern file records depth_percent"),
])
def test_a_bad_countermovement_file_names_the_field(naive, change, words):
    doc = json.loads(json.dumps(naive.to_dict()))
    change(doc)
    with pytest.raises(PatternError, match=words):
        PatternFile.from_dict(doc)


def test_a_squat_jump_pattern_file_with_a_release_time_is_refused(example_pattern):
    doc = example_pattern.to_dict()
    doc["muscles"]["VASTI"]["release_s"] = 0.1
    with pytest.raises(PatternError, match="muscles.VASTI.release_s: unknown field of a sj pattern"):
        Pattern.from_dict(doc)


def test_a_countermovement_jump_dips_then_rises(naive_jump, standing, model):
    """From standing, the body sinks (its extensors let go), is braked and pushed up, and takes off
    rising: the unloading below body weight, the lowest BCM far below standing, the take-off after it."""
    jump = Analysis(naive_jump, model)
    z = naive_jump.bcm_pos[:, 2]
    lowest = int(np.argmin(z[:jump.ground_end]))
    assert naive_jump.motion == "cmj" and naive_jump.time[-1] < CMJ_DURATION_S
    # it ends where it lands (without the landing controller a limp landing can crash the simulation)
    fz = naive_jump.grf[:, :, 2].sum(axis=1)
    assert fz[-1] > TOUCHDOWN_GRF_FRACTION * naive_jump.body_weight_n
    assert np.all(fz[jump.takeoff_index:-1] <= TOUCHDOWN_GRF_FRACTION * naive_jump.body_weight_n)
    assert z[0] == pytest.approx(standing.bcm[2]) and z[0] - z[lowest] > 0.15
    assert jump.takeoff is not None and jump.takeoff.time_s > naive_jump.time[lowest]
    assert jump.takeoff.vertical_velocity_mps > 1.5 and jump.flight_height_m > 0.1
    assert jump.unloading_grf_bw < 0.9  # unloading before the braking
    summary = metrics(naive_jump, model=model)
    assert summary.motion == "cmj" and summary.lowest_bcm_height_m == pytest.approx(z[lowest])
    assert summary.countermovement_m == pytest.approx(z[0] - z[lowest])


def test_the_take_off_of_a_countermovement_jump_is_not_its_unloaded_fall(model, standing):
    """Every group let go at once and never switched on: the legs fold and the feet carry under 1% of
    body weight while the body falls; that is no take-off (a squat jump's rule would call it one)."""
    from jumpsim.simulate import first_takeoff_sample
    n = len(PATTERN_GROUPS)
    fall = CountermovementPattern(release=np.zeros(n), onset=np.ones(n), offset=np.ones(n), magnitude=np.zeros(n))
    traj = simulate(fall, standing, model=model)
    fz = traj.grf[:, :, 2].sum(axis=1)
    k = first_takeoff_sample(fz, traj.body_weight_n)
    assert k is not None and traj.bcm_vel[k, 2] < 0  # unloaded while it falls
    assert Analysis(traj, model).takeoff is None


def test_the_depth_limit_costs_a_centimetre_of_apex_per_millimetre_beyond_10_mm(naive_jump, model, standing):
    from jumpsim.optimize.objectives import FORM_APEX_M_PER_UNIT, MaxHeight, countermovement_form
    lowest = Analysis(naive_jump, model).lowest_bcm_m
    scores = {}
    for miss_mm in (0.0, 10.0, 25.0):
        objective = MaxHeight(standing, model=model, **countermovement_form(lowest + miss_mm / 1000, maximal=True))
        evaluation = objective.score_trajectory(naive_jump)
        assert evaluation.form["depth_miss_mm"] == pytest.approx(miss_mm, abs=1e-9)
        assert "countermovement_mm" not in evaluation.form  # the squat jump's no-dip rule is not a CMJ's
        scores[miss_mm] = evaluation.score
    assert scores[10.0] == pytest.approx(scores[0.0], abs=1e-12)
    assert scores[25.0] - scores[10.0] == pytest.approx(15 * FORM_APEX_M_PER_UNIT)


def test_simulate_reproduces_a_countermovement_file_and_refuses_a_squat(naive, naive_jump, tmp_path):
    path = tmp_path / "cmj.json"
    path.write_text(json.dumps({**naive.to_dict(), "provenance": {"depth_percent": 100.0}}))
    res = _cli("simulate", str(path), "--json")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["motion"] == "cmj" and summary["depth_percent"] == 100.0  # the file's
    assert summary["lowest_bcm_percent"] == pytest.approx(100.0 * metrics(naive_jump).lowest_bcm_height_m / 0.7241888, abs=0.01)
    assert summary["flight_height_m"] == metrics(naive_jump).flight_height_m
    bad = _cli("simulate", str(path), "--squat", "90")
    assert bad.returncode == 2 and "--squat 90" in bad.stderr and "starts standing" in bad.stderr


@pytest.mark.parametrize("args, words", [
    (["--motion", "hop"], "--motion: invalid choice: 'hop'"),
    (["--motion", "cmj", "--depth", "70"], "--depth = 70.0: out of range, allowed [80, 120] %"),
    (["--motion", "cmj", "--depth", "deep"], "--depth = 'deep': must be a number in [80, 120] %"),
    (["--motion", "cmj", "--squat", "90"], "--squat 90: not for --motion cmj"),
    (["--depth", "90"], "--depth 90: only for --motion cmj"),
])
def test_optimize_bad_motion_inputs_exit_2_naming_field_value_and_range(tmp_path, args, words):
    res = _cli("optimize", *args, "--height", "100", "--budget", "20", "--out", str(tmp_path / "p.json"))
    assert res.returncode == 2 and words in res.stderr, res.stderr


def test_the_heel_lift_limit_sees_a_naive_dips_heels_rise(naive_jump, model, standing):
    """Standing still the heels stay where they are; in the naive dip, whose plantar flexors let go
    0.1 s after the hip's muscles, they rise 8 mm, beyond the limit (the unloaded sole alone: ~2 mm)."""
    from jumpsim.optimize.form import CMJ_FORM_LIMITS, FORM_MEASURES
    still = simulate(CountermovementPattern.holding(), standing, duration=0.3, model=model)
    assert Analysis(still, model).heel_lift_m < 1e-5
    lift_mm = FORM_MEASURES["heel_lift_mm"](Analysis(naive_jump, model))
    assert CMJ_FORM_LIMITS["heel_lift_mm"] == 5.0 < lift_mm < 20.0


@pytest.mark.parametrize("optimizer", ["cma", "bremermann"])
def test_optimize_a_countermovement_jump_writes_a_file_that_simulates_its_jump(optimizer, tmp_path):
    from jumpsim.optimize import optimize
    out = tmp_path / "cmj.json"
    res = optimize(motion="cmj", depth_percent=100.0, height_percent=100.0, optimizer=optimizer, budget=30,
                   nthread=1, out=out, progress=False)
    file = PatternFile.read(out)
    assert file.motion == "cmj" and file.depth_percent == 100.0 and file.squat_percent is None
    # first the approach, the depth held loosely, from the naive start; then the depth held tightly
    stage = PatternFile.read(str(out) + ".depth_approach.json")
    assert stage.provenance["depth_approach"] is True and stage.provenance["start"].startswith("naive countermovement")
    assert file.provenance["start"].startswith("the approach (cmj.json.depth_approach.json)")
    again = metrics(simulate(file.pattern))
    assert again.flight_height_m == res.metrics["flight_height_m"] == file.provenance["flight_height_m"]
    assert again.motion == "cmj" and not (tmp_path / "cmj.json.checkpoint.pkl").exists()


def test_a_lower_countermovement_jump_keeps_the_maximal_ones_relative_timing(tmp_path):
    """Its releases stay, its onsets and offsets move by one shift, its magnitudes scale by two gains."""
    from jumpsim.optimize import optimize
    from jumpsim.optimize.space import BIARTICULAR
    out = tmp_path / "cmj80.json"
    res = optimize(motion="cmj", depth_percent=100.0, height_percent=80.0, budget=24, nthread=1, out=out,
                   progress=False)
    maximal, file = PatternFile.read(str(out) + ".max_height.json").pattern, PatternFile.read(out)
    prov = file.provenance
    assert file.height_percent == 80.0 and prov["timing"] == "maximal" and set(prov["gains"]) == {"monoarticular", "biarticular"}
    np.testing.assert_array_equal(file.pattern.release, maximal.release)
    for name in ("onset", "offset"):
        np.testing.assert_allclose(getattr(file.pattern, name), np.clip(getattr(maximal, name) + prov["shift_s"], 0, 1),
                                   rtol=0, atol=1e-15)
    bi = np.array([g in BIARTICULAR for g in PATTERN_GROUPS])
    gains = np.where(bi, prov["gains"]["biarticular"], prov["gains"]["monoarticular"])
    np.testing.assert_allclose(file.pattern.magnitude, maximal.magnitude * gains, rtol=0, atol=1e-15)
    assert res.target_flight_height_m == pytest.approx(0.8 * PatternFile.read(str(out) + ".max_height.json")
                                                        .provenance["flight_height_m"])
