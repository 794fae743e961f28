"""What a worker process makes (jumpsim.web.jobs runs these in its processes): a jump's files, its
video, a start posture.

    init(network_path, cmj_network_path)     # once per process: the model, the plugin, the networks
    start = {"motion": "sj", "squat_percent": 95.0, "depth_percent": None}   # or motion "cmj", depth_percent D
    jump_files(start, 80.0, False, folder)   # -> the summary; writes FILES' files into folder (True: landing)
    jump_video(start, 80.0, False, folder)   # writes jump.mp4 (seconds: the frames are rendered)
    start_posture(start)                     # -> the posture's figures and its glTF joint transforms

The generator is deterministic, so a video made later, or by another process, shows the same jump
as the files made first.
"""
from __future__ import annotations

import functools
import os
import tempfile
import zipfile
from pathlib import Path

from jumpsim.export import write_outputs
from jumpsim.files import atomic_write, atomic_write_json
from jumpsim.generate import generate, load_network
from jumpsim.model import build
from jumpsim.optimize.plan import lowest_bcm_m
from jumpsim.pose import standing_start, start_state
from jumpsim.web.series import jump_series, posture

# format -> (file in the jump's folder, media type); mot and csv are several files, zipped
FILES = {"glb": ("jump.glb", "model/gltf-binary"), "bvh": ("jump.bvh", "text/plain; charset=utf-8"),
         "mot": ("jump_opensim.zip", "application/zip"), "csv": ("jump_csv.zip", "application/zip"),
         "json": ("summary.json", "application/json"), "mp4": ("jump.mp4", "video/mp4")}
SERIES = "series.json"
_ZIPPED = ("mot", "csv")   # all the files each of these formats writes, in one zip
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)   # a fixed date in the zip entries: the same jump, the same bytes

WORKER_NICENESS = 10   # below the server's process: answering requests goes first on a busy machine
_networks: dict = {}   # by motion; "cmj" only if the server has a countermovement-jump network


def init(network_path: str, cmj_network_path: str | None = None) -> None:
    os.nice(WORKER_NICENESS)
    _networks["sj"] = load_network(network_path)
    if cmj_network_path is not None:
        _networks["cmj"] = load_network(cmj_network_path, motion="cmj")
    build()


def ready() -> bool:
    return "sj" in _networks


def _key(start: dict) -> tuple:
    return start["motion"], start.get("squat_percent"), start.get("depth_percent")


@functools.lru_cache(maxsize=4)
def _generated(motion: str, squat: float | None, depth: float | None, height_percent: float, landing: bool):
    return generate(squat, height_percent, network=_networks[motion], landing=landing, motion=motion,
                    depth_percent=depth)


def _jump(start: dict, height_percent: float, landing: bool):
    """The jump of a start (motion, squat_percent, depth_percent: jumpsim.ranges.motion_start's, with
    the motion), its height and whether it lands."""
    return _generated(*_key(start), height_percent, landing)


def _zip(path: Path, folder: Path) -> None:
    """Every file in folder, by name, into the zip at path."""
    def write(tmp):
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            for file in sorted(folder.iterdir()):
                info = zipfile.ZipInfo(file.name, _ZIP_TIME)
                info.compress_type, info.external_attr = zipfile.ZIP_DEFLATED, 0o644 << 16
                z.writestr(info, file.read_bytes())
    atomic_write(path, write)


def jump_files(start: dict, height_percent: float, landing: bool, folder: str) -> dict:
    """Generates the jump from the start (a squat jump's squat, a countermovement jump's depth; with
    `landing`, the whole jump) and writes its GLB, BVH, zipped OpenSim and CSV files, summary and the
    page's series into folder; returns the summary."""
    jump = _jump(start, height_percent, landing)
    summary, model, out = jump.summary(), build(landing=landing), Path(folder)
    for fmt in _ZIPPED:
        with tempfile.TemporaryDirectory(dir=out) as loose:
            write_outputs(jump.trajectory, loose, {fmt}, progress=False, model=model)
            _zip(out / FILES[fmt][0], Path(loose))
    write_outputs(jump.trajectory, out, {"glb", "bvh"}, metrics=summary, progress=False, model=model)
    atomic_write_json(out / SERIES, jump_series(jump.trajectory, model, summary))
    return summary


def jump_video(start: dict, height_percent: float, landing: bool, folder: str) -> None:
    jump = _jump(start, height_percent, landing)
    with tempfile.TemporaryDirectory(dir=folder) as loose:
        paths = write_outputs(jump.trajectory, loose, {"mp4"}, progress=False, model=build(landing=landing))
        Path(paths["mp4"]).rename(Path(folder) / FILES["mp4"][0])


def start_posture(start: dict) -> dict:
    """The start's BCM height and knee flexion, and its glTF pose: a squat jump's start squat, or a
    countermovement jump's standing start (the same for every depth; the dip's target, its lowest
    BCM height, given with it)."""
    model = build()
    if start["motion"] == "cmj":
        depth = start["depth_percent"]
        state = standing_start(model)
        about = {"motion": "cmj", "start": "standing", "squat_percent": None, "depth_percent": depth,
                 "lowest_bcm_height_m": lowest_bcm_m(depth, model)}
    else:
        state = start_state(start["squat_percent"], model)
        about = {"motion": "sj", "start": "squat", "squat_percent": start["squat_percent"], "depth_percent": None}
    return {**about, "bcm_height_m": float(state.bcm[2]), "knee_flexion_deg": state.knee_flexion_deg,
            **posture(state, model)}
