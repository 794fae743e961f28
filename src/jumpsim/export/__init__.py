"""What people take away from a jump: files written from a Trajectory.

    from jumpsim.export import write_outputs
    paths = write_outputs(traj, out_dir, formats={"npz"}, metrics=m.to_dict())

Every file is written atomically (to a temporary name, then renamed), so an interrupted run never
leaves a half-written file under its final name.
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from jumpsim.simulate import Trajectory

FORMATS = ("npz",)


class ExportError(ValueError):
    """A bad format list or an output directory that cannot be written."""


def parse_formats(text: str | None) -> set[str]:
    if text is None:
        return set(FORMATS)
    chosen = {f.strip() for f in text.split(",") if f.strip()}
    unknown = sorted(chosen - set(FORMATS))
    if unknown or not chosen:
        raise ExportError(f"--formats {text!r}: unknown format {unknown[0] if unknown else '(none)'}; "
                          f"allowed: {','.join(FORMATS)}")
    return chosen


def atomic_write(path: Path, write) -> Path:
    """Calls write(tmp_path) and renames the result to path."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _prepare(out_dir: Path) -> Path:
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out, delete=True)
        probe.close()
    except OSError as err:
        raise ExportError(f"--out {str(out_dir)!r}: cannot write there ({err.strerror})") from err
    return out


def write_outputs(traj: Trajectory, out_dir, formats: set[str] | None = None, metrics: dict | None = None) -> dict[str, Path]:
    """Writes the chosen formats and summary.json (the metrics) into out_dir."""
    out = _prepare(out_dir)
    formats = set(FORMATS) if formats is None else formats
    paths = {}
    if "npz" in formats:
        def npz(tmp):
            with open(tmp, "wb") as f:
                np.savez_compressed(f, **traj.arrays())
        paths["npz"] = atomic_write(out / "trajectory.npz", npz)
    if metrics is not None:
        paths["summary"] = atomic_write(out / "summary.json",
                                        lambda tmp: tmp.write_text(json.dumps(metrics, indent=2) + "\n"))
    return paths
