"""Benchmark: a spatial arm (the bundled UR5) among 3-D obstacles: its checks and its figure.

It times, on this machine and in one run:

- the C-space map of ``ur5-shelf`` at 128 x 128 (two steered joints), against the baseline a
  user would write: a loop of pinocchio + coal collision calls over the same cell centres
  (`pinocchio.computeCollisions` of the same capsules, obstacles and pairs, the kinematics
  pinocchio's from the same URDF; the extra ``[robots]``: ``pip install
  'cspace-assist[robots]'``), and a loop of FCL contact calls (python-fcl, a core
  dependency), each checked to give the same map;
- the map of ``ur5-shelf`` with three steered joints (pan, lift, elbow) at 64^3;
- the certified motion check of a 0.1 rad step (Euclidean, over the six joints) of the UR5
  among 10 random boxes, from free configurations (median and 95th percentile);
- a drag step in the 3-D figure (`OperatorFigure3D` on the Agg canvas, ``ur5-shelf``): a
  synthetic pointer motion in C-space to the redrawn canvas (the arm and the C-point blitted
  over the background), against a full redraw of the figure measured in the same run.

Targets: the 128 x 128 map at most 100 ms and at least 5 times faster than the pinocchio +
coal loop (without pinocchio installed, the FCL loop's ratio is printed alone, and said); 64^3
at most 2 s; the certified 0.1 rad step at most 50 us median; the drag step at most 50 ms
median. Prints a table, and the JSON line last.

Run: ``python benchmarks/bench_3d.py``
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import fcl
import numpy as np

from cspace_assist.core.collision3d import Collider
from cspace_assist.core.cspace_map3d import axis_centres, compute_cspace3d
from cspace_assist.core.scene3d import SCENE3D_FORMAT, read_scene3d, scene3d_file, scene3d_from_dict
from cspace_assist.core.urdf import link_frames

UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]


def _median_s(run, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def fcl_loop_map(scene, resolution: int) -> np.ndarray:
    """Return the baseline map: per cell, FCL contact calls of the links and obstacles.

    Each link's shapes against every obstacle and against the links not adjacent to it.
    """
    geometry = {"box": lambda s: fcl.Box(*s), "sphere": lambda s: fcl.Sphere(s[0]),
                "capsule": lambda s: fcl.Capsule(*s)}
    obstacles = [fcl.CollisionObject(geometry[o.kind](o.size),
                                     fcl.Transform(o.frame[:3, :3], o.frame[:3, 3]))
                 for o in scene.obstacles]
    owners = [joint.child for joint in scene.chain] + [scene.robot.root]
    links = [(k, s, fcl.CollisionObject(geometry[s.kind](s.size)))
             for k, link in enumerate(owners) for s in scene.robot.collisions.get(link, ())]
    parent = {joint.child: joint.parent for joint in scene.chain}
    pairs = [(a, b) for a in range(len(links)) for b in range(a + 1, len(links))
             if parent.get(owners[links[a][0]]) != owners[links[b][0]]
             and parent.get(owners[links[b][0]]) != owners[links[a][0]]]
    request = fcl.CollisionRequest()
    first, second = axis_centres(scene, resolution)
    occupied = np.zeros((resolution, resolution), dtype=bool)
    for i, a in enumerate(first):
        for k, b in enumerate(second):
            frames = np.concatenate([link_frames(scene.chain, np.array([a, b]), scene.fixed,
                                                 scene.steered), np.eye(4)[None]])
            for n, shape, obj in links:
                frame = frames[n] @ shape.frame
                obj.setTransform(fcl.Transform(frame[:3, :3], frame[:3, 3]))
            occupied[i, k] = any(fcl.collide(obj, o, request, fcl.CollisionResult())
                                 for _, _, obj in links for o in obstacles) or any(
                fcl.collide(links[p][2], links[q][2], request, fcl.CollisionResult())
                for p, q in pairs)
    return occupied


def pinocchio_coal_loop_map(scene, resolution: int) -> np.ndarray | None:
    """Return the baseline map of pinocchio and coal, or None without pinocchio.

    The arm's kinematics from its URDF (`pinocchio.buildModelFromXML`, the collision elements
    left out: pinocchio's parser knows no capsule), its links' shapes and the obstacles as
    coal's, the same pairs as `fcl_loop_map`; per cell `pinocchio.computeCollisions`, which
    places the geometry and stops at the first collision.
    """
    try:
        import coal
        import pinocchio as pin
    except ImportError:
        return None
    import re

    text = re.sub(r"<collision>.*?</collision>", "", Path(scene.robot.source).read_text(),
                  flags=re.S)
    model = pin.buildModelFromXML(text)
    data = model.createData()
    geometry = {"box": lambda s: coal.Box(*s), "sphere": lambda s: coal.Sphere(s[0]),
                "capsule": lambda s: coal.Capsule(*s)}
    shapes = pin.GeometryModel()
    owners = [joint.child for joint in scene.chain] + [scene.robot.root]
    links = []
    for k, link in enumerate(owners):
        frame = model.frames[model.getFrameId(link)]
        for n, shape in enumerate(scene.robot.collisions.get(link, ())):
            placement = frame.placement * pin.SE3(shape.frame[:3, :3], shape.frame[:3, 3])
            links.append((k, shapes.addGeometryObject(pin.GeometryObject(
                f"{link}-{n}", frame.parentJoint, placement, geometry[shape.kind](shape.size)))))
    obstacles = [shapes.addGeometryObject(pin.GeometryObject(
        f"obstacle-{n}", 0, pin.SE3(o.frame[:3, :3], o.frame[:3, 3]), geometry[o.kind](o.size)))
        for n, o in enumerate(scene.obstacles)]
    parent = {joint.child: joint.parent for joint in scene.chain}
    for a, (ka, ga) in enumerate(links):
        for gb in obstacles:
            shapes.addCollisionPair(pin.CollisionPair(ga, gb))
        for kb, gb in links[a + 1:]:
            if parent.get(owners[ka]) != owners[kb] and parent.get(owners[kb]) != owners[ka]:
                shapes.addCollisionPair(pin.CollisionPair(ga, gb))
    geometry_data = shapes.createData()
    q = pin.neutral(model)
    index = {model.names[j]: model.idx_qs[j] for j in range(1, model.njoints)}
    for name, angle in scene.fixed.items():
        q[index[name]] = angle
    first, second = axis_centres(scene, resolution)
    occupied = np.zeros((resolution, resolution), dtype=bool)
    for i, a in enumerate(first):
        q[index[scene.steered[0]]] = a
        for k, b in enumerate(second):
            q[index[scene.steered[1]]] = b
            occupied[i, k] = pin.computeCollisions(model, data, shapes, geometry_data, q, True)
    return occupied


def among_boxes(seed: int = 0):
    rng = np.random.default_rng(seed)
    boxes = [{"box": {"size": rng.uniform(0.05, 0.3, 3).tolist()},
              "pose": {"xyz": rng.uniform(-0.8, 0.8, 3).tolist(),
                       "rpy": rng.uniform(-3, 3, 3).tolist()}} for _ in range(10)]
    return scene3d_from_dict({
        "format": SCENE3D_FORMAT, "name": "ur5 among 10 boxes",
        "arm": {"urdf": "ur5", "joints": UR5_JOINTS}, "obstacles": boxes,
        "start": {"theta": [0.0] * 6}, "target": {"theta": [0.0] * 6}})


def drag_steps(count: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Return the milliseconds of drag steps in the 3-D figure, and of full redraws."""
    from matplotlib.backend_bases import MouseEvent
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure3d import OperatorFigure3D
    from cspace_assist.operators.console3d import Console3D
    from cspace_assist.operators.session3d import Session3D

    figure = Figure(figsize=(12, 6))
    FigureCanvasAgg(figure)
    session = Session3D(read_scene3d("ur5-shelf"))
    ui = OperatorFigure3D(Console3D(session), figure)
    figure.canvas.draw()
    start = session.config
    x, y = ui.ax_c.transData.transform(start)
    MouseEvent("button_press_event", figure.canvas, x, y, button=1)._process()
    steps, redraws = [], []
    for k in range(count):
        goal = start + np.array([0.4, -0.3]) * (k + 1) / count
        gx, gy = ui.ax_c.transData.transform(goal)
        began = time.perf_counter()
        MouseEvent("motion_notify_event", figure.canvas, gx, gy, button=1)._process()
        steps.append(time.perf_counter() - began)
        if k % 10 == 0:
            began = time.perf_counter()
            figure.canvas.draw()
            redraws.append(time.perf_counter() - began)
    return np.array(steps) * 1e3, np.array(redraws) * 1e3


