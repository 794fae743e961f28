"""Muscle excitation patterns of the two motions, the same on both legs.

    p = Pattern.from_json(text)           # {"muscles": {"GMAXI": {"onset_s": .., "offset_s": .., "magnitude": ..}, ...}}
    u = p.excitation(times, holding)      # (n, muscles) excitations for the simulator
    f = PatternFile.read("p.json")        # the pattern and the jump its file records: f.squat_percent, ...
    c = CountermovementPattern.from_vector(x)   # a countermovement jump's: 13 x (release, onset, offset, magnitude)

The squat jump's (Pattern, motion "sj", the paper's): 13 groups x (onset, offset, magnitude), 39
numbers. The excitation of a group is the start squat's holding level before its onset, the
magnitude from onset to offset, and zero after (the activation then decays to the minimal active
state). An offset before the onset means the muscle is never switched on: it is released at the
onset.

The countermovement jump's (CountermovementPattern, motion "cmj", the file's "motion": "cmj"): it
starts standing (pose.standing_start), each group adds a release time to the three, 52 numbers.
As in Bobbert et al. 1996 (Med Sci Sports Exerc 28:1402), whose model also starts in static
equilibrium, each group's stimulation starts at the level that holds the standing posture, is
switched off (release_s), and is switched on (onset_s, at the magnitude, until offset_s): the body
falls into the dip when its extensors let go and the pattern brakes it and pushes it up. The
initial level is not a parameter: the standing posture's static optimization fixes it. A group
whose onset comes before its release goes straight from holding to its magnitude, so the squat
jump's pattern is the one whose releases are at its onsets. Times are in [0, 1.5] s (a dip and a
push-off take 0.6-1.1 s), magnitudes in [0, 1].

The vector of the optimizers is the fields in FIELDS order, each over PATTERN_GROUPS: onsets,
offsets, magnitudes (39), or releases, onsets, offsets, magnitudes (52); `bounds()` gives each
number's range. Both drive the paper's 13 groups (PATTERN_GROUPS); the model's other groups (the
antagonists) stay at their holding level throughout.
"""
from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, field

import numpy as np

from jumpsim.checks import number_in
from jumpsim.model import PATTERN_GROUPS
from jumpsim.ranges import DEFAULT_MOTION, DEPTH_RANGE, HEIGHT_RANGE, MOTIONS, SQUAT_RANGE, TYPICAL_SQUAT

ONSET_RANGE_S = (0.0, 0.5)
CMJ_TIME_RANGE_S = (0.0, 1.5)  # 1 s held the deepest dips' extensors off before take-off (docs/cmj.md)
MAGNITUDE_RANGE = (0.0, 1.0)
FIELDS = ("onset_s", "offset_s", "magnitude")
CMJ_FIELDS = ("release_s",) + FIELDS
N_PARAMETERS = 3 * len(PATTERN_GROUPS)  # the 39 numbers of a squat jump's pattern
_ATTRIBUTE = {"release_s": "release", "onset_s": "onset", "offset_s": "offset", "magnitude": "magnitude"}


class PatternError(ValueError):
    """A pattern that breaks the format or the allowed ranges; the message names the field."""


def _check(field: str, value, lo: float, hi: float) -> float:
    return number_in(field, value, lo, hi, " s" if field.endswith("_s") else "", error=PatternError)


