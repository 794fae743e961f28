"""The shipped maximal-jump patterns re-simulated: they reproduce their jumps, and the one from the
typical squat has the figures of real maximal squat jumps (REFERENCE.md sections 1 and 6)."""
import json
from importlib import resources

import numpy as np
import pytest

from jumpsim.metrics import metrics, segment_power, takeoff_index
from jumpsim.pattern import Pattern
from jumpsim.pose import start_state
from jumpsim.simulate import simulate

SHIPPED = sorted(int(p.name[len("max_height_squat"):-len(".json")])
                 for p in resources.files("jumpsim.data").iterdir() if p.name.startswith("max_height_squat"))


def shipped(percent):
    doc = json.loads(resources.files("jumpsim.data").joinpath(f"max_height_squat{percent}.json").read_text())
    return Pattern.from_dict(doc), doc["provenance"]


@pytest.fixture(scope="module")
def typical_jump(model):
    pattern, _ = shipped(100)
    traj = simulate(pattern, start_state(100, model), duration=0.6, model=model)
    return traj, metrics(traj)


def test_patterns_are_shipped_for_every_squat_of_the_figure():
    assert SHIPPED == [80, 90, 100, 110, 120, 130]


@pytest.mark.parametrize("percent", SHIPPED)
def test_shipped_pattern_reproduces_its_jump(percent, model):
    pattern, prov = shipped(percent)
    assert prov["objective"] == "max_height" and prov["squat_percent"] == percent
    assert prov["optimizer"] in ("cma", "bremermann") and prov["evaluations"] > 0 and "seed" in prov
    m = metrics(simulate(pattern, start_state(percent, model), duration=0.6, model=model))
    assert m.took_off and m.flight_height_m > 0.10
    assert m.flight_height_m == pytest.approx(prov["flight_height_m"], abs=1e-6)


def test_typical_maximal_jump_is_in_the_literature_ranges(typical_jump):
    _, m = typical_jump
    assert 0.30 <= m.flight_height_m <= 0.45        # 0.35 +- 0.05 m, adult men (Mitchell et al. 2017)
    assert 0.25 <= m.pushoff_duration_s <= 0.35     # paper: 290 ms
    assert 2.0 <= m.peak_vertical_grf_bw <= 3.2     # paper: 2.8 BW


def test_vasti_force_rises_before_the_plantar_flexors(typical_jump):
    order = typical_jump[1].force_onset_order
    assert all(order.index("VASTI") < order.index(g) for g in ("SOLEU", "GASTR", "OPFLE"))


def test_the_trunk_is_the_main_power_generator_until_shortly_before_take_off(typical_jump, model):
    traj, m = typical_jump
    k = takeoff_index(traj)
    power = segment_power(traj, model)
    stacked = np.stack([power[g][:k] for g in power], axis=1)
    main = np.argmax(stacked, axis=1)
    hat = list(power).index("HAT")
    last = np.nonzero(main == hat)[0][-1]
    pushing = traj.time[:k] >= traj.time[k] - m.pushoff_duration_s
    assert np.mean(main[pushing] == hat) > 0.8
    assert 0.0 < traj.time[k] - traj.time[last] < 0.06  # the distal segments take over at the end
