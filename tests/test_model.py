"""The model as built from its data files: the contract of `jumpsim model --json`, Table 1,
gait2392's segments and bodies, the plugin requirement, and the validated moment arms."""
import json
import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from jumpsim.model import GROUPS, SIDES, describe, leg_geometry, mjcf, trunk_geometry
from jumpsim.muscles import geometry

TABLE_1 = {  # the paper's Table 1: F_max, pennation, L_opt, L_slack
    "GMAXI": (1883.4, 5.0, 0.1420, 0.1250), "GMEDI": (1966.2, 8.0, 0.0535, 0.0780),
    "GMINI": (848.6, 1.0, 0.0380, 0.0510), "ADDLO": (716.0, 6.0, 0.1380, 0.1100),
    "ADDMA": (1915.8, 5.0, 0.0870, 0.0600), "ADDBR": (531.1, 0.0, 0.1330, 0.0200),
    "HEXRO": (1512.0, 0.0, 0.0540, 0.0240), "RECTF": (1353.2, 5.0, 0.0840, 0.4320),
    "HAMST": (3053.6, 15.0, 0.0800, 0.3590), "VASTI": (6718.3, 3.0, 0.0870, 0.3150),
    "GASTR": (2044.4, 17.0, 0.0450, 0.4080), "SOLEU": (5880.7, 25.0, 0.0300, 0.2680),
    "OPFLE": (3137.1, 12.0, 0.0310, 0.3100),
}
# where the model departs from Table 1, and why (muscles.toml): gait2392's soleus_r fibre and tendon
# (optimal_fiber_length 0.05, tendon_slack_length 0.25), Table 1's 3 cm fibres spanning too little
MODEL_TABLE = TABLE_1 | {"SOLEU": (5880.7, 25.0, 0.0500, 0.2500)}
REFERENCE = Path(__file__).parent / "data" / "gait2392_moment_arms.json"
# gait2392's .osim: in $JUMPSIM_MODEL_DATA, else in shared/model-data beside the repository
MODEL_DATA = Path(os.environ.get("JUMPSIM_MODEL_DATA", Path(__file__).resolve().parents[2] / "shared" / "model-data"))
GAIT2392 = MODEL_DATA / "gait2392_thelen2003muscle.osim"


def test_description_contract():
    info = describe()
    assert len(info["segments"]) == 9 and info["segments"][0] == "HAT"
    assert len(info["dofs"]) == 20 and all(len(d["range_rad"]) == 2 for d in info["dofs"])
    assert info["total_mass_kg"] == pytest.approx(75.1646, abs=1e-3)  # gait2392
    assert len(info["muscles"]) == 26
    for m in info["muscles"]:
        f, pen, lopt, lslack = MODEL_TABLE[m["group"]]
        assert (m["max_isometric_force_n"], m["pennation_deg"], m["optimal_fiber_length_m"],
                m["tendon_slack_length_m"]) == (f, pen, lopt, lslack)
        assert m["side"] in ("left", "right")


def test_anatomical_ranges_hold_a_jump(model):
    ranges = {d["name"]: d["range_rad"] for d in describe()["dofs"]}
    assert ranges["knee_angle_r"][0] <= -math.radians(120) and ranges["knee_angle_r"][1] <= math.radians(10)
    assert ranges["hip_flexion_l"][1] >= math.radians(110)
    assert ranges["ankle_angle_r"][0] <= -math.radians(45)


def test_segments_merge_gait2392_bodies(model):
    hat = model.body("HAT")
    assert hat.mass[0] == pytest.approx(11.777 + 34.2366)
    assert model.body("foot_r").mass[0] == pytest.approx(1.35)
    # merged HAT COM in the pelvis frame (gait2392, Y up) is (-0.1153, 0.2987, 0): (x, -z, y) here
    assert hat.ipos == pytest.approx([-0.1153, 0.0, 0.2987], abs=1e-4)


def _jumpsim_bodies() -> dict[str, dict]:
    """Every gait2392 body as jumpsim has it (body.toml, the left mirrored by the builder)."""
    trunk = trunk_geometry()
    bodies = {"pelvis": trunk["pelvis"], "torso": trunk["torso"]}
    for side in SIDES:
        bodies |= {f"{name}_{side}": b for name, b in leg_geometry(side)["bodies"].items()}
    return bodies


def _gait2392_mismatches() -> list[tuple[str, str, int]]:
    """(body, quantity, component) wherever jumpsim's mass, COM or inertia (xx yy zz xy xz yz, about the
    COM) of a gait2392 body differs from gait2392's .osim, parsed from the file."""
    if not GAIT2392.exists():
        pytest.skip(f"{GAIT2392} not found: set JUMPSIM_MODEL_DATA to the folder that holds it")
    ours = _jumpsim_bodies()
    found = {b.get("name"): b for b in ET.parse(GAIT2392).getroot().iter("Body")}
    assert set(found) == set(ours)
    bad = []
    for name, b in ours.items():
        theirs = {q: np.array(found[name].findtext(q).split(), float) for q in ("mass", "mass_center", "inertia")}
        mine = {"mass": [b["mass"]], "mass_center": b["com"], "inertia": list(b["inertia"]) + [0.0, 0.0, 0.0]}
        for q, v in mine.items():
            bad += [(name, q, int(i)) for i in np.flatnonzero(~np.isclose(v, theirs[q], rtol=0, atol=1e-9))]
    return bad


