"""Scenes of a spatial arm among 3-D obstacles: the ``cspace-assist/scene@3`` format, checked.

DESIGN.md's section "Arms in 3-D" is the contract: an arm from a URDF (a bundled arm's name,
or a file relative to the scene's), the steered joints (2 to `MAX_STEERED` of its moving
joints, by name, in theta's order) and the angles of the others, a padding added to every
link's collision geometry; obstacles as boxes, spheres, cylinders, capsules and meshes, each
with a pose; link pairs never checked against each other; the start's and the target's
angles of the steered joints (or the target's tool point). `read_scene3d` gives a `Scene3D`
or one line per problem, each naming the file and the field (`SceneError`), as every format
does. A limited joint's angles must lie within its limits.

Examples
--------
>>> scene = scene3d_from_dict({
...     "format": SCENE3D_FORMAT, "name": "two links, one box",
...     "arm": {"urdf": "planar2", "joints": ["joint1", "joint2"]},
...     "obstacles": [{"box": {"size": [0.2, 0.2, 1.0]}, "pose": {"xyz": [1.2, 0.6, 0.0]}}],
...     "start": {"theta": [0.0, 0.0]}, "target": {"theta": [1.5, 0.0]}})
>>> scene.steered, [o.kind for o in scene.obstacles], scene.obstacle_names
(('joint1', 'joint2'), ['box'], ('O1',))
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import CspaceAssistError, SceneError
from .fileio import parse_json, read_input_text
from .meshes import MeshError, read_hull
from .text import printable
from .urdf import (
    BUNDLED_ARMS,
    ROBOT_DATA_ARMS,
    SHAPE_KINDS,
    UrdfError,
    UrdfJoint,
    UrdfRobot,
    UrdfShape,
    mesh_file,
    read_robot_data_arm,
    read_urdf,
    rpy_matrix,
)

__all__ = ["MAX_OBSTACLES_3D", "MAX_STEERED", "SCENE3D_FORMAT", "Scene3D",
           "builtin_scene3d_names", "is_scene3d", "read_scene3d", "scene3d_file",
           "scene3d_from_dict", "scene3d_key"]

SCENE3D_FORMAT = "cspace-assist/scene@3"
#: The most steered joints, and obstacles of a 3-D scene.
MAX_STEERED = 6
MAX_OBSTACLES_3D = 500
#: The largest padding of the links' geometry, metres; the farthest coordinate of a pose.
MAX_PADDING, MAX_COORDINATE_3D = 0.5, 1e3
_FIELDS = {"format", "name", "arm", "obstacles", "allowed_pairs", "start", "target"}
_ARM_FIELDS = {"urdf", "joints", "fixed", "padding", "tool"}


@dataclass(frozen=True, eq=False)
class Scene3D:
    """A checked 3-D scene: the arm's chain, the steered joints, the obstacles, the task.

    Parameters
    ----------
    name : str
    robot : UrdfRobot
    chain : tuple of UrdfJoint
        The joints from the root to the tool link.
    steered : tuple of str
        The steered joints, in theta's order.
    fixed : dict of str to float
        The other moving joints' angles, radians (0 where not given).
    padding : float
        Metres added to every link's collision geometry.
    obstacles : tuple of UrdfShape
        In the world's frame (the root link's).
    obstacle_names : tuple of str
    allowed_pairs : frozenset of frozenset of str
        Link pairs never checked against each other.
    start : ndarray, shape (m,)
        The steered joints' angles, radians.
    target : ndarray, shape (m,), or None
        The same, or None when the target is a tool point (``target_xyz``).
    target_xyz : ndarray, shape (3,), or None
    source : str
    document : dict
        The scene's JSON as read (what a path file embeds).
    """

    name: str
    robot: UrdfRobot
    chain: tuple[UrdfJoint, ...]
    steered: tuple[str, ...]
    fixed: dict[str, float]
    padding: float
    obstacles: tuple[UrdfShape, ...]
    obstacle_names: tuple[str, ...]
    allowed_pairs: frozenset[frozenset[str]]
    start: np.ndarray
    target: np.ndarray | None = None
    target_xyz: np.ndarray | None = None
    source: str = "<scene>"
    document: dict = field(default_factory=dict, repr=False)

    @property
    def dof(self) -> int:
        """Return the number of steered joints."""
        return len(self.steered)

    @property
    def limits(self) -> tuple[tuple[float, float] | None, ...]:
        """Return each steered joint's limits (radians), None for a continuous one."""
        spans = {j.name: j.limits for j in self.chain}
        return tuple(spans[name] for name in self.steered)


