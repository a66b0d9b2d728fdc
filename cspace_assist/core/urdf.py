"""Arms from URDF files: the kinematic chain of a robot description, checked, and its poses.

A URDF (the ROS robot description, XML) names links and the joints between them. `read_urdf`
reads one into a `UrdfRobot` (constant: its joints in the tree's order from the root) and
`UrdfRobot.chain` gives the joints from the root to a tool link; `link_frames` places every
link of a chain for a configuration (pinocchio's split of a `Model` from the buffers of one
computation: the robot is read once and shared, poses are a free function of it and ``q``).

Taken: ``revolute`` (limited), ``continuous`` and ``fixed`` joints, each with its ``origin``
(``xyz`` metres, ``rpy`` radians: roll, pitch, yaw about the fixed x, y, z axes, the URDF
convention) and ``axis``, and ``prismatic`` joints off the arm's chain (a gripper's fingers),
held at 0 (`UrdfRobot.chain` refuses one on it); each link's ``<collision>`` geometry
(`UrdfShape`: a box, a sphere, a cylinder, a capsule, or a mesh file, whose name is resolved
inside the URDF's folder only: a relative path, or ``package://NAME/...`` under a folder NAME
there or above it within the allowed root; never an absolute path, another scheme or a way
out by ``..``). A link off the chain moves with the chain's link it hangs from
(`UrdfRobot.folded`). Refused, in one line naming the file, the element and what is wrong:
``planar`` and ``floating`` joints, a document type or entities (a URDF needs none, and they
are how an XML file grows without bound), more than `MAX_URDF_BYTES` bytes,
`MAX_URDF_JOINTS` joints or `MAX_LINK_SHAPES` shapes a link, a tree that is not one (a link
with two parents, a loop, two roots), and numbers that are not finite or sizes that are not
positive.

Examples
--------
>>> robot = read_urdf(BUNDLED_ARMS["planar2"])
>>> [j.name for j in robot.chain()], [j.kind for j in robot.chain()]
(['joint1', 'joint2', 'tool_joint'], ['continuous', 'continuous', 'fixed'])
>>> link_frames(robot.chain(), np.zeros(2))[-1][:3, 3].round(6).tolist()  # the tool point
[1.8, 0.0, 0.0]
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import InputError
from .meshes import MAX_MESH_BYTES, MeshError, read_hull

__all__ = ["BUNDLED_ARMS", "JOINT_KINDS", "MAX_LINK_SHAPES", "MAX_URDF_BYTES", "ROBOT_DATA_ARMS",
           "mesh_file", "MAX_URDF_JOINTS", "SHAPE_KINDS", "UrdfError", "UrdfJoint", "UrdfRobot",
           "UrdfShape", "link_frames", "read_robot_data_arm", "read_urdf", "rpy_matrix"]

#: The largest URDF read, bytes; the most joints (fixed ones included) and links of one.
MAX_URDF_BYTES = 2_000_000
MAX_URDF_JOINTS = 64
#: The most collision shapes of one link.
MAX_LINK_SHAPES = 32
#: The kinds of joint taken (prismatic off the arm's chain only, held at 0), and of
#: collision geometry.
JOINT_KINDS = ("revolute", "continuous", "fixed", "prismatic")
SHAPE_KINDS = ("box", "sphere", "cylinder", "capsule", "mesh")
_REFUSED_KINDS = ("planar", "floating")
#: The arms that come with the package, by the name a scene gives (``"arm": {"urdf": ...}``).
BUNDLED_ARMS = {name: resources.files("cspace_assist") / "arms" / f"{name}.urdf"
                for name in ("planar2", "planar3", "elbow3", "ur5")}
#: The real arms' descriptions a scene may name with the extra ``[robots]`` (the
#: example-robot-data package, meshes and all), by name, and their files in its robots folder.
ROBOT_DATA_ARMS = {"example-robot-data:ur5": "ur_description/urdf/ur5_robot.urdf",
                   "example-robot-data:panda": "panda_description/urdf/panda.urdf"}
_NUMBER = re.compile(r"\s+")


class UrdfError(InputError):
    """A URDF cannot be taken: the file, the element and what is wrong, on one line."""


@dataclass(frozen=True)
class UrdfJoint:
    """One joint of a URDF: where its child link is on its parent, and how it turns.

    Parameters
    ----------
    name, kind : str
        The joint's name and kind (of `JOINT_KINDS`).
    parent, child : str
        The links it joins.
    origin : ndarray, shape (4, 4)
        The child's frame in the parent's at angle 0 (metres).
    axis : ndarray, shape (3,)
        The unit axis it turns about, in the child's frame (zeros for a fixed joint).
    limits : (float, float) or None
        A revolute joint's lower and upper angle (radians); None for the others.
    """

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float] | None = None

    @property
    def moves(self) -> bool:
        """Return whether the joint turns (revolute or continuous); the others are held."""
        return self.kind in ("revolute", "continuous")


@dataclass(frozen=True, eq=False)
class UrdfShape:
    """One collision shape of a link, in the link's frame.

    Parameters
    ----------
    kind : str
        Of `SHAPE_KINDS`.
    frame : ndarray, shape (4, 4)
        The shape's frame in its link's (the ``<collision>``'s ``origin``; metres).
    size : ndarray
        A box's full extents (3,); a sphere's radius (1,); a cylinder's or a capsule's radius
        and length along its z axis (2,); a mesh's scale along x, y, z (3,).
    file : Path or None
        A mesh's file, resolved inside the allowed folder.
    hull : ndarray, shape (H, 3), or None
        A mesh's convex hull's vertices, scaled, in the shape's frame (`read_hull`): the
        mesh is taken by its hull, which contains it.
    """

    kind: str
    frame: np.ndarray
    size: np.ndarray
    file: Path | None = None
    hull: np.ndarray | None = None


@dataclass(frozen=True)
class UrdfRobot:
    """A URDF's robot: its name, its links and its joints, root first, its collision shapes.

    Examples
    --------
    >>> robot = read_urdf(BUNDLED_ARMS["planar3"])
    >>> robot.root, robot.leaves
    ('base_link', ('tool',))
    """

    name: str
    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]
    source: str = "<urdf>"
    #: Each link's collision shapes (links without any are left out).
    collisions: dict[str, tuple[UrdfShape, ...]] = dataclasses.field(default_factory=dict)

    @property
    def root(self) -> str:
        """Return the link that is no joint's child."""
        children = {j.child for j in self.joints}
        return next(link for link in self.links if link not in children)

    @property
    def leaves(self) -> tuple[str, ...]:
        """Return the links that are no joint's parent, in the file's order."""
        parents = {j.parent for j in self.joints}
        return tuple(link for link in self.links if link not in parents)

    def chain(self, tool: str | None = None) -> tuple[UrdfJoint, ...]:
        """Return the joints from the root to ``tool`` (the one leaf by default), in order.

        Raises
        ------
        UrdfError
            If ``tool`` is not a link, or no tool is named and the tree has several leaves.
        """
        if tool is None:
            if len(self.leaves) != 1:
                raise UrdfError(f"{self.source}: the tree has {len(self.leaves)} ends "
                                f"({', '.join(self.leaves[:4])}): name the tool link")
            tool = self.leaves[0]
        if tool not in self.links:
            raise UrdfError(f"{self.source}: no link {tool!r}")
        into = {j.child: j for j in self.joints}
        joints = []
        while tool in into:
            joints.append(into[tool])
            tool = into[tool].parent
        sliding = [j for j in joints if j.kind == "prismatic"]
        if sliding:
            raise UrdfError(f"{self.source}: joint {sliding[-1].name!r}: prismatic joints are "
                            "not taken on the arm's chain (revolute, continuous and fixed are; "
                            "one off it, a gripper's finger, is held at 0)")
        return tuple(reversed(joints))

    def folded(self, chain: tuple[UrdfJoint, ...]) -> UrdfRobot:
        """Return the robot with every link off ``chain`` folded into the chain's links.

        A link off the arm's chain (a branch: a flange, a camera, a gripper's fingers) moves
        with the chain's link it hangs from: its collision shapes become that link's, placed
        by the joints between at their zero positions (off the chain nothing is steered or
        held at another angle), so that every shape of the description is checked.
        """
        on = {self.root, *(j.child for j in chain)}
        into = {j.child: j for j in self.joints}
        collisions = {link: list(self.collisions.get(link, ())) for link in on}
        for link, shapes in self.collisions.items():
            if link in on:
                continue
            place, owner = np.eye(4), link
            while owner not in on:  # up the tree to the chain (the root is on it)
                place = into[owner].origin @ place
                owner = into[owner].parent
            collisions[owner].extend(dataclasses.replace(shape, frame=place @ shape.frame)
                                     for shape in shapes)
        return dataclasses.replace(self, collisions={
            link: tuple(shapes) for link, shapes in collisions.items() if shapes})


def read_robot_data_arm(name: str) -> UrdfRobot:
    """Read a real arm's description of the example-robot-data package (`ROBOT_DATA_ARMS`).

    Its meshes (``package://example-robot-data/...``) are resolved inside the package's
    share folder, and nowhere else.

    Raises
    ------
    UrdfError
        If the name is not one of `ROBOT_DATA_ARMS`, or the package is not installed (the
        extra ``[robots]``).
    """
    from importlib import metadata

    if name not in ROBOT_DATA_ARMS:
        raise UrdfError(f"{name[:60]!r}: not a description of example-robot-data here "
                        f"({', '.join(ROBOT_DATA_ARMS)})")
    try:
        package = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise UrdfError(f"{name}: needs the example-robot-data package: pip install "
                        "'cspace-assist[robots]'") from None
    share = Path(str(package.locate_file("cmeel.prefix/share/example-robot-data")))
    file = share / "robots" / ROBOT_DATA_ARMS[name]
    if not file.is_file():
        raise UrdfError(f"{name}: {file} is missing from the installed example-robot-data")
    return read_urdf(file, allowed_root=share)


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """Return the rotation (3, 3) of roll, pitch, yaw about the fixed x, y, z axes (radians).

    Examples
    --------
    >>> (rpy_matrix(np.array([0.0, 0.0, np.pi / 2])) @ [1.0, 0.0, 0.0]).round(6).tolist()
    [0.0, 1.0, 0.0]
    """
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Return the rotation (3, 3) by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def link_frames(chain: tuple[UrdfJoint, ...], q: np.ndarray,
                fixed: dict[str, float] | None = None,
                steered: tuple[str, ...] | None = None) -> np.ndarray:
    """Return the frame of each joint's child link in the root's, (J, 4, 4), metres.

    ``q`` (m,) radians: the angles of the ``steered`` joints (by name; the chain's moving
    joints in order by default), the other moving joints at ``fixed[name]`` (0 by default).
    """
    moving = [j.name for j in chain if j.moves]
    steered = tuple(moving) if steered is None else steered
    angles = dict.fromkeys(moving, 0.0) | (fixed or {}) | dict(
        zip(steered, np.asarray(q, dtype=float).tolist(), strict=True))
    frames = np.empty((len(chain), 4, 4))
    here = np.eye(4)
    for k, joint in enumerate(chain):
        here = here @ joint.origin
        if joint.moves:
            turn = np.eye(4)
            turn[:3, :3] = _axis_rotation(joint.axis, angles[joint.name])
            here = here @ turn
        frames[k] = here
    return frames


def read_urdf(file: str | os.PathLike[str] | resources.abc.Traversable, *,
              allowed_root: str | os.PathLike[str] | None = None) -> UrdfRobot:
    """Read and check a URDF file; see the module for what is taken and what is refused.

    ``allowed_root``: the folder its mesh files must lie in (the URDF's own folder by
    default; a scene's folder when the scene names the URDF).

    Raises
    ------
    UrdfError
        One line: the file, the element and what is wrong.
    """
    source = str(file)
    opened = file if hasattr(file, "open") else Path(file)
    try:
        with opened.open("rb") as stream:
            data = stream.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise UrdfError(f"{source}: cannot read ({exc.strerror or exc})") from None
    if len(data) > MAX_URDF_BYTES:
        raise UrdfError(f"{source}: more than {MAX_URDF_BYTES} bytes")
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise UrdfError(f"{source}: a document type or entities (a URDF needs none)")
    try:
        xml_root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise UrdfError(f"{source}: not XML ({exc})") from None
    if xml_root.tag != "robot":
        raise UrdfError(f"{source}: the root element is <{xml_root.tag}>, not <robot>")
    link_elements = xml_root.findall("link")
    links = [_name(e, "link", source) for e in link_elements]
    elements = xml_root.findall("joint")
    if len(elements) > MAX_URDF_JOINTS or len(links) > MAX_URDF_JOINTS + 1:
        raise UrdfError(f"{source}: more than {MAX_URDF_JOINTS} joints")
    if len(set(links)) != len(links):
        raise UrdfError(f"{source}: link {_first_twice(links)!r} is defined twice")
    joints = [_joint(e, source, set(links)) for e in elements]
    _check_tree(joints, links, source)
    folder = _folder_of(file)
    allowed = folder if allowed_root is None else Path(allowed_root)
    collisions = {}
    for element, link in zip(link_elements, links, strict=True):
        shapes = element.findall("collision")
        if len(shapes) > MAX_LINK_SHAPES:
            raise UrdfError(f"{source}: link {link!r}: more than {MAX_LINK_SHAPES} collision "
                            "shapes")
        if shapes:
            collisions[link] = tuple(_shape(s, f"{source}: link {link!r}: collision", folder,
                                            allowed) for s in shapes)
    return UrdfRobot(xml_root.get("name", "robot"), tuple(links),
                     tuple(_root_first(joints, links, source)), source, collisions)


def _name(element: ET.Element, what: str, source: str) -> str:
    name = element.get("name")
    if not name or len(name) > 200:
        raise UrdfError(f"{source}: a <{what}> without a name of 1 to 200 characters")
    return name


def _first_twice(names: list[str]) -> str:
    """Return the first name that comes a second time in ``names``."""
    seen: set[str] = set()
    for name in names:
        if name in seen:
            return name
        seen.add(name)
    raise ValueError("no name comes twice")


def _numbers(text: str | None, count: int, where: str, default: tuple[float, ...]
             ) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    parts = _NUMBER.split(text.strip())
    try:
        values = np.array([float(p) for p in parts], dtype=float)
    except ValueError:
        values = np.empty(0)
    if len(values) != count or not np.isfinite(values).all() or (np.abs(values) > 1e6).any():
        raise UrdfError(f"{where}: must be {count} finite numbers, got {text[:40]!r}")
    return values


def _joint(element: ET.Element, source: str, links: set[str]) -> UrdfJoint:
    name = _name(element, "joint", source)
    where = f"{source}: joint {name!r}"
    kind = element.get("type", "")
    if kind in _REFUSED_KINDS:
        raise UrdfError(f"{where}: {kind} joints are not taken (revolute, continuous and "
                        "fixed are; prismatic off the arm's chain)")
    if kind not in JOINT_KINDS:
        raise UrdfError(f"{where}: type must be one of {', '.join(JOINT_KINDS)}, got {kind!r}")
    ends = []
    for end in ("parent", "child"):
        found = element.find(end)
        link = None if found is None else found.get("link")
        if link not in links:
            raise UrdfError(f"{where}: {end} must name a link of the file, got {link!r}")
        ends.append(link)
    frame = _origin(element, where)
    axis = np.zeros(3)
    if kind != "fixed":
        found = element.find("axis")
        axis = _numbers(None if found is None else found.get("xyz"), 3, f"{where}: axis",
                        (1.0, 0.0, 0.0))
        size = float(np.linalg.norm(axis))
        if size < 1e-9:
            raise UrdfError(f"{where}: axis must not be zero")
        axis = axis / size
    limits = None
    if kind == "revolute":
        found = element.find("limit")
        if found is None or found.get("lower") is None or found.get("upper") is None:
            raise UrdfError(f"{where}: a revolute joint needs <limit lower=... upper=...>")
        lower, upper = (_numbers(found.get(k), 1, f"{where}: limit {k}", (0.0,))[0]
                        for k in ("lower", "upper"))
        if not lower <= upper:
            raise UrdfError(f"{where}: limit lower {lower:g} is above upper {upper:g}")
        limits = (float(lower), float(upper))
    return UrdfJoint(name, kind, ends[0], ends[1], frame, axis, limits)


def _check_tree(joints: list[UrdfJoint], links: list[str], source: str) -> None:
    """Refuse a set of joints that is not one tree over the links."""
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        raise UrdfError(f"{source}: joint {_first_twice(names)!r} is defined twice")
    children = [j.child for j in joints]
    if len(set(children)) != len(children):
        raise UrdfError(f"{source}: link {_first_twice(children)!r} has two parent joints")
    roots = [link for link in links if link not in set(children)]
    if len(roots) != 1:
        raise UrdfError(f"{source}: the links must form one tree; {len(roots)} roots "
                        f"({', '.join(roots[:4])})")
    if len(joints) != len(links) - 1:  # one root and one parent each: a loop somewhere
        raise UrdfError(f"{source}: the joints must form one tree over the links")


def _root_first(joints: list[UrdfJoint], links: list[str], source: str) -> list[UrdfJoint]:
    """Return the joints in an order in which each comes after the joint of its parent.

    Raises
    ------
    UrdfError
        If some joints hang off no link reached from the root (a loop apart from it).
    """
    placed = {next(link for link in links if link not in {j.child for j in joints})}
    ordered: list[UrdfJoint] = []
    left = list(joints)
    while left:
        ready = [j for j in left if j.parent in placed]
        if not ready:
            raise UrdfError(f"{source}: joint {left[0].name!r} is not reached from the root "
                            "link (a loop): the joints must form one tree over the links")
        for joint in ready:
            ordered.append(joint)
            placed.add(joint.child)
            left.remove(joint)
    return ordered


def _origin(element: ET.Element, where: str) -> np.ndarray:
    """Return the frame (4, 4) of an element's ``<origin xyz rpy>`` (the identity without)."""
    origin = element.find("origin")
    xyz, rpy = (_numbers(None if origin is None else origin.get(name), 3,
                         f"{where}: origin {name}", (0.0, 0.0, 0.0)) for name in ("xyz", "rpy"))
    frame = np.eye(4)
    frame[:3, :3], frame[:3, 3] = rpy_matrix(rpy), xyz
    return frame


def _folder_of(file: object) -> Path:
    """Return the folder of a URDF file (a bundled arm's too)."""
    return Path(str(file)).parent


def _positive(element: ET.Element, names: tuple[str, ...], where: str) -> np.ndarray:
    """Return the positive numbers of attributes ``names`` of ``element``."""
    values = []
    for name in names:
        text = element.get(name)
        value = (math.nan if text is None else
                 _numbers(text, 1, f"{where}: {element.tag} {name}", (math.nan,))[0])
        if not value > 0:
            raise UrdfError(f"{where}: {element.tag} {name} must be a positive number")
        values.append(value)
    return np.array(values)


def _shape(element: ET.Element, where: str, folder: Path, allowed: Path) -> UrdfShape:
    """Return a ``<collision>`` element's shape, checked (see the module)."""
    frame = _origin(element, where)
    geometry = element.find("geometry")
    kinds = [] if geometry is None else [g for g in geometry if g.tag in SHAPE_KINDS]
    if len(kinds) != 1:
        raise UrdfError(f"{where}: a <geometry> with one of {', '.join(SHAPE_KINDS)}")
    shape = kinds[0]
    if shape.tag == "box":
        size = _numbers(shape.get("size"), 3, f"{where}: box size", (math.nan,) * 3)
        if not (size > 0).all():
            raise UrdfError(f"{where}: box size must be three positive numbers")
        return UrdfShape("box", frame, size)
    if shape.tag == "sphere":
        return UrdfShape("sphere", frame, _positive(shape, ("radius",), where))
    if shape.tag == "cylinder":
        return UrdfShape(shape.tag, frame, _positive(shape, ("radius", "length"), where))
    if shape.tag == "capsule":  # a radius of 0 is a segment: a planar arm's link
        length = _positive(shape, ("length",), where)
        radius = _numbers(shape.get("radius"), 1, f"{where}: capsule radius", (math.nan,))[0]
        if not radius >= 0:
            raise UrdfError(f"{where}: capsule radius must be a number of at least 0")
        return UrdfShape("capsule", frame, np.array([radius, length[0]]))
    scale = _numbers(shape.get("scale"), 3, f"{where}: mesh scale", (1.0, 1.0, 1.0))
    if not (scale > 0).all():
        raise UrdfError(f"{where}: mesh scale must be three positive numbers")
    file = mesh_file(shape.get("filename"), where, folder, allowed)
    try:
        hull = read_hull(file, scale)
    except MeshError as exc:
        raise UrdfError(f"{where}: {exc}") from None
    return UrdfShape("mesh", frame, scale, file, hull)


def mesh_file(name: str | None, where: str, folder: Path, allowed: Path) -> Path:
    """Return a mesh's file named from ``folder``, resolved inside ``allowed``, or refuse it.

    A relative path, or ``package://NAME/...`` under a folder NAME at or above ``folder``
    (see the module). ``where`` begins the refusal's line (the file and the field).

    Raises
    ------
    UrdfError
        If the name is absolute, of another scheme, leads out of ``allowed``, or names no
        file of at most `MAX_MESH_BYTES`.
    """
    if not name or len(name) > 500:
        raise UrdfError(f"{where}: a mesh needs a filename of 1 to 500 characters")
    shown = repr(name[:60])
    if name.startswith("package://"):
        package, _, rest = name[len("package://"):].partition("/")
        bases = [p for p in (folder, *folder.parents) if p.name == package]
        if not package or not rest or not bases:
            raise UrdfError(f"{where}: mesh {shown}: no folder {package!r} at or above the "
                            "URDF's")
        path = bases[0] / rest
    elif "://" in name or name.startswith(("/", "\\")) or re.match(r"[A-Za-z]:", name):
        raise UrdfError(f"{where}: mesh {shown}: only a path relative to the URDF's folder, or "
                        "package://, is taken (no absolute path, no other location)")
    else:
        path = folder / name
    try:
        resolved = path.resolve(strict=True)
    except (OSError, RuntimeError):
        raise UrdfError(f"{where}: mesh {shown}: no such file") from None
    if not resolved.is_relative_to(allowed.resolve()):
        raise UrdfError(f"{where}: mesh {shown}: lies outside {allowed}")
    if not resolved.is_file() or resolved.stat().st_size > MAX_MESH_BYTES:
        raise UrdfError(f"{where}: mesh {shown}: not a file of at most {MAX_MESH_BYTES} bytes")
    return resolved
