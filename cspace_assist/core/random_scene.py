"""Seeded random scenes: obstacles of chosen count, size and shape, with a free start and target."""

from __future__ import annotations

from typing import Literal

import numpy as np
import shapely
from shapely import affinity

from .arm import Arm
from .collision import clearance
from .cspace_map import cell_centres, compute_cspace, default_resolution
from .errors import InputError
from .scene import Pose, Scene
from .torus import torus_distance

__all__ = ["MAX_RANDOM_OBSTACLES", "RANDOM_ARMS", "SHAPES", "random_name", "random_scene"]

#: The links of the arms a random scene of two, three or four links is made for: those of
#: the built-in scenes (``scene random --links``).
RANDOM_ARMS = {2: (1.0, 0.8), 3: (1.0, 0.7, 0.5), 4: (1.0, 0.7, 0.5, 0.3)}

Shape = Literal["convex", "box", "star", "mixed"]
SHAPES: tuple[str, ...] = ("convex", "box", "star", "mixed")

#: Smallest clearance (scene units) of the random start and target, so the task starts and ends
#: clear of the obstacles.
_POSE_CLEARANCE = 0.02
#: Most obstacles of a random scene.
MAX_RANDOM_OBSTACLES = 1000
#: Polygons drawn per obstacle placed before a layout is given up (most are kept at once;
#: they are refused only on the shoulder).
_DRAWS_PER_OBSTACLE = 50
#: Layouts in a row that leave no free cell before the obstacles are judged too many.
_BLOCKED_LAYOUTS = 5


def _polygon(
    rng: np.random.Generator, centre: np.ndarray, size: float, kind: str
) -> shapely.Polygon:
    """Return one random polygon of about ``size`` across (scene units) around ``centre``."""
    if kind == "mixed":
        kind = str(rng.choice(["convex", "box", "star"]))
    if kind == "box":
        w, h = rng.uniform(0.4, 1.0, 2) * size
        poly = shapely.box(-w / 2, -h / 2, w / 2, h / 2)
    elif kind == "star":
        k = int(rng.integers(5, 8))
        angles = np.sort(rng.uniform(0, 2 * np.pi, 2 * k))
        radii = np.where(np.arange(2 * k) % 2 == 0, 0.5, 0.22) * size
        poly = shapely.Polygon(np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1))
        poly = poly if poly.is_valid else poly.convex_hull
    else:
        pts = rng.normal(0.0, size / 4, (8, 2))
        poly = shapely.MultiPoint(pts).convex_hull
    angle = rng.uniform(0, 360)
    poly = affinity.rotate(poly, angle, origin=(0, 0))
    return affinity.translate(poly, *centre)


def _obstacles(rng: np.random.Generator, arm: Arm, count: int, size: tuple[float, float],
               shape: str) -> tuple[shapely.Polygon, ...]:
    inner = 0.15 * arm.reach[1]
    outer = arm.reach[1]
    base = shapely.Point(0, 0)
    out: list[shapely.Polygon] = []
    for _ in range(_DRAWS_PER_OBSTACLE * count):
        if len(out) == count:
            break
        radius = np.sqrt(rng.uniform(inner**2, outer**2))
        phi = rng.uniform(0, 2 * np.pi)
        poly = _polygon(rng, radius * np.array([np.cos(phi), np.sin(phi)]),
                        rng.uniform(*size), shape)
        if poly.area > 0 and poly.is_valid and not shapely.dwithin(
                base, poly, arm.link_radius + 0.05 * outer):
            out.append(poly)
    if len(out) < count:
        raise InputError(f"could place only {len(out)} of {count} obstacles off the shoulder "
                         f"in {_DRAWS_PER_OBSTACLE * count} draws; try fewer or smaller "
                         "obstacles, or thinner links")
    return tuple(out)


def random_name(seed: int, obstacles: int = 8, size: tuple[float, float] = (0.15, 0.45),
                shape: str = "mixed", arm: Arm | None = None, connected: bool = True) -> str:
    """Return the name of a random scene: ``random-<seed>``, then what differs from the defaults.

    Two random scenes of different settings get different names, e.g.
    ``random-7-12box-0.1-0.3-r0.05`` for 12 boxes of 0.1 to 0.3 and links of radius 0.05.
    """
    arm = arm or Arm()
    parts = [f"random-{seed}"]
    if (obstacles, shape) != (8, "mixed"):
        parts.append(f"{obstacles}{shape}")
    if tuple(size) != (0.15, 0.45):
        parts.append(f"{size[0]:g}-{size[1]:g}")
    if arm.links != Arm().links:
        parts.append("l" + "-".join(f"{length:g}" for length in arm.links))
    if arm.link_radius:
        parts.append(f"r{arm.link_radius:g}")
    if not connected:
        parts.append("any")
    return "-".join(parts)


