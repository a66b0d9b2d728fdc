"""The scene file formats ``cspace-assist/scene@1`` and ``@2`` (DESIGN.md), validation, built-ins.

Version 1 holds two-link arms (``"arm": {"l1", "l2", "link_radius"}``); version 2 holds arms of
two or three links (``"arm": {"links": [...], "link_radius"}``), poses with one angle per joint
or ``{"xy", "phi", "elbow"}`` for three links, and the optional ``information`` model. Both are
read; a two-link scene with complete information is written as version 1, byte for byte as
before version 2 existed, anything else as version 2.

Functions come in ``to_*``/``from_*`` pairs; `load_scene` takes a built-in name or a path.
Reading validates: every problem is reported as ``(field, message)`` in one `SceneError`, and
the command line prints each as one line naming the file and the field.

What validates, runs: every number is bounded by what the computations support.

- link lengths within `LENGTH_RANGE` scene units (the contact margin is an absolute 1e-5
  units, so a much larger arm would make certified checks take too many samples), a link
  radius of at most the shorter link;
- obstacle coordinates within `MAX_COORDINATE` of the base, at most `MAX_OBSTACLES` obstacles
  and `MAX_VERTICES` vertices in all;
- angles within `MAX_ANGLE` radians (beyond it a float cannot resolve one step of 1e-4 rad);
- names at most `MAX_NAME_LENGTH` characters, without control characters.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import mapping, shape

from .arm import DOFS, ELBOWS, LINK_LENGTHS, Arm, config_from_tip, joints_from_config
from .collision import CONTACT_MARGIN
from .errors import InputError, SceneError, UnknownFieldWarning
from .fileio import InputFileError, atomic_write_text, parse_json, read_input_text
from .motion import MAX_KEYFRAMES, MAX_SPEED, MAX_TIME_S, MAX_TURN_RATE, REPEATS, Keyframe, Motion
from .scene import INFORMATION_MODELS, Information, Pose, Scene
from .scene3d import builtin_scene3d_names
from .text import printable

__all__ = [
    "LENGTH_RANGE",
    "MAX_ANGLE",
    "MAX_COORDINATE",
    "MAX_NAME_LENGTH",
    "MAX_OBSTACLES",
    "MAX_VERTICES",
    "SCENE_FORMAT",
    "SCENE_FORMAT_V2",
    "builtin_scene_names",
    "load_scene",
    "parse_information",
    "information_for",
    "DEFAULT_PROXIMITY_RANGE",
    "read_scene",
    "scene_from_dict",
    "scene_from_json",
    "scene_key",
    "scene_problems",
    "scene_to_dict",
    "scene_to_json",
    "warn_unknown",
    "write_scene",
]

#: What a command of planar scenes says of a 3-D arm's scene (scene@3).
SCENE3D_NOT_HERE = ("a 3-D arm's scene (scene@3) is checked by `cspace-assist scene validate`, "
                    "mapped by `cspace`, planned by `plan`, steered by `draw`, benched by "
                    "`bench --suite 3d`, replayed by `replay` and run by `study run`; this "
                    "command takes planar scenes")

SCENE_FORMAT = "cspace-assist/scene@1"
SCENE_FORMAT_V2 = "cspace-assist/scene@2"
_FORMATS = (SCENE_FORMAT, SCENE_FORMAT_V2)
_BUILTIN = resources.files("cspace_assist") / "scenes"

#: Smallest and largest link length, scene units.
LENGTH_RANGE = LINK_LENGTHS
#: Largest distance of an obstacle vertex from the base along either axis, scene units.
MAX_COORDINATE = 1e4
#: Largest magnitude of a joint angle in a scene or a path, radians.
MAX_ANGLE = 1e4
#: Most obstacles in a scene, and most vertices of all obstacles together.
MAX_OBSTACLES = 10_000
MAX_VERTICES = 200_000
#: Longest scene name, characters.
MAX_NAME_LENGTH = 200


def shown(value: Any, width: int = 40) -> str:
    """Return ``value`` as JSON for a message, cut to ``width`` characters."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError, RecursionError):
        text = type(value).__name__
    return text if len(text) <= width else text[: width - 3] + "..."


