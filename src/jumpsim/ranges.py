"""The two numbers a user gives, and their ranges (the paper's):

    SQUAT_RANGE   the start squat: BCM height in % of the typical squat's (lower is deeper)
    HEIGHT_RANGE  the jump height: % of the maximal jump from that squat
    TYPICAL_SQUAT the typical squat (100 %), the scale's unit and the default start
    DEPTH_RANGE   the countermovement jump's depth: its lowest BCM height on the squat's scale
    MOTIONS       the motions: the squat jump (the paper's, the default) and the countermovement jump
    START_RANGES  by motion, the range of its start: the squat jump's squat, the countermovement jump's depth

    motion_start("cmj", None, 95)   # -> {"depth_percent": 95.0}: a motion's checked start
"""
from jumpsim.checks import number_in, one_of

SQUAT_RANGE = (80.0, 130.0)
HEIGHT_RANGE = (50.0, 100.0)
TYPICAL_SQUAT = 100.0
DEPTH_RANGE = (80.0, 120.0)
TYPICAL_DEPTH = 100.0
MOTIONS = ("sj", "cmj")
DEFAULT_MOTION = "sj"
MOTION_NAMES = {"sj": "squat jump", "cmj": "countermovement jump"}
START_RANGES = {"sj": SQUAT_RANGE, "cmj": DEPTH_RANGE}
TYPICAL_STARTS = {"sj": TYPICAL_SQUAT, "cmj": TYPICAL_DEPTH}


def motion_start(motion: str, squat_percent: float | None, depth_percent: float | None) -> dict:
    """The checked start of a motion: a squat jump's squat_percent (default TYPICAL_SQUAT), a
    countermovement jump's depth_percent (default TYPICAL_DEPTH); the other one must not be given."""
    motion = one_of("motion", motion, MOTIONS)
    given, other = ("depth_percent", "squat_percent") if motion == "cmj" else ("squat_percent", "depth_percent")
    values = {"squat_percent": squat_percent, "depth_percent": depth_percent}
    if values[other] is not None:
        raise ValueError(f"{other} = {values[other]!r}: not for motion {motion!r} (it takes {given})")
    value = TYPICAL_STARTS[motion] if values[given] is None else values[given]
    return {given: number_in(given, value, *START_RANGES[motion], "%")}