@pytest.mark.xfail(strict=True, reason="toes' COM z sign (issue 18 item 1), fixed with the rebuild of the "
                                       "optimal patterns")
def test_every_body_has_gait2392s_mass_com_and_inertia_on_both_sides():
    assert _gait2392_mismatches() == []


def test_no_body_departs_from_gait2392_but_the_toes_com_z():
    """Holds while the toes' COM z sign is open, and after: nothing else may depart."""
    assert set(_gait2392_mismatches()) <= {("toes_r", "mass_center", 2), ("toes_l", "mass_center", 2)}


def test_a_model_without_the_plugin_fails_loudly(tmp_path):
    """Compiled in a process where jumpsim never registered its plugin, the model must not run."""
    xml = tmp_path / "jumpsim.xml"
    xml.write_text(mjcf())
    code = f"import mujoco; mujoco.MjModel.from_xml_path({str(xml)!r})"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode != 0
    assert "jumpsim.body" in run.stderr


@pytest.mark.parametrize("group", GROUPS)
def test_moment_arms_match_gait2392(model, group):
    """Our moment arms (-dL/dq of the plugin's paths) against OpenSim's on gait2392 over a jump's
    range of motion (table made by tools/gait2392_moment_arms.py): RMS <= 1 cm per DOF."""
    ref = json.loads(REFERENCE.read_text())["groups"][group]
    data = mujoco.MjData(model)
    muscle = 13 + GROUPS.index(group)  # right leg
    ours = {dof: [] for dof in ref["dofs"]}
    for posture in ref["postures_rad"]:
        data.qpos[:] = 0.0
        data.qpos[2:4] = [1.0, 1.0]
        for dof, value in zip(ref["dofs"], posture):
            data.qpos[model.joint(f"{dof}_r").qposadr[0]] = value
        _, arms = geometry(model, data)
        for dof in ref["dofs"]:
            ours[dof].append(arms[muscle, model.joint(f"{dof}_r").dofadr[0]])
    for dof in ref["dofs"]:
        rms = np.sqrt(np.mean((np.array(ours[dof]) - np.array(ref["moment_arm_m"][dof])) ** 2))
        assert rms <= 0.01, f"{group} {dof}: RMS {rms * 100:.2f} cm"


def test_left_and_right_paths_mirror(model):
    data = mujoco.MjData(model)
    data.qpos[2:4] = [1.0, 1.0]
    for s in "lr":
        for dof, value in (("hip_flexion", 0.9), ("hip_adduction", 0.1), ("knee_angle", -1.2), ("ankle_angle", 0.3)):
            data.qpos[model.joint(f"{dof}_{s}").qposadr[0]] = value
    length, arms = geometry(model, data)
    assert length[:13] == pytest.approx(length[13:], abs=1e-12)


def test_fibres_work_between_half_and_one_and_a_half_optimal_lengths(model, squat):
    """From the typical squat to the take-off posture, every CE at muscle-tendon equilibrium stays
    within 0.5..1.5 L_opt (measured: 0.51..1.48; with Table 1's 3 cm fibres the soleus ran into its
    0.46 L_opt lower bound near take-off, muscles.toml)."""
    from jumpsim.muscles import MuscleTable, equilibrium_fiber_lengths
    table = MuscleTable.of(model)
    data = mujoco.MjData(model)
    start = squat.qpos.copy()
    end = start.copy()
    for s in "lr":
        for dof, value in (("hip_flexion", 0.0), ("hip_adduction", 0.0), ("hip_rotation", 0.0),
                           ("knee_angle", 0.0), ("ankle_angle", -0.5)):
            end[model.joint(f"{dof}_{s}").qposadr[0]] = value
    lows, highs = np.full(26, np.inf), np.zeros(26)
    for s in np.linspace(0, 1, 11):
        data.qpos[:] = (1 - s) * start + s * end
        l_mtu, _ = geometry(model, data)
        for a in (0.05, 1.0):  # relaxed and fully active
            x = equilibrium_fiber_lengths(table, l_mtu, np.full(26, a)) / table.l_opt
            lows, highs = np.minimum(lows, x), np.maximum(highs, x)
    for i, g in enumerate(GROUPS):
        assert 0.5 <= lows[13 + i] and highs[13 + i] <= 1.5, f"{g}: {lows[13 + i]:.2f}..{highs[13 + i]:.2f}"