def name_problem(name: Any) -> str | None:
    """Return what is wrong with a scene name, or None if it is a usable name."""
    if not isinstance(name, str) or not name.strip():
        return f"must be a non-empty string, got {shown(name)}"
    if len(name) > MAX_NAME_LENGTH:
        return f"must be at most {MAX_NAME_LENGTH} characters, got {len(name)}"
    if any(ord(c) < 32 or 127 <= ord(c) < 160 or 0xD800 <= ord(c) < 0xE000 for c in name):
        return f"must not hold control characters or lone surrogates, got {shown(name)}"
    return None


class _Problems:
    """Collects ``(field, message)`` pairs while a scene is parsed."""

    def __init__(self) -> None:
        self.items: list[tuple[str, str]] = []

    def add(self, field: str, message: str) -> None:
        self.items.append((field, message))


def _number(value: Any, field: str, problems: _Problems, *, low: float = -math.inf,
            high: float = math.inf, low_open: bool = False) -> float | None:
    """Return ``value`` as a float within ``[low, high]`` (``(low, high]``), or add a problem."""
    try:
        number = None if isinstance(value, bool) else float(value)
    except (TypeError, ValueError, OverflowError):
        number = None
    if not isinstance(value, (int, float)) or number is None or not math.isfinite(number):
        problems.add(field, f"must be a finite number, got {shown(value)}")
        return None
    if number > high or number < low or (low_open and number == low):
        bracket = "(" if low_open else "["
        problems.add(field, f"must be in {bracket}{low:g}, {high:g}], got {number!r}")
        return None
    return number


def _angles(value: Any, field: str, count: int, problems: _Problems) -> tuple[float, ...] | None:
    if not isinstance(value, list) or len(value) != count:
        problems.add(field, f"must be a list of {count} numbers, got {shown(value)}")
        return None
    parts = [_number(v, f"{field}[{i}]", problems, low=-MAX_ANGLE, high=MAX_ANGLE)
             for i, v in enumerate(value)]
    return None if None in parts else tuple(parts)


def _point(value: Any, field: str, problems: _Problems) -> tuple[float, float] | None:
    if not isinstance(value, list) or len(value) != 2:
        problems.add(field, f"must be a list of two numbers, got {shown(value)}")
        return None
    parts = [_number(v, f"{field}[{i}]", problems, low=-MAX_COORDINATE, high=MAX_COORDINATE)
             for i, v in enumerate(value)]
    return None if None in parts else (parts[0], parts[1])


def _arm(value: Any, version: int, problems: _Problems) -> Arm | None:
    """Parse ``arm``: ``{l1, l2, link_radius}`` in version 1, ``{links, link_radius}`` in 2."""
    keys = "l1, l2 and link_radius" if version == 1 else "links and link_radius"
    if not isinstance(value, dict):
        problems.add("arm", f"must be an object with {keys}")
        return None
    if version == 1:
        fields = [(f"arm.{key}", value[key]) for key in ("l1", "l2") if key in value]
        for key in ("l1", "l2"):
            if key not in value:
                problems.add(f"arm.{key}", "missing")
        if len(fields) < 2:
            return None
    else:
        links = value.get("links")
        if links is None:
            problems.add("arm.links", "missing")
            return None
        if not isinstance(links, list) or len(links) not in DOFS:
            problems.add("arm.links", f"must be a list of {DOFS[0]} to {DOFS[-1]} link "
                                      f"lengths, got {shown(links)}")
            return None
        fields = [(f"arm.links[{i}]", v) for i, v in enumerate(links)]
    lengths = [_number(v, field, problems, low=LENGTH_RANGE[0], high=LENGTH_RANGE[1])
               for field, v in fields]
    if None in lengths:
        return None
    radius = _number(value.get("link_radius", 0.0), "arm.link_radius", problems, low=0.0,
                     high=min(lengths))
    return None if radius is None else Arm(links=tuple(lengths), link_radius=radius)


def _information(value: Any, problems: _Problems) -> Information | None:
    """Parse the optional ``information`` object of version 2."""
    if not isinstance(value, dict) or value.get("model") not in INFORMATION_MODELS:
        model = value.get("model") if isinstance(value, dict) else value
        problems.add("information.model", f"must be one of {', '.join(INFORMATION_MODELS)}, "
                                          f"got {shown(model)}")
        return None
    if value["model"] != "proximity":
        if "range" in value:
            problems.add("information.range", f"only the proximity model has a range, not "
                                              f"{value['model']}")
            return None
        return Information(value["model"])
    if "range" not in value:
        problems.add("information.range", "missing (the proximity sensors' range)")
        return None
    sensed = _number(value["range"], "information.range", problems, low=0.0,
                     high=MAX_COORDINATE, low_open=True)
    return None if sensed is None else Information("proximity", sensed)


