"""The time step is converged: halving it changes the jump's metrics by less than 1%."""
import numpy as np
import pytest

from jumpsim.metrics import metrics
from jumpsim.model import build, timestep_default
from jumpsim.pose import typical_squat
from jumpsim.simulate import simulate

FIGURES = ("takeoff_time_s", "pushoff_duration_s", "flight_height_m", "apex_bcm_height_m",
           "takeoff_vertical_velocity_mps", "peak_vertical_grf_bw", "start_bcm_height_m")


@pytest.fixture(scope="module")
def both(example_pattern):
    out = {}
    for dt in (timestep_default, timestep_default / 2):
        model = build(dt)
        traj = simulate(example_pattern, typical_squat(model), duration=0.6, model=model)
        out[dt] = (traj, metrics(traj))
    return out


def test_halving_the_time_step_changes_the_metrics_by_less_than_1_percent(both):
    (t1, m1), (t2, m2) = both.values()
    assert m1.took_off and m2.took_off
    for key in FIGURES:
        a, b = getattr(m1, key), getattr(m2, key)
        assert abs(a - b) <= 0.01 * abs(b), f"{key}: {a} vs {b}"
    assert m1.force_onset_order == m2.force_onset_order


def test_the_grf_peak_is_the_same_plateau(both):
    """The vertical GRF has two near-equal peaks, so where its maximum falls (and the BCM height
    there) can jump between them; the force at either step's peak time agrees within 1%."""
    (t1, m1), (t2, m2) = both.values()
    fz2 = t2.grf[:, :, 2].sum(axis=1) / t2.body_weight_n
    k1 = int(np.argmin(np.abs(t2.bcm_pos[: int(0.45 / t2.timestep), 2] - m1.bcm_height_at_peak_grf_m)))
    assert fz2[k1] == pytest.approx(m2.peak_vertical_grf_bw, rel=0.01)