def builtin_scene3d_names() -> list[str]:
    """Return the names of the built-in 3-D scenes (``cspace_assist/scenes3d/NAME.json``)."""
    folder = resources.files("cspace_assist") / "scenes3d"
    return sorted(f.name[:-5] for f in folder.iterdir() if f.name.endswith(".json"))


def scene3d_file(name: str | os.PathLike[str]) -> Path | None:
    """Return the file of the built-in 3-D scene ``name``, or None for another name or path.

    A built-in name is the built-in scene (a file of that name is read as ``./NAME``).
    """
    if str(name) not in builtin_scene3d_names():
        return None
    return Path(str(resources.files("cspace_assist") / "scenes3d" / f"{name}.json"))


def is_scene3d(file: str | os.PathLike[str]) -> bool:
    """Return whether ``file`` names a built-in 3-D scene or a file of format ``scene@3``.

    A file that cannot be read or parsed is not: reading it as a scene says why.
    """
    if scene3d_file(file) is not None:
        return True
    try:
        if not Path(file).is_file():
            return False
        data = parse_json(read_input_text(file))
    except (CspaceAssistError, OSError):  # a name the file system cannot take, too
        return False
    return isinstance(data, dict) and data.get("format") == SCENE3D_FORMAT


def scene3d_key(scene: Scene3D) -> str:
    """Return a short hash (12 hex digits) of a 3-D scene's content: the identity of a task.

    Of its document and of the geometry it loaded (the chain's joints, every link's and
    obstacle's shapes, meshes' hulls), so that a task is the same under any file name and
    another when its URDF or a mesh changes.

    Examples
    --------
    >>> scene3d_key(read_scene3d("ur5-shelf")) == scene3d_key(read_scene3d("ur5-shelf"))
    True
    """
    digest = hashlib.sha256(json.dumps(scene.document, sort_keys=True).encode("utf-8"))
    shapes = [*scene.obstacles, *(shape for link in sorted(scene.robot.collisions)
                                  for shape in scene.robot.collisions[link])]
    for joint in scene.chain:
        digest.update(f"{joint.name}|{joint.kind}|{joint.limits}".encode())
        digest.update(np.asarray(joint.origin, dtype=float).tobytes())
        digest.update(np.asarray(joint.axis, dtype=float).tobytes())
    for shape in shapes:
        digest.update(shape.kind.encode())
        for part in (shape.frame, shape.size, shape.hull):
            if part is not None:
                digest.update(np.asarray(part, dtype=float).tobytes())
    return digest.hexdigest()[:12]


def read_scene3d(file: str | os.PathLike[str]) -> Scene3D:
    """Read and check a ``scene@3`` file (its URDF and meshes from its own folder).

    ``file`` may be a built-in 3-D scene's name (`builtin_scene3d_names`).

    Raises
    ------
    SceneError
        One line per problem, each naming the file and the field.
    """
    file = scene3d_file(file) or file
    source = os.fspath(file)
    return scene3d_from_dict(parse_json(read_input_text(file)), source, Path(source).parent)


def scene3d_from_dict(data: Any, source: str = "<scene>",
                      folder: str | os.PathLike[str] | None = None) -> Scene3D:
    """Return the `Scene3D` of a parsed ``scene@3`` document (see the module).

    ``folder``: where its URDF and meshes lie (the working folder by default).
    """
    problems: list[tuple[str, str]] = []
    if not isinstance(data, dict):
        raise SceneError(source, [("", "a scene is a JSON object")])
    if data.get("format") != SCENE3D_FORMAT:
        problems.append(("format", f"must be {SCENE3D_FORMAT!r}"))
    for extra in sorted(set(data) - _FIELDS, key=str)[:5]:
        problems.append((printable(str(extra))[:40], "is not a field of this format"))
    name = data.get("name", "")
    if not isinstance(name, str) or not 0 < len(name) <= 64 or not name.isprintable():
        problems.append(("name", "must be 1 to 64 printable characters"))
    base = Path(folder) if folder is not None else Path.cwd()
    arm = _arm(data.get("arm"), base, problems)
    obstacles = _obstacles(data.get("obstacles", []), base, problems)
    pairs = _pairs(data.get("allowed_pairs", []), arm, problems)
    start = target = target_xyz = None
    if arm is not None:
        start = _angles(data.get("start"), "start", arm, problems, required=True)
        goal = data.get("target")
        if isinstance(goal, dict) and "xyz" in goal:
            target_xyz = _vector(goal["xyz"], 3, "target.xyz", problems)
        else:
            target = _angles(goal, "target", arm, problems, required=True)
    if problems:
        raise SceneError(source, problems)
    robot, chain, steered, fixed, padding = arm
    return Scene3D(name, robot, chain, steered, fixed, padding, tuple(o for _, o in obstacles),
                   tuple(n for n, _ in obstacles), pairs, start, target, target_xyz, source,
                   data)