def parse_information(text: str) -> Information:
    """Return the information model written as `Information.label` writes it.

    ``"complete"``, ``"tactile"`` or ``"proximity:R"`` (R in scene units, in (0, 1e4]).

    Raises
    ------
    InputError
        Naming what is wrong.
    """
    model, colon, sensed = str(text).strip().partition(":")
    if model in ("complete", "tactile") and not colon:
        return Information(model)
    if model == "proximity":
        problems = _Problems()
        try:
            value: Any = float(sensed)
        except ValueError:
            value = sensed
        found = _information({"model": "proximity", "range": value}, problems)
        if found is not None:
            return found
        raise InputError(f"information {shown(text)}: proximity needs a range in (0, "
                         f"{MAX_COORDINATE:g}], as proximity:0.15")
    raise InputError(f"information {shown(text)}: must be complete, tactile or proximity:R")


#: The proximity sensors' range when only the proximity model is asked for, scene units.
DEFAULT_PROXIMITY_RANGE = 0.15


def information_for(own: Information, model: str | None, sensing_range: float | None
                    ) -> Information:
    """Return the information model asked for (``model``, ``sensing_range``), ``own`` by default.

    A proximity model without a range keeps ``own``'s range, or takes
    `DEFAULT_PROXIMITY_RANGE`.

    Examples
    --------
    >>> information_for(Information(), "proximity", None).label
    'proximity:0.15'
    >>> information_for(Information("proximity", 0.3), None, None).label
    'proximity:0.3'

    Raises
    ------
    InputError
        If the model is none of `INFORMATION_MODELS`, or a range is given for another
        model than proximity (named as the options ``--sensor`` and ``--range``).
    """
    if model is None and sensing_range is None:
        return own
    model = model or own.model
    if model not in INFORMATION_MODELS:
        raise InputError(f"--sensor must be one of {', '.join(INFORMATION_MODELS)}, not "
                         f"{model!r}")
    if model == "proximity":
        if sensing_range is None:
            sensing_range = own.range if own.model == "proximity" else DEFAULT_PROXIMITY_RANGE
        return parse_information(f"proximity:{sensing_range!r}")
    if sensing_range is not None:
        raise InputError(f"--range is the proximity sensors' range; the {model} model has "
                         "none (use --sensor proximity)")
    return parse_information(model)


def _coordinates_problem(value: Any) -> str | None:
    """Return what is wrong with a GeoJSON geometry's coordinates before shapely sees them."""
    if "coordinates" not in value:
        return "missing"
    depth = 3 if value["type"] == "Polygon" else 4
    flat = [value["coordinates"]]
    for level in range(depth - 1):
        if not all(isinstance(x, list) for x in flat):
            return "must be nested lists of [x, y] positions"
        flat = [y for x in flat for y in x]
        if len(flat) > MAX_VERTICES:
            return f"more than {MAX_VERTICES} {'positions' if level == depth - 2 else 'parts'}"
    for position in flat:
        if not (isinstance(position, list) and len(position) == 2):
            return f"a position must be [x, y], got {shown(position)}"
        for v in position:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                return f"a coordinate must be a number, got {shown(v)}"
            if not abs(float(v)) <= MAX_COORDINATE:
                return f"coordinates must be within {MAX_COORDINATE:g} of the base, got {v:g}"
    return None


def _obstacle(value: Any, field: str, problems: _Problems) -> shapely.Geometry | None:
    if not isinstance(value, dict) or value.get("type") not in ("Polygon", "MultiPolygon"):
        kind = value.get("type") if isinstance(value, dict) else type(value).__name__
        problems.add(field, f"must be a GeoJSON Polygon or MultiPolygon, got {shown(kind)}")
        return None
    problem = _coordinates_problem(value)
    if problem:
        problems.add(f"{field}.coordinates", problem)
        return None
    try:
        geom = shape(value)
    except Exception as exc:  # shapely raises several types for malformed rings
        problems.add(f"{field}.coordinates", f"not a polygon: {type(exc).__name__}: {exc}")
        return None
    if not geom.is_valid:
        problems.add(field, f"not a valid polygon: {shapely.is_valid_reason(geom)}")
        return None
    if geom.is_empty or geom.area <= 0:
        problems.add(field, "has no area")
        return None
    return geom


