"""Benchmark: how the bench scales, past one process and one machine, and with the scene.

1. The default suite (default settings) and a random suite of ``--tasks`` seeded tasks (one
   seed per sampling planner, no simulated operators: the spread of many small tasks), each
   run with one local worker (the baseline), two local workers, and on a Dask
   ``LocalCluster`` of two worker processes (the way to a real cluster: ``bench --scheduler``).
   It prints the seconds of running the tasks (outputs not written) and the speed-up over
   one worker, and counts the records (tasks, methods, seeds, statuses, lengths) that differ
   from one worker's: apart, those of the planners whose runs depend on timing
   (`planners.ompl_adapter.TIMING_DEPENDENT`: PRM grows its roadmap in a second thread), and
   the others (a run that ends near its time limit can end either way), with their planners.
2. The cost of one task as the scene grows: the exact C-space map and the optimum on random
   scenes of 5, 20 and 80 polygons at 512 x 512, and of 20 polygons at 256 to 2048 cells a
   side (median of 3).

Run: ``python benchmarks/bench_scaling.py [--tasks 200]``; the last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import platform
import statistics
import tempfile
import time
from pathlib import Path

from cspace_assist.apps.bench import Settings, run_bench
from cspace_assist.apps.bench_suite import load_suite
from cspace_assist.core.cspace_map import compute_cspace
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.scene_io import write_scene
from planners import plan
from planners.ompl_adapter import TIMING_DEPENDENT


def same(records: list[dict], timing: bool = False) -> list[tuple]:
    """Return what must not depend on how the tasks were spread, per record.

    The records of the planners that depend on timing are left out, or with ``timing`` are
    the only ones kept.
    """
    return [(r.task_id, r.method, r.information, r.seed, r.status, r.valid,
             None if math.isnan(r.path_length) else round(r.path_length, 9))
            for r in records if (r.method in TIMING_DEPENDENT) == timing]


def spread(tasks: list, settings: Settings) -> dict[str, object]:
    """Time the tasks with 1 and 2 local workers and on a 2-worker LocalCluster."""
    from distributed import LocalCluster

    seconds, results = {}, {}
    for way in ("1 worker", "2 workers", "cluster of 2"):
        began = time.perf_counter()
        if way == "cluster of 2":
            # Workers' logs below critical stay quiet: closing the cluster, a worker may log
            # a heartbeat to a scheduler already gone, which is no failure of the bench.
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                              dashboard_address=None, silence_logs=logging.CRITICAL) as cluster:
                began = time.perf_counter()  # the cluster's start-up is not the bench's
                records, _ = run_bench(tasks, settings, scheduler=cluster.scheduler_address)
                seconds[way] = time.perf_counter() - began
        else:
            records, _ = run_bench(tasks, settings, workers=int(way[0]))
            seconds[way] = time.perf_counter() - began
        results[way] = (same(records), same(records, timing=True))
    first = results["1 worker"]

    def differ(k: int) -> list[tuple]:
        return [b for r in results.values() for a, b in zip(r[k], first[k], strict=True)
                if a != b]

    return {"tasks": len(tasks), "runs": len(first[0]) + len(first[1]), "seconds": seconds,
            "speedup": {w: seconds["1 worker"] / s for w, s in seconds.items()},
            "others_differ": len(differ(0)),
            "others_differ_planners": sorted({d[1] for d in differ(0)}),
            "timing_dependent_differ": len(differ(1))}


def scene_costs() -> list[dict[str, object]]:
    """Time the map and the optimum as the polygons and the resolution grow."""
    rows = []
    for polygons, resolution in [(5, 512), (20, 512), (80, 512), (20, 256), (20, 1024),
                                 (20, 2048)]:
        scene = random_scene(1, polygons)
        maps, optima = [], []
        for _ in range(3):
            began = time.perf_counter()
            compute_cspace(scene, resolution)
            maps.append(1000 * (time.perf_counter() - began))
            optima.append(1000 * plan(scene, "optimal", resolution=resolution).planning_time)
        rows.append({"polygons": polygons, "resolution": resolution,
                     "map_ms": statistics.median(maps), "optimal_ms": statistics.median(optima)})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=200)
    args = parser.parse_args()
    suites = {}
    default, _ = load_suite("default")
    suites["default suite, default settings"] = spread(default, Settings())
    with tempfile.TemporaryDirectory() as folder:
        for k in range(args.tasks):
            write_scene(random_scene(k, 8), Path(folder) / f"random-{k}.json")
        tasks, _ = load_suite(folder)
    light = Settings(runs=1, simulated=False)
    suites[f"{args.tasks} random tasks, 1 seed, no simulated operators"] = spread(tasks, light)
    print(f"{'suite':>48} {'runs':>6} {'1 worker s':>11} {'2 workers s':>12} "
          f"{'cluster of 2 s':>15} {'PRM differ':>11} {'others differ':>14}")
    for name, row in suites.items():
        s, x = row["seconds"], row["speedup"]
        print(f"{name:>48} {row['runs']:>6} {s['1 worker']:>11.1f} "
              f"{s['2 workers']:>6.1f} ({x['2 workers']:.2f}x) "
              f"{s['cluster of 2']:>8.1f} ({x['cluster of 2']:.2f}x) "
              f"{row['timing_dependent_differ']:>11} {row['others_differ']:>5} "
              f"{', '.join(row['others_differ_planners'])}")
    costs = scene_costs()
    print(f"\n{'polygons':>9} {'cells':>10} {'map ms':>8} {'optimal ms':>11}")
    for row in costs:
        print(f"{row['polygons']:>9} {row['resolution']:>4} x {row['resolution']:<4} "
              f"{row['map_ms']:>8.1f} {row['optimal_ms']:>11.1f}")
    print(json.dumps({"benchmark": "scaling", "machine": platform.machine(), "suites": suites,
                      "scene_costs": costs}))


if __name__ == "__main__":
    main()
