"""Benchmark: the exact C-space map against a per-cell shapely baseline, in the same run.

For a 4-polygon and a 20-polygon random scene, with thin links and with thick ones (radius
0.05), and N = 256, 512, 1024, it times `compute_cspace` (median of several runs) and the
baseline: shapely's vectorised ``intersects`` (``dwithin`` for thick links) of all N*N arm
polylines against the prepared obstacles. It prints milliseconds, the speed-up, and the number
of cells where the two disagree; the last line is one JSON object with the same figures.

Three-link rows: the built-in ``three-link-demo`` and a 10-polygon three-link scene at 64^3
and 128^3, against the same shapely check at every cell centre (at 128^3 on a random tenth of
the cells, seeded).

Targets (2-core machine): 1024 x 1024 with 20 polygons in at most 15 ms, at least 1,500 times
faster than the baseline, 0 disagreements; thick links within 1.5 times the thin links' time;
128^3 with 10 polygons in at most 200 ms.

Run: ``python benchmarks/bench_cspace_map.py [--quick]``
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np
import shapely

from cspace_assist import Arm, Pose, Scene, compute_cspace, load_scene
from cspace_assist.core.collision import are_free
from cspace_assist.core.cspace_map import cell_centres
from cspace_assist.core.random_scene import random_scene

TARGET_MS = 15.0
TARGET_SPEEDUP = 1500.0
#: Thick links' map time, at most this many times the thin links'.
TARGET_THICK_RATIO = 1.5
TARGET_3D_MS = 200.0


def median_ms(fn, runs: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(runs):
        start = time.perf_counter()
        out = fn()
        times.append(1000 * (time.perf_counter() - start))
    return statistics.median(times), out


def baseline(scene, n: int) -> np.ndarray:
    c = cell_centres(n)
    qs = np.stack(np.meshgrid(c, c, indexing="ij"), axis=-1).reshape(-1, 2)
    return ~are_free(scene, qs).reshape(n, n)


def three_link_scenes() -> list[tuple[str, Scene]]:
    """Return the built-in three-link scene and a seeded one of 10 polygons within its reach."""
    demo = load_scene("three-link-demo")
    rng = np.random.default_rng(10)
    polygons = []
    while len(polygons) < 10:
        centre = rng.uniform(-2.0, 2.0, 2)
        if 0.5 < np.hypot(*centre) < 2.1:
            polygons.append(shapely.MultiPoint(centre + rng.normal(0, 0.1, (6, 2))).convex_hull)
    pose = Pose((0.0, 0.0, 0.0))
    return [("three-link-demo", demo),
            ("3-link 10-gon", Scene("ten", demo.arm, tuple(polygons), pose, pose))]


def three_link_rows(runs: int) -> list[dict]:
    rows = []
    for label, scene in three_link_scenes():
        compute_cspace(scene, 16)
        for n in (64, 128):
            map_ms, cmap = median_ms(lambda s=scene, n=n: compute_cspace(s, n), runs)
            c = cell_centres(n)
            cells = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3)
            if n > 64:  # a random tenth of the cells
                cells = cells[np.random.default_rng(n).random(len(cells)) < 0.1]
            began = time.perf_counter()
            expected = ~are_free(scene, c[cells])
            base_ms = 1000 * (time.perf_counter() - began)
            disagree = int((cmap.occupied[tuple(cells.T)] != expected).sum())
            per_cell = base_ms / len(cells) * n**3  # the baseline's time for every cell
            row = {"scene": label, "polygons": len(scene.obstacles), "resolution": n, "dof": 3,
                   "map_ms": round(map_ms, 2), "baseline_ms_all_cells": round(per_cell, 1),
                   "cells_checked": len(cells), "speedup": round(per_cell / map_ms, 1),
                   "disagreements": disagree}
            rows.append(row)
            print(f"{label:>15} {n:>4}^3 {map_ms:>8.2f} {per_cell:>11.1f} "
                  f"{row['speedup']:>8.0f}x {disagree:>9} ({len(cells)} cells checked)")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 256 and 512 only, fewer runs")
    args = parser.parse_args()
    sizes = (256, 512) if args.quick else (256, 512, 1024)
    map_runs, base_runs = (5, 1) if args.quick else (15, 3)

    rows = []
    print(f"{'scene':>12} {'radius':>6} {'N':>5} {'map ms':>8} {'shapely ms':>11} "
          f"{'speed-up':>9} {'disagree':>9}")
    for count in (4, 20):
        for radius in (0.0, 0.05):
            scene = random_scene(count, count, arm=Arm(1.0, 0.8, radius), size=(0.15, 0.4))
            compute_cspace(scene, 64)  # warm caches (prepared geometry, imports)
            for n in sizes:
                map_ms, cmap = median_ms(lambda s=scene, n=n: compute_cspace(s, n), map_runs)
                base_ms, expected = median_ms(lambda s=scene, n=n: baseline(s, n), base_runs)
                disagree = int((cmap.occupied != expected).sum())
                row = {"polygons": count, "link_radius": radius, "resolution": n,
                       "map_ms": round(map_ms, 3), "baseline_ms": round(base_ms, 1),
                       "speedup": round(base_ms / map_ms, 1), "disagreements": disagree,
                       "occupied_fraction": round(float(cmap.occupied.mean()), 4)}
                rows.append(row)
                print(f"{count:>9}-gon {radius:>6.2f} {n:>5} {map_ms:>8.2f} {base_ms:>11.1f} "
                      f"{row['speedup']:>8.0f}x {disagree:>9}")

    def pick(radius):
        return next(r for r in rows if r["polygons"] == 20 and r["link_radius"] == radius
                    and r["resolution"] == sizes[-1])

    thin, thick = pick(0.0), pick(0.05)
    print(f"\n{'three links':>15} {'N':>6} {'map ms':>8} {'shapely ms':>11} {'speed-up':>9} "
          f"{'disagree':>9}")
    rows3 = three_link_rows(map_runs)
    ten = next(r for r in rows3 if r["polygons"] == 10 and r["resolution"] == 128)
    verdict = {
        "thin_ms_ok": thin["map_ms"] <= TARGET_MS,
        "thin_speedup_ok": thin["speedup"] >= TARGET_SPEEDUP,
        "thick_ms_ok": thick["map_ms"] <= TARGET_THICK_RATIO * thin["map_ms"],
        "three_link_ms_ok": ten["map_ms"] <= TARGET_3D_MS,
        "no_disagreements": all(r["disagreements"] == 0 for r in rows + rows3),
    }
    print(f"\n20 polygons at {sizes[-1]}: thin {thin['map_ms']:.2f} ms "
          f"(target <= {TARGET_MS:g}), {thin['speedup']:.0f}x (target >= {TARGET_SPEEDUP:g}); "
          f"thick {thick['map_ms']:.2f} ms, {thick['map_ms'] / thin['map_ms']:.2f} times thin "
          f"(target <= {TARGET_THICK_RATIO:g}); "
          f"10 polygons at 128^3: {ten['map_ms']:.1f} ms (target <= {TARGET_3D_MS:g}); "
          f"disagreements {sum(r['disagreements'] for r in rows + rows3)}")
    print(json.dumps({"benchmark": "cspace_map", "machine": platform.machine(),
                      "python": platform.python_version(), "rows": rows, "three_link": rows3,
                      "targets": verdict}))


if __name__ == "__main__":
    main()