def _arm(value: Any, folder: Path, problems: list[tuple[str, str]]) -> tuple | None:
    """Return (robot, chain, steered, fixed, padding) of the ``arm`` field, or None."""
    if not isinstance(value, dict):
        problems.append(("arm", "must be an object with urdf and joints"))
        return None
    for extra in sorted(set(value) - _ARM_FIELDS, key=str)[:5]:
        problems.append((f"arm.{printable(str(extra))[:40]}", "is not a field of this format"))
    urdf = value.get("urdf")
    if not isinstance(urdf, str) or not urdf:
        problems.append(("arm.urdf", f"must be a bundled arm ({', '.join(BUNDLED_ARMS)}), a "
                                     f"real one with the extra [robots] "
                                     f"({', '.join(ROBOT_DATA_ARMS)}) or a URDF file "
                                     "relative to the scene"))
        return None
    try:
        if urdf in BUNDLED_ARMS:
            robot = read_urdf(BUNDLED_ARMS[urdf])
        elif urdf.startswith("example-robot-data:"):
            robot = read_robot_data_arm(urdf)
        else:
            path = (folder / urdf).resolve()
            if Path(urdf).is_absolute() or not path.is_relative_to(folder.resolve()):
                problems.append(("arm.urdf", "must lie inside the scene's folder"))
                return None
            robot = read_urdf(path, allowed_root=folder)
        tool = value.get("tool")
        chain = robot.chain(tool if isinstance(tool, str) else None)
        robot = robot.folded(chain)  # every shape of the description checked
    except UrdfError as exc:
        problems.append(("arm.urdf", str(exc)))
        return None
    moving = [j.name for j in chain if j.moves]
    joints = value.get("joints")
    if (not isinstance(joints, list) or not 2 <= len(joints) <= MAX_STEERED
            or len(set(map(str, joints))) != len(joints)):
        problems.append(("arm.joints", f"must name 2 to {MAX_STEERED} distinct moving joints "
                                       f"of the arm ({', '.join(moving[:8])})"))
        return None
    unknown = [j for j in joints if j not in moving]
    if unknown:
        problems.append(("arm.joints", f"{printable(str(unknown[0]))[:40]!r} is not a moving "
                                       "joint of the arm's chain"))
        return None
    fixed_value = value.get("fixed", {})
    fixed: dict[str, float] = {}
    if not isinstance(fixed_value, dict):
        problems.append(("arm.fixed", "must map joint names to angles"))
    else:
        for k, angle in fixed_value.items():
            if k not in moving or k in joints:
                problems.append((f"arm.fixed.{printable(str(k))[:40]}",
                                 "is not a moving joint held by the scene"))
            elif not _finite(angle):
                problems.append((f"arm.fixed.{k}", "must be a finite number of radians"))
            else:
                fixed[k] = float(angle)
    padding = value.get("padding", 0.0)
    if not _finite(padding) or not 0 <= padding <= MAX_PADDING:
        problems.append(("arm.padding", f"must be a number of metres in [0, {MAX_PADDING:g}]"))
        padding = 0.0
    return robot, chain, tuple(joints), fixed, float(padding)


def _finite(value: Any) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def _vector(value: Any, count: int, where: str, problems: list[tuple[str, str]],
            bound: float = MAX_COORDINATE_3D) -> np.ndarray | None:
    if (not isinstance(value, list) or len(value) != count
            or not all(_finite(v) and abs(v) <= bound for v in value)):
        problems.append((where, f"must be {count} finite numbers of at most {bound:g}"))
        return None
    return np.array(value, dtype=float)


def _angles(value: Any, where: str, arm: tuple, problems: list[tuple[str, str]], *,
            required: bool) -> np.ndarray | None:
    """Return a pose's steered angles, within the limited joints' limits."""
    _, chain, steered, _, _ = arm
    theta = value.get("theta") if isinstance(value, dict) else None
    angles = _vector(theta, len(steered), f"{where}.theta", problems)
    if angles is None:
        return None
    limits = {j.name: j.limits for j in chain}
    for k, (name, angle) in enumerate(zip(steered, angles, strict=True)):
        span = limits[name]
        if span is not None and not span[0] <= angle <= span[1]:
            problems.append((f"{where}.theta[{k}]", f"{name} is limited to [{span[0]:g}, "
                                                    f"{span[1]:g}] rad"))
    return angles