@dataclass(frozen=True)
class Pattern:
    """A squat jump's pattern: onset, offset (s) and magnitude per muscle group, in PATTERN_GROUPS order."""
    onset: np.ndarray
    offset: np.ndarray
    magnitude: np.ndarray
    motion = "sj"
    FIELDS = FIELDS
    TIME_RANGE_S = ONSET_RANGE_S

    @classmethod
    def field_range(cls, name: str) -> tuple[float, float]:
        return MAGNITUDE_RANGE if name == "magnitude" else cls.TIME_RANGE_S

    @classmethod
    def size(cls) -> int:
        """The numbers of the vector: 39 (squat jump) or 52 (countermovement jump)."""
        return len(cls.FIELDS) * len(PATTERN_GROUPS)

    def __post_init__(self):
        for name in self.FIELDS:
            values, (lo, hi) = getattr(self, _ATTRIBUTE[name]), self.field_range(name)
            if np.shape(values) != (len(PATTERN_GROUPS),):
                raise PatternError(f"{name}: expected {len(PATTERN_GROUPS)} values, got shape {np.shape(values)}")
            for g, v in zip(PATTERN_GROUPS, values):
                _check(f"muscles.{g}.{name}", float(v), lo, hi)

    # ---- the parameter vector of the optimizers (FIELDS in order, each over PATTERN_GROUPS) ----
    @classmethod
    def from_vector(cls, x) -> "Pattern":
        x = np.asarray(x, float)
        if x.shape != (cls.size(),):
            raise PatternError(f"a {cls.motion} pattern vector has {cls.size()} numbers, got shape {x.shape}")
        rows = x.reshape(len(cls.FIELDS), len(PATTERN_GROUPS))
        return cls(**{_ATTRIBUTE[f]: row.copy() for f, row in zip(cls.FIELDS, rows)})

    def vector(self) -> np.ndarray:
        return np.concatenate([getattr(self, _ATTRIBUTE[f]) for f in self.FIELDS])

    @classmethod
    def bounds(cls) -> tuple[np.ndarray, np.ndarray]:
        n = len(PATTERN_GROUPS)
        lo = np.concatenate([np.full(n, cls.field_range(f)[0]) for f in cls.FIELDS])
        hi = np.concatenate([np.full(n, cls.field_range(f)[1]) for f in cls.FIELDS])
        return lo, hi

    def with_magnitude(self, magnitude) -> "Pattern":
        """The same pattern (and motion) with other magnitudes."""
        return dataclasses.replace(self, magnitude=np.asarray(magnitude, float))

    # ---- the file format ----
    @classmethod
    def from_dict(cls, doc) -> "Pattern":
        """The pattern of a file's document, of the motion its "motion" field names (default "sj");
        called on a motion's class, a file of another motion is refused."""
        if not isinstance(doc, dict) or not isinstance(doc.get("muscles"), dict):
            raise PatternError(f'a pattern is a JSON object with a "muscles" object of the {len(PATTERN_GROUPS)} groups')
        unknown_keys = sorted(set(doc) - {"motion", "muscles", "provenance", "description"})
        if unknown_keys:
            raise PatternError(f"{unknown_keys[0]}: unknown field; a pattern file has motion, muscles, provenance, "
                               "description")
        motion = doc.get("motion", DEFAULT_MOTION)
        kind = PATTERN_TYPES.get(motion) if isinstance(motion, str) else None
        if kind is None:
            raise PatternError(f"motion = {motion!r}: allowed {' | '.join(MOTIONS)}")
        if not issubclass(kind, cls):
            raise PatternError(f"motion = {motion!r}: a {cls.motion} pattern was expected")
        return kind._parse_muscles(doc["muscles"])

    @classmethod
    def _parse_muscles(cls, muscles: dict) -> "Pattern":
        unknown = sorted(set(muscles) - set(PATTERN_GROUPS))
        if unknown:
            raise PatternError(f"muscles.{unknown[0]}: unknown muscle group of a pattern; allowed: "
                               f"{', '.join(PATTERN_GROUPS)}")
        values = {f: [] for f in cls.FIELDS}
        for g in PATTERN_GROUPS:
            if g not in muscles:
                raise PatternError(f"muscles.{g}: missing; a pattern names all {len(PATTERN_GROUPS)} groups: "
                                   f"{', '.join(PATTERN_GROUPS)}")
            entry = muscles[g]
            if not isinstance(entry, dict):
                raise PatternError(f"muscles.{g} = {entry!r}: must be an object with {', '.join(cls.FIELDS)}")
            for f in cls.FIELDS:
                if f not in entry:
                    raise PatternError(f"muscles.{g}.{f}: missing")
                values[f].append(_check(f"muscles.{g}.{f}", entry[f], *cls.field_range(f)))
            extra = sorted(set(entry) - set(cls.FIELDS))
            if extra:
                raise PatternError(f"muscles.{g}.{extra[0]}: unknown field of a {cls.motion} pattern; allowed: "
                                   f"{', '.join(cls.FIELDS)}")
        return cls(**{_ATTRIBUTE[f]: np.array(v) for f, v in values.items()})

    @classmethod
    def from_json(cls, text: str) -> "Pattern":
        return cls.from_dict(_json_document(text))

    def to_dict(self) -> dict:
        rows = [getattr(self, _ATTRIBUTE[f]) for f in self.FIELDS]
        muscles = {g: {f: float(row[i]) for f, row in zip(self.FIELDS, rows)} for i, g in enumerate(PATTERN_GROUPS)}
        return {"muscles": muscles} if self.motion == DEFAULT_MOTION else {"motion": self.motion, "muscles": muscles}

    # ---- the excitation it makes ----
    def excitation(self, times: np.ndarray, holding: np.ndarray) -> np.ndarray:
        """Excitations (len(times), muscles) in actuator order at ascending `times`, for a start squat
        held at `holding` (one per group of GROUPS): each pattern group at its holding level before its
        onset, at its magnitude from the onset until its offset (none if the offset is not after the
        onset), then 0; every other group at its holding level."""
        t = np.asarray(times, float)
        on = np.searchsorted(t, self.onset)  # each group's first sample at or after its onset
        off = np.searchsorted(t, np.maximum(self.offset, self.onset))
        per_group = np.tile(np.asarray(holding, float), (len(t), 1))
        for g, (a, b) in enumerate(zip(on, off)):  # the pattern groups are GROUPS' first
            per_group[a:b, g] = self.magnitude[g]
            per_group[b:, g] = 0.0
        return np.concatenate([per_group, per_group], axis=1)  # left, right

    @classmethod
    def holding(cls) -> "Pattern":
        """The pattern that never switches on: every muscle stays at its holding level to the end of the
        time range (0.5 s; the countermovement jump's 1.5 s)."""
        n, end = len(PATTERN_GROUPS), cls.TIME_RANGE_S[1]
        return cls(**{_ATTRIBUTE[f]: (np.zeros(n) if f == "magnitude" else np.full(n, end)) for f in cls.FIELDS})


