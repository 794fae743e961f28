"""Start postures in static equilibrium.

    from jumpsim.pose import typical_squat, start_state
    start = typical_squat()        # StartState: qpos, muscle states, holding activations
    deep = start_state(80)         # BCM at 80% of the typical squat's height
    stand = standing_start()       # the countermovement jump's start: standing, knees nearly straight

A posture of the family is fixed by its knee flexion (both legs alike): kinematically, the heels and
forefeet are level, the trunk (hip centre -> HAT COM) is parallel to the shanks and the BCM is above
the middle of the feet (`_Posture.family`). Then one static optimization (scipy SLSQP, `hold`)
finds the holding activations of every group with the least sum of squares and, with them, how the body settles
on its feet (pelvis height on the loaded springs, trunk lean near the family's, ankle, subtalar and
toe angles, hip adduction and rotation near 0) such that every generalized force balances; every CE
is at muscle-tendon equilibrium. The package ships the solutions every 0.5 %; a squat between two of
them is their interpolation, polished into the same equilibrium (`_between_shipped`). The standing
start of the countermovement jump is the same family's member at STANDING_KNEE_FLEXION_DEG, held by
the same static optimization, and shipped solved too (standing_start.json).
"""
from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import brentq, least_squares, minimize
from threadpoolctl import threadpool_limits

from jumpsim import native
from jumpsim.checks import number_in
from jumpsim.ranges import SQUAT_RANGE
from jumpsim.model import (GROUPS, LEG_DOFS, SIDES, body_outputs, body_weight_n, build, model_fingerprint, scratch_data,
                           timestep_default)
from jumpsim.muscles import MuscleTable, both_legs, equilibrium_fiber_lengths, geometry

TYPICAL_KNEE_FLEXION_DEG = 95.0  # Mitchell et al. 2017: squat-jump start 98.7 +- 11.2 deg
# The countermovement jump's start: standing with the knees nearly straight, as people stand. Not
# quite straight: a flexed knee is one gravity folds once its extensors let go (released at once,
# the BCM sinks 8 mm in 0.2 s at 3 deg, 12 mm at 5 deg, 22 mm at 10 deg; docs/cmj.md).
STANDING_KNEE_FLEXION_DEG = 5.0

# Unknowns of the static optimization besides the activations (one per group, both legs alike). The thigh's
# inclination comes from the posture family; these settle with the muscles.
_SETTLING = ("z", "lean", "ankle_angle", "subtalar_angle", "mtp_angle", "hip_adduction", "hip_rotation")
_SETTLING_SCALE = np.array([0.01, 0.1, 0.02, 0.02, 0.1, 0.05, 0.05])
_ACTIVATION_SCALE = 0.1
_SCALE = np.concatenate([_SETTLING_SCALE, np.full(len(GROUPS), _ACTIVATION_SCALE)])  # of hold's unknowns
_SETTLING_SPAN = np.array([0.02, 0.3, 0.05, 0.15, 0.3, 0.3, 0.4])
# The posture keeps to the family: a deviation of this size (rad) costs as much as one muscle fully
# active. Trunk lean from the family; hip adduction and rotation from 0 (knees over the feet).
_PRIOR_RAD = {"lean": 0.05, "hip_adduction": 0.1, "hip_rotation": 0.1}
# equilibrium residuals: the foot joints' as lever-arm errors of the foot load, the others' in 10 N m
_FOOT_DOFS = ("ankle_angle", "subtalar_angle", "mtp_angle")
_MUSCLE_DOFS = ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle")
_RESIDUAL_TOLERANCE_NM = 1e-3
# the polish of an interpolated start squat: its tolerance, at most this many Newton steps, the
# forward-difference step in the scaled unknowns
_POLISH_TOLERANCE_NM = 1e-5
_POLISH_ITERATIONS = 6
_POLISH_DIFFERENCE = 1e-7


class EquilibriumError(RuntimeError):
    """No static equilibrium was found for the requested posture."""


