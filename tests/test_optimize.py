"""The optimization machinery (issue 3): Bremermann's quartic line search, CMA-ES and Bremermann on
the jump, seeds, checkpoint/resume, bounds, input errors. Short simulations (0.45 s), small budgets."""
import json
import pickle
from importlib import resources

import numpy as np
import pytest

from jumpsim.optimize import (CheckpointError, MaxHeight, TargetHeight, minimize_bremermann, minimize_cma,
                              optimize)
from jumpsim.optimize import objectives as objectives_module
from jumpsim.optimize.bremermann import quartic_coefficients, stationary_points
from jumpsim.optimize.checkpoint import Checkpointer, checkpoint_path
from jumpsim.optimize.cmaes import DEFAULT_SIGMA0, REFINE_SIGMA0, check_stall, stalled
from jumpsim.optimize.objectives import (DEFAULT_EFFORT, FORM_APEX_M_PER_UNIT, FORM_LIMITS, FORM_MISS_M_PER_UNIT,
                                         HIP_LEAD_S, MAXIMAL_FORM_LIMITS, PENALTY_PER_M, SEARCH_TOLERANCE_M,
                                         TAKEOFF_WINDOW_MARGIN_S, TOLERANCE_M, UNSTABLE_SCORE_MAX, form_excess,
                                         simulate_robust)
from jumpsim.metrics import (EXTENSION_ONSET_DPS, OFF_SAGITTAL_DOFS, countermovement, flight_height,
                             flight_rotation_deg, hip_push_lead_s, joint_extension, takeoff, takeoff_index)
from jumpsim.model import build
from jumpsim.muscles import MuscleTable
from jumpsim.pattern import Pattern

SHORT = 0.45
FAST = dict(duration=SHORT, progress=False, popsize=6)


def bowl(m):
    return lambda X: ((np.atleast_2d(X) - m) ** 2).sum(axis=1)


# ---------------- Bremermann's quartic step ----------------

def test_quartic_through_five_values_is_exact():
    c = np.array([0.7, -0.2, -1.5, 0.3, 2.0])
    f5 = np.polyval(c, np.array([-2.0, -1.0, 0.0, 1.0, 2.0]))
    np.testing.assert_allclose(quartic_coefficients(f5), c, atol=1e-12)
    roots = stationary_points(f5)
    np.testing.assert_allclose(np.polyval(np.polyder(c), roots), 0, atol=1e-10)
    assert len(roots) == 3  # the cubic has three real roots here, the global minimum first
    grid = np.linspace(-5, 5, 200001)
    assert abs(roots[0] - grid[np.argmin(np.polyval(c, grid))]) < 1e-4


def test_quadratic_along_the_line_gives_its_vertex():
    f5 = [(t - 0.37) ** 2 for t in (-2, -1, 0, 1, 2)]
    np.testing.assert_allclose(stationary_points(f5), [0.37], atol=1e-12)
    assert stationary_points([1.0] * 5).size == 0  # flat: nothing to move to


def test_one_iteration_finds_the_minimum_of_a_quartic_exactly():
    # 1D: the direction is the axis; one iteration = x0 + 4 steps + up to 3 stationary points
    f = lambda X: np.array([(x - 0.7) ** 2 * (x + 1.1) ** 2 + 0.3 * x for x in np.atleast_2d(X)[:, 0]])
    grid = np.linspace(-3, 3, 600001)
    x_true = grid[np.argmin(f(grid[:, None]))]
    res = minimize_bremermann(f, [0.0], [-10.0], [10.0], budget=8, seed=0, s0=0.05, progress=False)
    assert res.evaluations <= 8 and len(res.history) == 2
    # the exact stationary point, not a grid neighbour: f'(x) = 0 to rounding
    x = res.x[0]
    df = 2 * (x - 0.7) * (x + 1.1) ** 2 + 2 * (x - 0.7) ** 2 * (x + 1.1) + 0.3
    assert abs(df) < 1e-9 and abs(x - x_true) < 1e-4


def test_bremermann_improves_a_quadratic_bowl():
    m = np.array([0.2, 0.8, 0.35, 0.6, 0.5])
    x0 = np.full(5, 0.95)
    f = bowl(m)
    res = minimize_bremermann(f, x0, np.zeros(5), np.ones(5), budget=400, seed=3, progress=False)
    assert res.f < 1e-3 * f(x0)[0]
    best = [h["best_score"] for h in res.history]
    assert all(b1 <= b0 for b0, b1 in zip(best, best[1:]))  # moves only when it improves


@pytest.mark.parametrize("minimize", [minimize_cma, minimize_bremermann])
def test_bounds_are_respected(minimize):
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([0.5, 0.5, 1.0])
    seen = []

    def f(X):
        seen.append(np.array(X))
        return bowl(np.array([-1.0, 0.25, 2.0]))(X)  # minimum outside the box: pushes on the bounds

    kwargs = {"popsize": 6} if minimize is minimize_cma else {"directions": 2}
    res = minimize(f, [0.4, 0.1, 0.5], lo, hi, budget=300, seed=1, progress=False, **kwargs)
    X = np.vstack(seen)
    assert res.evaluations == len(X) <= 300
    assert (X >= lo).all() and (X <= hi).all()
    np.testing.assert_allclose(res.x, [0.0, 0.25, 1.0], atol=0.03)


