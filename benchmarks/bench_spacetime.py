"""Benchmark: the certified motion check in space and time against the static one.

A 20-polygon two-link scene of which 5 polygons move (seeded keyframes, looping), and 400
operator-sized motions (0.02 rad in 0.05 s, at a free configuration and a random time): the
median microseconds of `segment_is_free(scene, a, b, t0, t1)` beside the static check of
the same motion among the obstacles frozen at ``t0`` (`segment_is_free(scene.at(t0), a, b)`,
its compiled edges made before the clock runs), measured in the same run, and the ratio.
The arm at rest over the same interval is timed too.

It also times a frame of the operator's figure on that scene (Agg backend; the world moved
on 0.05 s, its 512 x 512 map recomputed with the warning shade, the maze, the moving
obstacles and the arm blitted), beside a full redraw of the figure.

And the map alone at 512 x 512 on that scene: computed whole at each instant
(`compute_cspace(scene.at(t))`, the baseline) beside `MovingMap.at(t)`, which keeps the fixed
obstacles' cells and computes the moving ones' only; and the time-expanded optimum
(`optimal-in-time`) on moving-gate at 256 x 256.

Targets (issue "a dynamic environment"): the check in time at most 3 times the static one; a
frame at most 25 ms; the map alone at most 1 ms; the optimum in time at most 1 s. The last
line is one JSON object with the same figures.

Run: ``python benchmarks/bench_spacetime.py``
"""

from __future__ import annotations

import json
import platform
import statistics
import time

import numpy as np

from cspace_assist import compute_cspace, is_free, load_scene, segment_is_free
from cspace_assist.core.arm import Arm
from cspace_assist.core.motion import Keyframe, Motion
from cspace_assist.core.moving_map import MovingMap
from cspace_assist.core.random_scene import random_scene

TARGET_RATIO = 3.0
TARGET_FRAME_MS = 25.0
TARGET_MAP_MS = 1.0
TARGET_OPTIMUM_S = 1.0


def moving_scene(seed: int = 0):
    """Return a random 20-polygon scene whose first 5 polygons loop through 4 keyframes."""
    scene = random_scene(seed, 20, arm=Arm(1.0, 0.8))
    rng = np.random.default_rng(seed)
    motions = []
    for k in range(5):
        frames = [Keyframe(0.0, (0.0, 0.0), 0.0)]
        frames += [Keyframe(float(t), tuple(float(v) for v in rng.normal(0, 0.3, 2)),
                            float(rng.normal(0, 0.5))) for t in (1.0, 2.0, 3.0)]
        frames.append(Keyframe(4.0, (0.0, 0.0), 0.0))
        motions.append(Motion.of(scene.obstacles[k], k, frames, "loop"))
    return scene.replace(motions=tuple(motions))