@dataclass
class StartState:
    """A posture held in static equilibrium: everything a simulation starts from."""
    qpos: np.ndarray
    act: np.ndarray            # per muscle (q, L_CE), actuator order
    plugin_state: np.ndarray   # friction-spring stretches of the contact points
    holding: np.ndarray        # excitations (= activations) that hold the posture, one per group (GROUPS)
    knee_flexion_deg: float
    bcm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    residual_nm: float = 0.0   # largest leg moment left unbalanced (N m)

    def joint_angles_deg(self, model: mujoco.MjModel | None = None) -> dict[str, float]:
        model = model or build()
        out = {}
        for j in range(1, model.njnt):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
            out[name] = math.degrees(self.qpos[model.jnt_qposadr[j]])
        return out

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}

    @classmethod
    def from_dict(cls, doc: dict) -> "StartState":
        return cls(**{k: (np.asarray(v, float) if isinstance(v, list) else v) for k, v in doc.items()})

    def to_data(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        mujoco.mj_resetData(model, data)
        data.qpos[:] = self.qpos
        data.act[:] = self.act
        data.plugin_state[:len(self.plugin_state)] = self.plugin_state  # a controller's state after: 0
        data.ctrl[:] = both_legs(self.holding)
        mujoco.mj_forward(model, data)

    def physics_state(self, model: mujoco.MjModel) -> np.ndarray:
        """The full MuJoCo physics state (mjSTATE_FULLPHYSICS) of this start."""
        data = scratch_data(model)
        self.to_data(model, data)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, state, spec)
        return state


