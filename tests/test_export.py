"""Export (issue 4): every file is written, opens in its real reader and agrees with the trajectory.

One simulation of the example pattern (0.6 s) and one write_outputs of every format, shared by the
module; rendering small (480x360) and at 25 fps to keep CI fast."""
from __future__ import annotations

import dataclasses
import importlib.resources
import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from jumpsim.export import FORMATS, ExportError, parse_formats, write_comparison_filmstrip, write_outputs
from jumpsim.metrics import metrics, takeoff_index
from jumpsim.model import build
from jumpsim.pattern import Pattern
from jumpsim.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
FPS = 120
VIDEO_FPS = 25
SIZE = (480, 360)
MJ_TO_YUP = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])     # OpenSim / BVH axes
MJ_TO_GLTF = np.array([[0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0]])     # glTF axes
GAIT2392_COORDINATES = {
    "pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
    *(f"{d}_{s}" for s in "rl" for d in ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle",
                                         "ankle_angle", "subtalar_angle", "mtp_angle")),
    "lumbar_extension", "lumbar_bending", "lumbar_rotation"}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    text = importlib.resources.files("jumpsim.data").joinpath("example_pattern.json").read_text()
    traj = simulate(Pattern.from_json(text), duration=0.6)
    summary = metrics(traj).to_dict()
    out = tmp_path_factory.mktemp("export")
    paths = write_outputs(traj, out, set(FORMATS), summary, fps=FPS, progress=False,
                          video_fps=VIDEO_FPS, gif_fps=VIDEO_FPS, size=SIZE)
    return {"traj": traj, "paths": paths, "out": out, "metrics": summary, "model": build()}


def _aligned_frames(traj, fps=FPS):
    """Frame indices whose time is exactly a simulation step, with that step."""
    dt = traj.timestep
    frames = []
    for k in range(int((traj.time[-1] - traj.time[0]) * fps) + 1):
        step = k / fps / dt
        if abs(step - round(step)) < 1e-6:
            frames.append((k, int(round(step))))
    return frames


def _kinematics(model, qpos):
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model, d)
    return d


def _truncated(traj, n):
    kw = {f.name: getattr(traj, f.name)[:n] for f in dataclasses.fields(traj)
          if isinstance(getattr(traj, f.name), np.ndarray)}
    return dataclasses.replace(traj, **kw)


# ---- every file, atomically -------------------------------------------------------------------

def test_every_format_writes_its_files(run):
    out = run["out"]
    expected = ["trajectory.npz", "jump.bvh", "jump.glb", "coordinates.mot", "grf.mot",
                "grf_external_loads.xml", "joint_moments.sto", "inverse_dynamics_setup.xml", "model.osim",
                "coordinates.csv", "bcm.csv", "grf.csv", "muscles.csv",
                "jump.mp4", "jump.gif", "filmstrip.png", "summary.json", "report.html"]
    expected += [f"{p}.{e}" for p in ("joint_angles", "grf", "segment_power", "muscles", "bcm")
                 for e in ("png", "svg")]
    for name in expected:
        assert (out / name).stat().st_size > 0, name
    leftovers = [p.name for p in out.iterdir() if p.name.startswith(".")]
    assert not leftovers, f"temporary files left behind: {leftovers}"
    assert (out / "jump.bvh").stat().st_mode & 0o044, "files keep the usual permissions"


def test_npz_and_summary(run):
    traj = run["traj"]
    with np.load(run["out"] / "trajectory.npz") as z:
        for k, v in traj.arrays().items():
            np.testing.assert_array_equal(z[k], v)
    assert json.loads((run["out"] / "summary.json").read_text()) == json.loads(json.dumps(run["metrics"]))


# ---- BVH ------------------------------------------------------------------------------------------

