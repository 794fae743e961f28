"""Forward simulation of jumps: one pattern or many at once on native threads.

    from jumpsim.simulate import simulate, simulate_many
    traj = simulate(pattern)                       # Trajectory from the typical squat, 0.6 s
    trajs = simulate_many(patterns, nthread=2)     # same results, bit for bit, on MuJoCo's threads

Uses mujoco.rollout: the GIL is released and each thread has its own MjData; every simulation is
independent of the thread that runs it, so batched and one-at-a-time results are identical.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco import rollout

from jumpsim.model import build, muscle_names
from jumpsim.pattern import Pattern
from jumpsim.pose import StartState, typical_squat

DEFAULT_DURATION_S = 0.6
MAX_DURATION_S = 5.0
_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


class SimulationError(RuntimeError):
    """A simulation went unstable (non-finite state or a MuJoCo warning); never returned as a jump."""

    def __init__(self, message: str, indices: list[int]):
        super().__init__(message)
        self.indices = indices


@dataclass
class Trajectory:
    """A simulated jump sampled at every time step (row k is the state at time[k]).
    GRF, centres of pressure and per-muscle arrays have left first, then right."""
    time: np.ndarray            # (n,)
    qpos: np.ndarray            # (n, nq)
    qvel: np.ndarray            # (n, nv)
    bcm_pos: np.ndarray         # (n, 3) body centre of mass, m
    bcm_vel: np.ndarray         # (n, 3)
    grf: np.ndarray             # (n, 2, 3) ground reaction force per foot, N
    cop: np.ndarray             # (n, 2, 3) centre of pressure per foot, m
    excitation: np.ndarray      # (n, 26)
    activation: np.ndarray      # (n, 26)
    fiber_length: np.ndarray    # (n, 26) CE length, m
    muscle_force: np.ndarray    # (n, 26) tendon force, N
    muscle_moment: np.ndarray   # (n, nv) all muscles' generalized force on each DOF (N m; N on translations)
    muscle_names: list[str] = field(default_factory=muscle_names)
    body_mass_kg: float = 0.0
    gravity: float = 9.80665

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
                "muscle_names": np.array(self.muscle_names)}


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
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not np.isfinite(duration):
        raise ValueError(f"duration = {duration!r}: must be a number of seconds in (0, {MAX_DURATION_S}]")
    if not 0 < duration <= MAX_DURATION_S:
        raise ValueError(f"duration = {duration!r} s: out of range, allowed (0, {MAX_DURATION_S}] s")
    return max(2, int(round(duration / timestep)))


def simulate_many(patterns: list[Pattern], start: StartState | None = None,
                  duration: float = DEFAULT_DURATION_S, *, model: mujoco.MjModel | None = None,
                  nthread: int | None = None) -> list[Trajectory]:
    """Simulates every pattern from the same start; nthread defaults to all cores."""
    model = model or build()
    start = start or typical_squat(model)
    nstep = _check_duration(duration, model.opt.timestep)
    nthread = (os.cpu_count() or 1) if nthread is None else nthread
    times = np.arange(nstep) * model.opt.timestep
    controls = np.stack([p.excitation(times, start.holding) for p in patterns])
    init = start.physics_state(model)
    threads = nthread if len(patterns) > 1 else 0
    datas = [mujoco.MjData(model) for _ in range(max(1, threads))]
    with rollout.Rollout(nthread=threads) as pool:
        state, sensor = pool.rollout(model, datas, init[None, :], controls, nstep=nstep)
    # MuJoCo resets an unstable simulation (bad acceleration) to the model's default state: a reset
    # shows as time starting again, a divergence as non-finite numbers
    clock = init[0] + model.opt.timestep * np.arange(1, nstep + 1)
    bad = [i for i in range(len(patterns)) if not (np.isfinite(state[i]).all() and np.isfinite(sensor[i]).all()
                                                   and np.allclose(state[i, :, 0], clock, atol=1e-9))]
    if bad:
        raise SimulationError(f"{len(bad)} simulation(s) went unstable (divergence or MuJoCo reset): "
                              f"{bad[:10]}", bad)
    return [_trajectory(model, init, state[i], sensor[i], controls[i], times) for i in range(len(patterns))]


def simulate(pattern: Pattern, start: StartState | None = None, duration: float = DEFAULT_DURATION_S,
             *, model: mujoco.MjModel | None = None) -> Trajectory:
    """Simulates one pattern (on the calling thread)."""
    return simulate_many([pattern], start, duration, model=model, nthread=0)[0]


def _trajectory(model, init, state, sensor, control, times) -> Trajectory:
    sl = _state_slices(model)
    states = np.vstack([init[None, :], state[:-1]])  # row k: the state at times[k]
    act = states[:, sl["act"]]
    bcm = model.sensor("bcm_pos").adr[0]
    vel = model.sensor("bcm_vel").adr[0]
    out = model.sensor("body_outputs").adr[0]
    grf_cop = sensor[:, out:out + 12].reshape(-1, 2, 6)
    return Trajectory(time=times, qpos=states[:, sl["qpos"]], qvel=states[:, sl["qvel"]],
                      bcm_pos=sensor[:, bcm:bcm + 3], bcm_vel=sensor[:, vel:vel + 3],
                      grf=grf_cop[:, :, :3].copy(), cop=grf_cop[:, :, 3:].copy(), excitation=control,
                      activation=act[:, 0::2], fiber_length=act[:, 1::2],
                      muscle_force=sensor[:, out + 12:out + 12 + model.nu].copy(),
                      muscle_moment=sensor[:, out + 12 + model.nu:out + 12 + model.nu + model.nv].copy(),
                      body_mass_kg=float(sum(model.body_mass)), gravity=float(-model.opt.gravity[2]))