class _Posture:
    """A symmetric posture on its feet: sets it, settles it, gives what still needs holding."""

    def __init__(self, model: mujoco.MjModel, knee_angle: float):
        self.model = model
        self.data = mujoco.MjData(model)
        self.table = MuscleTable.of(model)
        jid = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        self.qadr = {(d, s): model.jnt_qposadr[jid(f"{d}_{s}")] for d in LEG_DOFS for s in SIDES}
        self.dadr = {d: model.jnt_dofadr[jid(f"{d}_r")] for d in LEG_DOFS}
        sid = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n)  # noqa: E731
        self.medial = [sid("contact_r_heel_medial"), sid("contact_r_met1")]
        self.lateral = [sid("contact_r_heel_lateral"), sid("contact_r_met5")]
        self.heel, self.fore = [self.medial[0], self.lateral[0]], [self.medial[1], self.lateral[1]]
        self.contacts = [i for i in range(model.nsite) if model.site(i).name.startswith("contact_")]
        bid = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
        self.hat, self.thigh, self.shank, self.foot = (bid(n) for n in ("HAT", "thigh_r", "shank_r", "foot_r"))
        self.weight = body_weight_n(model)
        tilt = -knee_angle / 3.0
        # the posture: thigh flexion from the vertical, trunk lean, pelvis height, and the leg angles
        self.p = {"thigh": -knee_angle - tilt, "lean": tilt, "z": 1.0, "hip_adduction": 0.0,
                  "hip_rotation": 0.0, "knee_angle": knee_angle, "ankle_angle": tilt,
                  "subtalar_angle": 0.0, "mtp_angle": 0.0}
        self.activation = np.full(len(GROUPS), native.load().jumpsim_minimal_activation())

    def apply(self, **changes) -> None:
        """Writes the posture (with changes) and the activations into data; CEs at equilibrium."""
        self.p.update(changes)
        p, d = self.p, self.data
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qpos[2] = p["z"]
        d.qpos[3:7] = [math.cos(p["lean"] / 2), 0.0, math.sin(p["lean"] / 2), 0.0]  # forward lean about +y
        for s in SIDES:
            d.qpos[self.qadr["hip_flexion", s]] = p["thigh"] + p["lean"]  # the lean rotates the trunk only
            for dof in LEG_DOFS[1:]:
                d.qpos[self.qadr[dof, s]] = p[dof]
        a = both_legs(self.activation)
        d.act[0::2] = a
        d.ctrl[:] = a
        l_mtu, _ = geometry(self.model, d)
        d.act[1::2] = equilibrium_fiber_lengths(self.table, l_mtu, a)
        d.qacc[:] = 0.0
        mujoco.mj_inverse(self.model, d)

    def vertical_grf(self) -> float:
        """Both feet's vertical ground reaction force (N) in the applied posture."""
        return float(body_outputs(self.model, self.data.sensordata).grf[:, 2].sum())

    def carry_weight(self) -> None:
        """Pelvis height at which the contact springs carry the body weight."""
        def excess(z):
            self.apply(z=z)
            return self.vertical_grf() / self.weight - 1.0

        self.apply(z=1.0)
        top = 1.0 - min(self.data.site_xpos[s, 2] for s in self.contacts) + 0.01
        self.apply(z=brentq(excess, top - 0.05, top, xtol=1e-13))

    def family(self) -> None:
        """The posture family (kinematic): heels and forefoot level (feet flat, also medial to lateral),
        the trunk (hip centre -> HAT COM) parallel to the shank (ankle -> knee), the BCM above the
        middle of the contact points."""
        d = self.data
        angle = lambda v: math.atan2(v[0], v[2])  # noqa: E731

        def residual(u):
            self.apply(thigh=u[0], lean=u[1], ankle_angle=u[2], subtalar_angle=u[3])
            trunk = d.xipos[self.hat] - d.xpos[self.thigh]
            shank = d.xpos[self.shank] - d.xpos[self.foot]
            z = d.site_xpos[:, 2]
            return np.array([
                (z[self.heel].mean() - z[self.fore].mean()) / 0.001,
                (z[self.medial].mean() - z[self.lateral].mean()) / 0.001,
                (angle(trunk) - angle(shank)) / 0.01,
                (d.subtree_com[self.hat, 0] - d.site_xpos[self.contacts, 0].mean()) / 0.001])

        p = self.p
        least_squares(residual, [p["thigh"], p["lean"], p["ankle_angle"], p["subtalar_angle"]],
                      x_scale=0.1, xtol=1e-12, ftol=1e-12)
        self.carry_weight()

    def equilibrium(self, x: np.ndarray) -> np.ndarray:
        """Static-equilibrium residuals of the settling unknowns and activations x, in smooth
        normalised forms: log of (vertical GRF / weight); the pelvis pitch moment and the ankle,
        subtalar and toe moments as lever-arm errors (cm) of the loads they balance; the hip and
        knee moments in units of 10 N m."""
        n = len(_SETTLING)
        self.activation = x[n:]
        self.apply(**dict(zip(_SETTLING, x[:n])))
        d = self.data
        fz = self.vertical_grf()
        if fz <= 1e-9:
            return np.full(2 + len(_FOOT_DOFS) + len(_MUSCLE_DOFS), 50.0)
        f = d.qfrc_inverse
        foot = self.weight / 2.0
        return np.array([math.log(fz / self.weight), f[4] / self.weight / 0.01,
                         *(f[self.dadr[dof]] / foot / 0.01 for dof in _FOOT_DOFS),
                         *(f[self.dadr[dof]] / 10.0 for dof in _MUSCLE_DOFS)])

    def hold(self) -> None:
        """Static optimization: least squared activations such that the posture, settled on its
        feet, is in equilibrium on every DOF (SLSQP, equality constraints; scaled unknowns)."""
        n = len(_SETTLING)
        q_min = native.load().jumpsim_minimal_activation()
        start = np.array([self.p[k] for k in _SETTLING])
        scale = _SCALE
        x0 = np.concatenate([start, np.full(len(GROUPS), 0.05)]) / scale
        bounds = [((lo - w) / s, (lo + w) / s) for lo, w, s in zip(start, _SETTLING_SPAN, _SETTLING_SCALE)]
        bounds += [(q_min / _ACTIVATION_SCALE, 1.0 / _ACTIVATION_SCALE)] * len(GROUPS)
        prior_at = np.array([_SETTLING.index(k) for k in _PRIOR_RAD])
        prior_target = np.array([x0[_SETTLING.index("lean")], 0.0, 0.0])
        prior_w = np.array([(_SETTLING_SCALE[i] / tol) ** 2 for i, tol in zip(prior_at, _PRIOR_RAD.values())])

        def cost(y):
            dev = y[prior_at] - prior_target
            return 0.01 * float(y[n:] @ y[n:]) + float(prior_w @ dev ** 2)

        def grad(y):
            g = np.concatenate([np.zeros(n), 0.02 * y[n:]])
            g[prior_at] = 2 * prior_w * (y[prior_at] - prior_target)
            return g

        res = minimize(cost, x0, jac=grad,
                       constraints=[{"type": "eq", "fun": lambda y: self.equilibrium(y * scale)}],
                       bounds=bounds, method="SLSQP", options={"maxiter": 500, "ftol": 1e-14})
        self.equilibrium(res.x * scale)

    def unknowns(self, state: "StartState") -> np.ndarray:
        """A solved state's posture (the family's thigh and knee angles, then _SETTLING) and holding
        activations: what apply() wrote, read back from its qpos."""
        q = state.qpos
        lean = 2.0 * math.atan2(q[5], q[3])
        p = {"z": q[2], "lean": lean, **{d: q[self.qadr[d, "r"]] for d in LEG_DOFS}}
        p["thigh"] = p["hip_flexion"] - lean
        return np.concatenate([[p[k] for k in ("thigh", "knee_angle", *_SETTLING)], state.holding])

    def polish(self, unknowns: np.ndarray) -> bool:
        """From these unknowns (as `unknowns` gives them), Gauss-Newton steps of least norm in hold's
        scaled unknowns (the family's two angles fixed) until every generalized force balances to
        _POLISH_TOLERANCE_NM: a neighbouring solution moved into equilibrium, near where hold() would
        end. Whether it converged."""
        self.apply(thigh=unknowns[0], knee_angle=unknowns[1])
        y = unknowns[2:] / _SCALE
        q_min = native.load().jumpsim_minimal_activation()
        lo = np.concatenate([np.full(len(_SETTLING), -np.inf), np.full(len(GROUPS), q_min)]) / _SCALE
        hi = np.concatenate([np.full(len(_SETTLING), np.inf), np.ones(len(GROUPS))]) / _SCALE
        r = self.equilibrium(y * _SCALE)
        for _ in range(_POLISH_ITERATIONS):
            if self.residual_nm() <= _POLISH_TOLERANCE_NM:
                return True
            free = np.nonzero((y > lo) & (y < hi))[0]  # an activation at its bound stays there, as in hold()
            jac = np.empty((len(r), len(free)))
            for j, i in enumerate(free):  # forward differences
                step = np.zeros(len(y))
                step[i] = _POLISH_DIFFERENCE
                jac[:, j] = (self.equilibrium((y + step) * _SCALE) - r) / _POLISH_DIFFERENCE
            y[free] -= jac.T @ np.linalg.solve(jac @ jac.T, r)
            y = np.clip(y, lo, hi)
            r = self.equilibrium(y * _SCALE)
        return self.residual_nm() <= _POLISH_TOLERANCE_NM

    def residual_nm(self) -> float:
        """Largest generalized force (N m; N for the pelvis) that the posture still needs."""
        return float(np.max(np.abs(self.data.qfrc_inverse)))

    def state(self, knee_flexion_deg: float) -> "StartState":
        """The posture as it is applied, as a start state."""
        d = self.data
        return StartState(qpos=d.qpos.copy(), act=d.act.copy(), plugin_state=np.zeros(self.model.npluginstate),
                          holding=self.activation.copy(), knee_flexion_deg=knee_flexion_deg,
                          bcm=d.subtree_com[self.hat].copy(), residual_nm=self.residual_nm())


