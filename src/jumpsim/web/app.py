"""The server: settings, the state a running app keeps (cache, workers, versions) and its assembly.

    app = create_app(network="weights.json")      # None: the shipped networks
    create_app(cmj_network="cmj_weights.json")    # the countermovement jump's (None: the shipped one, if any)
    uvicorn.run(app, host="127.0.0.1", port=8000)
"""
from __future__ import annotations

import contextlib
import gc
import hashlib
import shutil
import tempfile
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

from fastapi import FastAPI
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

import jumpsim
from jumpsim.generate import load_network
from jumpsim.model import model_fingerprint
from jumpsim.ranges import MOTION_NAMES
from jumpsim.shipped import NETWORKS
from jumpsim.train.network import NetworkError
from jumpsim.web import errors, make
from jumpsim.web.cache import Entry, JumpCache, cache_key
from jumpsim.web.jobs import STANDING, Workers, once
from jumpsim.web.routes import router

STATIC = Path(__file__).parent / "static"   # the page, built from web/ by install.sh (npm run build)
NOT_BUILT = ("<!doctype html><title>jumpsim</title><p>The page is not built: run <code>bash install.sh</code> "
             "(or <code>npm ci && npm run build</code>) in the repository. The API answers at "
             "<a href='/docs'>/docs</a>.</p>")


@dataclass
class Settings:
    network: str | Path | None = None   # weights file; None: the shipped network
    cmj_network: str | Path | None = None   # the countermovement jump's; None: the shipped one (if shipped)
    processes: int = 2                  # worker processes making jumps
    cache_size: int = 64                # jumps kept (about 1 MB each on disk)
    cache_dir: str | Path | None = None  # None: a temporary folder, removed at shutdown
    max_queued: int = 32                # jobs waiting at most; more are refused (503)
    job_timeout_s: float = 120.0        # a request waits at most this long for its job (then 504)
    max_body_bytes: int = 4096
    postures_kept: int = 64


def network_file(network: str | Path | None, motion: str = "sj") -> Path | None:
    """The weights file to serve for the motion, checked now (its format, model and motion) rather than
    at the first jump. None for a countermovement jump when none is given and none is shipped: the
    server then makes squat jumps only."""
    name = "network" if motion == "sj" else f"{motion}_network"
    path = Path(network) if network is not None else NETWORKS[motion]
    if not path.is_file():
        if network is None and motion != "sj":
            return None
        raise NetworkError(f"{name} {str(path)!r}: no such file")
    loaded = load_network(path)
    if loaded.motion != motion:
        raise NetworkError(f"{name} {str(path)!r}: a {MOTION_NAMES[loaded.motion]} network ({loaded.motion}), "
                           f"not a {MOTION_NAMES[motion]} one ({motion})")
    return path


def affinity(start: dict):
    """The key a jump's job goes to a worker by: its start squat, or STANDING (a countermovement jump)."""
    return STANDING if start["motion"] == "cmj" else start["squat_percent"]


class Server:
    """What a running app keeps: the jump cache, the workers, the jobs in flight, the postures."""

    def __init__(self, settings: Settings, network: Path, cache_root: Path, cmj_network: Path | None = None):
        self.settings = settings
        self.versions = {"jumpsim": jumpsim.__version__, "model": model_fingerprint(),
                         "landing_model": model_fingerprint(landing=True),
                         "network": hashlib.sha256(network.read_bytes()).hexdigest()[:16]}
        if cmj_network is not None:
            self.versions["network_cmj"] = hashlib.sha256(cmj_network.read_bytes()).hexdigest()[:16]
        self.motions = ("sj", "cmj") if cmj_network is not None else ("sj",)
        self.cache = JumpCache(cache_root, settings.cache_size)
        self.workers = Workers(str(network), settings.processes, settings.max_queued,
                               None if cmj_network is None else str(cmj_network))
        self.inflight: dict = {}
        self.postures: OrderedDict[tuple, dict] = OrderedDict()

    async def _job(self, key, start: dict, fn, *args):
        return await once(self.inflight, key, lambda: self.workers.run(affinity(start), fn, *args),
                          self.settings.job_timeout_s)

    async def jump(self, start: dict, height: float, landing: bool = False) -> tuple[Entry, bool]:
        """The jump's cache entry, made now if needed, and whether it was there before. `start`: the
        motion and its start, {"motion", "squat_percent", "depth_percent"} (the other one None)."""
        jump_id = cache_key(start["squat_percent"], height, self.versions, landing, motion=start["motion"],
                            depth_percent=start["depth_percent"])
        entry = self.cache.get(jump_id)
        if entry is not None:
            return entry, True
        return await once(self.inflight, jump_id, lambda: self._make(jump_id, start, height, landing),
                          self.settings.job_timeout_s), False

    async def _make(self, jump_id: str, start: dict, height: float, landing: bool) -> Entry:
        with self.cache.filling(jump_id) as folder:
            summary = await self.workers.run(affinity(start), make.jump_files, start, height, landing, str(folder))
        return self.cache.put(jump_id, {**start, "height_percent": height, "landing": landing}, summary)

    async def video(self, entry: Entry) -> None:
        if entry.file(make.FILES["mp4"][0]) is None:
            inputs = entry.inputs
            start = {k: inputs.get(k) for k in ("motion", "squat_percent", "depth_percent")}
            await self._job((entry.jump_id, "mp4"), start, make.jump_video, start, inputs["height_percent"],
                            inputs.get("landing", False), str(entry.folder))

    async def posture(self, start: dict) -> dict:
        key = (start["motion"], start["squat_percent"], start["depth_percent"])
        if key not in self.postures:
            self.postures[key] = await self._job(("pose", *key), start, make.start_posture, start)
            while len(self.postures) > self.settings.postures_kept:
                self.postures.popitem(last=False)
        self.postures.move_to_end(key)
        return self.postures[key]

    def close(self) -> None:
        self.workers.close()


def create_app(network: str | Path | None = None, **options) -> FastAPI:
    """The app serving the page and the API; options: the fields of Settings."""
    settings = Settings(network=network, **options)
    weights = network_file(settings.network)
    cmj_weights = network_file(settings.cmj_network, "cmj")

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI):
        own = settings.cache_dir is None
        root = Path(tempfile.mkdtemp(prefix="jumpsim-web-")) if own else Path(settings.cache_dir)
        server = Server(settings, weights, root, cmj_weights)
        server.workers.start_all()
        app.state.server = server
        # what is loaded by now (the libraries, the model) lives as long as the server: out of the
        # collector's sight, a full collection takes milliseconds, not the 0.3 s that stalled /api/health
        gc.collect()
        gc.freeze()
        try:
            yield
        finally:
            gc.unfreeze()
            server.close()
            if own:
                shutil.rmtree(root, ignore_errors=True)

    app = FastAPI(title="jumpsim", version=jumpsim.__version__, lifespan=lifespan,
                  description="Physics-based human vertical jumps from two numbers: the start squat and "
                              "the jump height (a squat jump), or the dip's depth and the jump height (a "
                              "countermovement jump, experimental). Generate a jump, then download its files "
                              "by id and format.")
    errors.install(app)
    app.add_middleware(errors.BodyLimit, max_bytes=settings.max_body_bytes)
    app.include_router(router)
    if (STATIC / "index.html").is_file():
        app.mount("/", StaticFiles(directory=STATIC, html=True), name="page")
    else:
        app.get("/", response_class=HTMLResponse, include_in_schema=False)(lambda: NOT_BUILT)
    return app