def test_bvh_reads_back_with_bvhio_within_1mm(run):
    bvhio = pytest.importorskip("bvhio")
    traj, model = run["traj"], run["model"]
    path = run["out"] / "jump.bvh"
    text = path.read_text()
    assert re.search(r"Frame Time:\s+0\.0083333", text)
    assert "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" in text
    root = bvhio.readAsHierarchy(str(path))
    joints = {j.Name: j for j, _, _ in root.layout()}
    for s in "lr":
        for n in ("hip", "knee", "ankle", "subtalar", "mtp"):
            assert f"{n}_{s}" in joints
    assert len(re.findall(r"^\s*End Site", text, re.M)) == 3       # head top, two toe tips
    frames = _aligned_frames(traj)
    n_frames = int(re.search(r"Frames:\s+(\d+)", text).group(1))
    assert n_frames == int((traj.time[-1] - traj.time[0]) * FPS + 1e-6) + 1
    jid = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
    hat = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "HAT")
    checked = 0
    for k, step in frames[::4] + [frames[-1]]:
        d = _kinematics(model, traj.qpos[step])
        ref = {"pelvis": d.xpos[hat]}
        for s in "lr":
            for n, j in (("hip", "hip_flexion"), ("knee", "knee_angle"), ("ankle", "ankle_angle"),
                         ("subtalar", "subtalar_angle"), ("mtp", "mtp_angle")):
                ref[f"{n}_{s}"] = d.xanchor[jid(f"{j}_{s}")]
        root.loadPose(k)
        for name, p in ref.items():
            got = np.array(joints[name].PositionWorld) / 100.0        # cm -> m
            err = np.linalg.norm(got - MJ_TO_YUP @ p)
            assert err < 1e-3, f"frame {k} {name}: {1000 * err:.3f} mm"
            checked += 1
    assert checked > 50


# ---- glTF -----------------------------------------------------------------------------------------

def _validator():
    node = shutil.which("node")
    if node is None or not (ROOT / "node_modules" / "gltf-validator").is_dir():
        pytest.skip("Khronos glTF validator not installed (npm ci at the repository root)")
    return node


def test_glb_passes_the_khronos_validator(run):
    node = _validator()
    res = subprocess.run([node, str(ROOT / "tools" / "gltf_validate.mjs"), str(run["out"] / "jump.glb")],
                         capture_output=True, text=True, timeout=120)
    report = json.loads(res.stdout.strip().splitlines()[-1])
    assert report["errors"] == 0, report["messages"]
    assert res.returncode == 0


def _accessor(gltf, blob, i):
    acc = gltf.accessors[i]
    view = gltf.bufferViews[acc.bufferView]
    n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
    assert acc.componentType == 5126
    arr = np.frombuffer(blob, np.float32, acc.count * n, view.byteOffset + (acc.byteOffset or 0))
    return arr.reshape(acc.count, n) if n > 1 else arr


def _quat_mat(q):  # x, y, z, w
    return Rotation.from_quat(q).as_matrix()


def test_glb_node_poses_within_1mm(run):
    import pygltflib
    traj, model = run["traj"], run["model"]
    gltf = pygltflib.GLTF2.load(str(run["out"] / "jump.glb"))
    blob = gltf.binary_blob()
    names = [n.name for n in gltf.nodes]
    bodies = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, model.nbody)]
    assert sorted(names) == sorted(bodies)
    assert all(n.mesh is not None for n in gltf.nodes), "every segment has a mesh"
    anim = gltf.animations[0]
    tracks = {}
    for ch in anim.channels:
        s = anim.samplers[ch.sampler]
        tracks[(ch.target.node, ch.target.path)] = (_accessor(gltf, blob, s.input), _accessor(gltf, blob, s.output))
    assert len(tracks) == 2 * len(names)
    times = tracks[(0, "translation")][0]
    np.testing.assert_allclose(times, np.arange(len(times)) / FPS, atol=1e-6)
    parent = {c: i for i, n in enumerate(gltf.nodes) for c in n.children}

    def world(i, k):
        r = _quat_mat(tracks[(i, "rotation")][1][k])
        t = tracks[(i, "translation")][1][k].astype(float)
        if i in parent:
            rp, tp = world(parent[i], k)
            return rp @ r, rp @ t + tp
        return r, t

    for k, step in _aligned_frames(traj)[::3]:
        d = _kinematics(model, traj.qpos[step])
        for i, name in enumerate(names):
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            r, t = world(i, k)
            assert np.linalg.norm(t - MJ_TO_GLTF @ d.xpos[b]) < 1e-3, (k, name)
            r_ref = MJ_TO_GLTF @ d.xmat[b].reshape(3, 3) @ MJ_TO_GLTF.T
            assert np.abs(r - r_ref).max() < 1e-3, (k, name)