def _one_blas_thread(solver):
    """The solver run with one BLAS thread: with several, the reductions in LAPACK round differently
    and the static optimization ends elsewhere (by 1e-7 of a coordinate), so a start squat, and every
    jump from it, would depend on the machine's thread count (a Dask worker runs with one)."""
    @functools.wraps(solver)
    def run(*args):
        with threadpool_limits(limits=1):
            return solver(*args)
    return run


def _solve(knee_flexion_deg: float, model: mujoco.MjModel) -> StartState:
    post = _Posture(model, -math.radians(knee_flexion_deg))
    post.family()
    post.hold()
    worst = post.residual_nm()
    if worst > _RESIDUAL_TOLERANCE_NM:
        raise EquilibriumError(f"no static equilibrium at {knee_flexion_deg:.1f} deg knee flexion "
                               f"(a generalized force of {worst:.3g} N m left over)")
    return post.state(knee_flexion_deg)


@functools.cache
@_one_blas_thread
def _typical(timestep: float) -> StartState:
    return _solve(TYPICAL_KNEE_FLEXION_DEG, build(timestep))


def typical_squat(model: mujoco.MjModel | None = None) -> StartState:
    """The typical start squat (100%) in static equilibrium: start_state(100)."""
    return start_state(100.0, model)


@functools.cache
@_one_blas_thread
def _standing(timestep: float) -> float:
    post = _Posture(build(timestep), 0.0)
    post.apply(thigh=0.0, lean=0.0, ankle_angle=0.0)
    post.carry_weight()
    return float(post.data.subtree_com[post.hat, 2])


