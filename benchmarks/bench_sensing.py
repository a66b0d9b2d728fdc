"""Benchmark: incomplete information, the cost of sensing and of the sensor-based planners.

1. A session drives the arm along the optimal path of ``cluttered`` at 512 x 512 with proximity
   sensing (R = 0.1), one update of at most 0.02 rad at a time, and reads what is known after
   each (`OperatorSession.known`: one sensing update). It prints the median and 95th
   percentile of the sensing update against the update itself (the certified move), measured
   in the same run. Target: at most 5 ms median per sensing update.
2. Bug2 and replan at 512 on paper-fig3, narrow-passage and cluttered under tactile and
   proximity (R = 0.1) sensing: median planning time of 7 runs, with Bug1 (the sensor-based
   planner of the paper) timed in the same run as the baseline. Target: at most 100 ms each.

The drag step of the figure under proximity sensing is measured by ``bench_figure.py``.

Run: ``python benchmarks/bench_sensing.py``; the last line is one JSON object.
"""

from __future__ import annotations

import json
import platform
import time

import numpy as np

from cspace_assist import load_scene
from cspace_assist.core.scene import Information
from cspace_assist.core.torus import subdivide
from cspace_assist.operators.session import OperatorSession
from planners import plan

RESOLUTION = 512
PROXIMITY = Information("proximity", 0.1)
SCENES = ("paper-fig3", "narrow-passage", "cluttered")
MODELS = (Information("tactile"), PROXIMITY)
#: Runs of each planner per scene and model (the machine's noise is about 30% run to run).
RUNS = 7


def sensing_updates() -> dict[str, float]:
    """Time each update and each sensing update along the optimal path of cluttered."""
    scene = load_scene("cluttered").replace(information=PROXIMITY)
    way = plan(scene, "optimal", resolution=RESOLUTION).path
    session = OperatorSession(scene, step=0.02, resolution=RESOLUTION)
    known = session.known  # the first sensing, at the start
    moves, senses = [], []
    for waypoint in subdivide(way, 0.02)[1:]:
        began = time.perf_counter()
        session.request_config(waypoint)
        moved = time.perf_counter()
        known = session.known  # reading it senses the configuration taken
        senses.append(1000 * (time.perf_counter() - moved))
        moves.append(1000 * (moved - began))
    return {"updates": len(senses), "sense_median_ms": float(np.median(senses)),
            "sense_p95_ms": float(np.percentile(senses, 95)),
            "move_median_ms": float(np.median(moves)),
            "known_fraction": known.known_fraction, "reached": session.reached}


def planner_times() -> list[dict[str, object]]:
    """Time bug1, bug2 and replan, `RUNS` runs each, per scene and information model."""
    rows = []
    for name in SCENES:
        for model in MODELS:
            scene = load_scene(name).replace(information=model)
            row: dict[str, object] = {"scene": name, "information": model.label}
            for planner in ("bug1", "bug2", "replan"):
                runs = [plan(scene, planner, resolution=RESOLUTION, time_limit=10.0)
                        for _ in range(RUNS)]
                row[planner] = {
                    "median_ms": float(np.median([1000 * r.planning_time for r in runs])),
                    "status": runs[0].status, "valid": runs[0].valid,
                    "path_length": runs[0].path_length,
                    "known_fraction": runs[0].details["known_fraction"]}
            rows.append(row)
    return rows


def main() -> None:
    sensing = sensing_updates()
    print(f"sensing along the optimal path of cluttered at {RESOLUTION} x {RESOLUTION}, "
          f"proximity R = {PROXIMITY.range:g}: {sensing['updates']} updates")
    print(f"  sensing update: median {sensing['sense_median_ms']:.2f} ms, p95 "
          f"{sensing['sense_p95_ms']:.2f} ms; the move itself: median "
          f"{sensing['move_median_ms']:.2f} ms (ratio "
          f"{sensing['sense_median_ms'] / sensing['move_median_ms']:.2f}); known at the end "
          f"{100 * sensing['known_fraction']:.1f}%; target <= 5 ms: "
          f"{'met' if sensing['sense_median_ms'] <= 5 else 'MISSED'}")
    rows = planner_times()
    print(f"\n{'scene':>15} {'information':>15} {'planner':>8} {'median ms':>10} "
          f"{'x bug1':>7} {'status':>8} {'length':>8} {'known':>6}")
    for row in rows:
        for planner in ("bug1", "bug2", "replan"):
            r = row[planner]
            ratio = r["median_ms"] / row["bug1"]["median_ms"]
            print(f"{row['scene']:>15} {row['information']:>15} {planner:>8} "
                  f"{r['median_ms']:>10.1f} {ratio:>7.2f} {r['status']:>8} "
                  f"{r['path_length']:>8.3f} {100 * r['known_fraction']:>5.1f}%")
    worst = {p: max(row[p]["median_ms"] for row in rows) for p in ("bug2", "replan")}
    print("\ntarget bug2 and replan <= 100 ms: " + ", ".join(
        f"{p} worst {ms:.0f} ms ({'met' if ms <= 100 else 'MISSED'})" for p, ms in worst.items()))
    print(json.dumps({"benchmark": "sensing", "machine": platform.machine(),
                      "resolution": RESOLUTION, "sensing": sensing, "planners": rows},
                     default=float))


if __name__ == "__main__":
    main()
