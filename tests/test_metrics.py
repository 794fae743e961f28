"""The figures of a jump (jumpsim.metrics) on synthetic trajectories with known events."""
import numpy as np
import pytest

from fake_jump import FakeJump
from jumpsim.metrics import EXTENSION_ONSET_DPS, Analysis
from jumpsim.model import build


def test_flight_rotation_of_a_rigidly_spinning_body_is_its_spin_times_the_flight_time():
    v, spin = 2.0, 0.5
    got = Analysis(FakeJump(v, spin=spin)).flight_rotation_deg
    assert got == pytest.approx(np.degrees(spin * 2 * v / 9.81), rel=1e-9)  # L / I = spin for a rigid body
    assert Analysis(FakeJump(v, spin=-spin)).flight_rotation_deg == pytest.approx(got)
    assert Analysis(FakeJump(0, k=None, spin=spin)).flight_rotation_deg == 0.0  # no flight, no rotation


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
        state = Analysis(jump).takeoff
        assert state.time_s == pytest.approx(t_end - 0.001, abs=1e-12)
        assert state.vertical_velocity_mps == pytest.approx(2.5 + 9.81 * 0.001, abs=1e-12)
        assert state.bcm_height_m == pytest.approx(np.interp(t_end - 0.001, t, jump.bcm_pos[:, 2]), abs=1e-12)
        flights.append(Analysis(jump).flight_height_m)
    assert flights == pytest.approx([(2.5 + 9.81 * 0.001) ** 2 / (2 * 9.81)] * 11, abs=1e-12)
    assert Analysis(FakeJump(0, k=None)).takeoff is None and Analysis(FakeJump(0, k=None)).flight_height_m == 0.0


def test_countermovement_is_the_bcm_dip_below_the_start_before_take_off():
    jump = FakeJump(2.0)  # take-off at 150 ms
    t = jump.time
    jump.bcm_pos[:, 2] = 0.7 - 0.013 * np.sin(np.pi * np.clip(t / 0.1, 0.0, 1.0)) + 3.0 * np.clip(t - 0.1, 0.0, None)
    jump.bcm_pos[170:, 2] = 0.5  # after take-off (a landing) does not count
    assert Analysis(jump).countermovement_m == pytest.approx(0.013, rel=1e-3)
    assert Analysis(FakeJump(2.0)).countermovement_m == 0.0  # rising all the way
    assert Analysis(FakeJump(0, k=None, top=0.6)).countermovement_m == pytest.approx(0.1)  # no take-off: the whole window


def test_joint_extension_timing_of_known_velocity_ramps():
    """Hip extension (-flexion velocity) ramping 0 -> 1000 deg/s over 50..150 ms, ankle plantar
    flexion (-dorsiflexion) 0 -> 500 deg/s over 100..150 ms, knee still; take-off at 150 ms."""
    jump, model = FakeJump(2.0), build()
    dof = lambda joint: model.jnt_dofadr[model.joint(joint).id]  # noqa: E731
    t = jump.time
    jump.qvel[:, dof("hip_flexion_r")] = -np.radians(1000.0) * np.clip((t - 0.05) / 0.1, 0.0, 1.0)
    jump.qvel[:, dof("ankle_angle_r")] = -np.radians(500.0) * np.clip((t - 0.10) / 0.05, 0.0, 1.0)
    onset, when, peak = Analysis(jump).joint_extension()
    assert onset["hip"] == pytest.approx(0.05 + 0.1 * EXTENSION_ONSET_DPS / 1000.0, abs=0.0011)
    assert onset["ankle"] == pytest.approx(0.10 + 0.05 * EXTENSION_ONSET_DPS / 500.0, abs=0.0011)
    assert onset["knee"] is None  # it never extends
    assert when["hip"] == when["ankle"] == pytest.approx(0.149)  # the last sample on the ground
    assert peak["hip"] == pytest.approx(990.0) and peak["ankle"] == pytest.approx(490.0)