def _pose(value: Any, field: str, arm: Arm | None, dof: int, problems: _Problems
          ) -> Pose | None:
    """Parse a start or target of an arm of ``dof`` joints (``arm`` None if it was bad)."""
    angles = ", ".join(f"t{k + 1}" for k in range(dof))
    tip = '"xy": [x, y], "phi": angle, "elbow"' if dof == 3 else '"xy": [x, y], "elbow"'
    if dof >= 4:  # x, y and phi leave four links or more redundant
        if not isinstance(value, dict) or set(value) != {"theta"}:
            problems.add(field, f'must be {{"theta": [{angles}]}} (an arm of four or more '
                                'links is given by its angles)')
            return None
    elif not isinstance(value, dict) or ("theta" in value) == ("xy" in value):
        problems.add(field, f'must be {{"theta": [{angles}]}} or {{{tip}: "up"|"down"}}')
        return None
    if "theta" in value:
        theta = _angles(value["theta"], f"{field}.theta", dof, problems)
        return None if theta is None else Pose(theta)
    xy = _point(value["xy"], f"{field}.xy", problems)
    elbow = value.get("elbow")
    if elbow not in ELBOWS:
        problems.add(f"{field}.elbow", f"must be 'up' or 'down', got {shown(elbow)}")
        return None
    phi = None
    if dof == 3:
        if "phi" not in value:
            problems.add(f"{field}.phi", "missing (the tip's orientation, for three links)")
            return None
        phi = _number(value["phi"], f"{field}.phi", problems, low=-MAX_ANGLE, high=MAX_ANGLE)
        if phi is None:
            return None
    elif "phi" in value:
        problems.add(f"{field}.phi", "only a three-link arm's pose has phi")
        return None
    if xy is None or arm is None:
        return None
    try:
        theta = config_from_tip(arm, xy, elbow, phi)
    except InputError as exc:
        problems.add(f"{field}.xy", str(exc))
        return None
    return Pose(tuple(float(v) for v in theta), xy, elbow, phi)


def scene_problems(scene: Scene) -> list[tuple[str, str]]:
    """Return what makes a well-formed scene unusable, as ``(field, message)`` pairs.

    Checks that no obstacle covers the shoulder, and that the start and the target are free
    with at least `CONTACT_MARGIN` of clearance (so that a certified motion can leave them):
    among moving obstacles the start where they are at time 0, the target from the fixed
    ones (a moving obstacle may pass over it and leave it).
    """
    problems: list[tuple[str, str]] = []
    base = shapely.Point(0.0, 0.0)
    radius = scene.arm.link_radius
    covering = [i for i, g in enumerate(scene.at(0.0).obstacles)
                if shapely.dwithin(base, g, radius)]
    for i in covering:
        problems.append((f"obstacles[{i}]", "covers the arm's base (the shoulder at (0, 0))"))
    if covering:
        return problems
    at_start = np.array(scene.at(0.0).obstacles, dtype=object)
    moving = {m.obstacle for m in scene.motions}
    for field, pose in (("start", scene.start), ("target", scene.target)):
        arm_line = shapely.linestrings(joints_from_config(scene.arm, pose.config))
        gaps = shapely.distance(arm_line, at_start) - radius
        if field == "target":  # a moving obstacle may leave the target free later
            gaps[list(moving)] = np.inf
        theta = ", ".join(f"{t:.4g}" for t in pose.theta)
        hit = np.flatnonzero(gaps <= 0)
        near = np.flatnonzero((gaps > 0) & (gaps < CONTACT_MARGIN))
        if len(hit):
            where = ", ".join(f"obstacles[{i}]" for i in hit)
            problems.append((field, f"the arm at theta=({theta}) is in collision with {where}"))
        elif len(near):
            where = ", ".join(f"obstacles[{i}]" for i in near)
            problems.append((field, f"the arm at theta=({theta}) is closer than the contact "
                                    f"margin {CONTACT_MARGIN:g} to {where}"))
    return problems


#: The fields of a scene file, of its arm (by version), of a pose and of its information.
_SCENE_FIELDS = {1: {"format", "name", "arm", "obstacles", "start", "target"},
                 2: {"format", "name", "arm", "obstacles", "start", "target", "information",
                     "motions"}}