@pytest.mark.parametrize("minimize", [minimize_cma, minimize_bremermann])
def test_analytic_checkpoint_resume_equals_uninterrupted(minimize, tmp_path):
    f = bowl(np.array([0.3, 0.6, 0.2, 0.9]))
    lo, hi = np.zeros(4), np.ones(4)
    args = (np.full(4, 0.5), lo, hi, 200)
    whole = minimize(f, *args, seed=5, progress=False)
    calls = []

    def flaky(X):
        calls.append(1)
        if len(calls) == 9:
            raise KeyboardInterrupt
        return f(X)

    key = {"problem": "bowl"}
    path = tmp_path / "state.pkl"
    with pytest.raises(KeyboardInterrupt):
        minimize(flaky, *args, seed=5, progress=False, checkpointer=Checkpointer(path, key, every=50))
    assert path.exists()
    resumed = minimize(f, *args, seed=5, progress=False, checkpointer=Checkpointer(path, key, every=50))
    assert resumed.f == whole.f and np.array_equal(resumed.x, whole.x)
    assert [h["best_score"] for h in resumed.history] == [h["best_score"] for h in whole.history]
    with pytest.raises(CheckpointError, match="different problem"):
        minimize(f, *args, seed=5, progress=False, checkpointer=Checkpointer(path, {"problem": "other"}))


def test_a_run_stalls_when_its_best_improved_less_than_the_tolerance_over_its_last_evaluations():
    run_best = [(1, 5.0), (7, 4.0), (13, 3.9), (19, 3.85)]  # (evaluations, best score) per generation
    assert stalled(run_best, 12, 0.2)  # since evaluation 7: 4.0 -> 3.85
    assert not stalled(run_best, 12, 0.1)
    assert not stalled(run_best, 18, 0.2)  # since evaluation 1: 5.0 -> 3.85
    assert not stalled(run_best, 19, 1e9)  # younger than the window: never judged
    for bad in [(0, 0.1), (10, -1.0), (10, float("nan")), 5, (True, 0.1)]:
        with pytest.raises(ValueError, match="stall"):
            check_stall(bad)


def test_cma_restarts_a_stalled_run_from_x0_and_keeps_the_best():
    seen = []

    def plateau(X):  # improves up to x[0] = 0.5, flat beyond: a run gets there and stalls
        X = np.atleast_2d(X)
        seen.append(X.copy())
        return -np.minimum(X[:, 0], 0.5)

    x0, lo, hi = np.array([0.05, 0.5, 0.5]), np.zeros(3), np.ones(3)
    stall = (60, 1e-6)
    res = minimize_cma(plateau, x0, lo, hi, budget=600, seed=4, popsize=6, progress=False, stall=stall)
    assert res.restarts and res.evaluations == sum(len(X) for X in seen) <= 600
    ends = np.cumsum([len(X) for X in seen])
    for r in res.restarts:
        before, after = seen[int(np.searchsorted(ends, r))], seen[int(np.searchsorted(ends, r)) + 1]
        assert before[:, 0].mean() > 0.4  # the stalled run sat on the plateau
        assert abs(after[:, 0].mean() - x0[0]) < 0.15  # the new run samples around x0 (sigma0 0.15)
    assert np.all(np.diff([0] + res.restarts) >= stall[0])
    assert res.f == -0.5 and res.f == min(-np.minimum(X[:, 0], 0.5).min() for X in seen)
    assert "restarted after" in res.stop
    plain = minimize_cma(plateau, x0, lo, hi, budget=600, seed=4, popsize=6, progress=False)
    assert not plain.restarts  # without stall: one run, bit-identical up to the first restart
    first = next(i for i, h in enumerate(res.history) if h["evaluations"] > res.restarts[0])
    assert [h["best_score"] for h in res.history[:first]] == [h["best_score"] for h in plain.history[:first]]


def test_cma_resumes_across_a_restart(tmp_path):
    f = lambda X: -np.minimum(np.atleast_2d(X)[:, 0], 0.5)  # noqa: E731
    args = (np.array([0.05, 0.5]), np.zeros(2), np.ones(2), 300)
    kwargs = dict(seed=1, popsize=6, progress=False, stall=(40, 1e-6))
    whole = minimize_cma(f, *args, **kwargs)
    calls = []

    def flaky(X):
        calls.append(1)
        if len(calls) == 2 + (whole.restarts[0] + 12) // 6:  # after the first restart
            raise KeyboardInterrupt
        return f(X)

    path, key = tmp_path / "state.pkl", {"problem": "plateau"}
    with pytest.raises(KeyboardInterrupt):
        minimize_cma(flaky, *args, checkpointer=Checkpointer(path, key, every=1), **kwargs)
    resumed = minimize_cma(f, *args, checkpointer=Checkpointer(path, key, every=1), **kwargs)
    assert resumed.restarts == whole.restarts and len(whole.restarts) >= 2
    assert resumed.f == whole.f and np.array_equal(resumed.x, whole.x)
    assert [h["best_score"] for h in resumed.history] == [h["best_score"] for h in whole.history]


# ---------------- on the jump ----------------

