"""The exported OpenSim model (issues 18, 37) checked with OpenSim itself (the [opensim] extra): it loads,
its skeleton is jumpsim's segment for segment, its muscle paths, joint forces and contact springs are
jumpsim's, its muscles' curves and forces are jumpsim's within the fit, OpenSim's inverse dynamics of
the example jump on it recovers what jumpsim applied, and OpenSim's ForwardTool on the exported files
replays the jump.

One simulation of the example pattern and one export (mot, npz) shared by the module."""
from __future__ import annotations

import json
import os
import types

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq

from jumpsim import native
from jumpsim.cli import main
from jumpsim.export import write_outputs
from jumpsim.export.motion import MJ_TO_YUP
from jumpsim.export.opensim import coordinate_table
from jumpsim.export.osim_model import CURVES_FILE
from jumpsim.model import LEG_DOFS, SIDES, body_weight_n, model_data, muscle_names
from jumpsim.metrics import Analysis
from jumpsim.muscles import geometry
from jumpsim.pattern import PatternFile
from jumpsim.shipped import example_pattern, shipped_cell
from jumpsim.simulate import simulate

# CI installs the extra: there a missing package is a failure, elsewhere a skip
osim = __import__("opensim") if os.environ.get("CI") else pytest.importorskip("opensim")
# the OpenSim bodies of each jumpsim segment
SEGMENTS = {"HAT": ("pelvis", "torso")} | {
    f"{seg}_{s}": tuple(f"{b}_{s}" for b in bodies) for s in SIDES
    for seg, bodies in (("thigh", ("femur",)), ("shank", ("tibia",)), ("foot", ("talus", "calcn")),
                        ("toes", ("toes",)))}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The model as `jumpsim model --osim` writes it, loaded in OpenSim."""
    path = tmp_path_factory.mktemp("osim") / "jumpsim.osim"
    assert main(["model", "--osim", str(path)]) == 0
    osim.Logger.setLevelString("error")  # gait2392's display meshes live with the OpenSim application
    model = osim.Model(str(path))
    return model, model.initSystem()


@pytest.fixture(scope="module")
def jump(tmp_path_factory):
    """The example jump exported in the mot format."""
    traj = simulate(example_pattern(), duration=0.6)
    out = tmp_path_factory.mktemp("jump")
    write_outputs(traj, out, {"mot", "npz"}, progress=False)
    return traj, out


def _random_poses(model, n, seed):
    """n qpos: the root anywhere, every leg angle uniform over its range."""
    rng = np.random.default_rng(seed)
    q = np.tile(model.qpos0, (n, 1))
    q[:, :3] = rng.uniform([-0.5, -0.5, 0.5], [0.5, 0.5, 1.5], (n, 3))
    quat = rng.normal(size=(n, 4))
    q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    for j in range(1, model.njnt):
        lo, hi = model.jnt_range[j]
        q[:, model.jnt_qposadr[j]] = rng.uniform(lo, hi, n)
    return q


def _pose_opensim(osim_model, state, mj_model, qpos):
    names, values, _ = coordinate_table(types.SimpleNamespace(qpos=qpos[None], time=np.zeros(1)), mj_model)
    coords = osim_model.getCoordinateSet()
    for name, v in zip(names, values[0]):
        coords.get(name).setValue(state, float(v), False)
    osim_model.realizeVelocity(state)


def _np(vec3) -> np.ndarray:
    return np.array([vec3.get(i) for i in range(3)])


def _opensim_segment(osim_model, state, bodies):
    """Mass, COM and inertia about the COM in ground of rigidly moving OpenSim bodies."""
    parts = []
    for name in bodies:
        b = osim_model.getBodySet().get(name)
        rot = np.column_stack([_np(b.expressVectorInGround(state, osim.Vec3(*e))) for e in np.eye(3)])
        i = b.getInertia()
        mom, prod = _np(i.getMoments()), _np(i.getProducts())
        local = np.diag(mom) + np.array([[0, prod[0], prod[1]], [prod[0], 0, prod[2]], [prod[1], prod[2], 0]])
        parts.append((b.getMass(), _np(b.findStationLocationInGround(state, b.getMassCenter())),
                      rot @ local @ rot.T))
    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = sum(i + m * ((c - com) @ (c - com) * np.eye(3) - np.outer(c - com, c - com)) for m, c, i in parts)
    return mass, com, inertia


def test_every_segment_has_jumpsims_mass_com_and_inertia_in_any_pose(exported, model):
    om, state = exported
    assert om.getTotalMass(state) == pytest.approx(float(sum(model.body_mass)), abs=1e-12)
    d = mujoco.MjData(model)
    C = MJ_TO_YUP
    for qpos in _random_poses(model, 10, seed=18):
        d.qpos[:] = qpos
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        _pose_opensim(om, state, model, qpos)
        for seg, bodies in SEGMENTS.items():
            b = model.body(seg)
            mass, com, inertia = _opensim_segment(om, state, bodies)
            r_mj = d.ximat[b.id].reshape(3, 3)
            inertia_mj = C @ r_mj @ np.diag(model.body_inertia[b.id]) @ r_mj.T @ C.T
            assert mass == pytest.approx(model.body_mass[b.id], abs=1e-12), seg
            np.testing.assert_allclose(com, C @ d.xipos[b.id], atol=1e-9, err_msg=seg)
            np.testing.assert_allclose(inertia, inertia_mj, atol=1e-9, err_msg=seg)
        np.testing.assert_allclose(_np(om.calcMassCenterPosition(state)), C @ d.subtree_com[1], atol=1e-9)


def test_muscles_have_table_1s_parameters_and_jumpsims_paths_in_any_pose(exported, model):
    om, state = exported
    d = mujoco.MjData(model)
    muscles = om.getMuscles()
    assert [muscles.get(i).getName() for i in range(muscles.getSize())] == muscle_names()
    for name in muscle_names():
        m, p = osim.Millard2012EquilibriumMuscle.safeDownCast(muscles.get(name)), model_data()["muscles"][name[:-2]]
        assert (m.getMaxIsometricForce(), m.getOptimalFiberLength(), m.getTendonSlackLength()) == (
            p["f_max"], p["l_opt"], p["l_slack"])
        pennation = m.getPennationAngleAtOptimalFiberLength()
        assert pennation == pytest.approx(np.radians(p["pennation_deg"]), abs=1e-15)
    poses = _random_poses(model, 12, seed=2392)
    poses[:6, [model.jnt_qposadr[model.joint(f"hip_flexion_{s}").id] for s in SIDES]] = np.radians(100)  # wrapped
    for qpos in poses:
        d.qpos[:] = qpos
        length, arms = geometry(model, d)
        _pose_opensim(om, state, model, qpos)
        for k, name in enumerate(muscle_names()):
            m = muscles.get(name)
            assert m.getLength(state) == pytest.approx(length[k], abs=1e-9), name  # MJCF: 9 digits
            side = name[-1]
            for dof in LEG_DOFS:
                coord = om.getCoordinateSet().get(f"{dof}_{side}")
                arm = arms[k, model.jnt_dofadr[model.joint(f"{dof}_{side}").id]]
                # the MJCF carries 9 digits; the iliopsoas's 37-term polynomial sums their rounding to 1.3e-9 m
                assert m.computeMomentArm(state, coord) == pytest.approx(arm, abs=3e-9), (name, dof)


def test_contact_springs_sit_at_jumpsims_points_with_its_normal_force(exported, model, squat):
    om, state = exported
    d = mujoco.MjData(model)
    d.qpos[:] = squat.qpos  # the start squat: the feet carry the body
    mujoco.mj_kinematics(model, d)
    _pose_opensim(om, state, model, d.qpos)
    om.realizeDynamics(state)
    c = model_data()["contact"]
    params = native.doubles([c[k] for k in ("d0", "d1", "d2", "cz", "kp", "kv", "mu_static", "mu_kinetic",
                                            "v_transition")])
    lib = native.load()
    forces = om.getForceSet()
    total = 0.0
    for side in SIDES:
        for point in model_data()["body"]["contact_points"]:
            name = f"contact_{side}_{point}"
            spring = osim.ExponentialContactForce.safeDownCast(forces.get(name))
            site = d.site(name).xpos
            np.testing.assert_allclose(_np(spring.getStationPosition(state)), MJ_TO_YUP @ site, atol=1e-12)
            fz = lib.jumpsim_contact_normal(params, site[2], 0.0)  # at rest: the elastic part only
            assert _np(spring.getNormalForce(state))[1] == pytest.approx(fz, rel=1e-9, abs=1e-9), name
            total += fz
    # standing still in the squat, OpenSim's springs carry the body's weight as jumpsim's do
    assert total == pytest.approx(body_weight_n(model), rel=0.01)


@pytest.fixture(scope="module")
def inverse_dynamics(jump, load_script):
    """OpenSim's inverse dynamics of the push-off (tools/opensim_inverse_dynamics.py) against
    joint_moments.sto."""
    traj, out = jump
    return load_script("tools/opensim_inverse_dynamics.py").compare(out)


def test_opensim_inverse_dynamics_of_the_push_off_recovers_what_jumpsim_applied(jump, inverse_dynamics):
    """InverseDynamicsTool as a biomechanist runs it: unfiltered coordinates through its splines."""
    traj, _ = jump
    r = inverse_dynamics["spline"]
    k = Analysis(traj).takeoff_index
    assert r["window_s"] == pytest.approx([0.0, traj.time[k]]) and r["samples"] == k + 1
    assert inverse_dynamics["body_weight_n"] == pytest.approx(traj.body_weight_n, rel=1e-12)
    assert r["residual_force_max_bw"] <= 0.05     # issue 18: pelvis residual forces <= 5 % BW
    assert r["residual_moment_max_nm"] <= 10.0    # and moments <= 10 N m
    for side in SIDES:
        for dof in ("hip_flexion", "knee_angle", "ankle_angle"):
            assert r["rms_difference_nm"][f"{dof}_{side}"] <= 2.0, (dof, side)


def test_on_the_steps_own_accelerations_opensim_finds_every_joint_moment_jumpsim_applied(inverse_dynamics):
    """OpenSim's solver with the accelerations the simulation had (its Euler steps' differences): what
    is left is the model's own disagreement, and the loads' (without the free moments hip rotation and
    subtalar would be off by 1 N m RMS)."""
    r = inverse_dynamics["steps"]
    assert r["residual_force_max_n"] <= 1.0
    assert r["residual_moment_max_nm"] <= 0.2
    assert max(r["max_difference_nm"].values()) <= 0.05, r["max_difference_nm"]


def test_the_toes_carry_their_share_of_the_force(jump, inverse_dynamics):
    """The toes' load on the toes at their own centre of pressure: OpenSim's mtp moment is jumpsim's
    (with the toes' load on calcn it would be off by 2 N m RMS, about jumpsim's whole mtp moment)."""
    traj, _ = jump
    k = Analysis(traj).takeoff_index
    toes = [traj.contact_bodies.index(f"toes_{s}") for s in SIDES]
    assert traj.contact_force[:k, toes, 2].max() > 50.0
    for side in SIDES:
        assert inverse_dynamics["steps"]["max_difference_nm"][f"mtp_angle_{side}"] <= 0.01
        assert inverse_dynamics["spline"]["rms_difference_nm"][f"mtp_angle_{side}"] <= 0.05


@pytest.fixture(scope="module")
def model_check(load_script):
    return load_script("tools/opensim_model_check.py")


def test_every_joint_force_is_jumpsims_in_random_states(model_check):
    """Riener & Edrich's coupled moments, Anderson's, the stabilizers, the damping and the stops of
    model.osim, each against jumpsim's own value (its C equations, MuJoCo's springs and dampers, the
    plugin's net joint moment), in 60 random states over and 10 % beyond every range of motion."""
    r = model_check.joint_force_errors(60)
    assert set(r["error"]) == {"passive_RE", "passive_A99", "stabilizer", "damping", "stop", "total"}
    for kind in ("passive_RE", "passive_A99", "stabilizer", "stop"):
        assert r["largest_moment_nm"][kind] > 100.0, kind  # the states reach where each one matters
    for kind, error in r["error"].items():
        assert error <= 1e-9, (kind, error)  # N m, relative beyond 1 N m


