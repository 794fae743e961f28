"""Finished jumps on disk, found by an id that is a digest of everything their bytes depend on.

    cache = JumpCache(root, size=64)
    jump_id = cache_key(95.0, 80.0, versions)     # the same inputs and versions: the same id, always
    cache_key(None, 80.0, versions, motion="cmj", depth_percent=95.0)   # a countermovement jump's
    cache.get(jump_id)                             # an Entry (its folder, summary) or None
    with cache.filling(jump_id) as folder: ...     # a job writes there; the entry appears whole, or not

At most `size` jumps are kept; the least recently used goes first, folder and all. A jump's files
are written into a partial folder and renamed into place only when all are there, so a failed job
leaves nothing under the id.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import shutil
import threading
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

ID_LENGTH = 16   # hex digits of the id: a sha256 prefix


def _number(value) -> float | None:
    return None if value is None else float(value)


def cache_key(squat_percent: float | None, height_percent: float, versions: dict, landing: bool = False, *,
              motion: str = "sj", depth_percent: float | None = None) -> str:
    """The id of a jump: a digest of its inputs (the motion, its start as exact floats: a squat jump's
    squat, a countermovement jump's depth; the height, whether it lands) and of the versions its
    bytes depend on (the model's fingerprints, the networks' digests, the package version). A
    countermovement jump and a squat jump never share an id: the motion is in the digest."""
    text = json.dumps({"motion": motion, "squat_percent": _number(squat_percent),
                       "depth_percent": _number(depth_percent), "height_percent": float(height_percent),
                       "landing": bool(landing), **versions}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:ID_LENGTH]


def is_id(text: str) -> bool:
    """Whether text has the form of a jump id (so that nothing else ever reaches the file system)."""
    return len(text) == ID_LENGTH and all(c in "0123456789abcdef" for c in text)


@dataclass
class Entry:
    jump_id: str
    folder: Path
    inputs: dict       # motion, squat_percent, depth_percent (one of the two is None), height_percent, landing
    summary: dict

    def file(self, name: str) -> Path | None:
        path = self.folder / name
        return path if path.is_file() else None


class JumpCache:
    """A bounded, least-recently-used store of jump folders under root."""

    def __init__(self, root: Path, size: int = 64):
        if size < 1:
            raise ValueError(f"cache size = {size!r}: must be a positive integer")
        self.root, self.size = Path(root), size
        self.root.mkdir(parents=True, exist_ok=True)
        self._entries: OrderedDict[str, Entry] = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, jump_id: str) -> Entry | None:
        with self._lock:
            entry = self._entries.get(jump_id)
            if entry is not None:
                self._entries.move_to_end(jump_id)
            return entry

    def put(self, jump_id: str, inputs: dict, summary: dict) -> Entry:
        """Records the finished folder root/jump_id; evicts the least recently used beyond size."""
        entry = Entry(jump_id, self.root / jump_id, dict(inputs), summary)
        with self._lock:
            self._entries[jump_id] = entry
            self._entries.move_to_end(jump_id)
            evicted = [self._entries.popitem(last=False)[1] for _ in range(len(self._entries) - self.size)]
        for old in evicted:
            shutil.rmtree(old.folder, ignore_errors=True)
        return entry

    @contextlib.contextmanager
    def filling(self, jump_id: str):
        """A fresh partial folder for the jump's files, renamed to root/jump_id when the block ends
        without an error, removed when it raises."""
        partial = self.root / f"{jump_id}.partial"
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir()
        try:
            yield partial
        except BaseException:
            shutil.rmtree(partial, ignore_errors=True)
            raise
        final = self.root / jump_id
        shutil.rmtree(final, ignore_errors=True)
        partial.rename(final)
