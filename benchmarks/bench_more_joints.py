"""Benchmark: three and four joints, the maps, the optimum and the operator's figure.

Measured in one run, medians (milliseconds), each beside a baseline of the same run:

- the 3-D map of a 10-polygon three-link scene at 128^3 and 256^3, and the 4-D map of
  four-link-demo at 32^4 (baseline: the shapely check at a random thousand cell centres,
  scaled to every cell);
- the optimum on three-link-maze at 128^3: the search alone, and with its lower bound
  (baseline: the map alone);
- the operator's figure on three-link-demo (Agg backend, synthetic events): a theta3 step
  (``]``: the slice, its title, the overview's frame and marks, the status line, blitted;
  every step, and apart the steps that cross into another slice, about two in five), a
  drag step in the slice, and a drag step of an obstacle (the edit tool) to a new 3-D map
  with its slice and overview (baseline: a full redraw of the figure).

Targets (issue "three links and more joints"): 128^3 at most 5 ms, 256^3 at most 40 ms, 32^4
at most 1,000 ms, the optimum on the maze at most 100 ms, a theta3 step at most 10 ms, a drag
step at most 10 ms, an obstacle move at most 100 ms. The last line is one JSON object with the
same figures.

Run: ``python benchmarks/bench_more_joints.py``
"""

from __future__ import annotations

import json
import platform
import statistics
import time
from collections.abc import Callable

import numpy as np
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cspace_assist import compute_cspace, load_scene
from cspace_assist.apps.figure import OperatorFigure
from cspace_assist.core.arm import Arm
from cspace_assist.core.collision import are_free
from cspace_assist.core.cspace_map import cell_centres
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.torus import wrap
from cspace_assist.operators.console import Console
from cspace_assist.operators.session import OperatorSession
from planners.grid_optimum import optimal

TARGETS_MS = {"map 128^3": 5.0, "map 256^3": 40.0, "map 32^4": 1000.0,
              "optimum maze 128^3": 100.0, "theta3 step": 10.0,
              "theta3 step to a new slice": 10.0, "drag step": 10.0,
              "obstacle move": 100.0}


def median_ms(work: Callable[[], object], repeat: int = 7) -> float:
    """Return the median milliseconds of ``work`` over ``repeat`` runs after one warm-up."""
    work()
    times = []
    for _ in range(repeat):
        began = time.perf_counter()
        work()
        times.append(1000 * (time.perf_counter() - began))
    return statistics.median(times)


def shapely_per_cell_ms(scene, n: int) -> float:
    """Return the baseline: the exact check at a seeded thousand cell centres, scaled to N^n."""
    dof = scene.arm.dof
    rng = np.random.default_rng(0)
    qs = cell_centres(n)[rng.integers(n, size=(1000, dof))]
    return median_ms(lambda: are_free(scene, qs), 3) * n**dof / 1000


def maps() -> dict[str, tuple[float, float]]:
    three = random_scene(3, 10, arm=Arm(links=(1.0, 0.7, 0.5)))
    four = load_scene("four-link-demo")
    return {"map 128^3": (median_ms(lambda: compute_cspace(three, 128)),
                          shapely_per_cell_ms(three, 128)),
            "map 256^3": (median_ms(lambda: compute_cspace(three, 256), 3),
                          shapely_per_cell_ms(three, 256)),
            "map 32^4": (median_ms(lambda: compute_cspace(four, 32)),
                         shapely_per_cell_ms(four, 32))}


def optimum() -> dict[str, tuple[float, float]]:
    maze = load_scene("three-link-maze")
    fresh = iter(range(10**6))  # a new name each run: the lower bound is not reused
    search = median_ms(lambda: optimal(maze, resolution=128, bound=False), 5)
    with_bound = median_ms(lambda: optimal(maze.replace(name=f"maze-{next(fresh)}"),
                                           resolution=128), 5)
    alone = median_ms(lambda: compute_cspace(maze, 128), 5)
    return {"optimum maze 128^3 (search)": (search, alone),
            "optimum maze 128^3": (with_bound, alone)}


def figure_steps() -> dict[str, tuple[float, float]]:
    scene = load_scene("three-link-demo")
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(OperatorSession(scene, step=0.02)), figure)
    canvas = figure.canvas
    canvas.draw()

    def key(name: str) -> None:
        KeyEvent("key_press_event", canvas, name)._process()
        KeyEvent("key_release_event", canvas, name)._process()

    steps, new_slices = [], []  # every step; those that drew another slice
    for k in range(60):
        drawn = ui._slice_drawn
        began = time.perf_counter()
        key("]" if k % 40 < 20 else "[")
        steps.append(1000 * (time.perf_counter() - began))
        if ui._slice_drawn != drawn:
            new_slices.append(steps[-1])
    q = ui.console.session.config
    x, y = ui.ax_c.transData.transform(wrap(q[:2]))
    MouseEvent("button_press_event", canvas, x, y, button=1)._process()
    drags = []
    for k in range(1, 80):
        px, py = ui.ax_c.transData.transform(wrap(q[:2] + [0.0, 0.004 * k]))
        began = time.perf_counter()
        MouseEvent("motion_notify_event", canvas, px, py, button=1)._process()
        drags.append(1000 * (time.perf_counter() - began))
    MouseEvent("button_release_event", canvas, px, py, button=1)._process()
    key("m")  # the edit tool: drag obstacle 0 up, its map and views recomputed each event
    obstacle = np.array(ui.console.session.scene.obstacles[0].representative_point().coords[0])
    x, y = ui.ax_w.transData.transform(obstacle)
    MouseEvent("button_press_event", canvas, x, y, button=1)._process()
    moves = []
    for k in range(1, 21):
        px, py = ui.ax_w.transData.transform(obstacle + [0.0, 0.003 * k])
        began = time.perf_counter()
        MouseEvent("motion_notify_event", canvas, px, py, button=1)._process()
        moves.append(1000 * (time.perf_counter() - began))
    MouseEvent("button_release_event", canvas, px, py, button=1)._process()
    full = median_ms(canvas.draw, 5)
    return {"theta3 step": (statistics.median(steps), full),
            "theta3 step to a new slice": (statistics.median(new_slices), full),
            "drag step": (statistics.median(drags), full),
            "obstacle move": (statistics.median(moves), full)}


def main() -> None:
    rows = {**maps(), **optimum(), **figure_steps()}
    print(f"{'measure':30s} {'median ms':>10s} {'baseline ms':>12s} {'ratio':>8s} "
          f"{'target ms':>10s}  met")
    out = {}
    for name, (ms, base) in rows.items():
        target = TARGETS_MS.get(name)
        met = "" if target is None else "yes" if ms <= target else "NO"
        print(f"{name:30s} {ms:10.2f} {base:12.2f} {base / ms:8.1f} "
              f"{'' if target is None else f'{target:10.0f}':>10s}  {met}")
        out[name] = {"median_ms": round(ms, 2), "baseline_ms": round(base, 2),
                     "target_ms": target, "met": None if target is None else ms <= target}
    print(json.dumps({"machine": platform.machine(), "python": platform.python_version(),
                      "results": out}))


if __name__ == "__main__":
    main()
