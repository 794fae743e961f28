"""The API's routes and their schemas (FastAPI documents them at /docs and /openapi.json).

    POST /api/jumps {squat_percent, height_percent[, landing]}   the jump: id, metrics, file links
    POST /api/jumps {motion: "cmj"[, depth_percent], height_percent[, landing]}   a countermovement jump
    GET  /api/jumps/{id}                               the same, for a jump made before
    GET  /api/jumps/{id}/{format}                      glb | bvh | mot | csv | json | mp4
    GET  /api/jumps/{id}/series                        what the page plots and draws
    GET  /api/pose?squat_percent=P                     a start squat's posture
    GET  /api/pose?motion=cmj[&depth_percent=D]        the countermovement jump's start: standing
    GET  /api/health                                   status, versions, jobs waiting
"""
from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from jumpsim.ranges import DEFAULT_MOTION, DEPTH_RANGE, HEIGHT_RANGE, SQUAT_RANGE
from jumpsim.web.cache import Entry, is_id
from jumpsim.web.errors import check_start
from jumpsim.web.make import FILES, SERIES

router = APIRouter(prefix="/api")
IMMUTABLE = {"Cache-Control": "public, max-age=31536000, immutable"}   # an id's bytes never change

_SQUAT_DOC = ("motion sj: the start squat, BCM height in % of the typical squat's (lower is deeper); "
              "not with motion cmj")
_HEIGHT_DOC = "jump height in % of the maximal jump from that start (100 = maximal)"
_MOTION_DOC = ("sj: the squat jump, from a held squat (default); cmj (experimental): the countermovement jump, "
               "from standing, down into a dip and up")
_DEPTH_DOC = ("motion cmj: the dip's depth, its lowest BCM height in % of the typical squat's BCM height "
              "(the squat's scale; lower is deeper; default 100); not with motion sj")
_LANDING_DOC = ("experimental: the whole jump, through the landing to standing, with the landing controller "
                "(default false: the push-off and the flight)")


def _bounds(lo_hi: tuple) -> dict:
    """An optional number's range at the top of its schema too (beside anyOf: number or null)."""
    return {"minimum": lo_hi[0], "maximum": lo_hi[1]}


class JumpRequest(BaseModel):
    """A squat jump's squat_percent (required), or motion "cmj" and its depth_percent (default 100)."""
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [
        {"squat_percent": 100, "height_percent": 80},
        {"motion": "cmj", "depth_percent": 95, "height_percent": 80}]})
    squat_percent: float | None = Field(default=None, ge=SQUAT_RANGE[0], le=SQUAT_RANGE[1], strict=True,
                                        description=_SQUAT_DOC, json_schema_extra=_bounds(SQUAT_RANGE))
    height_percent: float = Field(ge=HEIGHT_RANGE[0], le=HEIGHT_RANGE[1], strict=True, description=_HEIGHT_DOC)
    motion: Literal["sj", "cmj"] = Field(default=DEFAULT_MOTION, description=_MOTION_DOC)
    depth_percent: float | None = Field(default=None, ge=DEPTH_RANGE[0], le=DEPTH_RANGE[1], strict=True,
                                        description=_DEPTH_DOC, json_schema_extra=_bounds(DEPTH_RANGE))
    landing: bool = Field(default=False, strict=True, description=_LANDING_DOC)


class JumpResponse(BaseModel):
    id: str = Field(description="the jump's id: a digest of its inputs and of the model's and network's versions")
    cached: bool = Field(description="true if the jump was made before (the same bytes)")
    motion: str = Field(description="sj (squat jump) or cmj (countermovement jump)")
    squat_percent: float | None = Field(description="the squat jump's start squat (null for a cmj)")
    depth_percent: float | None = Field(description="the countermovement jump's depth (null for a sj)")
    height_percent: float
    landing: bool
    metrics: dict = Field(description="the jump's metrics and the generator's figures (summary.json)")
    files: dict[str, str] = Field(description="download links by format; mp4 is rendered on request (seconds)")
    series: str = Field(description="the link to the page's time series")


class Health(BaseModel):
    status: str
    versions: dict[str, str]
    workers: int
    jobs_waiting: int
    jumps_cached: int


def _server(request: Request):
    return request.app.state.server


def _describe(entry: Entry, cached: bool) -> JumpResponse:
    base = f"{router.prefix}/jumps/{entry.jump_id}"
    inputs = {"motion": "sj", "depth_percent": None, **entry.inputs}
    return JumpResponse(id=entry.jump_id, cached=cached, **inputs, metrics=entry.summary,
                        files={fmt: f"{base}/{fmt}" for fmt in FILES}, series=f"{base}/series")