def _obstacles(value: Any, folder: Path, problems: list[tuple[str, str]]
               ) -> list[tuple[str, UrdfShape]]:
    """Return the obstacles as (name, shape) in the world's frame; meshes by their hulls."""
    if not isinstance(value, list) or len(value) > MAX_OBSTACLES_3D:
        problems.append(("obstacles", f"must be a list of at most {MAX_OBSTACLES_3D}"))
        return []
    found = []
    for k, item in enumerate(value):
        where = f"obstacles[{k}]"
        if not isinstance(item, dict):
            problems.append((where, "must be an object"))
            continue
        kinds = [kind for kind in SHAPE_KINDS if kind in item]
        if len(kinds) != 1:
            problems.append((where, f"must have one of {', '.join(SHAPE_KINDS)}"))
            continue
        kind, spec = kinds[0], item[kinds[0]]
        if kind == "mesh":
            mesh = _mesh(spec, f"{where}.mesh", folder, problems)
            size, file, hull = (None, None, None) if mesh is None else mesh
        else:
            size, file, hull = _size(kind, spec, f"{where}.{kind}", problems), None, None
        pose = item.get("pose", {})
        xyz = _vector(pose.get("xyz", [0, 0, 0]) if isinstance(pose, dict) else None, 3,
                      f"{where}.pose.xyz", problems)
        rpy = _vector(pose.get("rpy", [0, 0, 0]) if isinstance(pose, dict) else None, 3,
                      f"{where}.pose.rpy", problems, bound=100.0)
        name = item.get("name", f"O{k + 1}")
        if not isinstance(name, str) or not 0 < len(name) <= 40 or not name.isprintable():
            problems.append((f"{where}.name", "must be 1 to 40 printable characters"))
            continue
        if size is None or xyz is None or rpy is None:
            continue
        frame = np.eye(4)
        frame[:3, :3], frame[:3, 3] = rpy_matrix(rpy), xyz
        found.append((name, UrdfShape(kind, frame, size, file, hull)))
    return found


def _mesh(spec: Any, where: str, folder: Path, problems: list[tuple[str, str]]
          ) -> tuple[np.ndarray, Path, np.ndarray] | None:
    """Return a mesh obstacle's scale, file (inside the scene's folder) and hull."""
    if not isinstance(spec, dict) or set(spec) - {"file", "scale"}:
        problems.append((where, "must be an object with file and, if wanted, scale"))
        return None
    scale = _vector(spec.get("scale", [1.0, 1.0, 1.0]), 3, f"{where}.scale", problems)
    if scale is None or not (scale > 0).all():
        if scale is not None:
            problems.append((f"{where}.scale", "must be three positive numbers"))
        return None
    name = spec.get("file")
    try:
        file = mesh_file(name if isinstance(name, str) else None, f"{where}.file", folder,
                         folder)
        hull = read_hull(file, scale)
    except UrdfError as exc:  # its line begins with the field, given here apart
        problems.append((f"{where}.file", str(exc).split(": ", 1)[-1]))
        return None
    except MeshError as exc:  # its line names the mesh's file
        problems.append((f"{where}.file", str(exc)))
        return None
    return scale, file, hull


def _size(kind: str, spec: Any, where: str, problems: list[tuple[str, str]]
          ) -> np.ndarray | None:
    """Return a primitive's size as `UrdfShape` keeps it (a mesh's: `_mesh`)."""
    wanted = {"box": ("size",), "sphere": ("radius",), "cylinder": ("radius", "length"),
              "capsule": ("radius", "length")}[kind]
    if not isinstance(spec, dict):
        problems.append((where, f"must be an object with {' and '.join(wanted)}"))
        return None
    values = []
    for key in wanted:
        value = spec.get(key)
        parts = value if key == "size" else [value]
        if (not isinstance(parts, list) or len(parts) != (3 if key == "size" else 1)
                or not all(_finite(v) and 0 < v <= MAX_COORDINATE_3D for v in parts)):
            problems.append((f"{where}.{key}", "must be positive metres"
                             + (" (three: x, y, z)" if key == "size" else "")))
            return None
        values += parts
    return np.array(values, dtype=float)


def _pairs(value: Any, arm: tuple | None, problems: list[tuple[str, str]]
           ) -> frozenset[frozenset[str]]:
    """Return the allowed link pairs, each of two links of the arm."""
    links = set(arm[0].links) if arm is not None else set()
    if not isinstance(value, list) or len(value) > 1000:
        problems.append(("allowed_pairs", "must be a list of at most 1000 pairs of links"))
        return frozenset()
    pairs = set()
    for k, pair in enumerate(value):
        if (not isinstance(pair, list) or len(pair) != 2 or pair[0] == pair[1]
                or (arm is not None and not set(map(str, pair)) <= links)):
            problems.append((f"allowed_pairs[{k}]", "must be two links of the arm"))
            continue
        pairs.add(frozenset(pair))
    return frozenset(pairs)