# ---- OpenSim --------------------------------------------------------------------------------------

def _parse_mot(path):
    """A strict parser of OpenSim's .mot/.sto text format (header, endheader, tab-separated table)."""
    lines = Path(path).read_text().split("\n")
    assert lines[-1] == ""
    end = lines.index("endheader")
    header = dict(line.split("=", 1) for line in lines[1:end] if "=" in line)
    assert header["version"] == "1"
    labels = lines[end + 1].split("\t")
    rows = [line.split("\t") for line in lines[end + 2:-1]]
    assert all(len(r) == len(labels) for r in rows)
    values = np.array(rows, dtype=float)
    assert values.shape == (int(header["nRows"]), int(header["nColumns"]))
    return header, labels, values


def test_coordinates_mot_is_gait2392_in_degrees(run):
    traj, model = run["traj"], run["model"]
    header, labels, v = _parse_mot(run["out"] / "coordinates.mot")
    assert header["inDegrees"] == "yes"
    assert labels[0] == "time" and set(labels[1:]) == GAIT2392_COORDINATES
    col = {n: v[:, i] for i, n in enumerate(labels)}
    np.testing.assert_allclose(col["time"], traj.time, atol=1e-9)
    for j in range(1, model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        np.testing.assert_allclose(col[name], np.degrees(traj.qpos[:, model.jnt_qposadr[j]]), atol=1e-6)
    # the pelvis: body-fixed Z-X-Y in OpenSim's ground reproduces the free joint's orientation
    for k in (0, len(traj.time) // 2, len(traj.time) - 1):
        r = Rotation.from_euler("ZXY", [col["pelvis_tilt"][k], col["pelvis_list"][k],
                                        col["pelvis_rotation"][k]], degrees=True).as_matrix()
        q = traj.qpos[k, 3:7]
        r_mj = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
        np.testing.assert_allclose(r, MJ_TO_YUP @ r_mj @ MJ_TO_YUP.T, atol=1e-7)
        np.testing.assert_allclose([col["pelvis_tx"][k], col["pelvis_ty"][k], col["pelvis_tz"][k]],
                                   MJ_TO_YUP @ traj.qpos[k, :3], atol=1e-9)
    assert np.all(col["lumbar_extension"] == 0)


def test_grf_mot_external_loads_layout(run):
    traj = run["traj"]
    header, labels, v = _parse_mot(run["out"] / "grf.mot")
    col = {n: v[:, i] for i, n in enumerate(labels)}
    bodies = ("calcn_l", "toes_l", "calcn_r", "toes_r")  # the Trajectory's contact body order
    for b, body in enumerate(bodies):
        f, cop = traj.contact_force[:, b], traj.contact_cop[:, b]
        np.testing.assert_allclose(col[f"{body}_ground_force_vx"], f[:, 0], atol=1e-6)
        np.testing.assert_allclose(col[f"{body}_ground_force_vy"], f[:, 2], atol=1e-6)
        np.testing.assert_allclose(col[f"{body}_ground_force_vz"], -f[:, 1], atol=1e-6)
        loaded = f[:, 2] > 1.0
        np.testing.assert_allclose(col[f"{body}_ground_force_px"][loaded], cop[loaded, 0], atol=1e-8)
        np.testing.assert_allclose(col[f"{body}_ground_force_pz"][loaded], -cop[loaded, 1], atol=1e-8)
        # the free moment is about the vertical: OpenSim's y
        np.testing.assert_allclose(col[f"{body}_ground_torque_y"][loaded], traj.contact_free_moment[loaded, b],
                                   atol=1e-8)
        assert np.all(col[f"{body}_ground_torque_x"] == 0) and np.all(col[f"{body}_ground_torque_z"] == 0)
    # per foot, the foot's and the toes' shares add up to the whole foot's force
    for side, i in (("l", 0), ("r", 1)):
        total = col[f"calcn_{side}_ground_force_vy"] + col[f"toes_{side}_ground_force_vy"]
        np.testing.assert_allclose(total, traj.grf[:, i, 2], rtol=1e-9, atol=1e-6)
    k = takeoff_index(traj)
    assert col["calcn_r_ground_force_vy"][:k].min() > 0
    xml = ET.parse(run["out"] / "grf_external_loads.xml").getroot()
    assert xml.find("ExternalLoads/datafile").text == "grf.mot"
    applied = {e.find("applied_to_body").text: e.find("force_identifier").text for e in xml.iter("ExternalForce")}
    assert applied == {b: f"{b}_ground_force_v" for b in bodies}


def test_joint_moments_sto_names_the_generalized_forces_as_opensim_does(run):
    traj, model = run["traj"], run["model"]
    header, labels, v = _parse_mot(run["out"] / "joint_moments.sto")
    assert header["inDegrees"] == "no"
    translations = {f"pelvis_t{a}" for a in "xyz"}
    expected = {f"{c}_moment" for c in GAIT2392_COORDINATES - translations if not c.startswith("lumbar")}
    assert set(labels) == {"time"} | expected | {f"{c}_force" for c in translations}
    col = {n: v[:, i] for i, n in enumerate(labels)}
    for j in range(1, model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        np.testing.assert_allclose(col[f"{name}_moment"], traj.joint_moment[:, model.jnt_dofadr[j]], atol=1e-6)
    assert all(np.all(col[n] == 0) for n in labels if n.startswith("pelvis"))
    assert np.all(traj.joint_moment[:, :6] == 0)  # nothing acts at the root
    # during the push-off the knee extensors work: a knee extension (positive) moment
    k = takeoff_index(traj)
    assert np.median(col["knee_angle_r_moment"][:k]) > 50


def test_mot_files_open_in_opensim(run):
    osim = pytest.importorskip("opensim")
    table = osim.TimeSeriesTable(str(run["out"] / "coordinates.mot"))
    assert table.getNumRows() == len(run["traj"].time)
    assert "knee_angle_r" in list(table.getColumnLabels())
    grf = osim.Storage(str(run["out"] / "grf.mot"))
    assert grf.getSize() == len(run["traj"].time)


# ---- CSV ------------------------------------------------------------------------------------------

def test_csv_tables_read_with_pandas(run):
    pd = pytest.importorskip("pandas")
    traj, out = run["traj"], run["out"]
    frames = {n: pd.read_csv(out / f"{n}.csv") for n in ("coordinates", "bcm", "grf", "muscles")}
    for name, df in frames.items():
        assert len(df) == len(traj.time), name
        assert all(re.fullmatch(r".+ \[[^\]]+\]", c) for c in df.columns), (name, list(df.columns)[:5])
        np.testing.assert_allclose(df["time [s]"], traj.time, atol=1e-9)
    np.testing.assert_allclose(frames["grf"]["grf_r_z [N]"], traj.grf[:, 1, 2], rtol=1e-8, atol=1e-6)
    np.testing.assert_allclose(frames["bcm"]["bcm_z [m]"], traj.bcm_pos[:, 2], atol=1e-9)
    np.testing.assert_allclose(frames["coordinates"]["knee_angle_l [deg]"],
                               np.degrees(traj.qpos[:, 7 + 3]), atol=1e-6)
    name = traj.muscle_names[20]
    np.testing.assert_allclose(frames["muscles"][f"{name}_force [N]"], traj.muscle_force[:, 20],
                               rtol=1e-8, atol=1e-6)
    assert frames["muscles"].shape[1] == 1 + 3 * 26


# ---- video and pictures ---------------------------------------------------------------------------

def test_mp4_is_real_time(run):
    duration = float(run["traj"].time[-1] - run["traj"].time[0])
    path = run["out"] / "jump.mp4"
    meta = iio.immeta(path, plugin="pyav") if _has_pyav() else iio.immeta(path, plugin="FFMPEG")
    frames = iio.imread(path, plugin="FFMPEG") if not _has_pyav() else iio.imread(path, plugin="pyav")
    assert frames.shape[1:] == (SIZE[1], SIZE[0], 3)
    assert abs(meta["fps"] - VIDEO_FPS) < 1e-6
    n = int(duration * VIDEO_FPS + 1e-6) + 1
    assert len(frames) == n
    assert abs(len(frames) / meta["fps"] - duration) <= 1.0 / VIDEO_FPS + 1e-9


def _has_pyav():
    try:
        import av  # noqa: F401
        return True
    except ImportError:
        return False


def test_gif_is_real_time(run):
    duration = float(run["traj"].time[-1] - run["traj"].time[0])
    path = run["out"] / "jump.gif"
    frames = iio.imread(path, index=None)
    delays = [iio.immeta(path, index=i)["duration"] for i in range(len(frames))]
    assert len(frames) == int(duration * VIDEO_FPS + 1e-6) + 1
    assert all(abs(d - 1000 / VIDEO_FPS) < 1e-9 for d in delays)
    assert abs(sum(delays) / 1000 - len(frames) / VIDEO_FPS) < 1e-9
    assert abs(sum(delays) / 1000 - duration) <= 1 / VIDEO_FPS


def test_filmstrip_every_25ms_shows_ground_bcm_and_coloured_muscles(run):
    img = iio.imread(run["out"] / "filmstrip.png")
    duration = float(run["traj"].time[-1] - run["traj"].time[0])
    n = int(duration / 0.025 + 1e-6) + 1
    tile_w = int(SIZE[0] * 0.46)
    per_row = 13
    rows = -(-n // per_row)
    assert img.shape[1] == per_row * tile_w
    assert img.shape[0] > rows * SIZE[1]
    rgb = img[..., :3].astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    yellow = (r > 200) & (g > 160) & (b < 80)                   # the BCM and its trace
    red = (r > 150) & (g < 90) & (b < 90)                       # active muscles
    blue = (b > 150) & (r < 110) & (g < 140)                    # relaxed muscles
    assert yellow.sum() > 50 and red.sum() > 50 and blue.sum() > 50
    ground = (abs(r - g) < 30) & (g > 70) & (g < 190) & (abs(b - g) < 30)
    assert ground[-5:].mean() > 0.5, "the ground fills the bottom of the frames"


def test_comparison_filmstrip_has_one_row_per_jump(run, tmp_path):
    traj = run["traj"]
    short = _truncated(traj, 601)         # the first 0.3 s: a second, different "jump"
    path = write_comparison_filmstrip([traj, short], ["full", "first 0.3 s"], tmp_path / "compare.png",
                                      dt=0.05, size=(320, 240), progress=False)
    img = iio.imread(path)
    columns = int((traj.time[-1] - traj.time[0]) / 0.05 + 1e-6) + 1
    assert img.shape[0] > 2 * 240 and img.shape[1] == columns * int(320 * 0.46)
    # the second row is blank where the short jump has no frames
    right_of_second = img[-100:, -int(320 * 0.46):, :3]
    assert (right_of_second == 255).all()
    with pytest.raises(ExportError):
        write_comparison_filmstrip([traj], ["one"], tmp_path / "x.png")


def test_progress_bar_goes_to_stderr_only_when_asked(run, tmp_path, capfd):
    short = _truncated(run["traj"], 81)
    write_outputs(short, tmp_path / "a", {"gif"}, None, progress=True, size=(128, 96), gif_fps=25)
    err = capfd.readouterr().err
    assert "rendering" in err
    write_outputs(short, tmp_path / "b", {"gif"}, None, progress=False, size=(128, 96), gif_fps=25)
    assert "rendering" not in capfd.readouterr().err


# ---- plots and report -----------------------------------------------------------------------------

def test_plots_have_titles_units_and_takeoff(run):
    out = run["out"]
    for name, needles in {"joint_angles": ["Joint angles", "time [s]", "angle [deg]", "take-off"],
                          "grf": ["body weights", "BCM height [m]", "take-off"],
                          "segment_power": ["Segmental power", "power [kW]", "HAT", "thighs", "shanks", "feet"],
                          "muscles": ["VASTI", "force [kN]", "take-off", "excitation"],
                          "bcm": ["BCM height [m]", "BCM vertical velocity [m/s]", "take-off"]}.items():
        png = iio.imread(out / f"{name}.png")
        assert png.shape[0] > 200 and png.shape[1] > 300
        svg = (out / f"{name}.svg").read_text()
        ET.fromstring(svg)
        for n in needles:
            assert n in svg, (name, n)


def test_segment_power_is_the_rate_of_change_of_segment_energy(run):
    from jumpsim.metrics import SEGMENT_GROUPS, segment_energy, segment_power
    traj, model = _truncated(run["traj"], 400), run["model"]
    e = segment_energy(traj, model)
    total = sum(e.values())
    m, g = traj.body_mass_kg, traj.gravity
    bcm = m * g * traj.bcm_pos[:, 2] + 0.5 * m * (traj.bcm_vel ** 2).sum(1)
    assert np.all(total - bcm > -1e-6 * np.abs(bcm))      # Koenig: KE >= KE of the BCM
    p = segment_power(traj, model)
    assert set(p) == set(SEGMENT_GROUPS)
    np.testing.assert_allclose(sum(p.values()), np.gradient(total, traj.time), rtol=1e-9, atol=1e-9)


def test_report_is_self_contained(run):
    html = (run["out"] / "report.html").read_text()
    assert "data:video/mp4;base64," in html and "data:image/png;base64," in html
    srcs = re.findall(r'src="([^"]*)"', html)
    assert srcs and all(s.startswith("data:") for s in srcs)
    assert "takeoff_time_s" in html and "Filmstrip" in html
    onset = run["metrics"]["extension_onset_s"]["hip"]  # per-joint metrics spelled out, 4 digits
    assert f"hip: {onset:.4g}, knee: " in html


# ---- errors ---------------------------------------------------------------------------------------

def test_bad_formats_and_out_dir_raise_export_error(tmp_path, run):
    with pytest.raises(ExportError, match=r"'?mpeg'?.*allowed: npz,bvh,glb,mot,csv,mp4,gif,png,plots"):
        parse_formats("bvh,mpeg")
    with pytest.raises(ExportError, match="allowed"):
        parse_formats(" , ")
    assert parse_formats("bvh, glb") == {"bvh", "glb"}
    assert parse_formats(None) == set(FORMATS)
    with pytest.raises(ExportError, match="nope"):
        write_outputs(run["traj"], tmp_path, {"nope"})
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ExportError, match="cannot write"):
        write_outputs(run["traj"], blocker / "sub", {"npz"})
    with pytest.raises(ExportError, match="fps"):
        write_outputs(run["traj"], tmp_path, {"bvh"}, fps=0)


def test_cli_bad_formats_exit_status_2(tmp_path, capsys):
    from jumpsim.cli import main
    assert main(["simulate", "--formats", "bvh,mpeg", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "mpeg" in err and "allowed: npz,bvh,glb,mot,csv,mp4,gif,png,plots" in err


def test_motion_samples_at_the_animation_rate(run, tmp_path):
    from jumpsim.export.motion import Motion
    traj, model = run["traj"], run["model"]
    mo = Motion.from_trajectory(traj, fps=40, model=model)
    duration = float(traj.time[-1] - traj.time[0])
    assert len(mo) == int(duration * 40 + 1e-6) + 1
    np.testing.assert_allclose(mo.time, np.arange(len(mo)) / 40, atol=1e-12)
    for k in (0, 7, len(mo) - 1):                  # 25 ms frames are whole simulation steps
        step = int(round(mo.time[k] / traj.timestep))
        np.testing.assert_allclose(mo.qpos[k], traj.qpos[step], atol=1e-12)
        d = _kinematics(model, traj.qpos[step])
        np.testing.assert_allclose(mo.xpos[k], d.xpos, atol=1e-12)
    paths = write_outputs(traj, tmp_path, {"bvh", "glb"}, None, fps=30, progress=False)
    text = paths["bvh"].read_text()
    assert "Frame Time: 0.03333333" in text
    assert f"Frames: {int(duration * 30 + 1e-6) + 1}" in text