_MOTION_FIELDS = {"obstacle", "pivot", "keyframes", "repeat"}
_KEYFRAME_FIELDS = {"t", "offset", "angle"}
_ARM_FIELDS = {1: {"l1", "l2", "link_radius"}, 2: {"links", "link_radius"}}
_POSE_FIELDS = {"theta", "xy", "elbow", "phi"}
_INFORMATION_FIELDS = {"model", "range"}


def warn_unknown(data: Any, known: set[str], source: str, prefix: str = "") -> None:
    """Warn (`UnknownFieldWarning`) of each key of ``data`` that is not a ``known`` field.

    A typo such as ``"informaton"`` would otherwise leave what the user asked for silently
    off. At most five fields are named.
    """
    if not isinstance(data, dict):
        return
    for key in sorted((k for k in data if k not in known), key=str)[:5]:
        warnings.warn(f"{source}: {prefix}{printable(str(key))[:40]}: is not a field of this "
                      "format; ignored",
                      UnknownFieldWarning, stacklevel=3)


def scene_from_dict(data: Any, source: str = "<scene>") -> Scene:
    """Build and validate a `Scene` from a dictionary in either scene format.

    Parameters
    ----------
    data : dict
        The parsed JSON.
    source : str
        Named in error messages: the file path or the built-in name.

    Raises
    ------
    SceneError
        Listing every problem found, each with its field.
    """
    problems = _Problems()
    if not isinstance(data, dict):
        raise SceneError(source, [("scene", "must be a JSON object")])
    fmt = data.get("format")
    expected = " or ".join(repr(f) for f in _FORMATS)
    if fmt is None:
        raise SceneError(source, [("format", f"missing (expected {expected})")])
    if fmt == "cspace-assist/scene@3":
        raise SceneError(source, [("format", SCENE3D_NOT_HERE)])
    if fmt not in _FORMATS:
        raise SceneError(source, [("format", f"unknown format {shown(fmt)} (expected "
                                             f"{expected})")])
    version = _FORMATS.index(fmt) + 1
    warn_unknown(data, _SCENE_FIELDS[version], source)
    warn_unknown(data.get("arm"), _ARM_FIELDS[version], source, "arm.")
    for key in ("start", "target"):
        warn_unknown(data.get(key), _POSE_FIELDS, source, f"{key}.")
    if version == 2:
        warn_unknown(data.get("information"), _INFORMATION_FIELDS, source, "information.")
    for key in ("arm", "obstacles", "start", "target"):
        if key not in data:
            problems.add(key, "missing")
    name = data.get("name", Path(source).stem or "scene")
    problem = name_problem(name)
    if problem:
        problems.add("name", problem)
    arm = _arm(data["arm"], version, problems) if "arm" in data else None
    dof = arm.dof if arm is not None else _dof_hint(data.get("arm"), version)
    information = Information()
    if version == 2 and "information" in data:
        information = _information(data["information"], problems)
    obstacles: list[shapely.Geometry | None] = []
    if "obstacles" in data:
        if not isinstance(data["obstacles"], list):
            problems.add("obstacles", "must be a list of GeoJSON polygons")
        elif len(data["obstacles"]) > MAX_OBSTACLES:
            problems.add("obstacles", f"at most {MAX_OBSTACLES} obstacles, got "
                                      f"{len(data['obstacles'])}")
        else:
            obstacles = [_obstacle(o, f"obstacles[{i}]", problems)
                         for i, o in enumerate(data["obstacles"])]
            vertices = sum(shapely.get_num_coordinates(g) for g in obstacles if g is not None)
            if vertices > MAX_VERTICES:
                problems.add("obstacles", f"at most {MAX_VERTICES} vertices in all, got "
                                          f"{vertices}")
    poses = {key: _pose(data[key], key, arm, dof, problems)
             for key in ("start", "target") if key in data}
    motions: tuple[Motion, ...] = ()
    if version == 2 and "motions" in data:
        motions = _motions(data["motions"], obstacles, problems, source)
    if problems.items:
        raise SceneError(source, problems.items)
    scene = Scene(name, arm, tuple(obstacles), poses["start"], poses["target"], information,
                  motions)
    semantic = scene_problems(scene)
    if semantic:
        raise SceneError(source, semantic)
    return scene


