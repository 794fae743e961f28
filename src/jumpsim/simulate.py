"""Forward simulation of jumps: one pattern or many at once on native threads.

    from jumpsim.simulate import simulate, simulate_many
    traj = simulate(pattern)                       # Trajectory from the typical squat, 0.6 s
    traj = simulate(cmj_pattern)                   # a countermovement jump: from standing, 1.5 s
    traj = simulate(pattern, squat_percent=95)     # from the 95 % squat
    trajs = simulate_many(patterns, nthread=2)     # same results, bit for bit, on MuJoCo's threads

Uses mujoco.rollout: the GIL is released and each thread has its own MjData; every simulation is
independent of the thread that runs it, so batched and one-at-a-time results are identical.
With until_takeoff=True each trajectory ends at its take-off sample, and only its push-off must be
stable: what a maximal jump's score needs, in fewer steps when a first window (window_s) that ends
soon after the take-offs is given (see simulate_many). A call's trajectories are views of its
rollouts' arrays, not copies (the Python around the native threads is what keeps two cores from
running twice as fast): each owns its rows, but keeping one keeps its batch's arrays.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field, fields

import mujoco
import numpy as np
from mujoco import rollout

from jumpsim import native
from jumpsim.checks import number_in
from jumpsim.model import (BodyOutputs, body_outputs, body_weight_n, build, contact_bodies, muscle_names,
                           scratch_datas, stepped)
from jumpsim.pattern import Pattern
from jumpsim.pose import StartState, standing_start, start_state, typical_squat

DEFAULT_DURATION_S = 0.6   # a squat jump: its push-off and its flight to beyond the apex
CMJ_DURATION_S = 1.5       # a countermovement jump: the dip, the push-off (take-off by 1.2 s) and the flight to its apex
DURATIONS_S = {"sj": DEFAULT_DURATION_S, "cmj": CMJ_DURATION_S}
MAX_DURATION_S = 5.0
TAKEOFF_GRF_FRACTION = 0.01  # take-off: the total vertical GRF falls below 1% of body weight
TOUCHDOWN_GRF_FRACTION = 0.05  # touchdown: it rises above 5% again (the landing controller's too, jumpsim_control.h)
_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


class SimulationError(RuntimeError):
    """A simulation went unstable (non-finite state or a MuJoCo warning); never returned as a jump."""

    def __init__(self, message: str, indices: list[int]):
        super().__init__(message)
        self.indices = indices


@dataclass
class Trajectory:
    """A simulated jump sampled at every time step (row k is the state at time[k], and the forces the
    model applied in it). Per foot: left, then right; per muscle: muscle_names; per contact body:
    contact_bodies (foot_l, toes_l, foot_r, toes_r; "foot" is the calcaneus segment). A centre of
    pressure is the point of the ground plane about which the contact forces' moment is vertical (as a
    force plate reports it); the free moment is that vertical moment; both are 0 while unloaded. So the
    force at the centre of pressure plus the free moment is the ground's load exactly.

    joint_moment is the net generalized force the model applied at each joint over the step from row k
    to k + 1: muscles, passive joint moments, joint stops, the stabilizer springs and joint damping
    (everything but gravity, inertia and the ground: what inverse dynamics recovers); 0 on the free
    root's 6 DOFs. So the recorded motion obeys M(q) (qvel[k+1] - qvel[k]) / h + bias(q, qvel) =
    joint_moment + J^T (the contact bodies' forces at their centres of pressure and free moments)."""
    time: np.ndarray                 # (n,)
    qpos: np.ndarray                 # (n, nq)
    qvel: np.ndarray                 # (n, nv)
    bcm_pos: np.ndarray              # (n, 3) body centre of mass, m
    bcm_vel: np.ndarray              # (n, 3)
    grf: np.ndarray                  # (n, 2, 3) ground reaction force per foot, N (the sum of its bodies')
    cop: np.ndarray                  # (n, 2, 3) centre of pressure per foot, m (its bodies' Fz-weighted mean)
    excitation: np.ndarray           # (n, muscles)
    activation: np.ndarray           # (n, muscles)
    fiber_length: np.ndarray         # (n, muscles) CE length, m
    muscle_force: np.ndarray         # (n, muscles) tendon force, N
    muscle_moment: np.ndarray        # (n, nv) all muscles' generalized force on each DOF (N m; N on translations)
    joint_moment: np.ndarray         # (n, nv) net joint moment per DOF, N m (0 on the root)
    contact_force: np.ndarray        # (n, 4, 3) ground reaction force per contact body, N, world
    contact_cop: np.ndarray          # (n, 4, 3) its centre of pressure on the ground plane, m
    contact_free_moment: np.ndarray  # (n, 4) its free moment (vertical, about its COP), N m
    muscle_names: list[str] = field(default_factory=muscle_names)
    contact_bodies: list[str] = field(default_factory=lambda: contact_bodies(build()))
    body_mass_kg: float = 0.0
    gravity: float = 9.80665
    motion: str = "sj"               # the pattern's motion (ranges.MOTIONS)

    @property
    def timestep(self) -> float:
        return float(self.time[1] - self.time[0])

    @property
    def body_weight_n(self) -> float:
        return self.body_mass_kg * self.gravity

    def arrays(self) -> dict[str, np.ndarray]:
        """The trajectory.npz contents."""
        return {"time": self.time, "qpos": self.qpos, "qvel": self.qvel, "bcm_pos": self.bcm_pos,
                "bcm_vel": self.bcm_vel, "grf": self.grf, "cop": self.cop, "excitation": self.excitation,
                "activation": self.activation, "fiber_length": self.fiber_length,
                "muscle_force": self.muscle_force, "muscle_moment": self.muscle_moment,
                "joint_moment": self.joint_moment, "contact_force": self.contact_force,
                "contact_cop": self.contact_cop, "contact_free_moment": self.contact_free_moment,
                "muscle_names": np.array(self.muscle_names), "contact_bodies": np.array(self.contact_bodies)}


def _state_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Where qpos, qvel and act sit in a mjSTATE_FULLPHYSICS vector (fields in bit order)."""
    out, start = {}, 0
    for name, bit in (("time", mujoco.mjtState.mjSTATE_TIME), ("qpos", mujoco.mjtState.mjSTATE_QPOS),
                      ("qvel", mujoco.mjtState.mjSTATE_QVEL), ("act", mujoco.mjtState.mjSTATE_ACT)):
        size = mujoco.mj_stateSize(model, bit)
        out[name] = slice(start, start + size)
        start += size
    return out


def _check_duration(duration: float, timestep: float) -> int:
    """The number of steps of a duration (s) in (0, MAX_DURATION_S]."""
    duration = number_in("duration", duration, 0.0, MAX_DURATION_S, " s", lo_open=True)
    return max(2, int(round(duration / timestep)))


def first_takeoff_sample(fz_total: np.ndarray, body_weight_n: float, rising: np.ndarray | None = None) -> int | None:
    """Index of the first sample with total vertical GRF below TAKEOFF_GRF_FRACTION of body weight;
    with `rising` (the BCM's vertical velocity per sample: a countermovement jump's), the first such
    sample with the BCM moving up. A countermovement jump's dip can unload the feet that far while the
    body falls (its extensors let go, the legs fold): a fall, not a take-off."""
    low = fz_total < TAKEOFF_GRF_FRACTION * body_weight_n
    below = np.nonzero(low if rising is None else low & (rising > 0.0))[0]
    return int(below[0]) if below.size else None


def first_touchdown_sample(fz_total: np.ndarray, body_weight_n: float, takeoff: int | None) -> int | None:
    """Index of the first sample after the take-off sample with the total vertical GRF above
    TOUCHDOWN_GRF_FRACTION of body weight, or None."""
    if takeoff is None:
        return None
    back = np.nonzero(fz_total[takeoff:] > TOUCHDOWN_GRF_FRACTION * body_weight_n)[0]
    return takeoff + int(back[0]) if back.size else None


def takeoff_sample(traj: "Trajectory") -> int | None:
    """first_takeoff_sample of a trajectory, by its motion's rule."""
    return first_takeoff_sample(traj.grf[:, :, 2].sum(axis=1), traj.body_weight_n,
                                traj.bcm_vel[:, 2] if traj.motion == "cmj" else None)


def motion_of(patterns: list[Pattern]) -> str:
    """The one motion of a batch of patterns ("sj" for none); ValueError for a mixed batch."""
    motions = {p.motion for p in patterns}
    if len(motions) > 1:
        raise ValueError(f"patterns of one motion per batch, got {sorted(motions)}")
    return motions.pop() if motions else "sj"


def default_start(motion: str, model: mujoco.MjModel | None = None) -> StartState:
    """Where a motion starts by default: the typical squat (squat jump) or standing (countermovement jump)."""
    return standing_start(model) if motion == "cmj" else typical_squat(model)


def simulate_many(patterns: list[Pattern], start: StartState | None = None,
                  duration: float | None = None, *, model: mujoco.MjModel | None = None,
                  nthread: int | None = None, until_takeoff: bool = False,
                  window_s: float | None = None, until_touchdown: bool | None = None) -> list[Trajectory]:
    """Simulates every pattern from the same start on nthread native threads (default: all cores; a
    single pattern always runs on the calling thread). The patterns are of one motion, whose
    default_start and duration (DURATIONS_S) are the defaults.

    until_takeoff: each trajectory ends at its first take-off sample (or at `duration` if it never
    takes off), and only that part must be stable. All are first simulated for `window_s` (default:
    the whole duration); those that have not taken off by then are simulated again, from the start,
    for the whole duration. A rollout's first steps are the same, bit for bit, whatever its length,
    so the window changes only the time spent, never a trajectory.

    until_touchdown (default: for a countermovement jump not cut at take-off): each trajectory ends at
    its first sample back on the ground (first_touchdown_sample), and only that part must be stable.
    Without the landing controller a body lands limp and can crash the simulation; a squat jump's
    0.6 s ends in the air, but a countermovement jump's window, which holds its latest take-off and
    apex, holds its earliest landings too."""
    model = model or build()
    motion = motion_of(patterns)
    if until_touchdown is None:
        until_touchdown = motion == "cmj"
    until = "takeoff" if until_takeoff else "touchdown" if until_touchdown else None
    start = start or default_start(motion, model)
    nstep = _check_duration(DURATIONS_S[motion] if duration is None else duration, model.opt.timestep)
    nthread = (os.cpu_count() or 1) if nthread is None else nthread
    times = np.arange(nstep) * model.opt.timestep
    init = start.physics_state(model)
    first = nstep
    if until_takeoff and window_s is not None:
        first = min(nstep, _check_duration(window_s, model.opt.timestep))
    threads = nthread if len(patterns) > 1 else 0  # rollout's pool: 0 = the calling thread
    physics = stepped(model)
    # this thread's MjData, reused between calls: a rollout sets each one's whole physics state before
    # its first step and the model has no constraints to warm-start, so a reused one steps as a new one
    datas = scratch_datas(physics, max(1, threads))
    runs: list = [None] * len(patterns)  # per pattern: its states from the start, sensor, controls, stable
    todo = list(range(len(patterns)))
    with rollout.Rollout(nthread=threads) as pool, native.timers_off():
        for steps in dict.fromkeys((first, nstep)):  # the window, then the whole duration if still needed
            controls = np.stack([patterns[i].excitation(times[:steps], start.holding) for i in todo])
            rows, after, sensor = _rollout(pool, physics, datas, init, controls)
            kept = _kept_rows(model, sensor, motion, until) if until else [steps] * len(todo)
            stable = [_stable(init, after[j, :n], sensor[j, :n], model.opt.timestep) for j, n in enumerate(kept)]
            rows[0:len(todo) * steps:steps] = init  # every jump's first row: its start (see _rollout)
            for j, i in enumerate(todo):
                n = kept[j]
                runs[i] = (rows[j * steps:j * steps + n], sensor[j, :n], controls[j, :n], stable[j])
            todo = [i for i, n in zip(todo, kept) if n == steps < nstep]  # not taken off in the window
            if not todo:
                break
    bad = [i for i, run in enumerate(runs) if not run[3]]
    if bad:
        raise SimulationError(f"{len(bad)} simulation(s) went unstable (divergence or MuJoCo reset): "
                              f"{bad[:10]}", bad)
    common = _common_fields(model)
    return [_trajectory(model, states, sensor, control, times[:len(states)], common | {"motion": motion})
            for states, sensor, control, _ in runs]


def _rollout(pool, physics, datas, init, controls):
    """Rolls out a batch of controls from `init` and returns (rows, after, sensor) without copying:
    after[j, k] is jump j's state after its step k + 1 and sensor[j, k] what the step computed at the
    state before it. `after` is a view of `rows` one row down, so rows[j * steps + k] is jump j's
    state at step k, aligned with its sensor rows, once each jump's first row is set to `init`: that
    row is the previous jump's state after its last step, which no trajectory keeps (its last row is
    the state before that step)."""
    nbatch, steps = controls.shape[:2]
    rows = np.empty((nbatch * steps + 1, len(init)))
    after = rows[1:].reshape(nbatch, steps, len(init))
    state, sensor = pool.rollout(physics, datas, init[None, :], controls, nstep=steps, state=after)
    assert state is after  # written in place
    return rows, after, sensor


def _kept_rows(model, sensor, motion: str, until: str) -> list[int]:
    """Per jump of a rollout's sensor rows (nbatch, nstep, nsensordata), how many rows a trajectory cut
    after its first take-off sample (until "takeoff") or its first touchdown after it ("touchdown")
    keeps (at least 2; all if there is none)."""
    outputs = body_outputs(model, sensor)
    fz, weight = outputs.grf[..., 2].sum(axis=-1), body_weight_n(model)
    rising = outputs.bcm_vel[..., 2] if motion == "cmj" else [None] * len(fz)
    cuts = [first_takeoff_sample(f, weight, r) for f, r in zip(fz, rising)]
    if until == "touchdown":
        cuts = [first_touchdown_sample(f, weight, k) for f, k in zip(fz, cuts)]
    return [fz.shape[1] if k is None else max(k + 1, 2) for k in cuts]


def _stable(init, after, sensor, timestep) -> bool:
    """Whether a rollout's kept rows are a stable simulation. MuJoCo resets a simulation whose qpos,
    qvel or qacc goes non-finite to the model's default state, and every kept state is checked by the
    step after it: a reset shows as the time starting again. The sensor rows are checked in one pass
    (a sum is finite only if every number is)."""
    clock = init[0] + timestep * np.arange(1, len(after) + 1)
    return bool(np.isfinite(sensor.sum()) and np.abs(after[:, 0] - clock).max() <= 1e-9)


def simulate(pattern: Pattern, start: StartState | None = None, duration: float | None = None,
             *, model: mujoco.MjModel | None = None, squat_percent: float | None = None,
             landing: bool = False) -> Trajectory:
    """Simulates one pattern (on the calling thread) from `start`, or from the start squat
    `squat_percent` (80..130; a pattern file's PatternFile.start_squat_percent reproduces its jump),
    or else from the motion's default start (the typical squat; a countermovement jump's pattern:
    standing), for `duration` (default: the motion's, DURATIONS_S). With `landing` (experimental) the
    whole jump with the landing controller, to 0.3 s after it comes to rest (jumpsim.landing;
    `duration` its own)."""
    if squat_percent is not None:
        if start is not None:
            raise ValueError("simulate: give start or squat_percent, not both")
        if pattern.motion != "sj":
            raise ValueError(f"squat_percent = {squat_percent!r}: a {pattern.motion} starts standing, not from a squat")
        start = start_state(squat_percent, model)
    if landing:
        from jumpsim.landing import simulate_whole  # it simulates through this module
        return simulate_whole([pattern], start or default_start(pattern.motion, model), model, nthread=0)[0]
    return simulate_many([pattern], start, duration, model=model)[0]


def _common_fields(model) -> dict:
    """The Trajectory fields that are the same for every simulation of `model`."""
    return {"muscle_names": muscle_names(), "contact_bodies": contact_bodies(model),
            "body_mass_kg": float(sum(model.body_mass)), "gravity": float(-model.opt.gravity[2])}


def _trajectory(model, states, sensor, control, times, common) -> Trajectory:
    sl = _state_slices(model)
    act = states[:, sl["act"]]
    bcm = model.sensor("bcm_pos").adr[0]
    outputs = body_outputs(model, sensor)
    body = {f.name: getattr(outputs, f.name) for f in fields(BodyOutputs)}
    driven = body.pop("excitation")  # the landing controller's excitations, if the model has it
    return Trajectory(time=times, qpos=states[:, sl["qpos"]], qvel=states[:, sl["qvel"]],
                      bcm_pos=sensor[:, bcm:bcm + 3],
                      excitation=driven if driven.shape[-1] else control, activation=act[:, 0::2],
                      fiber_length=act[:, 1::2], **body,
                      muscle_names=list(common["muscle_names"]), contact_bodies=list(common["contact_bodies"]),
                      body_mass_kg=common["body_mass_kg"], gravity=common["gravity"], motion=common["motion"])