def file_stem(inputs: dict) -> str:
    """The start of a download's file name: squat100_height80_ or cmj_depth95_height80_."""
    start = (f"cmj_depth{inputs['depth_percent']:g}" if inputs.get("motion") == "cmj"
             else f"squat{inputs['squat_percent']:g}")
    return f"{start}_height{inputs['height_percent']:g}_"


def _start(server, where: str, motion: str, squat_percent, depth_percent, nulls=()) -> dict:
    """The checked start (422 for one that is not the motion's, or a start sent as null); 503 if the
    server has no network for the motion."""
    start = check_start(where, motion, squat_percent, depth_percent, nulls)
    if motion not in server.motions:
        raise HTTPException(503, f"motion {motion!r}: this server has no countermovement-jump network "
                                 f"(jumpsim's data/network_cmj.json); it makes squat jumps (motion 'sj')")
    return start


def _entry(server, jump_id: str) -> Entry:
    entry = server.cache.get(jump_id) if is_id(jump_id) else None
    if entry is None:
        raise HTTPException(404, f"no jump {jump_id!r} here: ids come from POST /api/jumps, and this server "
                                 f"keeps its last {server.cache.size} jumps")
    return entry


async def _file(entry: Entry, name: str, media_type: str, download: bool) -> Response:
    path = entry.file(name)
    if path is None:
        raise HTTPException(404, f"jump {entry.jump_id!r} has no {name} any more (evicted): generate it again")
    stem = file_stem(entry.inputs)
    headers = {**IMMUTABLE, **({"Content-Disposition": f'attachment; filename="{stem}{name}"'} if download else {})}
    return Response(await run_in_threadpool(path.read_bytes), media_type=media_type, headers=headers)


@router.post("/jumps", response_model=JumpResponse, summary="Generate a jump (or find it made before)")
async def create_jump(body: JumpRequest, server=Depends(_server)) -> JumpResponse:
    nulls = {f for f in ("squat_percent", "depth_percent") if f in body.model_fields_set and getattr(body, f) is None}
    start = _start(server, "body", body.motion, body.squat_percent, body.depth_percent, nulls)
    entry, cached = await server.jump(start, body.height_percent, body.landing)
    return _describe(entry, cached)


@router.get("/jumps/{jump_id}", response_model=JumpResponse, summary="A jump made before")
async def get_jump(jump_id: str, server=Depends(_server)) -> JumpResponse:
    return _describe(_entry(server, jump_id), True)


@router.get("/jumps/{jump_id}/series", summary="The page's data of a jump: plots, BCM path, muscle lines")
async def get_series(jump_id: str, server=Depends(_server)) -> Response:
    return await _file(_entry(server, jump_id), SERIES, "application/json", download=False)


@router.get("/jumps/{jump_id}/{fmt}", summary="A jump's file: glb, bvh, mot (zip), csv (zip), json, mp4",
            responses={200: {"content": {t: {} for _, t in FILES.values()}}})
async def get_file(jump_id: str, fmt: str, server=Depends(_server)) -> Response:
    entry = _entry(server, jump_id)
    if fmt not in FILES:
        raise HTTPException(404, f"no format {fmt!r}; the formats are {', '.join(FILES)}")
    if fmt == "mp4":
        await server.video(entry)
    return await _file(entry, *FILES[fmt], download=True)


@router.get("/pose", summary="A start posture: BCM height, knee flexion, glTF joint transforms; a squat "
                              "jump's start squat, or the countermovement jump's standing start")
async def get_pose(squat_percent: float | None = Query(None, ge=SQUAT_RANGE[0], le=SQUAT_RANGE[1],
                                                       description=_SQUAT_DOC + " (required with sj)"),
                   motion: Literal["sj", "cmj"] = Query(DEFAULT_MOTION, description=_MOTION_DOC),
                   depth_percent: float | None = Query(None, ge=DEPTH_RANGE[0], le=DEPTH_RANGE[1],
                                                       description=_DEPTH_DOC + "; the start is standing at "
                                                       "every depth, the answer gives the dip's lowest BCM height"),
                   server=Depends(_server)) -> dict:
    return await server.posture(_start(server, "query", motion, squat_percent, depth_percent))


@router.get("/health", response_model=Health, summary="Whether the server answers, and how busy it is")
async def health(server=Depends(_server)) -> Health:
    return Health(status="ok", versions=server.versions, workers=server.workers.count,
                  jobs_waiting=server.workers.pending, jumps_cached=len(server.cache))