@pytest.fixture(scope="module")
def start():
    from jumpsim.pose import start_state
    return start_state(100.0)


def weak_start() -> Pattern:
    """The naive squat jump at half its magnitudes: a start any optimizer step can improve on."""
    from jumpsim.optimize.run import naive_start
    naive = naive_start()
    return Pattern(naive.onset, naive.offset, 0.5 * naive.magnitude)


@pytest.mark.parametrize("optimizer", ["cma", "bremermann"])
def test_optimizers_improve_the_apex_height(optimizer):
    res = optimize(optimizer=optimizer, seed=0, budget=40, x0=weak_start(), x0_label="weak", **FAST)
    start_score = res.history[0]["best_score"]  # the starting pattern, evaluated first
    assert res.history[0]["evaluations"] == 1
    assert res.score < start_score
    # the score is -apex plus 1 cm per unit beyond the form limits, measured on a re-simulation
    from jumpsim.pose import start_state
    from jumpsim.simulate import simulate
    model = build()
    _, excess = form_excess(simulate(res.pattern, start_state(100.0), SHORT, model=model), model, MAXIMAL_FORM_LIMITS)
    assert res.metrics["apex_bcm_height_m"] == pytest.approx(-res.score + FORM_APEX_M_PER_UNIT * excess, abs=1e-12)
    assert res.evaluations <= 40
    assert res.provenance == {"objective": "max_height", "squat_percent": 100.0, "height_percent": 100.0,
                              "optimizer": optimizer, "seed": 0, "evaluations": res.evaluations,
                              "start": "weak", "flight_height_m": res.metrics["flight_height_m"],
                              "version": res.provenance["version"]} | (
                                  {"restarts": [], "sigma0": DEFAULT_SIGMA0} if optimizer == "cma" else {})
    lo, hi = Pattern.bounds()
    v = res.pattern.vector()
    assert (v >= lo).all() and (v <= hi).all()


@pytest.mark.parametrize("optimizer", ["cma", "bremermann"])
def test_seeds_reproduce_bit_identical_results(optimizer):
    a, b, c = (optimize(optimizer=optimizer, seed=s, budget=25, x0=weak_start(), **FAST) for s in (7, 7, 8))
    assert np.array_equal(a.pattern.vector(), b.pattern.vector()) and a.score == b.score
    assert [h["best_score"] for h in a.history] == [h["best_score"] for h in b.history]
    assert not np.array_equal(a.pattern.vector(), c.pattern.vector())