def standing_bcm_height(model: mujoco.MjModel | None = None) -> float:
    """BCM height of the upright posture (every joint angle 0) resting on its loaded contact springs."""
    model = model or build()
    return _standing(float(model.opt.timestep))


_KNEE_SEARCH_DEG = (30.0, 135.0)
_BCM_TOLERANCE_M = 0.0001  # a squat's BCM height this close to its percent (the table's spread was 1 mm)
_BCM_CORRECTIONS = 5


def _family_bcm_height(knee_flexion_deg: float, model: mujoco.MjModel) -> float:
    """BCM height of the posture family at this knee flexion (kinematics and loaded springs only)."""
    post = _Posture(model, -math.radians(knee_flexion_deg))
    post.family()
    return float(post.data.subtree_com[post.hat, 2])


@functools.cache
@_one_blas_thread
def _start_state(squat_percent: float, timestep: float) -> StartState:
    """The start squat solved from scratch (root finding on the knee, then the static optimization)."""
    model = build(timestep)
    if squat_percent == 100.0:
        return _typical(timestep)
    target = squat_percent / 100.0 * _typical(timestep).bcm[2]
    lo, hi = _KNEE_SEARCH_DEG
    knee = brentq(lambda k: _family_bcm_height(k, model) - target, lo, hi, xtol=1e-4)
    state = _solve(knee, model)
    for _ in range(_BCM_CORRECTIONS):  # settling on the feet moves the BCM a little: correct the knee angle
        miss = state.bcm[2] - target
        if abs(miss) < _BCM_TOLERANCE_M:
            return state
        slope = (_family_bcm_height(knee + 1.0, model) - _family_bcm_height(knee - 1.0, model)) / 2.0
        knee -= miss / slope
        state = _solve(knee, model)
    if abs(state.bcm[2] - target) >= _BCM_TOLERANCE_M:
        raise EquilibriumError(f"squat {squat_percent}%: BCM {state.bcm[2]:.4f} m, wanted {target:.4f} m")
    return state


_TABLE_STEP_PERCENT = 0.5  # the shipped start squats' spacing (tools/start_states.py)
STANDING_FILE = "standing_start.json"


