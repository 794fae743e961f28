"""How the server answers what it cannot do: every failure as JSON that says what went wrong.

    422  a bad request: each problem names the field, the value and what is allowed (also a start that
         is not the motion's: squat_percent with motion cmj, depth_percent with motion sj)
    404  no such jump or file (ids and format names only: no path from a request reaches the disk)
    413  a request body over the limit (a jump request is two numbers)
    503  too many jobs waiting, or a worker process died (try again)
    504  a job took longer than a request waits (it goes on; ask again)
"""
from __future__ import annotations

import json

from fastapi import FastAPI, HTTPException, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from jumpsim.checks import number_in
from jumpsim.ranges import DEPTH_RANGE, HEIGHT_RANGE, MOTION_NAMES, MOTIONS, SQUAT_RANGE, motion_start
from jumpsim.web.jobs import Busy, JobFailed, JobTimeout

RANGES = {"squat_percent": SQUAT_RANGE, "height_percent": HEIGHT_RANGE, "depth_percent": DEPTH_RANGE}
FLAGS = ("landing",)
CHOICES = {"motion": MOTIONS}
FIELDS = ("squat_percent", "height_percent", "motion", "depth_percent", "landing")   # of a jump request
EXAMPLE = '{"squat_percent": 100, "height_percent": 80}'
START_OF = {"sj": "squat_percent", "cmj": "depth_percent"}   # the field of each motion's start


def _allowed(field: str) -> str | None:
    if field in FLAGS:
        return "true or false"
    if field in CHOICES:
        return " or ".join(f"{c!r} ({MOTION_NAMES[c]})" for c in CHOICES[field])
    lo, hi = RANGES.get(field, (None, None))
    return None if lo is None else f"a number in [{lo:g}, {hi:g}] %"


def start_problems(where: str, motion: str, squat_percent, depth_percent, nulls=()) -> list[dict]:
    """The errors (in pydantic's form, at `where`: "body" or "query") of a start that is not the
    motion's: the other motion's start given, or a squat jump's squat_percent missing (a
    countermovement jump's depth_percent defaults to 100); `nulls`, the fields sent as null, are not
    numbers (null is not "not given")."""
    given = {"squat_percent": squat_percent, "depth_percent": depth_percent}
    errors = [{"type": "float_type", "loc": (where, field), "input": None} for field in given if field in nulls]
    if errors:
        return errors
    errors = [{"type": "not_for_motion", "loc": (where, field), "input": value, "ctx": {"motion": motion}}
              for field, value in given.items() if value is not None and field != START_OF[motion]]
    if motion == "sj" and squat_percent is None:
        errors.append({"type": "missing", "loc": (where, "squat_percent"), "input": None})
    return errors


def check_start(where: str, motion: str, squat_percent, depth_percent, nulls=()) -> dict:
    """The motion and its start, {"motion", "squat_percent", "depth_percent"} (the other one None; a
    countermovement jump's depth 100 if not given), or a RequestValidationError (422) naming the
    field given that is not the motion's."""
    problems = start_problems(where, motion, squat_percent, depth_percent, nulls)
    if problems:
        raise RequestValidationError(problems)
    return {"motion": motion, "squat_percent": None, "depth_percent": None,
            **motion_start(motion, squat_percent, depth_percent)}


def _not_for_motion(field: str, motion: str) -> str:
    takes = START_OF[motion]
    return (f"not given with motion {motion!r} (a {MOTION_NAMES[motion]} takes {takes}, {_allowed(takes)}"
            + (", default 100)" if takes == "depth_percent" else ")"))


def _json_safe(value):
    try:
        json.dumps(value, allow_nan=False)
        return value
    except (TypeError, ValueError):
        return repr(value)


def _message(field: str, error: dict) -> str:
    kind, value = error.get("type", ""), error.get("input")
    if kind == "missing":
        return f"{field}: missing; send {EXAMPLE}" if field == "body" else f"{field}: missing; give {_allowed(field)}"
    if kind == "extra_forbidden":
        return f"{field} = {value!r}: not a field; the fields are {', '.join(FIELDS)}"
    if kind == "not_for_motion":
        return f"{field} = {value!r}: {_not_for_motion(field, error['ctx']['motion'])}"
    if kind == "json_invalid":
        return f"body: not valid JSON ({error.get('ctx', {}).get('error', 'decode error')}); send {EXAMPLE}"
    if field in FLAGS or field in CHOICES:
        return f"{field} = {value!r}: must be {_allowed(field)}"
    if field in RANGES:
        try:
            number_in(field, value, *RANGES[field], " %")
        except ValueError as err:
            return str(err)
    return f"{field} = {value!r}: {error.get('msg', 'invalid')}" + (f"; send {EXAMPLE}" if field == "body" else "")


def _query_number(value):
    """A query parameter's text as the number it spells, if it spells one ("79" -> 79.0)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return value


def problem(error: dict) -> dict:
    """One validation error of FastAPI/pydantic as field, value, allowed and a sentence."""
    loc = [str(x) for x in error.get("loc", ())]
    field = loc[-1] if len(loc) > 1 and not loc[-1].isdigit() else "body"   # ("body", 31): a JSON offset
    if loc[:1] == ["query"] and "input" in error:
        error = {**error, "input": _query_number(error["input"])}
    value = None if error.get("type") == "missing" else _json_safe(error.get("input"))
    allowed = _not_for_motion(field, error["ctx"]["motion"]) if error.get("type") == "not_for_motion" \
        else _allowed(field)
    return {"field": field, "value": value, "allowed": allowed, "message": _message(field, error), "loc": loc}


async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
    return JSONResponse(status_code=422, content={"detail": [problem(e) for e in exc.errors()]})


def _answer(status: int, retry: bool = False):
    async def handler(request: Request, exc: Exception) -> JSONResponse:
        return JSONResponse(status_code=status, content={"detail": str(exc)},
                            headers={"Retry-After": "5"} if retry else None)
    return handler


def install(app: FastAPI) -> None:
    app.add_exception_handler(RequestValidationError, _invalid)
    app.add_exception_handler(Busy, _answer(503, retry=True))
    app.add_exception_handler(JobFailed, _answer(503, retry=True))
    app.add_exception_handler(JobTimeout, _answer(504, retry=True))


class BodyLimit:
    """ASGI middleware: a request body over max_bytes is refused with 413, by its Content-Length
    before reading or, without one, as soon as the bytes received pass the limit."""

    def __init__(self, app, max_bytes: int):
        self.app, self.max_bytes = app, max_bytes

    def _too_large(self) -> HTTPException:
        return HTTPException(413, f"request body over {self.max_bytes} bytes (a jump request is {EXAMPLE})")

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = dict(scope.get("headers", [])).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.max_bytes):
            error = self._too_large()
            return await JSONResponse({"detail": error.detail}, status_code=error.status_code)(scope, receive, send)
        received = 0

        async def limited():
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise self._too_large()
            return message
        await self.app(scope, limited, send)
