"""Regenerate the built-in scenes in ``cspace_assist/scenes/`` (deterministic).

Each scene is searched for with a fixed seed sequence until it has the property its name
promises, checked on the exact C-space map at several resolutions:

- ``paper-fig3``: four W-space obstacles forming exactly one virtual obstacle; target at
  theta = (0, 0); all four straight C-space lines from start to target blocked.
- ``open``: one small obstacle; the short straight line from start to target is free.
- ``narrow-passage``: start and target in two wide free regions (14 cells of 512 from any
  obstacle) joined only through passages at most 4 cells wide.
- ``no-path``: two posts within link 1's reach cut the shoulder's circle in two; start and target
  lie on different sides.
- ``cluttered``: twenty polygons; start and target connected, the straight line blocked.
- ``three-link-demo``: a three-link arm among six polygons; start and target connected on the
  map of T^3 at 32, 64 and 128 cells per axis, all eight straight ways between them blocked,
  so the way round an obstacle must be found.
- ``three-link-maze``: a three-link arm among seven polygons, start and target at the same
  theta3; every way between them turns theta3 by more than 1 rad (on the maps at 64 and 128
  cells per axis, no window of theta3 1 rad wide holding both joins them), the straight ways
  are blocked, and the optimum (certified) turns theta3 by more than 1 rad at both.
- ``three-link-no-path``: the no-path posts for a three-link arm: two posts within link 1's
  reach cut the shoulder's circle in two, start and target on different sides.
- ``moving-gate``: the ``no-path`` posts, the one at pi/2 a gate that slides out of the arm's
  reach and back (closed 2 s, moving 1 s, open 2 s, moving 1 s, in a loop): a way from start
  to target exists only while it is open.
- ``sweeper``: a wiper, a thin bar from 1.3 to 2.0 from the base, swings to and fro across the
  upper half of the reach (from 2.9 down to 0.2 rad about the base and back, 8 s each way,
  0.34 rad/s: slower than the arm's top speed of 0.4 rad/s, so that an arm warned in time can
  get out of its way) while the arm must turn from pointing down to pointing up (a fixed post
  low on the left); the straight ways at the arm's top speed are struck, and the earliest
  certified arrival waits for the wiper (more than 2 s after the arrival's lower bound).
- ``four-link-demo``: a four-link arm among six polygons; start and target connected on the
  map of T^4 at 16, 24 and 32 cells per axis, all sixteen straight ways between them
  blocked.

Run: ``python benchmarks/make_builtin_scenes.py`` (prints what it chose).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import shapely
from shapely import affinity

from cspace_assist import compute_cspace, is_free, segment_is_free
from cspace_assist.core.arm import Arm
from cspace_assist.core.collision import clearance
from cspace_assist.core.cspace_map import CSpaceMap, cell_centres, label_on_torus
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.scene import Pose, Scene
from cspace_assist.core.scene_io import write_scene
from cspace_assist.core.torus import straight_displacements

OUT = Path(__file__).resolve().parent.parent / "cspace_assist" / "scenes"
ARM = Arm(1.0, 0.8, 0.0)
RESOLUTIONS = (256, 512, 1024)


def _blocked_all_ways(scene: Scene) -> bool:
    a, b = scene.start.config, scene.target.config
    return not any(segment_is_free(scene, a, a + d) for d in straight_displacements(a, b))


def _free_pose(scene: Scene, cmap: CSpaceMap, rng: np.random.Generator, label: int) -> Pose:
    centres = cell_centres(cmap.resolution)
    cells = np.argwhere(cmap.free_labels == label)
    while True:
        i, j = cells[rng.integers(len(cells))]
        q = np.array([centres[i], centres[j]])
        if clearance(scene, q) > 0.03:
            return Pose((round(float(q[0]), 4), round(float(q[1]), 4)))


def paper_fig3() -> Scene:
    rng = np.random.default_rng(3)
    target = Pose((0.0, 0.0))
    while True:
        polys = []
        while len(polys) < 4:
            r, phi = rng.uniform(0.75, 1.6), rng.uniform(0.35, 2 * np.pi - 0.35)
            pts = r * np.array([np.cos(phi), np.sin(phi)]) + rng.normal(0, 0.09, (7, 2))
            p = shapely.MultiPoint(np.round(pts, 3)).convex_hull
            if all(p.distance(o) > 0.15 for o in polys):
                polys.append(p)
        scene = Scene("paper-fig3", ARM, tuple(polys), target, target)
        if clearance(scene, target.config) < 0.1:
            continue
        maps = [compute_cspace(scene, n) for n in RESOLUTIONS]
        if any(m.virtual_obstacle_count != 1 for m in maps):
            continue
        label = maps[1].free_labels[maps[1].cell_of(target.config)]
        for _ in range(200):
            scene = scene.replace(start=_free_pose(scene, maps[1], rng, label))
            if _blocked_all_ways(scene) and all(m.path_exists for m in maps):
                return scene


def open_scene() -> Scene:
    obstacle = shapely.box(1.2, 0.9, 1.4, 1.1)
    start, target = Pose((2.5, 0.8)), Pose((5.5, 5.0))
    return Scene("open", ARM, (obstacle,), start, target)


def narrow_passage() -> Scene:
    """Two wide free regions joined only by a passage at most 4 cells (0.05 rad) wide at 512."""
    wide, narrow = 14, 4
    for seed in range(2000):
        rng = np.random.default_rng(seed)
        polys = tuple(shapely.MultiPoint(
            np.round(np.sqrt(rng.uniform(0.5, 2.6)) * np.array([np.cos(a), np.sin(a)])
                     + rng.normal(0, 0.12, (7, 2)), 3)).convex_hull
            for a in rng.uniform(0, 2 * np.pi, 5))
        scene = Scene("narrow-passage", ARM, polys, Pose((0.0, 0.0)), Pose((0.0, 0.0)))
        cmap = compute_cspace(scene, 512)
        width = cmap.free_distance()
        regions = label_on_torus(width >= wide)
        if regions.max() < 2:
            continue
        joined = label_on_torus(width >= narrow)
        free = cmap.free_labels
        for a in range(1, regions.max() + 1):
            for b in range(a + 1, regions.max() + 1):
                ia = np.unravel_index(np.argmax(np.where(regions == a, width, 0)), width.shape)
                ib = np.unravel_index(np.argmax(np.where(regions == b, width, 0)), width.shape)
                if free[ia] != free[ib] or joined[ia] == joined[ib]:
                    continue
                centres = cell_centres(512)
                scene = scene.replace(start=Pose(tuple(round(float(centres[k]), 4) for k in ia)),
                                      target=Pose(tuple(round(float(centres[k]), 4) for k in ib)))
                maps = [compute_cspace(scene, n) for n in RESOLUTIONS]
                if all(m.path_exists for m in maps) and _blocked_all_ways(scene):
                    print(f"narrow-passage: seed {seed}, regions {a} and {b}")
                    return scene
    raise RuntimeError("no narrow passage found")


def no_path() -> Scene:
    posts = tuple(shapely.box(-0.08, -0.08, 0.08, 0.08).buffer(0.0) for _ in range(2))
    posts = tuple(affinity.translate(p, 0.6 * np.cos(a), 0.6 * np.sin(a))
                  for p, a in zip(posts, (np.pi / 2, 3 * np.pi / 2), strict=True))
    rim = shapely.Polygon([(1.3, -1.3), (1.5, -1.3), (1.5, -0.9), (1.3, -0.9)])
    return Scene("no-path", ARM, (*posts, rim), Pose((np.pi, 0.6)), Pose((0.0, 0.0)))


def cluttered() -> Scene:
    for seed in range(1000):
        scene = random_scene(seed, 20, size=(0.1, 0.3), arm=ARM, name="cluttered",
                             resolution=512)
        maps = [compute_cspace(scene, n) for n in RESOLUTIONS]
        if all(m.path_exists for m in maps) and _blocked_all_ways(scene):
            return scene
    raise RuntimeError("no cluttered scene found")


THREE_LINKS = Arm(links=(1.0, 0.7, 0.5))


def _scattered(rng: np.random.Generator, count: int, radii: tuple[float, float],
               spread: float, gap: float) -> tuple[shapely.Polygon, ...]:
    """Return ``count`` convex polygons round the base, each at least ``gap`` from the others.

    Each is the hull of 7 points scattered (normal, ``spread``) about a centre at a radius in
    ``radii``.
    """
    polys: list[shapely.Polygon] = []
    while len(polys) < count:
        r, phi = rng.uniform(*radii), rng.uniform(0, 2 * np.pi)
        pts = r * np.array([np.cos(phi), np.sin(phi)]) + rng.normal(0, spread, (7, 2))
        p = shapely.MultiPoint(np.round(pts, 3)).convex_hull
        if all(p.distance(o) > gap for o in polys):
            polys.append(p)
    return tuple(polys)


def _free_tasks(scene: Scene, rng: np.random.Generator, tries: int, resolution: int = 64,
                same_theta3: bool = False) -> Iterator[Scene]:
    """Yield the scene with start and target at free cell centres of its map (64 per axis).

    ``tries`` pairs of free cells drawn with ``rng``; with ``same_theta3`` the target takes the
    start's theta3 (a pair whose target cell is then blocked is passed over). Both poses at
    least 0.05 from the obstacles.
    """
    cmap = compute_cspace(scene, resolution)
    centres = cell_centres(resolution)
    cells = np.argwhere(cmap.free_labels > 0)
    for _ in range(tries):
        a, b = cells[rng.integers(len(cells), size=2)]
        if same_theta3:
            b = b.copy()
            b[2] = a[2]
            if cmap.free_labels[tuple(b)] == 0:
                continue
        poses = [Pose(tuple(round(float(centres[k]), 4) for k in c)) for c in (a, b)]
        task = scene.replace(start=poses[0], target=poses[1])
        if min(clearance(task, p.config) for p in poses) >= 0.05:
            yield task


def _demo(name: str, arm: Arm, radii: tuple[float, float], task_cells: int,
          check_cells: tuple[int, ...]) -> Scene:
    """Return the first seeded scene of six polygons whose task is joined round an obstacle.

    Start and target at free cells of the ``task_cells`` map, joined on the maps of every
    ``check_cells``, all ``2^n`` straight ways between them blocked.
    """
    for seed in range(1000):
        rng = np.random.default_rng(seed)
        placeholder = Pose((0.0,) * arm.dof)
        world = Scene(name, arm, _scattered(rng, 6, radii, 0.1, 0.15), placeholder, placeholder)
        for scene in _free_tasks(world, rng, 50, resolution=task_cells):
            maps = [compute_cspace(scene, n) for n in check_cells]
            if all(m.path_exists for m in maps) and _blocked_all_ways(scene):
                print(f"{name}: seed {seed}")
                return scene
    raise RuntimeError(f"no {name} scene found")


def three_link_demo() -> Scene:
    return _demo("three-link-demo", THREE_LINKS, (0.6, 2.0), 64, (32, 64, 128))


def _turns_theta3(cmap: CSpaceMap, a: np.ndarray, b: np.ndarray, width: float = 1.0) -> bool:
    """Return whether every way from ``a`` to ``b`` on the map turns theta3 by more than ``width``.

    A way that turns theta3 by at most ``width`` stays in some window of theta3 that wide and
    holding both ends; none joins them when the map's free cells inside each such window (half
    a cell apart) put ``a`` and ``b`` in different components.
    """
    n = cmap.resolution
    h = 2 * np.pi / n
    low, high = sorted((a[2], b[2]))
    if high - low > width:
        return True
    ends = cmap.cells_of(np.array([a, b]))
    centres = (np.arange(n) + 0.5) * h
    for start in np.arange(high - width, low + 1e-9, h / 2):
        inside = (centres - start) % (2 * np.pi) <= width
        labels = label_on_torus(~cmap.occupied & inside[None, None, :])
        if labels[tuple(ends[0])] and labels[tuple(ends[0])] == labels[tuple(ends[1])]:
            return False
    return True


def three_link_maze() -> Scene:
    from planners import plan

    for seed in range(400):
        rng = np.random.default_rng(seed)
        placeholder = Pose((0.0, 0.0, 0.0))
        world = Scene("three-link-maze", THREE_LINKS, _scattered(rng, 7, (0.9, 2.1), 0.12, 0.12),
                      placeholder, placeholder)
        # The same theta3 at both ends: the turn is the maze's.
        for scene in _free_tasks(world, rng, 40, same_theta3=True):
            maps = [compute_cspace(scene, n) for n in (64, 128)]
            if not (all(m.path_exists for m in maps) and _blocked_all_ways(scene)):
                continue
            if not all(_turns_theta3(m, scene.start.config, scene.target.config) for m in maps):
                continue
            optima = [plan(scene, "optimal", resolution=n) for n in (64, 128)]
            if all(r.succeeded and np.ptp(r.path[:, 2]) > 1.0 for r in optima):
                print(f"three-link-maze: seed {seed}")
                return scene
    raise RuntimeError("no three-link maze found")


def three_link_no_path() -> Scene:
    posts = tuple(affinity.translate(shapely.box(-0.08, -0.08, 0.08, 0.08), 0.6 * np.cos(a),
                                     0.6 * np.sin(a)) for a in (np.pi / 2, 3 * np.pi / 2))
    return Scene("three-link-no-path", THREE_LINKS, posts, Pose((np.pi, 0.6, 0.3)),
                 Pose((0.0, 0.4, -0.3)))


def moving_gate() -> Scene:
    """Return the no-path posts, the one at pi/2 a gate: closed 2 s, out 2 s, in a loop."""
    from cspace_assist.core.motion import Keyframe, Motion

    scene = no_path().replace(name="moving-gate")
    closed, opened = (0.0, 0.0), (0.0, 1.6)  # radius 0.6, then 2.2: beyond the arm's reach
    frames = [Keyframe(t, where, 0.0) for t, where in
              ((0.0, closed), (2.0, closed), (3.0, opened), (5.0, opened), (6.0, closed))]
    gate = Motion.of(scene.obstacles[0], 0, frames, "loop")
    scene = scene.replace(motions=(gate,))
    assert not compute_cspace(scene.at(1.0)).path_exists  # closed: no way
    assert compute_cspace(scene.at(4.0)).path_exists  # open: a way through pi/2
    return scene


def sweeper() -> Scene:
    """Return the wiper swinging across the upper half of the reach (see the module)."""
    from cspace_assist.core.motion import Keyframe, Motion
    from cspace_assist.core.spacetime import TOP_JOINT_SPEED, path_is_free_in_time
    from planners import plan

    wiper = shapely.box(1.3, -0.04, 2.0, 0.04)
    swing = Motion.of(wiper, 0, [Keyframe(0.0, (0.0, 0.0), 2.9), Keyframe(8.0, (0.0, 0.0), 0.2)],
                      "bounce", pivot=(0.0, 0.0))
    post = shapely.box(-1.75, -0.35, -1.45, -0.05)
    scene = Scene("sweeper", ARM, (wiper, post), Pose((-np.pi / 2, 0.0)), Pose((np.pi / 2, 0.0)),
                  motions=(swing,))
    t = np.linspace(0.0, np.pi / TOP_JOINT_SPEED, 50)
    for way in (1.0, -1.0):  # up through 0, and down through pi: both struck
        straight = np.stack([-np.pi / 2 + way * TOP_JOINT_SPEED * t, 0.0 * t], axis=1)
        assert not path_is_free_in_time(scene, t, straight)
    best = plan(scene, "optimal-in-time", resolution=256)
    assert best.valid
    assert best.details["arrival_time"] > best.details["arrival_lower_bound"] + 2.0
    return scene


FOUR_LINKS = Arm(links=(1.0, 0.7, 0.5, 0.3))


def four_link_demo() -> Scene:
    return _demo("four-link-demo", FOUR_LINKS, (0.7, 2.3), 24, (16, 24, 32))


def main() -> None:
    for make in (paper_fig3, open_scene, narrow_passage, no_path, cluttered, three_link_demo,
                 three_link_maze, three_link_no_path, four_link_demo, moving_gate, sweeper):
        scene = make()
        at_start = scene.at(0.0)
        assert is_free(at_start, scene.start.config) and is_free(at_start, scene.target.config)
        m = compute_cspace(at_start)
        path = write_scene(scene, OUT / f"{scene.name}.json")
        print(f"{scene.name:15s} obstacles={len(scene.obstacles):2d} "
              f"virtual={m.virtual_obstacle_count:2d} free_components={m.free_component_count:2d} "
              f"path_exists={m.path_exists} start={scene.start.theta} -> {path.name}")


if __name__ == "__main__":
    main()