@functools.cache
def _table() -> dict[float, dict]:
    """The package's solved start squats (tools/start_states.py), if they were solved for this model."""
    path = Path(str(resources.files("jumpsim.data"))) / "start_states.json"
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    return {float(k): v for k, v in doc["states"].items()} if doc.get("model") == model_fingerprint() else {}


def solve_start_state(squat_percent: float, model: mujoco.MjModel | None = None) -> StartState:
    """start_state, always solved (never read from the table)."""
    percent = number_in("squat_percent", squat_percent, *SQUAT_RANGE, "%")
    return _start_state(percent, float((model or build()).opt.timestep))


def interpolated_unknowns(percent: float, post: _Posture) -> np.ndarray | None:
    """The postures and holding activations (_Posture.unknowns) of the two shipped squats around
    `percent`, interpolated linearly in the squat percent; None where the table has no two."""
    table, step = _table(), _TABLE_STEP_PERCENT
    below = math.floor(percent / step) * step
    if below not in table or below + step not in table:
        return None
    w = (percent - below) / step
    a, b = (post.unknowns(StartState.from_dict(table[k])) for k in (below, below + step))
    return (1.0 - w) * a + w * b


def _between_shipped(percent: float, model: mujoco.MjModel) -> StartState | None:
    """The start squat between two shipped ones: their interpolation polished into equilibrium
    (_Posture.polish); None where there are no two or the polish does not converge."""
    post = _Posture(model, 0.0)
    unknowns = interpolated_unknowns(percent, post)
    if unknowns is None or not post.polish(unknowns):
        return None
    return post.state(-math.degrees(unknowns[1]))


def start_state(squat_percent: float = 100.0, model: mujoco.MjModel | None = None) -> StartState:
    """The start squat whose BCM height is squat_percent of the typical squat's (80..130%; lower is
    deeper), in static equilibrium. The posture family is one-parameter (the knee flexion); the
    knee angle that gives the requested BCM height is found by root finding, and the static
    optimization holds it: seconds of work, so the package ships the solutions every 0.5 % (the
    same numbers). A squat between them starts from its two neighbours, interpolated and polished
    into equilibrium in milliseconds (_between_shipped); only a model the table was not solved for
    (another time step or another model) solves it (once per process)."""
    percent = number_in("squat_percent", squat_percent, *SQUAT_RANGE, "%")
    model = model or build()
    timestep = float(model.opt.timestep)
    if timestep == timestep_default:
        solved = _table().get(percent)
        if solved is not None:
            return StartState.from_dict(solved)
        between = _between_shipped(percent, model)
        if between is not None:
            return between
    return _start_state(percent, timestep)


def solve_standing_start(model: mujoco.MjModel | None = None) -> StartState:
    """standing_start, always solved (never read from the shipped file)."""
    return _solved_standing(float((model or build()).opt.timestep))


@functools.cache
@_one_blas_thread
def _solved_standing(timestep: float) -> StartState:
    return _solve(STANDING_KNEE_FLEXION_DEG, build(timestep))


@functools.cache
def _shipped_standing() -> dict | None:
    """The package's solved standing start (tools/start_states.py), if solved for this model."""
    path = Path(str(resources.files("jumpsim.data"))) / STANDING_FILE
    if not path.is_file():
        return None
    doc = json.loads(path.read_text())
    return doc["state"] if doc.get("model") == model_fingerprint() else None


def standing_start(model: mujoco.MjModel | None = None) -> StartState:
    """The countermovement jump's start: standing, knees flexed STANDING_KNEE_FLEXION_DEG, a member of
    the start squats' posture family (feet flat, trunk parallel to the shanks, BCM over the middle of
    the feet) held in static equilibrium by the same static optimization of all the groups' holding
    activations. Solving takes about 2 s, so the package ships it solved (the same numbers); a model
    it was not solved for solves it (once per process)."""
    model = model or build()
    if float(model.opt.timestep) == timestep_default:
        shipped = _shipped_standing()
        if shipped is not None:
            return StartState.from_dict(shipped)
    return solve_standing_start(model)