def _motions(value: Any, obstacles: list[Any], problems: _Problems,
             source: str) -> tuple[Motion, ...]:
    """Parse ``"motions"``: at most one per obstacle, each bounded (see `motion`'s limits)."""
    if not isinstance(value, list) or len(value) > max(len(obstacles), 1):
        problems.add("motions", "must be a list of at most one motion per obstacle")
        return ()
    out, moved = [], set()
    for k, item in enumerate(value):
        field = f"motions[{k}]"
        warn_unknown(item, _MOTION_FIELDS, source, f"{field}.")
        if not isinstance(item, dict):
            problems.add(field, "must be an object with obstacle, keyframes and repeat")
            continue
        index = item.get("obstacle")
        if isinstance(index, bool) or not isinstance(index, int) or not (
                0 <= index < len(obstacles)):
            problems.add(f"{field}.obstacle", f"must be an index into obstacles (0 to "
                                              f"{len(obstacles) - 1}), got {shown(index)}")
            continue
        if index in moved:
            problems.add(f"{field}.obstacle", f"obstacle {index} already has a motion")
            continue
        moved.add(index)
        repeat = item.get("repeat", "hold")
        if repeat not in REPEATS:
            problems.add(f"{field}.repeat", f"must be one of {', '.join(REPEATS)}, got "
                                            f"{shown(repeat)}")
            continue
        pivot = _point(item["pivot"], f"{field}.pivot", problems) if "pivot" in item else None
        keyframes = _keyframes(item.get("keyframes"), f"{field}.keyframes", problems, source)
        if keyframes is None or ("pivot" in item and pivot is None) or obstacles[index] is None:
            continue
        motion = Motion.of(obstacles[index], index, keyframes, repeat, pivot)
        if repeat == "loop" and not motion.closed:
            problems.add(f"{field}.keyframes", "a loop's last keyframe must be its first (the "
                                               "same offset, the angle the same or whole turns "
                                               "from it), or the obstacle would jump")
            continue
        translation, rotation = motion.top_speeds
        if translation > MAX_SPEED or rotation > MAX_TURN_RATE:
            problems.add(f"{field}.keyframes", f"moves faster than {MAX_SPEED:g} units/s or "
                                               f"{MAX_TURN_RATE:g} rad/s (top: "
                                               f"{translation:.10g} units/s, {rotation:.10g} "
                                               "rad/s)")
            continue
        out.append(motion)
    return tuple(out)


def _keyframes(value: Any, field: str, problems: _Problems, source: str) -> list[Keyframe] | None:
    """Parse a motion's keyframes: 1 to `MAX_KEYFRAMES`, times from 0 up, within limits."""
    if not isinstance(value, list) or not 0 < len(value) <= MAX_KEYFRAMES:
        problems.add(field, f"must be a list of 1 to {MAX_KEYFRAMES} keyframes")
        return None
    out: list[Keyframe] = []
    for k, frame in enumerate(value):
        at = f"{field}[{k}]"
        warn_unknown(frame, _KEYFRAME_FIELDS, source, f"{at}.")
        if not isinstance(frame, dict) or "t" not in frame:
            problems.add(at, 'must be {"t": seconds, "offset": [dx, dy], "angle": radians}')
            return None
        t = _number(frame["t"], f"{at}.t", problems, low=0.0, high=MAX_TIME_S)
        offset = _point(frame.get("offset", [0.0, 0.0]), f"{at}.offset", problems)
        angle = _number(frame.get("angle", 0.0), f"{at}.angle", problems, low=-MAX_ANGLE,
                        high=MAX_ANGLE)
        if t is None or offset is None or angle is None:
            return None
        if (k == 0 and t != 0.0) or (k > 0 and t <= out[-1].t):
            problems.add(f"{at}.t", "keyframe times start at 0 and increase, got "
                                    f"{t:g} after {out[-1].t:g}" if k else
                                    f"the first keyframe is at t = 0, got {t:g}")
            return None
        out.append(Keyframe(t, offset, angle))
    return out


def _dof_hint(arm: Any, version: int) -> int:
    """Return the number of joints a bad ``arm`` seems to mean, to check the poses against."""
    if version == 2 and isinstance(arm, dict) and isinstance(arm.get("links"), list) and len(
            arm["links"]) in DOFS:
        return len(arm["links"])
    return 2


