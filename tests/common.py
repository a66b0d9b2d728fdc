"""Shared test scenes and independent oracles."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from cspace_assist import Arm, Pose, Scene, clearance

ARM = Arm(1.0, 0.8)


def make_scene(obstacles, arm: Arm = ARM, start=None, target=None) -> Scene:
    """A test scene; a start or target left out is a seeded free configuration."""
    scene = Scene("test", arm, tuple(obstacles), Pose((0.0, 0.0)), Pose((0.0, 0.0)))
    free = [q for q in np.random.default_rng(0).uniform(0, 2 * np.pi, (200, 2))
            if not obstacles or clearance(scene, q) > 0.01][:2]
    start = free[0] if start is None else start
    target = free[1] if target is None else target
    return scene.replace(start=Pose((float(start[0]), float(start[1]))),
                         target=Pose((float(target[0]), float(target[1]))))


def random_polygons(rng: np.random.Generator, count: int, spread: float = 0.12):
    """Random convex polygons within the arm's reach, away from the base."""
    out = []
    while len(out) < count:
        centre = rng.uniform(-1.8, 1.8, 2)
        if np.hypot(*centre) < 0.45:
            continue
        poly = shapely.MultiPoint(centre + rng.normal(0, spread, (6, 2))).convex_hull
        if poly.geom_type == "Polygon":
            out.append(poly)
    return out


def ring_with_hole() -> Polygon:
    """A square frame around the arm: the arm lives in its hole."""
    outer = [(-2.2, -2.2), (2.2, -2.2), (2.2, 2.2), (-2.2, 2.2)]
    inner = [(-1.6, -1.6), (1.6, -1.6), (1.6, 1.6), (-1.6, 1.6)]
    return Polygon(outer, [inner])


SCENES = {
    "four": lambda: make_scene(random_polygons(np.random.default_rng(4), 4)),
    "twenty": lambda: make_scene(random_polygons(np.random.default_rng(20), 20, 0.07)),
    "thick": lambda: make_scene(random_polygons(np.random.default_rng(5), 6),
                                arm=Arm(1.0, 0.8, 0.05)),
    "hole": lambda: make_scene([ring_with_hole(), box(0.6, 0.5, 0.8, 0.9)]),
    "multi": lambda: make_scene([shapely.MultiPolygon([box(1.1, 0, 1.3, 0.3),
                                                       box(-1.0, -1.4, -0.8, -1.1)])],
                                arm=Arm(0.9, 0.9, 0.02)),
}


def arm_body(arm: Arm, q) -> shapely.Geometry:
    """The arm at q as a shapely geometry, built directly from the paper's eqs. 3-4."""
    t1, t2 = q
    j2 = (arm.l1 * np.cos(t1), arm.l1 * np.sin(t1))
    tip = (j2[0] + arm.l2 * np.cos(t1 + t2), j2[1] + arm.l2 * np.sin(t1 + t2))
    line = shapely.LineString([(0.0, 0.0), j2, tip])
    return line.buffer(arm.link_radius, quad_segs=64) if arm.link_radius > 0 else line


def oracle_free(scene: Scene, q) -> bool:
    """Independent collision oracle: shapely on each obstacle separately.

    For thick links the buffered line is a polygon approximation of the capsule, so it is only
    trusted away from contact; the callers use it with a tolerance.
    """
    body = arm_body(scene.arm, q)
    return not any(body.intersects(g) for g in scene.obstacles)


def uncertified_recording(folder):
    """A recording on paper-fig3 that drives into O1 (its later segments fail the certified
    check), with a pause of 298 s; returns the path record read back."""
    from cspace_assist.core.path_io import read_path, write_path
    from cspace_assist.core.scene_io import load_scene

    scene = load_scene("paper-fig3")
    theta = np.array([scene.start.config + [0.4 * k, 0.0] for k in range(6)])
    write_path(folder / "bad.json", scene, theta, [0, 1, 2, 300, 301, 302], allow_invalid=True)
    return read_path(folder / "bad.json")