def main() -> None:
    shelf = read_scene3d("ur5-shelf")
    compute_cspace3d(shelf, 8)  # the kernels compiled (or loaded from numba's cache)
    ours = _median_s(lambda: compute_cspace3d(shelf, 128), 5)
    ours_map = compute_cspace3d(shelf, 128)
    start = time.perf_counter()
    baseline_map = fcl_loop_map(shelf, 128)
    baseline = time.perf_counter() - start
    same = bool((baseline_map == ours_map).all())
    pin_map = pinocchio_coal_loop_map(shelf, 128)
    pinocchio = (None if pin_map is None else  # its median of three, as ours of five
                 _median_s(lambda: pinocchio_coal_loop_map(shelf, 128), 3))
    pin_differ = None if pin_map is None else int((pin_map != ours_map).sum())

    spec = json.loads(scene3d_file("ur5-shelf").read_text())
    spec["arm"]["joints"] = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
    spec["start"]["theta"] = [0.0, *spec["start"]["theta"]]
    spec["target"]["theta"] = [0.0, *spec["target"]["theta"]]
    shelf3 = scene3d_from_dict(spec, "ur5-shelf, three joints")
    cube = _median_s(lambda: compute_cspace3d(shelf3, 64), 1)

    scene = among_boxes()
    collider = Collider(scene)
    rng = np.random.default_rng(1)
    starts = rng.uniform(-np.pi, np.pi, (4000, 6))
    starts = starts[collider.free_many(starts)][:400]
    steps = rng.standard_normal(starts.shape)
    steps *= 0.1 / np.linalg.norm(steps, axis=1)[:, None]
    collider.segment_is_free(starts[0], starts[0] + steps[0])
    checks = []
    for a, d in zip(starts, steps, strict=True):
        t0 = time.perf_counter()
        collider.segment_is_free(a, a + d)
        checks.append(time.perf_counter() - t0)
    checks = np.array(checks) * 1e6

    drags, redraws = drag_steps()
    pin_row = (("  pinocchio + coal loop over the same cells (baseline)",
                f"{pinocchio * 1e3:.0f} ms",
                f"x{pinocchio / ours:.1f} (target x5); cells that differ: {pin_differ}")
               if pinocchio is not None else
               ("  pinocchio + coal loop (baseline)", "-",
                "not installed: pip install 'cspace-assist[robots]'"))
    rows = [("ur5-shelf map 128 x 128", f"{ours * 1e3:.1f} ms", "100 ms"), pin_row,
            ("  FCL loop over the same cells", f"{baseline * 1e3:.0f} ms",
             f"x{baseline / ours:.1f}; same map: {same}"),
            ("ur5-shelf, three joints, 64^3", f"{cube:.2f} s", "2 s"),
            ("certified 0.1 rad step, UR5 among 10 boxes (median)",
             f"{np.median(checks):.0f} us", "50 us"),
            ("  95th percentile", f"{np.percentile(checks, 95):.0f} us", ""),
            ("drag step in the 3-D figure (median)", f"{np.median(drags):.1f} ms", "50 ms"),
            ("  full redraw of the figure (baseline)", f"{np.median(redraws):.1f} ms",
             f"x{np.median(redraws) / np.median(drags):.1f}")]
    print(f"3-D collision analysis on {platform.processor() or platform.machine()}")
    for name, value, target in rows:
        print(f"{name:<55} {value:>10}   {target}")
    print(json.dumps({"map_128_ms": ours * 1e3,
                      "baseline_pinocchio_coal_ms": None if pinocchio is None
                      else pinocchio * 1e3,
                      "ratio": None if pinocchio is None else pinocchio / ours,
                      "pinocchio_cells_differ": pin_differ,
                      "baseline_fcl_loop_ms": baseline * 1e3,
                      "fcl_ratio": baseline / ours, "same_map": same, "map_64_cubed_s": cube,
                      "step_median_us": float(np.median(checks)),
                      "step_p95_us": float(np.percentile(checks, 95)),
                      "steps": int(len(checks)), "drag_step_ms": float(np.median(drags)),
                      "redraw_ms": float(np.median(redraws))}))


if __name__ == "__main__":
    main()
