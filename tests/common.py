"""Shared test scenes and independent oracles."""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box

from cspace_assist import Arm, Pose, Scene, clearance
from cspace_assist.core.arm import joints_from_config
from cspace_assist.core.motion import Keyframe, Motion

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


# -- moving obstacles: the dense oracle -------------------------------------------------------

def _played_time(motion, t):
    """The keyframe time a time plays, written out (the oracle's own, not the code's)."""
    end = motion.keyframes[-1].t
    if motion.repeat == "hold" or end == 0:
        return np.minimum(t, end)
    if motion.repeat == "loop":
        return np.mod(t, end)
    u = np.mod(t, 2 * end)
    return np.where(u <= end, u, 2 * end - u)


def _polygons_at(geometry, motion, taus):
    """The obstacle (a polygon without holes) at each time: rotated, then moved, by hand."""
    times = [k.t for k in motion.keyframes]
    local = _played_time(motion, taus)
    dx, dy, angle = (np.interp(local, times, [k.offset[0] for k in motion.keyframes]),
                     np.interp(local, times, [k.offset[1] for k in motion.keyframes]),
                     np.interp(local, times, [k.angle for k in motion.keyframes]))
    ring = np.asarray(geometry.exterior.coords) - motion.pivot
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    x = c * ring[None, :, 0] - s * ring[None, :, 1] + motion.pivot[0] + dx[:, None]
    y = s * ring[None, :, 0] + c * ring[None, :, 1] + motion.pivot[1] + dy[:, None]
    return shapely.polygons(np.stack([x, y], axis=-1))


def collides_densely(scene, a, b, t0, t1):
    """The oracle: the arm every 1e-4 rad and the obstacles every 1e-4 s, by shapely.

    The samples are fractions of the motion, each an instant and a configuration, so that a
    motion over a few ulps of time is sampled along its whole sweep too.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    steps = int(np.ceil(max((t1 - t0) / 1e-4, np.abs(b - a).max() / 1e-4))) + 1
    fractions = np.linspace(0.0, 1.0, steps)
    taus = t0 + fractions * (t1 - t0)
    qs = a + np.outer(fractions, b - a)
    arms = shapely.linestrings(joints_from_config(scene.arm, qs))
    for k, geometry in enumerate(scene.obstacles):
        motion = next((m for m in scene.motions if m.obstacle == k), None)
        where = _polygons_at(geometry, motion, taus) if motion else geometry
        if shapely.dwithin(arms, where, scene.arm.link_radius).any():
            return True
    return False


def random_moving_scene(rng, thin, small=False, many_edges=False):
    """Two-link arm, a fixed box and two moving bars (thin ones 0.004 wide, fast).

    ``small``: the bars wobble fast and little (keyframes 2 ms apart, offsets of about 0.01
    and angles of about 0.02 rad, up to about 10 units/s), the motions the spread certifies;
    ``many_edges``: the fixed obstacle a disc of more edges than the compiled check takes (the
    shapely fallback measures).
    """
    from cspace_assist.core.kernels import MAX_KERNEL_EDGES

    width = 0.004 if thin else 0.1
    bars = [box(-width / 2, -0.3, width / 2, 0.3) for _ in range(2)]
    bars = [affinity.translate(b, *rng.uniform(-1.4, 1.4, 2)) for b in bars]
    fixed = (Point(-1.4, 1.35).buffer(0.15, quad_segs=MAX_KERNEL_EDGES // 3) if many_edges
             else box(-1.6, 1.2, -1.2, 1.5))
    gap, offset, turn = (0.002, 0.01, 0.02) if small else (0.5, 0.6, 3.0)
    motions = []
    for k, bar in enumerate(bars):
        frames = [Keyframe(0.0, (0.0, 0.0), 0.0)]
        for t in (gap, 2 * gap, 3 * gap):
            frames.append(Keyframe(t, tuple(rng.normal(0, offset, 2)),
                                   float(rng.normal(0, turn))))
        repeat = rng.choice(["loop", "bounce", "hold"])
        if repeat == "loop":
            frames.append(Keyframe(4 * gap, (0.0, 0.0), 0.0))
        motions.append(Motion.of(bar, k, frames, repeat))
    return Scene("moving", Arm(1.0, 0.8), (*bars, fixed), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
                 motions=tuple(motions))


class Restricted:
    """A console reached only through the names in ``reachable``; any other raises.

    The simulated participants' tests hand them such a console: what they read or set
    beyond their inputs and their view fails the test, naming it.
    """

    reachable: frozenset[str] = frozenset()
    who = "a simulated participant"

    def __init__(self, console):
        object.__setattr__(self, "console", console)

    def __getattr__(self, name):
        if name not in self.reachable:
            raise AssertionError(f"{self.who} read console.{name}")
        return getattr(self.console, name)

    def __setattr__(self, name, value):
        if name not in self.reachable:
            raise AssertionError(f"{self.who} set console.{name}")
        setattr(self.console, name, value)