@dataclass(frozen=True)
class CountermovementPattern(Pattern):
    """A countermovement jump's pattern: per muscle group (PATTERN_GROUPS order) its release from the
    standing holding level (s), onset and offset (s) and magnitude; the module's docstring has the rules."""
    release: np.ndarray
    motion = "cmj"
    FIELDS = CMJ_FIELDS
    TIME_RANGE_S = CMJ_TIME_RANGE_S

    def switched_on_later(self, shift_s: float) -> "CountermovementPattern":
        """The same pattern with every onset and offset `shift_s` later (earlier if negative; clipped to
        the time range), the releases kept: a later switch-on lets the body fall further."""
        lo, hi = self.TIME_RANGE_S
        return dataclasses.replace(self, onset=np.clip(self.onset + shift_s, lo, hi),
                                   offset=np.clip(self.offset + shift_s, lo, hi))

    def excitation(self, times: np.ndarray, holding: np.ndarray) -> np.ndarray:
        """Excitations (len(times), muscles) in actuator order at ascending `times`, for a standing start
        held at `holding` (one per group of GROUPS): each pattern group at its holding level until its
        release or its onset, whichever comes first, at its magnitude from its onset until its offset,
        else 0; every other group at its holding level. With the releases at the onsets, exactly a
        squat jump's pattern's excitation."""
        t = np.asarray(times, float)[:, None]
        hold = np.asarray(holding, float)
        n = len(PATTERN_GROUPS)
        per_group = np.tile(hold, (len(t), 1))
        on = (t >= self.onset) & (t < self.offset)
        held = t < np.minimum(self.release, self.onset)
        per_group[:, :n] = np.where(on, self.magnitude, np.where(held, hold[:n], 0.0))
        return np.concatenate([per_group, per_group], axis=1)  # left, right