def test_the_muscles_carry_jumpsims_curves_within_the_fit(exported):
    """Millard's curves as model.osim carries them, against jumpsim's C curves: within what the fit
    allows (docs/opensim.md): the force-length and force-velocity curves where the grid's maximal
    jumps carry 99 % of their force, the passive and tendon curves over their range."""
    om, _ = exported
    lib = native.load()
    fit = json.loads(CURVES_FILE.read_text())
    m = osim.Millard2012EquilibriumMuscle.safeDownCast(om.getMuscles().get(muscle_names()[0]))
    fl, fv = m.getActiveForceLengthCurve(), m.getForceVelocityCurve()
    pee, tendon = m.getFiberForceLengthCurve(), m.getTendonForceLengthCurve()
    x = np.linspace(*fit["ActiveForceLengthCurve"]["carried_over"], 100)
    assert max(abs(fl.calcValue(v) - lib.jumpsim_force_length(v)) for v in x) <= 0.14
    v_max = m.getMaxContractionVelocity()
    assert v_max == pytest.approx(-lib.jumpsim_fiber_velocity_rel(0.0, 1.0, 1.0), rel=1e-15)
    speeds = np.linspace(*fit["ForceVelocityCurve"]["carried_over"], 50)
    for v in speeds:  # jumpsim's CE at full activation and L_opt, lengthening at v v_max, carries fv(v)
        f = fv.calcValue(v)
        assert lib.jumpsim_fiber_velocity_rel(f - 0.055, 1.0, 1.0) <= v * v_max <= lib.jumpsim_fiber_velocity_rel(
            f + 0.055, 1.0, 1.0), v
    x = np.linspace(*fit["FiberForceLengthCurve"]["fitted_over"]["norm_fiber_length"], 100)  # to F_max
    assert max(abs(pee.calcValue(v) - lib.jumpsim_pee_force_rel(v)) for v in x) <= 0.005
    for f in np.linspace(0.01, 1.25, 50):  # the tendon's strain at each force
        strain = lambda c: brentq(lambda e: c(1.0 + e) - f, 0.0, 1.0)  # noqa: E731
        assert strain(tendon.calcValue) == pytest.approx(strain(lambda y: lib.jumpsim_tendon_force_rel(y, 1.0)),
                                                          abs=0.003)


