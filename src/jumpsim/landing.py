"""The whole jump: push-off, flight, landing and standing, with the landing controller.

    from jumpsim.landing import simulate_whole, LandingAnalysis
    traj = simulate_whole([pattern], start)[0]   # until 0.3 s after it comes to rest, at most 2.5 s
                                                 # after touchdown
    land = LandingAnalysis(traj)                 # touchdown, GRF peaks, deepest flexions, rest, fall

The controller is the model's (model.build(landing=True); its law in native/jumpsim_control.h, its
parameters in model/landing.toml): the pattern drives the push-off as it does without it, bit for
bit, and from the handover after take-off the controller's reflexes drive every muscle. Rest: the
BCM slower than REST_SPEED_MPS, the trunk within REST_LEAN_DEG of upright and the BCM over the feet,
for REST_HOLD_S on end. A fall: the trunk beyond FALL_LEAN_DEG or the BCM outside the feet.
"""
from __future__ import annotations

import dataclasses
from functools import cached_property

import mujoco
import numpy as np

from jumpsim.model import build, scratch_data
from jumpsim.simulate import DURATIONS_S, Trajectory, first_touchdown_sample, simulate_many, takeoff_sample

LANDING_AFTER_S = 3.0         # simulated beyond the motion's own window: the longest flight, 2.5 s after it
MAX_AFTER_TOUCHDOWN_S = 2.5
REST_HOLD_S = 0.3             # at rest this long; the window ends as long after the rest begins
REST_SPEED_MPS = 0.05
REST_LEAN_DEG = 15.0
FALL_LEAN_DEG = 30.0
SUPPORT_MARGIN_M = 0.02        # the BCM may be this far beyond the feet's ends and still over them
_SUPPORT_EVERY_S = 0.005       # the feet's extent is computed at this interval


def landing_duration_s(motion: str) -> float:
    """What a whole jump of the motion simulates before the cut: its push-off window (DURATIONS_S) and
    LANDING_AFTER_S (the squat jump's 3.6 s, the countermovement jump's 4.2 s)."""
    return DURATIONS_S[motion] + LANDING_AFTER_S


LANDING_DURATION_S = landing_duration_s("sj")


def trunk_lean_deg(traj: Trajectory) -> np.ndarray:
    """The trunk's (the HAT's) forward lean from upright (deg) at every sample, about the lateral axis."""
    return np.degrees(2.0 * np.arctan2(traj.qpos[:, 5], traj.qpos[:, 3]))


def cut(traj: Trajectory, n: int) -> Trajectory:
    """The trajectory's first n samples."""
    return dataclasses.replace(traj, **{f.name: getattr(traj, f.name)[:n] for f in dataclasses.fields(traj)
                                        if isinstance(getattr(traj, f.name), np.ndarray)})


def first_run(flags: np.ndarray, start: int, end: int, length: int) -> int | None:
    """The first index i in [start, end) from which flags[i:i + length] are all true within [start,
    end), or None."""
    window = flags[start:end].astype(int)
    if len(window) < length:
        return None
    runs = np.convolve(window, np.ones(length, int), mode="valid")
    found = np.nonzero(runs == length)[0]
    return start + int(found[0]) if found.size else None


