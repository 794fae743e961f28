"""The form of a jump a person would make: limits the objectives hold every pattern to.

    measured, excess = form_excess(Analysis(traj, model), FORM_LIMITS)   # units beyond the limits

Each unit (deg, mm, ms) beyond a limit costs the objective as much as 1 cm of apex or 1 mm of height
miss (objectives.py):
  - the legs stay in their plane: off-sagittal excursion (metrics: hip adduction, hip rotation,
    subtalar angle from the start squat) at most 10 deg; the body's stabilizer (body.toml) already
    holds them, this keeps the search away from jumps that fight it;
  - it lands upright: whole-body rotation over the flight (metrics.Analysis.flight_rotation_deg) at
    most 10 deg. The apex alone rewards taking off with the trunk still swinging back; a jumper who
    did so would land on their back;
  - it is a squat jump: the BCM sinks at most 2 mm before it rises (metrics); a dip makes it a
    countermovement jump, a different task (REFERENCE.md section 6).
A countermovement jump (CMJ_FORM_LIMITS) keeps the first two and, in place of the third, dips to
the depth it was asked for: its lowest BCM on the ground within 10 mm of the target height
(depth_measures gives the measure its target), each mm beyond costing 1 cm of apex as the others do
(at 1 cm per cm the search gave up 6-7 cm of depth at 80 and 120 % for a better jump; docs/cmj.md).
A search from the naive start first holds the depth loosely (CMJ_APPROACH_LIMITS: 1 cm of apex per
cm beyond 1 cm): held tightly from there it settles on a poor jump (0.296 m at 100 %, against 0.410 m).
And its heels stay down in the dip: from the start to the lowest BCM they rise at most 5 mm (unloaded to a third of
body weight, the sole's springs alone let them rise 2 mm). Without the limit the maximal search
lifted them 32 mm while the body fell and let them slam down at 1.4 m/s: a 9.9 BW spike that braked
the dip, which people's heel pads and shins would not take.
The maximal jump also finishes its hip extension before take-off, as the paper's does
(MAXIMAL_FORM_LIMITS):
  - the muscles' net hip moment stops extending at least 5 ms before take-off (hip_push_lead_s), so
    the hip's work is done while the feet still push;
  - it takes off with the hip no more flexed than a straight body: 8.5 deg, where gait2392's hip
    zero puts the HAT's centre of mass behind the thigh's line.
"""
from __future__ import annotations

import math

import numpy as np

from jumpsim.metrics import Analysis

FORM_LIMITS = {"off_sagittal_deg": 10.0, "flight_rotation_deg": 10.0, "countermovement_mm": 2.0}
HIP_LEAD_S = 0.005  # the net hip moment stops extending at least this long before take-off
MAXIMAL_FORM_LIMITS = FORM_LIMITS | {"hip_extending_late_ms": 0.0, "hip_at_takeoff_deg": 8.5}
FORM_PENALTY_CAP = 100.0       # units: keeps every penalised score better than an unstable one
DEPTH_TOLERANCE_MM = 10.0      # a countermovement jump's lowest BCM this close to the depth asked for
HEEL_LIFT_MM = 5.0             # a countermovement jump's heels rise at most this far in its dip
CMJ_FORM_LIMITS = {k: v for k, v in FORM_LIMITS.items() if k != "countermovement_mm"} | {
    "depth_miss_mm": DEPTH_TOLERANCE_MM, "heel_lift_mm": HEEL_LIFT_MM}
CMJ_APPROACH_LIMITS = {"depth_miss_cm": DEPTH_TOLERANCE_MM / 10.0}  # the depth held loosely, in cm
CMJ_MAXIMAL_FORM_LIMITS = CMJ_FORM_LIMITS | {k: MAXIMAL_FORM_LIMITS[k] for k in ("hip_extending_late_ms",
                                                                                  "hip_at_takeoff_deg")}


def hip_push_lead_s(jump: Analysis, window_s: float) -> float | None:
    """How long before take-off (s) the muscles' net hip moment (right leg; the legs are alike) last
    extended the hip, looked for in the last `window_s` up to take-off: `window_s` if it did not
    extend there, None if the jump never takes off."""
    k, traj = jump.takeoff_index, jump.traj
    if k is None:
        return None
    steps = np.nonzero(traj.time[:k + 1] >= traj.time[k] - window_s)[0]
    moment = traj.muscle_moment[steps, jump.model.jnt_dofadr[jump.model.joint("hip_flexion_r").id]]
    extending = steps[moment < 0]  # hip flexion is positive
    return float(traj.time[k] - traj.time[extending[-1]]) if len(extending) else window_s


def _hip_extending_late_ms(jump: Analysis) -> float:
    lead = hip_push_lead_s(jump, HIP_LEAD_S)
    return 0.0 if lead is None else 1000.0 * (HIP_LEAD_S - lead)  # None: never took off, scored by its height


def _hip_at_takeoff_deg(jump: Analysis) -> float:
    """Right hip flexion (deg) at take-off; 0 if the jump never takes off."""
    k = jump.takeoff_index
    return 0.0 if k is None else math.degrees(jump.qpos("hip_flexion_r")[k])


FORM_MEASURES = {
    "off_sagittal_deg": lambda jump: jump.off_sagittal_excursion_deg,
    "flight_rotation_deg": lambda jump: jump.flight_rotation_deg,
    "countermovement_mm": lambda jump: 1000.0 * jump.countermovement_m,
    "hip_extending_late_ms": _hip_extending_late_ms,
    "hip_at_takeoff_deg": _hip_at_takeoff_deg,
    "heel_lift_mm": lambda jump: 1000.0 * jump.heel_lift_m,
}


def depth_measures(lowest_bcm_m: float) -> dict:
    """FORM_MEASURES with the countermovement jump's depth miss: how far (mm, and in cm) its lowest
    BCM on the ground is from `lowest_bcm_m`, above or below."""
    miss = lambda jump: abs(jump.lowest_bcm_m - lowest_bcm_m)  # noqa: E731
    return FORM_MEASURES | {"depth_miss_mm": lambda jump: 1000.0 * miss(jump), "depth_miss_cm": lambda jump: 100.0 * miss(jump)}


def form_excess(jump: Analysis, limits: dict, measures: dict = FORM_MEASURES) -> tuple[dict, float]:
    """The form measures named in `limits` (computed by `measures`) and their summed excess over those
    limits, capped."""
    measured = {k: measures[k](jump) for k in limits}
    excess = sum(max(measured[k] - limit, 0.0) for k, limit in limits.items())
    return measured, min(excess, FORM_PENALTY_CAP)
