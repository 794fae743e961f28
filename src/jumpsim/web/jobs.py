"""The processes that make jumps, and the waiting for them.

    workers = Workers(network_path, processes=2, max_queued=32, cmj_network_path=None)
    summary = await workers.run(squat, make.jump_files, start, height, landing, folder)   # squat: the affinity key
    result = await once(inflight, key, lambda: workers.run(...), timeout_s=120)
    workers.close()

Making a jump is CPU-bound (the start squat's static optimization in scipy, MuJoCo rollouts, the
exports in numpy), much of it holding the GIL. In worker processes it leaves the server's event loop
and its GIL free, so /api/health answers at once while jumps are made, and a render (OpenGL) never
shares a process with the server. Each process loads the network once and keeps the start squats
it has solved (seconds each), so a job goes to a process that knows its squat unless that one has
more than AFFINITY_SLACK jobs more waiting than the least busy one. A countermovement jump's start is
the standing posture, shipped solved: its affinity key is STANDING, which every process solves fast.
"""
from __future__ import annotations

import asyncio
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field

from jumpsim.web import make

AFFINITY_SLACK = 4   # jobs of ~0.5 s each: waiting behind a few is cheaper than a new start squat
STANDING = "standing"   # the affinity key of the countermovement jump's start


class Busy(RuntimeError):
    """More jobs are waiting than the server takes."""


class JobFailed(RuntimeError):
    """A worker process died during a job (it is replaced)."""


class JobTimeout(RuntimeError):
    """A job took longer than the request may wait (it goes on, and its result is kept)."""


@dataclass
class _Worker:
    pool: ProcessPoolExecutor
    pending: int = 0
    squats: set = field(default_factory=set)   # start squats (or STANDING) this process has solved or is solving


class Workers:
    """A few single-process pools, each job sent to one of them by its start squat."""

    def __init__(self, network_path: str, processes: int = 2, max_queued: int = 32,
                 cmj_network_path: str | None = None):
        if processes < 1 or max_queued < 1:
            raise ValueError(f"processes = {processes}, max_queued = {max_queued}: both must be >= 1")
        self.network_path, self.max_queued = str(network_path), max_queued
        self.cmj_network_path = None if cmj_network_path is None else str(cmj_network_path)
        self._context = multiprocessing.get_context("spawn")   # never fork a process with threads
        self._workers = [self._start() for _ in range(processes)]

    def _start(self) -> _Worker:
        return _Worker(ProcessPoolExecutor(1, mp_context=self._context, initializer=make.init,
                                           initargs=(self.network_path, self.cmj_network_path)))

    @property
    def count(self) -> int:
        return len(self._workers)

    @property
    def pending(self) -> int:
        return sum(w.pending for w in self._workers)

    def start_all(self) -> None:
        """Starts every process now (model, plugin and network loaded) rather than at its first job."""
        for w in self._workers:
            w.pool.submit(make.ready)

    def _choose(self, squat) -> _Worker:
        least = min(self._workers, key=lambda w: w.pending)
        knowing = [w for w in self._workers if squat in w.squats]
        if knowing:
            best = min(knowing, key=lambda w: w.pending)
            if best.pending <= least.pending + AFFINITY_SLACK:
                return best
        return least

    async def run(self, squat, fn, *args):
        """fn(*args) in the process chosen for this start squat (a number, or STANDING)."""
        if self.pending >= self.max_queued:
            raise Busy(f"{self.pending} jobs are waiting (at most {self.max_queued}): try again shortly")
        key = squat if squat == STANDING else float(squat)
        worker = self._choose(key)
        worker.squats.add(key)
        worker.pending += 1
        try:
            return await asyncio.wrap_future(worker.pool.submit(fn, *args))
        except BrokenProcessPool as err:
            self._replace(worker)
            raise JobFailed("a worker process died while making the jump; try again") from err
        finally:
            worker.pending -= 1

    def _replace(self, worker: _Worker) -> None:
        if worker in self._workers:
            self._workers[self._workers.index(worker)] = self._start()
            worker.pool.shutdown(wait=False, cancel_futures=True)

    def close(self) -> None:
        for w in self._workers:
            w.pool.shutdown(wait=True, cancel_futures=True)


async def once(inflight: dict, key, start, timeout_s: float):
    """The result of the job under key: the one already running, or start() as a new one. Waits at
    most timeout_s (then JobTimeout); the job itself runs on, so a later request gets its result."""
    task = inflight.get(key)
    if task is None:
        task = asyncio.ensure_future(start())
        inflight[key] = task

        def finished(done: asyncio.Future) -> None:
            inflight.pop(key, None)
            if not done.cancelled():
                done.exception()   # retrieved here too: no warning when every waiter timed out
        task.add_done_callback(finished)
    try:
        return await asyncio.wait_for(asyncio.shield(task), timeout_s)
    except asyncio.TimeoutError:
        raise JobTimeout(f"the job took longer than {timeout_s:g} s; it goes on: ask again later") from None