def main() -> None:
    scene = moving_scene()
    rng = np.random.default_rng(1)
    cases = []
    while len(cases) < 400:
        a, t0 = rng.uniform(0, 2 * np.pi, 2), float(rng.uniform(0, 8))
        if is_free(scene, a, t0):
            cases.append((a, a + rng.normal(0, 1, 2) * 0.02 / np.sqrt(2), t0))
    timed = {"in time": [], "static": [], "at rest": []}
    for a, b, t0 in cases:
        frozen = scene.at(t0)
        segment_is_free(frozen, a, a)  # its edges and union made before the clock runs
        for name, args in (("in time", (scene, a, b, t0, t0 + 0.05)), ("static", (frozen, a, b)),
                           ("at rest", (scene, a, a, t0, t0 + 0.05))):
            began = time.perf_counter()
            segment_is_free(*args)
            timed[name].append(1e6 * (time.perf_counter() - began))
    medians = {name: statistics.median(times) for name, times in timed.items()}
    frame_ms, full_ms = figure_frames(scene)
    whole_ms, kept_ms = map_alone(scene)
    optimum_s = optimum_in_time()
    ratio = medians["in time"] / medians["static"]
    for name, us in medians.items():
        print(f"{name:10s} {us:9.1f} us median")
    print(f"in time / static: {ratio:.2f} (target <= {TARGET_RATIO:g}: "
          f"{'met' if ratio <= TARGET_RATIO else 'NOT met'})")
    print(f"a frame of the figure {frame_ms:.1f} ms median, a full redraw {full_ms:.1f} ms "
          f"(target <= {TARGET_FRAME_MS:g} ms: "
          f"{'met' if frame_ms <= TARGET_FRAME_MS else 'NOT met'})")
    print(f"the map alone at 512 x 512: {kept_ms:.2f} ms median with the fixed cells kept, "
          f"{whole_ms:.2f} ms computed whole ({whole_ms / kept_ms:.1f} times; target <= "
          f"{TARGET_MAP_MS:g} ms: {'met' if kept_ms <= TARGET_MAP_MS else 'NOT met'})")
    print(f"optimal-in-time on moving-gate at 256 x 256: {optimum_s:.3f} s median (target <= "
          f"{TARGET_OPTIMUM_S:g} s: {'met' if optimum_s <= TARGET_OPTIMUM_S else 'NOT met'})")
    print(json.dumps({"machine": platform.machine(), "medians_us": medians, "ratio": ratio,
                      "target_ratio": TARGET_RATIO, "met": ratio <= TARGET_RATIO,
                      "frame_ms": frame_ms, "full_redraw_ms": full_ms,
                      "target_frame_ms": TARGET_FRAME_MS,
                      "frame_met": frame_ms <= TARGET_FRAME_MS, "map_whole_ms": whole_ms,
                      "map_kept_ms": kept_ms, "target_map_ms": TARGET_MAP_MS,
                      "map_met": kept_ms <= TARGET_MAP_MS, "optimum_in_time_s": optimum_s,
                      "target_optimum_s": TARGET_OPTIMUM_S,
                      "optimum_met": optimum_s <= TARGET_OPTIMUM_S}))


def map_alone(scene) -> tuple[float, float]:
    """Return the median ms of the 512 x 512 map of an instant: whole, and the fixed part kept."""
    maps = MovingMap(scene, 512)
    maps.at(0.0)  # the fixed cells, once
    whole, kept = [], []
    for t in np.linspace(0.0, 4.0, 41):
        began = time.perf_counter()
        expected = compute_cspace(scene.at(t), 512).occupied
        whole.append(1000 * (time.perf_counter() - began))
        began = time.perf_counter()
        got = maps.at(t).occupied
        kept.append(1000 * (time.perf_counter() - began))
        assert np.array_equal(got, expected)
    return statistics.median(whole), statistics.median(kept)


def optimum_in_time() -> float:
    """Return the median seconds of optimal-in-time on moving-gate at 256 x 256 (5 runs)."""
    from planners import plan

    scene = load_scene("moving-gate")
    runs = []
    for _ in range(5):
        result = plan(scene, "optimal-in-time", resolution=256)
        assert result.valid
        runs.append(result.planning_time)
    return statistics.median(runs)


def figure_frames(scene) -> tuple[float, float]:
    """Return the median milliseconds of a frame of the figure, and of a full redraw."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure import OperatorFigure
    from cspace_assist.operators.console import Console
    from cspace_assist.operators.hand import SimulatedClock
    from cspace_assist.operators.session import OperatorSession

    clock = SimulatedClock()
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(OperatorSession(scene, clock=clock), clock=clock), figure)
    figure.canvas.draw()
    frames = []
    for _ in range(60):
        clock.now += 0.05
        began = time.perf_counter()
        ui.inputs.tick()
        frames.append(1000 * (time.perf_counter() - began))
    full = []
    for _ in range(5):
        began = time.perf_counter()
        figure.canvas.draw()
        full.append(1000 * (time.perf_counter() - began))
    return statistics.median(frames[5:]), statistics.median(full)


if __name__ == "__main__":
    main()
