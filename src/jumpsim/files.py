"""Files written atomically: a reader sees the old file or the whole new one, never a part.

    atomic_write(path, lambda tmp: fig.savefig(tmp))   # any writer that takes a path
    atomic_write_bytes(path, data); atomic_write_text(path, text); atomic_write_json(path, doc)

The writer writes a temporary file in the same directory (its name keeps the suffix: writers such as
ffmpeg pick the container from it); it is flushed to disk, given the mode a new file gets under the
umask (mkstemp makes 0600), and renamed over `path`; the directory is flushed too, so a crash or a
kill -9 right after leaves the new file in place. On any error the temporary file is removed.
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Callable


def _fsync(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """Calls write(tmp_path), then makes that file `path`; returns path."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        _fsync(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
        _fsync(path.parent, directory=True)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def atomic_write_json(path: str | os.PathLike, doc) -> Path:
    return atomic_write_text(path, json.dumps(doc, indent=2) + "\n")
