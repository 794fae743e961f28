"""Resumable optimizer state.

A checkpoint is a pickle next to the output (``OUT.checkpoint.pkl``) holding the problem key (what
is being optimized: objective, start squat, target, optimizer, seed, ...) and the optimizer's state
at the end of its last complete iteration. Written atomically (jumpsim.files), so an interrupted
write never leaves a broken checkpoint.

Only load checkpoints you wrote yourself: unpickling runs code from the file.
"""
from __future__ import annotations

import os
import pickle
from pathlib import Path

from jumpsim.checks import integer_in
from jumpsim.files import atomic_write_bytes

CHECKPOINT_SUFFIX = ".checkpoint.pkl"
FORMAT = 1


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed: unreadable, or of a different problem."""


def checkpoint_path(out: str | os.PathLike) -> Path:
    return Path(str(out) + CHECKPOINT_SUFFIX)


class Checkpointer:
    """Writes the optimizer state every `every` evaluations (at iteration boundaries) and on
    interruption; `load` returns a saved state of the same problem or None."""

    def __init__(self, path: str | os.PathLike | None, key: dict, every: int = 200):
        every = integer_in("checkpoint_every", every, 1)
        self.path = Path(path) if path is not None else None
        self.key = dict(key)
        self.every = every
        self._last_written = None
        self._latest: bytes | None = None
        self._latest_evaluations = None

    def load(self) -> dict | None:
        if self.path is None or not self.path.exists():
            return None
        try:
            doc = pickle.loads(self.path.read_bytes())
        except Exception as err:  # noqa: BLE001 - any unreadable file is the same user error
            raise CheckpointError(f"checkpoint {self.path}: cannot read it ({err}); delete it to start afresh") from err
        if not isinstance(doc, dict) or doc.get("format") != FORMAT or "key" not in doc:
            raise CheckpointError(f"checkpoint {self.path}: not a jumpsim optimizer checkpoint; delete it "
                                  "to start afresh")
        if doc["key"] != self.key:
            diffs = [f"{k} {doc['key'].get(k)!r} (asked: {self.key.get(k)!r})"
                     for k in sorted(set(doc["key"]) | set(self.key)) if doc["key"].get(k) != self.key.get(k)]
            raise CheckpointError(f"checkpoint {self.path} is of a different problem: {'; '.join(diffs)}. "
                                  "Delete it or choose another output file")
        self._last_written = doc["state"]["evaluations"]
        return doc["state"]

    def snapshot(self, state: dict) -> None:
        """Records the state at an iteration boundary; writes it if `every` evaluations have passed."""
        if self.path is None:
            return
        self._latest = pickle.dumps({"format": FORMAT, "key": self.key, "state": state})
        self._latest_evaluations = state["evaluations"]
        if self._last_written is None or state["evaluations"] - self._last_written >= self.every:
            self.flush()

    def flush(self) -> None:
        """Writes the latest snapshot (called on interruption too)."""
        if self.path is None or self._latest is None or self._latest_evaluations == self._last_written:
            return
        atomic_write_bytes(self.path, self._latest)
        self._last_written = self._latest_evaluations

    def remove(self) -> None:
        if self.path is not None:
            try:
                self.path.unlink()
            except FileNotFoundError:
                pass