def random_scene(
    seed: int,
    obstacles: int = 8,
    *,
    size: tuple[float, float] = (0.15, 0.45),
    shape: Shape = "mixed",
    arm: Arm | None = None,
    connected: bool = True,
    resolution: int | None = None,
    name: str | None = None,
    max_tries: int = 100,
) -> Scene:
    """Return a random scene, the same for the same arguments.

    Parameters
    ----------
    seed : int
        Seed of the random generator.
    obstacles : int
        Number of polygons, placed within the arm's reach and never on the shoulder.
    size : (float, float)
        Range of the obstacles' diameters, in scene units.
    shape : {"convex", "box", "star", "mixed"}
        Convex hulls of random points, rotated boxes, non-convex stars, or a mix.
    arm : Arm, optional
        Defaults to ``Arm(1.0, 0.8)``; two to `MAX_MAP_JOINTS` links. The obstacles lie
        within its reach.
    connected : bool
        Guarantee that the target can be reached from the start (checked on the C-space map at
        ``resolution``); otherwise start and target are only free.
    resolution : int, optional
        Map resolution used to place start and target: 256 for two links, half the default
        map's for more (64 for three, 16 for four).
    name : str, optional
        Defaults to `random_name` of the settings.
    max_tries : int
        Obstacle layouts drawn before giving up.

    Raises
    ------
    InputError
        For bad arguments, or when no layout with a free, connected start and target was found
        (at most ``max_tries`` layouts of at most ``50 * obstacles`` draws each).
    """
    arm = arm or Arm()
    if resolution is None:
        resolution = 256 if arm.dof == 2 else default_resolution(arm.dof) // 2
    if not 0 <= obstacles <= MAX_RANDOM_OBSTACLES:
        raise InputError(f"obstacles must be from 0 to {MAX_RANDOM_OBSTACLES}, got {obstacles}")
    if not 0 < size[0] <= size[1] <= 2 * arm.reach[1]:
        raise InputError(f"size must be a range 0 < low <= high <= twice the arm's reach "
                         f"({2 * arm.reach[1]:g}), got {tuple(size)}")
    if shape not in SHAPES:
        raise InputError(f"shape must be one of {', '.join(SHAPES)}, got {shape!r}")
    if not 0 <= seed < 2**63:
        raise InputError(f"seed must be from 0 to 2**63 - 1, got {seed}")
    rng = np.random.default_rng(seed)
    placeholder = Pose((0.0,) * arm.dof)
    centres = cell_centres(resolution)
    label = name or random_name(seed, obstacles, size, shape, arm, connected)
    blocked = 0  # layouts in a row that left no free configuration at all
    for _ in range(max_tries):
        polys = _obstacles(rng, arm, obstacles, size, shape)
        scene = Scene(label, arm, polys, placeholder, placeholder)
        cmap = compute_cspace(scene, resolution)
        labels = cmap.free_labels
        cells = np.argwhere(labels > 0)
        if len(cells) < 2:
            blocked += 1
            if blocked == _BLOCKED_LAYOUTS:
                raise InputError(f"{blocked} layouts in a row left no free configuration; try "
                                 "fewer or smaller obstacles")
            continue
        blocked = 0
        for _ in range(20):
            a, b = cells[rng.integers(len(cells), size=2)]
            if connected and labels[tuple(a)] != labels[tuple(b)]:
                continue
            qa, qb = centres[a], centres[b]
            if torus_distance(qa, qb) < 1.0:
                continue
            if min(clearance(scene, qa), clearance(scene, qb)) < _POSE_CLEARANCE:
                continue
            return scene.replace(start=Pose.at(qa), target=Pose.at(qb))
    raise InputError(
        f"no random scene with a free{' and connected' if connected else ''} start and target "
        f"after {max_tries} layouts; try fewer or smaller obstacles"
    )