def test_in_jumpsims_states_opensims_muscles_carry_its_forces(jump, model_check):
    """At the push-off's states (every 10th sample, every muscle): OpenSim's tendon force within 0.035
    F_max of jumpsim's (the tendon curve's fit), and the fibre velocity of the active, loaded muscles
    (activation >= 0.5, tendon >= 5 % F_max) within 0.5 L_opt/s RMS, 2 L_opt/s at most (Millard's
    force-length and force-velocity curves against van Soest & Bobbert's)."""
    _, out = jump
    r = model_check.muscle_errors(out)
    assert r["samples"] >= 1000 and r["active_samples"] >= 500
    assert r["tendon_force_max"] <= 0.035
    assert r["fiber_velocity_rms"] <= 0.5 and r["fiber_velocity_max"] <= 2.0, r


@pytest.fixture(scope="module")
def forward(jump, load_script):
    """OpenSim's ForwardTool on the exported forward_setup.xml (tools/opensim_forward.py)."""
    _, out = jump
    return load_script("tools/opensim_forward.py").compare(out)


def test_opensims_forward_tool_replays_the_maximal_jump(jump, forward):
    """forward_setup.xml run as it is: model.osim from initial_states.sto, its muscles driven by
    jumpsim's activations. The centre of mass's apex within 2 cm and the take-off within 5 ms of
    jumpsim's; hip flexion within 3 deg RMS over the push-off, knee and ankle within 4.5 (issue 37 asks
    3: Millard's force-length curve cannot follow the parabola's descending limb, docs/opensim.md);
    under 60 s."""
    traj, _ = jump
    r = forward
    assert r["apex_m"]["jumpsim"] == pytest.approx(traj.bcm_pos[:, 2].max(), abs=1e-6)  # the same body
    assert abs(r["apex_m"]["difference"]) <= 0.02
    assert abs(r["takeoff_s"]["difference"]) <= 0.005
    for side in SIDES:
        assert r["pushoff_rms_deg"][f"hip_flexion_{side}"] <= 3.0
        assert r["pushoff_rms_deg"][f"knee_angle_{side}"] <= 4.5
        assert r["pushoff_rms_deg"][f"ankle_angle_{side}"] <= 4.5
    assert r["wall_s"] < 60.0