def _pose_to_dict(pose: Pose) -> dict[str, Any]:
    if pose.xy is not None:
        tip: dict[str, Any] = {"xy": list(pose.xy)}
        if pose.phi is not None:
            tip["phi"] = pose.phi
        return {**tip, "elbow": pose.elbow}
    return {"theta": list(pose.theta)}


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """Return the scene as a dictionary: version 1 for two links and complete information.

    Anything else (three links, or a sensing model) is written as version 2.
    """
    arm = scene.arm
    version_1 = arm.dof == 2 and scene.information == Information() and not scene.motions
    out: dict[str, Any] = {"format": SCENE_FORMAT if version_1 else SCENE_FORMAT_V2,
                           "name": scene.name}
    if version_1:
        out["arm"] = {"l1": arm.l1, "l2": arm.l2, "link_radius": arm.link_radius}
    else:
        out["arm"] = {"links": list(arm.links), "link_radius": arm.link_radius}
    out["obstacles"] = [json.loads(json.dumps(mapping(g))) for g in scene.obstacles]
    out["start"] = _pose_to_dict(scene.start)
    out["target"] = _pose_to_dict(scene.target)
    if scene.information != Information():
        info = scene.information
        out["information"] = {"model": info.model, **(
            {"range": info.range} if info.range is not None else {})}
    if scene.motions:
        out["motions"] = [{"obstacle": m.obstacle, "pivot": list(m.pivot),
                           "keyframes": [{"t": k.t, "offset": list(k.offset), "angle": k.angle}
                                         for k in m.keyframes], "repeat": m.repeat}
                          for m in scene.motions]
    return out


def scene_to_json(scene: Scene) -> str:
    """Return the scene as JSON text (floats written losslessly)."""
    return json.dumps(scene_to_dict(scene), indent=1) + "\n"


def scene_from_json(text: str, source: str = "<scene>") -> Scene:
    """Parse and validate JSON text; see `scene_from_dict`."""
    try:
        data = parse_json(text)
    except InputFileError as exc:
        raise SceneError(source, [(exc.field, str(exc))]) from None
    return scene_from_dict(data, source)


def read_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file (a regular file of UTF-8 JSON; see `fileio`)."""
    try:
        text = read_input_text(path)
    except InputFileError as exc:
        raise SceneError(str(path), [(exc.field, str(exc))]) from None
    return scene_from_json(text, str(path))


def write_scene(scene: Scene, path: str | os.PathLike[str]) -> Path:
    """Write the scene to ``path`` atomically; return the path."""
    return atomic_write_text(path, scene_to_json(scene))


def builtin_scene_names() -> list[str]:
    """Return the names of the built-in scenes, sorted."""
    return sorted(p.name[: -len(".json")] for p in _BUILTIN.iterdir() if p.name.endswith(".json"))


def load_scene(name_or_path: str | os.PathLike[str]) -> Scene:
    """Return a built-in scene by name (see `builtin_scene_names`) or read a scene file.

    Raises
    ------
    SceneError
        If there is no such built-in scene or file, or the file is invalid.

    Examples
    --------
    >>> scene = load_scene("paper-fig3")
    >>> scene.name, len(scene.obstacles), scene.arm.links
    ('paper-fig3', 4, (1.0, 0.8))
    """
    text = os.fspath(name_or_path)
    if text in builtin_scene_names():
        return scene_from_json((_BUILTIN / f"{text}.json").read_text(encoding="utf-8"), text)
    if Path(text).exists():
        return read_scene(text)
    if text in builtin_scene3d_names():
        raise SceneError(text, [("scene", SCENE3D_NOT_HERE)])
    known = ", ".join(builtin_scene_names())
    raise SceneError(text, [("scene", f"no such file or built-in scene (built-in: {known})")])


def scene_key(scene: Scene) -> str:
    """Return a short hash (12 hex digits) of the scene's content: the identity of a task.

    The information model is not part of it: a task is the same under any model (the bench
    runs it under each). The bench and the study report match recordings to their tasks by
    it, never by name.

    Examples
    --------
    >>> scene_key(load_scene("open")) == scene_key(load_scene("open").replace(name="other"))
    False
    >>> len(scene_key(load_scene("open")))
    12
    """
    text = json.dumps(scene_to_dict(scene.replace(information=Information())), sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]