class LandingAnalysis:
    """The landing's events and measures of a whole jump (None where the jump never lands)."""

    def __init__(self, traj: Trajectory, model: mujoco.MjModel | None = None):
        self.traj, self.model = traj, model or build(traj.timestep)
        self.fz = traj.grf[:, :, 2].sum(axis=1)

    @cached_property
    def takeoff_index(self) -> int | None:
        return takeoff_sample(self.traj)

    @cached_property
    def touchdown_index(self) -> int | None:
        return first_touchdown_sample(self.fz, self.traj.body_weight_n, self.takeoff_index)

    @cached_property
    def lean_deg(self) -> np.ndarray:
        return trunk_lean_deg(self.traj)

    @cached_property
    def beyond_feet_m(self) -> np.ndarray:
        """Per sample: how far (m) the BCM is behind the feet's hindmost or ahead of their foremost
        contact point (0 between them), on a grid of _SUPPORT_EVERY_S held between."""
        traj, model = self.traj, self.model
        every = max(1, int(round(_SUPPORT_EVERY_S / traj.timestep)))
        sites = [i for i in range(model.nsite) if model.site(i).name.startswith("contact_")]
        data = scratch_data(model)
        beyond = np.zeros(len(traj.time))
        for k in range(0, len(traj.time), every):
            data.qpos[:] = traj.qpos[k]
            mujoco.mj_kinematics(model, data)
            x, bcm = data.site_xpos[sites, 0], traj.bcm_pos[k, 0]
            beyond[k:k + every] = max(x.min() - bcm, bcm - x.max(), 0.0)
        return beyond

    @property
    def over_feet(self) -> np.ndarray:
        """Per sample: whether the BCM is over the feet (SUPPORT_MARGIN_M beyond either end allowed)."""
        return self.beyond_feet_m <= SUPPORT_MARGIN_M

    @cached_property
    def fall_index(self) -> int | None:
        """The first sample after touchdown with the trunk beyond FALL_LEAN_DEG or the BCM off the feet."""
        k = self.touchdown_index
        if k is None:
            return None
        fallen = np.nonzero((np.abs(self.lean_deg[k:]) > FALL_LEAN_DEG) | ~self.over_feet[k:])[0]
        return k + int(fallen[0]) if fallen.size else None

    @cached_property
    def rest_index(self) -> int | None:
        """The first sample after touchdown from which the body is at rest for REST_HOLD_S, before any
        fall, or None."""
        k, traj = self.touchdown_index, self.traj
        if k is None:
            return None
        still = ((np.linalg.norm(traj.bcm_vel, axis=1) < REST_SPEED_MPS) & (np.abs(self.lean_deg) < REST_LEAN_DEG)
                 & self.over_feet)
        end = self.fall_index if self.fall_index is not None else len(still)
        return first_run(still, k, end, int(round(REST_HOLD_S / traj.timestep)) + 1)

    @property
    def window_end(self) -> int:
        """Where a whole jump's trajectory ends: 0.3 s after it comes to rest, at most 2.5 s after
        touchdown (or all of it)."""
        ends = [len(self.traj.time)]
        if self.touchdown_index is not None:
            ends.append(self.touchdown_index + int(round(MAX_AFTER_TOUCHDOWN_S / self.traj.timestep)) + 1)
        if self.rest_index is not None:
            ends.append(self.rest_index + 2 * int(round(REST_HOLD_S / self.traj.timestep)) + 1)
        return min(ends)

    def grf_peaks(self) -> tuple[list[float], list[float]] | None:
        """The first vertical GRF peak above 1 BW after touchdown and the highest: (BW, s after
        touchdown) each."""
        k = self.touchdown_index
        if k is None:
            return None
        f, dt = self.fz[k:self.window_end] / self.traj.body_weight_n, self.traj.timestep
        top = int(np.argmax(f))
        first = next((i for i in range(1, len(f) - 1) if f[i] > 1.0 and f[i] >= f[i - 1] and f[i] > f[i + 1]), top)
        return [float(f[first]), float(f[top])], [first * dt, top * dt]

    def flexion_max_deg(self, joint: str, sign: float) -> float | None:
        """The deepest flexion (deg, sign: +1 for a joint whose flexion is positive) after touchdown."""
        k = self.touchdown_index
        if k is None:
            return None
        q = self.traj.qpos[k:self.window_end, self.model.jnt_qposadr[self.model.joint(joint).id]]
        return float(np.degrees(sign * q).max())

    def metrics(self) -> dict:
        """The landing's figures (jumpsim.metrics adds them to a whole jump's)."""
        peaks, dt = self.grf_peaks(), self.traj.timestep
        k = self.touchdown_index
        return {"touchdown_time_s": None if k is None else float(self.traj.time[k]),
                "landing_grf_peaks_bw": None if peaks is None else peaks[0],
                "landing_grf_peak_times_s": None if peaks is None else peaks[1],
                "landing_knee_flexion_max_deg": self.flexion_max_deg("knee_angle_r", -1.0),
                "landing_hip_flexion_max_deg": self.flexion_max_deg("hip_flexion_r", 1.0),
                "at_rest": self.rest_index is not None,
                "rest_time_s": None if self.rest_index is None else (self.rest_index - k) * dt,
                "fell": self.fall_index is not None and (self.rest_index is None or self.fall_index < self.window_end)}


def simulate_whole(patterns, start, model: mujoco.MjModel | None = None, nthread: int | None = None
                   ) -> list[Trajectory]:
    """Whole jumps with the landing controller (`model`: one with it, default build(landing=True)),
    each cut to its window (LandingAnalysis.window_end). The patterns are of one motion."""
    model = model or build(landing=True)
    trajs = simulate_many(patterns, start, landing_duration_s(patterns[0].motion), model=model, nthread=nthread,
                          until_touchdown=False)
    return [cut(t, LandingAnalysis(t, model).window_end) for t in trajs]


def landing_metrics(traj: Trajectory, model: mujoco.MjModel | None = None) -> dict:
    """A whole jump's landing figures, and range_excess_deg: the most any joint went past its range
    over the whole jump, take-off included."""
    from jumpsim.metrics import Analysis
    model = model or build(traj.timestep, landing=True)
    excess = Analysis(traj, model).range_excess_deg()
    return {**LandingAnalysis(traj, model).metrics(), "range_excess_deg": max(excess.values(), default=0.0)}