def test_checkpoint_resume_gives_the_uninterrupted_result(tmp_path, monkeypatch):
    whole = optimize(optimizer="cma", seed=2, budget=31, out=tmp_path / "whole.json", checkpoint_every=1, **FAST)
    assert not checkpoint_path(tmp_path / "whole.json").exists()  # removed once the pattern is written
    out = tmp_path / "p.json"
    original = MaxHeight.evaluate
    calls = []

    def interrupted(self, X):  # the first call scores the shipped patterns to choose the start
        calls.append(1)
        if len(calls) == 5:
            raise KeyboardInterrupt
        return original(self, X)

    monkeypatch.setattr(MaxHeight, "evaluate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        optimize(optimizer="cma", seed=2, budget=31, out=out, checkpoint_every=1, **FAST)
    monkeypatch.setattr(MaxHeight, "evaluate", original)
    ck = checkpoint_path(out)
    assert ck.exists() and not out.exists()
    assert pickle.loads(ck.read_bytes())["state"]["evaluations"] == 1 + 2 * 6
    with pytest.raises(CheckpointError, match="seed"):
        optimize(optimizer="cma", seed=3, budget=31, out=out, **FAST)
    resumed = optimize(optimizer="cma", seed=2, budget=31, out=out, checkpoint_every=1, **FAST)
    assert np.array_equal(resumed.pattern.vector(), whole.pattern.vector()) and resumed.score == whole.score
    assert resumed.evaluations == whole.evaluations
    assert json.loads(out.read_text()) == json.loads((tmp_path / "whole.json").read_text())
    doc = json.loads(out.read_text())
    assert Pattern.from_dict(doc).vector().tolist() == whole.pattern.vector().tolist()
    assert doc["provenance"]["evaluations"] == whole.evaluations and not ck.exists()


def test_unstable_simulations_score_badly_but_finitely(start, monkeypatch):
    obj = MaxHeight(start, duration=SHORT)
    good = Pattern.holding().vector()
    from jumpsim.simulate import SimulationError
    real = objectives_module.simulate_many

    def flaky(patterns, *a, **k):  # the second pattern of any batch of 3 "goes unstable"
        if len(patterns) == 3:
            raise SimulationError("unstable", [1])
        return real(patterns, *a, **k)

    monkeypatch.setattr(objectives_module, "simulate_many", flaky)
    scores = obj(np.array([good, good, good]))
    assert scores[1] == UNSTABLE_SCORE_MAX and np.isfinite(scores).all()
    assert scores[0] == scores[2] < scores[1]


def test_max_height_scores_do_not_depend_on_its_first_simulation_window(start):
    """MaxHeight simulates up to take-off, first for a window ending 30 ms after the previous
    population's latest take-off: the scores are those of whole simulations, bit for bit, with no
    window, that window, or one that ends before any take-off; the held squat never takes off."""
    shipped = Pattern.from_json(resources.files("jumpsim.data").joinpath("max_height_squat100.json").read_text())
    lo, hi = Pattern.bounds()
    rng = np.random.default_rng(7)
    X = np.clip(shipped.vector() + 0.1 * (hi - lo) * rng.standard_normal((5, len(lo))), lo, hi)
    X = np.vstack([X, Pattern.holding().vector()])
    obj = MaxHeight(start)
    trajs = simulate_robust(obj.patterns(X), start, obj.duration, obj.model, 2)
    whole = [obj.score_trajectory(t).score for t in trajs]
    takeoffs = [t.time[takeoff_index(t)] for t in trajs[:5]]
    assert takeoff_index(trajs[5]) is None and max(takeoffs) + TAKEOFF_WINDOW_MARGIN_S < obj.duration
    assert obj.window_s is None
    first = obj(X)
    assert obj.window_s == max(takeoffs) + TAKEOFF_WINDOW_MARGIN_S
    assert np.array_equal(first, whole) and np.array_equal(obj(X), whole)
    obj.window_s = 0.05
    assert np.array_equal(obj(X), whole)


class FakeJump:
    """A synthetic trajectory: the feet leave the ground at sample k with vertical BCM velocity v."""

    def __init__(self, v, k=150, n=200, dt=0.001, activation=0.5, top=0.9, twist_deg=0.0, spin=0.0, dip=0.0):
        self.time, self.timestep, self.gravity, self.body_weight_n = np.arange(n) * dt, dt, 9.81, 700.0
        self.grf = np.zeros((n, 2, 3))
        self.grf[:k if k is not None else n, :, 2] = 400.0
        self.bcm_vel = np.zeros((n, 3))
        self.bcm_pos = np.zeros((n, 3))
        self.bcm_pos[:, 2] = np.linspace(0.7, top, n)
        if dip:
            self.bcm_pos[1:k - 1, 2] = 0.7 - dip  # it sinks by `dip` (m) at once and rises to take off
        if k is not None:
            self.bcm_vel[max(k - 1, 0):k + 1, 2] = v  # at the samples around the take-off instant
        self.activation = np.full((n, 26), activation)
        self.qpos = np.zeros((n, build().nq))
        self.qpos[:, 3] = 1.0  # upright
        self.qpos[:, self.twist_adr()] = np.radians(twist_deg) * np.clip(np.linspace(0.0, 2.0, n), 0.0, 1.0)[:, None]
        self.qvel = np.zeros((n, build().nv))
        self.qvel[:, 4] = spin  # the whole body turning rigidly about the lateral axis (rad/s)
        self.muscle_force = np.zeros((n, 26))  # slack muscles
        self.muscle_moment = np.zeros((n, build().nv))  # and no joint moments

    @staticmethod
    def twist_adr():
        """qpos addresses of the off-sagittal DOFs (hip adduction, hip rotation, subtalar; both legs)."""
        model = build()
        return [model.jnt_qposadr[model.joint(f"{d}_{s}").id] for d in OFF_SAGITTAL_DOFS for s in "lr"]


def test_target_height_penalty_dominates_effort(start):
    duration = 0.2
    v = 2.5
    flight = v ** 2 / (2 * 9.81)
    on = TargetHeight(start, flight_height_m=flight, duration=duration)
    e = on.score_trajectory(FakeJump(v))
    # effort: force-weighted mean of a^2 (0.25) integrated over the whole window (0.2 s), not to take-off
    assert e.effort == pytest.approx(0.25 * 0.200) and e.score == pytest.approx(e.effort) and e.took_off
    assert on.feasible(e.score)
    near = TargetHeight(start, flight_height_m=flight + 0.0009, duration=duration)
    assert near.score_trajectory(FakeJump(v)).score == pytest.approx(e.effort)  # within 1 mm: no penalty
    edge = TargetHeight(start, flight_height_m=flight + 0.000995, duration=duration)  # the search keeps 10 um
    assert not edge.feasible(edge.score_trajectory(FakeJump(v)).score)                # inside the promised 1 mm
    assert SEARCH_TOLERANCE_M == TOLERANCE_M - 1e-5
    off = TargetHeight(start, flight_height_m=flight + 0.005, duration=duration)
    lazy = off.score_trajectory(FakeJump(v, activation=0.01)).score
    strong = off.score_trajectory(FakeJump(v, activation=1.0)).score
    assert lazy > duration and not off.feasible(lazy)  # worse than any on-target pattern (effort < duration)
    assert lazy == pytest.approx(duration + PENALTY_PER_M * (0.005 - SEARCH_TOLERANCE_M) + 0.2 * 1e-4)
    assert strong - lazy < 1.0  # effort only breaks ties among violators; 1 mm more miss costs 1
    # order of the infeasible: nearer flight heights, then take-off with no flight, then no take-off
    # ordered by the BCM height reached, then unstable
    scores = [off.score_trajectory(t).score for t in (FakeJump(v * 0.9), FakeJump(v * 0.5), FakeJump(-0.1),
                                                      FakeJump(0, k=None, top=1.0), FakeJump(0, k=None, top=0.8))]
    scores.append(off.score_trajectory(None).score)
    assert scores == sorted(scores) and len(set(scores)) == len(scores) and np.isfinite(scores).all()
    assert TargetHeight.from_percent(start, 50, 0.4, duration=duration).target == pytest.approx(0.2)


def test_effort_weights_squared_activation_alike_by_force_or_by_muscle_volume(start):
    """One muscle group fully active, the rest off: its share of the effort is its share of the weights,
    1 per muscle (activation: 2 of 26 muscles), F_max (force) or F_max x L_opt (volume; the soleus's
    5 cm fibres, shorter than the force-weighted mean of 7 cm, make its volume share smaller than its
    force share, the vasti's 9 cm ones larger)."""
    model = build()
    table = MuscleTable.of(model)
    flight = 2.5 ** 2 / (2 * 9.81)
    for group in ("SOLEU", "VASTI"):
        on = np.array([model.actuator(i).name.startswith(group + "_") for i in range(model.nu)])
        jump = FakeJump(2.5, activation=0.0)
        jump.activation[:, on] = 1.0
        share = {}
        for effort, weights in (("activation", np.ones(model.nu)), ("force", table.f_max),
                                ("volume", table.f_max * table.l_opt)):
            e = TargetHeight(start, flight, effort=effort, duration=0.2).score_trajectory(jump)
            assert e.effort == pytest.approx(weights[on].sum() / weights.sum() * 0.2, rel=1e-12)
            share[effort] = e.effort
        assert share["activation"] == pytest.approx(2 / 26 * 0.2, rel=1e-12)  # one muscle per leg
        assert (share["volume"] < share["force"]) == (group == "SOLEU")
    with pytest.raises(ValueError, match=r"effort = 'work'.*activation \| force \| volume"):
        TargetHeight(start, flight, effort="work")


def test_flight_rotation_of_a_rigidly_spinning_body_is_its_spin_times_the_flight_time():
    v, spin = 2.0, 0.5
    got = flight_rotation_deg(FakeJump(v, spin=spin))
    assert got == pytest.approx(np.degrees(spin * 2 * v / 9.81), rel=1e-9)  # L / I = spin for a rigid body
    assert flight_rotation_deg(FakeJump(v, spin=-spin)) == pytest.approx(got)
    assert flight_rotation_deg(FakeJump(0, k=None, spin=spin)) == 0.0  # no flight, no rotation


def test_take_off_is_the_instant_the_grf_falls_to_1_percent_of_body_weight_between_samples():
    """The GRF falls linearly to 0 at t_end over 0.1 s while the BCM decelerates at g: take-off is
    when it reaches 1% BW, 1 ms before t_end, wherever that falls between the 1 ms samples, and the
    flight height is v there squared over 2g, so it moves with t_end continuously (the first sample
    below 1% BW would make it jump by v g dt / g = 2.5 mm per sample)."""
    flights = []
    for t_end in 0.150 + 0.001 * np.linspace(0.0, 1.0, 11):
        jump = FakeJump(2.5)
        t = jump.time
        jump.grf[:, :, 2] = 0.5 * 700.0 * np.clip((t_end - t) / 0.1, 0.0, None)[:, None]
        jump.bcm_vel[:, 2] = 2.5 - 9.81 * (t - t_end)
        state = takeoff(jump)
        assert state.time_s == pytest.approx(t_end - 0.001, abs=1e-12)
        assert state.vertical_velocity_mps == pytest.approx(2.5 + 9.81 * 0.001, abs=1e-12)
        assert state.bcm_height_m == pytest.approx(np.interp(t_end - 0.001, t, jump.bcm_pos[:, 2]), abs=1e-12)
        flights.append(flight_height(jump))
    assert flights == pytest.approx([(2.5 + 9.81 * 0.001) ** 2 / (2 * 9.81)] * 11, abs=1e-12)
    assert takeoff(FakeJump(0, k=None)) is None and flight_height(FakeJump(0, k=None)) == 0.0


def test_countermovement_is_the_bcm_dip_below_the_start_before_take_off():
    jump = FakeJump(2.0)  # take-off at 150 ms
    t = jump.time
    jump.bcm_pos[:, 2] = 0.7 - 0.013 * np.sin(np.pi * np.clip(t / 0.1, 0.0, 1.0)) + 3.0 * np.clip(t - 0.1, 0.0, None)
    jump.bcm_pos[170:, 2] = 0.5  # after take-off (a landing) does not count
    assert countermovement(jump) == pytest.approx(0.013, rel=1e-3)
    assert countermovement(FakeJump(2.0)) == 0.0  # rising all the way
    assert countermovement(FakeJump(0, k=None, top=0.6)) == pytest.approx(0.1)  # no take-off: the whole window


def test_joint_extension_timing_of_known_velocity_ramps():
    """Hip extension (-flexion velocity) ramping 0 -> 1000 deg/s over 50..150 ms, ankle plantar
    flexion (-dorsiflexion) 0 -> 500 deg/s over 100..150 ms, knee still; take-off at 150 ms."""
    jump, model = FakeJump(2.0), build()
    dof = lambda joint: model.jnt_dofadr[model.joint(joint).id]  # noqa: E731
    t = jump.time
    jump.qvel[:, dof("hip_flexion_r")] = -np.radians(1000.0) * np.clip((t - 0.05) / 0.1, 0.0, 1.0)
    jump.qvel[:, dof("ankle_angle_r")] = -np.radians(500.0) * np.clip((t - 0.10) / 0.05, 0.0, 1.0)
    onset, when, peak = joint_extension(jump)
    assert onset["hip"] == pytest.approx(0.05 + 0.1 * EXTENSION_ONSET_DPS / 1000.0, abs=0.0011)
    assert onset["ankle"] == pytest.approx(0.10 + 0.05 * EXTENSION_ONSET_DPS / 500.0, abs=0.0011)
    assert onset["knee"] is None  # it never extends
    assert when["hip"] == when["ankle"] == pytest.approx(0.149)  # the last sample on the ground
    assert peak["hip"] == pytest.approx(990.0) and peak["ankle"] == pytest.approx(490.0)


@pytest.mark.parametrize("measure", ["off_sagittal_deg", "flight_rotation_deg", "countermovement_mm"])
def test_form_beyond_its_limit_is_penalised(start, measure):
    limit = FORM_LIMITS[measure]
    spin_per_deg = np.radians(1.0) / (2 * 2.5 / 9.81)  # rad/s that turn the body 1 deg in the flight

    def jump(v, units):
        if measure == "off_sagittal_deg":
            return FakeJump(v, twist_deg=units)
        if measure == "flight_rotation_deg":
            return FakeJump(v, spin=units * spin_per_deg)
        return FakeJump(v, dip=units / 1000.0)

    obj = MaxHeight(start, duration=0.2)
    straight = obj.score_trajectory(jump(2.5, 0))
    assert obj.score_trajectory(jump(2.5, limit - 1)).score == pytest.approx(straight.score)  # within: free
    bad = obj.score_trajectory(jump(2.5, limit + 5))
    assert bad.form[measure] == pytest.approx(limit + 5)
    assert bad.score == pytest.approx(straight.score + 5 * FORM_APEX_M_PER_UNIT)
    assert obj.score_trajectory(jump(2.5, 400)).score < UNSTABLE_SCORE_MAX  # capped, finite
    on = TargetHeight(start, flight_height_m=2.5 ** 2 / (2 * 9.81), duration=0.2)
    assert on.feasible(on.score_trajectory(jump(2.5, limit - 1)).score)
    e = on.score_trajectory(jump(2.5, limit + 5))  # 5 units count as 5 mm of miss
    assert not on.feasible(e.score)
    assert e.score == pytest.approx(0.2 + PENALTY_PER_M * (5 * FORM_MISS_M_PER_UNIT - SEARCH_TOLERANCE_M) + e.effort)


def test_a_maximal_jump_that_pushes_the_hip_until_take_off_is_penalised(start):
    """The muscles' net hip moment extends the hip until `late_s` before take-off: each ms of extending
    hip moment within 5 ms of take-off costs 1 cm of apex, and so does each degree of hip flexion at
    take-off beyond 8.5 (the maximal jump only); a sub-maximal jump is free of both."""
    model = build()
    hip, hip_dof = model.jnt_qposadr[model.joint("hip_flexion_r").id], model.jnt_dofadr[model.joint("hip_flexion_r").id]

    def jump(late_s, hip_deg=0.0, k=150, dt=0.001):
        j = FakeJump(2.5, k=k, dt=dt)
        j.muscle_moment[:k - int(round(late_s / dt)) + 1, hip_dof] = -100.0  # extending: hip flexion is positive
        j.muscle_moment[:, hip_dof + 1] = -100.0  # an adducting moment does not count
        j.qpos[:, hip] = np.radians(hip_deg)
        return j

    assert hip_push_lead_s(jump(0.0), model, HIP_LEAD_S) == 0.0
    obj = MaxHeight(start, duration=0.2)
    early = obj.score_trajectory(jump(0.006))
    assert early.form["hip_extending_late_ms"] == 0.0
    late = obj.score_trajectory(jump(0.002))
    assert late.form["hip_extending_late_ms"] == pytest.approx(3.0)
    assert late.score == pytest.approx(early.score + 3 * FORM_APEX_M_PER_UNIT)
    assert obj.score_trajectory(jump(0.006, hip_deg=8.0)).score == pytest.approx(early.score)
    flexed = obj.score_trajectory(jump(0.006, hip_deg=12.5))
    assert flexed.form["hip_at_takeoff_deg"] == pytest.approx(12.5)
    assert flexed.score == pytest.approx(early.score + (12.5 - MAXIMAL_FORM_LIMITS["hip_at_takeoff_deg"])
                                         * FORM_APEX_M_PER_UNIT)
    on = TargetHeight(start, flight_height_m=2.5 ** 2 / (2 * 9.81), duration=0.2)
    assert on.feasible(on.score_trajectory(jump(0.0, hip_deg=20.0)).score)


def test_max_height_scores_are_finite_and_ordered(start):
    obj = MaxHeight(start, duration=0.2)
    jump = obj.score_trajectory(FakeJump(2.0, top=0.95))
    ground = obj.score_trajectory(FakeJump(0, k=None, top=0.95))
    lower = obj.score_trajectory(FakeJump(0, k=None, top=0.85))
    unstable = obj.score_trajectory(None)
    assert jump.score < ground.score < lower.score < unstable.score == UNSTABLE_SCORE_MAX
    assert ground.score == pytest.approx(-0.95)


def test_effort_of_a_simulated_pattern(start):
    from jumpsim.optimize.run import naive_start
    example = naive_start()
    e = TargetHeight(start, flight_height_m=0.3, duration=SHORT).evaluate(example.vector()[None])[0]
    assert 0 < e.effort < SHORT and np.isfinite(e.score)


def test_target_height_run_writes_pattern_with_provenance(tmp_path):
    out = tmp_path / "sub.json"
    res = optimize(height_percent=60, optimizer="bremermann", seed=1, budget=20, max_height_m=0.02,
                   out=out, **FAST)
    assert res.target_flight_height_m == pytest.approx(0.012)
    assert res.effort is not None and res.effort > 0
    doc = json.loads(out.read_text())
    prov = doc["provenance"]
    assert prov["objective"] == "target_height" and prov["height_percent"] == 60.0 and prov["timing"] == "maximal"
    assert prov["effort"] == DEFAULT_EFFORT == "activation"
    assert set(prov["gains"]) == {"monoarticular", "biarticular"} and prov["start"].endswith("amplitudes x 0.6")
    Pattern.from_dict(doc)


def start_candidate_scores(squat: float, duration: float) -> dict[str, float]:
    """The maximal-jump score from the squat of every shipped maximal pattern and of the blends of
    the two shipped squats around it, by start label."""
    from jumpsim.optimize.run import BLEND_WEIGHTS, shipped_max_pattern_name, shipped_max_squats
    from jumpsim.pose import start_state
    vectors = {shipped_max_pattern_name(s): Pattern.from_json(resources.files("jumpsim.data").joinpath(
        shipped_max_pattern_name(s)).read_text()).vector() for s in shipped_max_squats()}
    lower = [s for s in shipped_max_squats() if s < squat]
    upper = [s for s in shipped_max_squats() if s > squat]
    if lower and upper:
        a, b = shipped_max_pattern_name(lower[-1]), shipped_max_pattern_name(upper[0])
        for w in BLEND_WEIGHTS:
            vectors[f"{1 - w:g} x {a} + {w:g} x {b}"] = (1 - w) * vectors[a] + w * vectors[b]
    scores = MaxHeight(start_state(squat), duration=duration)(np.array(list(vectors.values())))
    return dict(zip(vectors, scores))


@pytest.mark.parametrize("squat", [80, 87, 95, 100, 126, 130])
def test_maximal_search_starts_from_the_best_scoring_shipped_pattern_or_blend(squat):
    from jumpsim.optimize.run import _default_max_start, shipped_max_pattern_name, shipped_max_squats
    from jumpsim.pose import start_state
    from jumpsim.simulate import DEFAULT_DURATION_S  # whole jumps: the 130% one pushes off for 0.49 s
    assert shipped_max_squats() == [80, 90, 100, 110, 120, 130]
    pattern, label = _default_max_start(squat, MaxHeight(start_state(squat)))
    scores = start_candidate_scores(squat, DEFAULT_DURATION_S)
    assert scores[label] == min(scores.values())
    if squat in shipped_max_squats():  # each shipped pattern is the best of them at its own squat
        assert label == shipped_max_pattern_name(squat)
    if squat == 95:  # the even blend of the 90% and 100% patterns beats both (docs/optimal-jumps.md)
        assert label == "0.5 x max_height_squat90.json + 0.5 x max_height_squat100.json"
    assert MaxHeight(start_state(squat))(pattern.vector()[None])[0] == scores[label]


def test_maximal_search_from_an_unshipped_squat_is_at_least_its_best_start():
    res = optimize(squat_percent=95, optimizer="cma", seed=0, budget=13, **FAST)
    scores = start_candidate_scores(95, SHORT)
    assert res.provenance["start"] == min(scores, key=scores.get)
    assert res.score <= min(scores.values())
    assert res.provenance["sigma0"] == REFINE_SIGMA0  # it refines a good jump


def test_cma_steps_small_only_from_a_good_default_start(monkeypatch):
    from jumpsim.optimize import run as run_module
    given = optimize(squat_percent=95, optimizer="cma", seed=0, budget=13, x0=weak_start(), **FAST)
    assert given.provenance["sigma0"] == DEFAULT_SIGMA0  # a given start may be anything
    monkeypatch.setattr(run_module, "_shipped_max_pattern", lambda squat: None)  # as if none were shipped
    naive = optimize(squat_percent=95, optimizer="cma", seed=0, budget=13, **FAST)
    assert naive.provenance["start"] == "naive squat jump" and naive.provenance["sigma0"] == DEFAULT_SIGMA0
    bremermann = optimize(squat_percent=95, optimizer="bremermann", seed=0, budget=13, **FAST)
    assert "sigma0" not in bremermann.provenance


def test_motor_program_keeps_the_timing_and_scales_each_class(start):
    from jumpsim.model import GROUPS
    from jumpsim.optimize.run import naive_start
    from jumpsim.optimize.space import BIARTICULAR, MotorProgram
    program = naive_start()
    space = MotorProgram(program)
    assert space.size == 2 and [b.tolist() for b in space.bounds()] == [[0, 0], [1, 1]]
    p = space.pattern([0.5, 0.25])
    assert np.array_equal(p.onset, program.onset) and np.array_equal(p.offset, program.offset)
    for i, g in enumerate(GROUPS):
        assert p.magnitude[i] == pytest.approx(program.magnitude[i] * (0.25 if g in BIARTICULAR else 0.5))
    assert set(BIARTICULAR) == {"RECTF", "HAMST", "GASTR"}
    assert np.array_equal(space.pattern([1.0, 1.0]).magnitude, program.magnitude)
    assert space.describe([0.5, 1.2]) == {"gains": {"monoarticular": 0.5, "biarticular": 1.0}}
    with pytest.raises(ValueError, match="2 numbers"):
        TargetHeight(start, 0.2, duration=SHORT, space=space)(np.zeros((1, 39)))


def test_free_timing_searches_every_parameter(tmp_path):
    res = optimize(height_percent=60, optimizer="cma", seed=1, budget=13, max_height_m=0.02, timing="free",
                   out=tmp_path / "free.json", **FAST)
    assert res.provenance["timing"] == "free" and "gains" not in res.provenance
    assert res.provenance["start"] == "maximal pattern, magnitudes x 0.6"
    written = Pattern.from_json((tmp_path / "free.json").read_text())
    assert np.array_equal(written.vector(), res.pattern.vector())


def test_target_height_without_a_known_maximum_optimizes_it_first(tmp_path, monkeypatch):
    from jumpsim.optimize import run as run_module
    monkeypatch.setattr(run_module, "_shipped_max_pattern", lambda squat: None)  # as if none were shipped
    out = tmp_path / "sub.json"
    res = optimize(height_percent=80, optimizer="cma", seed=0, budget=13, out=out, **FAST)
    stage = json.loads((tmp_path / "sub.json.max_height.json").read_text())
    assert stage["provenance"]["objective"] == "max_height"
    assert res.provenance["objective"] == "target_height" and res.target_flight_height_m is not None


def test_target_height_uses_the_shipped_maximal_pattern(tmp_path):
    out = tmp_path / "sub.json"
    res = optimize(height_percent=80, optimizer="cma", seed=0, budget=13, out=out, **FAST)
    assert not (tmp_path / "sub.json.max_height.json").exists()
    assert res.provenance["objective"] == "target_height" and res.target_flight_height_m is not None


@pytest.mark.parametrize("squat, height, optimizer", [(80, 50, "cma"), (130, 99.5, "bremermann"), (87.5, 63, "cma")])
def test_target_heights_work_across_the_ranges(squat, height, optimizer, tmp_path):
    """The ends of both ranges and an unshipped squat (whose maximal jump is optimized first): the
    target is height% of that maximal flight height, the pattern file says what was asked. (The
    whole 0.6 s: from the 130% squat the maximal jump pushes off for 0.49 s.)"""
    out = tmp_path / "p.json"
    res = optimize(squat, height, optimizer=optimizer, seed=0, budget=13, out=out, progress=False, popsize=6)
    prov = json.loads(out.read_text())["provenance"]
    assert prov["squat_percent"] == squat and prov["height_percent"] == height and prov["optimizer"] == optimizer
    maximal = json.loads((tmp_path / "p.json.max_height.json").read_text()) if squat == 87.5 else None
    if maximal is not None:  # the maximal stage's flight is what the target scales
        assert res.target_flight_height_m == pytest.approx(height / 100 * maximal["provenance"]["flight_height_m"])
    assert 0 < res.target_flight_height_m < 0.45
    lo, hi = Pattern.bounds()
    assert np.all((lo <= res.pattern.vector()) & (res.pattern.vector() <= hi))


@pytest.mark.parametrize("kwargs, match", [
    ({"squat_percent": 79}, r"squat_percent = 79: out of range, allowed \[80, 130\]"),
    ({"squat_percent": 131.5}, r"squat_percent = 131.5: out of range, allowed \[80, 130\]"),
    ({"squat_percent": "100"}, r"squat_percent = '100': must be a number in \[80, 130\]"),
    ({"height_percent": 49}, r"height_percent = 49: out of range, allowed \[50, 100\]"),
    ({"height_percent": 100.5}, r"height_percent = 100.5: out of range, allowed \[50, 100\]"),
    ({"height_percent": float("nan")}, r"height_percent = nan: must be a number"),
    ({"optimizer": "nelder-mead"}, r"optimizer = 'nelder-mead': allowed cma \| bremermann"),
    ({"timing": "relative"}, r"timing = 'relative': allowed maximal \| free"),
    ({"budget": 0}, r"budget = 0: must be a positive integer"),
    ({"budget": 10.5}, r"budget = 10.5: must be a positive integer"),
    ({"budget": True}, r"budget = True: must be a positive integer"),
    ({"seed": -1}, r"seed = -1: must be an integer"),
    ({"max_height_m": -0.1}, r"max_height_m = -0.1: out of range"),
    ({"out": "/nonexistent-dir/p.json"}, r"does not exist"),
])
def test_bad_inputs_raise_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        optimize(progress=False, **kwargs)