@pytest.fixture(scope="module")
def cmj_jump(tmp_path_factory):
    """The CMJ grid's maximal jump from a 100 % dip, exported from its standing start."""
    traj = simulate(PatternFile.from_dict(shipped_cell(100, 100, "cmj")).pattern)
    out = tmp_path_factory.mktemp("cmj")
    write_outputs(traj, out, {"mot", "npz"}, progress=False)
    return traj, out


def test_a_countermovement_jumps_files_replay_it_with_jumpsims_muscle_forces(cmj_jump, load_script):
    """The CMJ's files (the standing start, contact, joint forces) carry its motion: with jumpsim's
    tendon forces as the controls of path actuators on the muscles' paths (the muscles' curves left
    out), ForwardTool replays the dip and the push-off from standing: apex within 1 cm, take-off
    within 3 ms, hip, knee and ankle within 1.5 deg RMS. (Through Millard's muscles it does not:
    docs/opensim.md, "The countermovement jump".)"""
    traj, out = cmj_jump
    r = load_script("tools/opensim_forward.py").compare(out, "tendon-forces")
    assert r["apex_m"]["jumpsim"] == pytest.approx(traj.bcm_pos[:, 2].max(), abs=1e-6)
    assert r["takeoff_s"]["jumpsim"] > 0.6  # the dip is in it
    assert abs(r["apex_m"]["difference"]) <= 0.01
    assert abs(r["takeoff_s"]["difference"]) <= 0.003
    for side in SIDES:
        for dof in ("hip_flexion", "knee_angle", "ankle_angle"):
            assert r["pushoff_rms_deg"][f"{dof}_{side}"] <= 1.5, (dof, r["pushoff_rms_deg"])