PATTERN_TYPES = {"sj": Pattern, "cmj": CountermovementPattern}  # by motion (ranges.MOTIONS)
assert tuple(PATTERN_TYPES) == MOTIONS


def _json_document(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise PatternError(f"malformed JSON at line {err.lineno}, column {err.colno}: {err.msg}") from err


@dataclass(frozen=True)
class PatternFile:
    """A pattern file: the pattern, and the jump it was made for as its provenance records it (the
    optimizer's, the grid's and the generator's files all do): a squat jump's start squat, a
    countermovement jump's depth, and the height in percent. Simulating a squat jump's pattern from
    `start_squat_percent` reproduces that jump (a file that records no squat, a hand-written one,
    starts from the typical squat); a countermovement jump always starts standing."""
    pattern: Pattern
    squat_percent: float | None = None    # provenance.squat_percent (squat jump), checked against SQUAT_RANGE
    height_percent: float | None = None   # provenance.height_percent, checked against HEIGHT_RANGE
    landing: bool = False                 # provenance.landing: the jump was simulated through its landing
    description: str = ""
    provenance: dict = field(default_factory=dict)
    depth_percent: float | None = None    # provenance.depth_percent (countermovement jump), DEPTH_RANGE

    @property
    def motion(self) -> str:
        return self.pattern.motion

    @property
    def start_squat_percent(self) -> float:
        return TYPICAL_SQUAT if self.squat_percent is None else self.squat_percent

    @classmethod
    def from_dict(cls, doc) -> "PatternFile":
        pattern = Pattern.from_dict(doc)
        prov = doc.get("provenance", {})
        if not isinstance(prov, dict):
            raise PatternError(f"provenance = {prov!r}: must be an object")
        start = ("depth_percent", DEPTH_RANGE) if pattern.motion == "cmj" else ("squat_percent", SQUAT_RANGE)
        other = "squat_percent" if pattern.motion == "cmj" else "depth_percent"
        if prov.get(other) is not None:
            raise PatternError(f"provenance.{other} = {prov[other]!r}: a {pattern.motion} pattern file records "
                               f"{start[0]}")
        recorded = {}
        for key, (lo, hi) in (start, ("height_percent", HEIGHT_RANGE)):
            if prov.get(key) is not None:
                recorded[key] = number_in(f"provenance.{key}", prov[key], lo, hi, "%", error=PatternError)
        landing = prov.get("landing", False)
        if not isinstance(landing, bool):
            raise PatternError(f"provenance.landing = {landing!r}: must be true or false")
        return cls(pattern, landing=landing, description=str(doc.get("description", "")), provenance=prov,
                   **recorded)

    @classmethod
    def from_json(cls, text: str) -> "PatternFile":
        return cls.from_dict(_json_document(text))

    @classmethod
    def read(cls, path: str | os.PathLike) -> "PatternFile":
        """The file at path; OSError if it cannot be read, PatternError if it is no pattern file."""
        with open(path) as f:
            return cls.from_json(f.read())

    def started_from(self, squat_percent: float) -> "PatternFile":
        """The same squat jump's pattern as the jump from another start squat: its height percent no
        longer applies, and the provenance it had is kept under "pattern_of"."""
        if self.motion != "sj":
            raise PatternError(f"motion = {self.motion!r}: a countermovement jump starts standing, not from a squat")
        if squat_percent == self.squat_percent:
            return self
        return PatternFile(self.pattern, squat_percent, None, self.landing, self.description,
                           {"pattern_of": self.provenance} if self.provenance else {})

    def to_dict(self) -> dict:
        recorded = ("squat_percent", "depth_percent", "height_percent", "landing")
        prov = {k: v for k, v in self.provenance.items() if k not in recorded}
        prov.update((k, v) for k, v in (("squat_percent", self.squat_percent), ("depth_percent", self.depth_percent),
                                        ("height_percent", self.height_percent)) if v is not None)
        if self.landing:
            prov["landing"] = True
        doc = {**({"description": self.description} if self.description else {}), **self.pattern.to_dict()}
        return {**doc, "provenance": prov} if prov else doc
