"""Benchmark: the certified segment check, one motion per call as OMPL's motion validator calls it.

For paper-fig3, the narrow passage and the cluttered scene it draws 3,400 random straight
motions each (0.05 to 1.2 rad long, both ends free; 10,200 in all) and times
`segment_is_free` on each: compiled (`cspace_assist.core.kernels`, as it is) against the
baseline measured in the same run, the same certificate in numpy over shapely's clearances
(how it was before the compiled kernels). A dense sampled check (the exact point test every
0.002 rad) is the oracle. It prints microseconds per motion (median of 3 passes), the speed-up,
the share of motions accepted, how many answers differ between the two (must be 0), and how
many motions either accepts that the dense check rejects (must be 0); the last line is one
JSON object with the same figures.

Run: ``python benchmarks/bench_segment_check.py``
"""

from __future__ import annotations

import json
import platform
import statistics
import time

import numpy as np

from cspace_assist import load_scene
from cspace_assist.core import collision
from cspace_assist.core.collision import are_free, segment_is_free

SCENES = ("paper-fig3", "narrow-passage", "cluttered")
MOTIONS = 3400
DENSE_STEP = 0.002


def random_motions(scene, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Return ``MOTIONS`` motions as starts and ends, shape (MOTIONS, 2) each, ends free."""
    a = rng.uniform(-np.pi, np.pi, (20 * MOTIONS, 2))
    d = rng.normal(size=a.shape)
    d *= rng.uniform(0.05, 1.2, (len(a), 1)) / np.linalg.norm(d, axis=1, keepdims=True)
    keep = are_free(scene, a) & are_free(scene, a + d)
    return a[keep][:MOTIONS], (a + d)[keep][:MOTIONS]


def dense_free(scene, a: np.ndarray, b: np.ndarray) -> bool:
    n = int(np.ceil(np.abs(b - a).max() / DENSE_STEP)) + 1
    return bool(are_free(scene, a + np.linspace(0, 1, n)[:, None] * (b - a)).all())


def baseline_is_free(scene, a: np.ndarray, b: np.ndarray) -> bool:
    """Return the certificate of one motion in numpy over shapely's clearances."""
    return bool(collision._segments_are_free(scene, a[None], b[None],
                                             collision.shapely_link_clearances)[0])


def time_per_motion_us(check, scene, starts: np.ndarray, ends: np.ndarray,
                       passes: int = 3) -> tuple[float, np.ndarray]:
    times, accepted = [], None
    for _ in range(passes):
        began = time.perf_counter()
        accepted = np.array([check(scene, a, b) for a, b in zip(starts, ends, strict=True)])
        times.append(1e6 * (time.perf_counter() - began) / len(starts))
    return statistics.median(times), accepted


def main() -> None:
    rows = []
    print(f"{'scene':>15} {'motions':>8} {'compiled us':>12} {'baseline us':>12} "
          f"{'speed-up':>9} {'accepted':>9} {'differ':>7} {'false free':>11}")
    for name in SCENES:
        scene = load_scene(name)
        starts, ends = random_motions(scene, np.random.default_rng(0))
        segment_is_free(scene, starts[0], ends[0])  # compiled (or loaded) before timing
        baseline_us, baseline = time_per_motion_us(baseline_is_free, scene, starts, ends, 1)
        us, accepted = time_per_motion_us(segment_is_free, scene, starts, ends)
        dense = np.array([dense_free(scene, a, b) for a, b in zip(starts, ends, strict=True)])
        false_free = int((accepted & ~dense).sum()) + int((baseline & ~dense).sum())
        differ = int((accepted != baseline).sum())
        row = {"scene": name, "motions": len(starts), "compiled_us": round(us, 1),
               "baseline_us": round(baseline_us, 1), "speedup": round(baseline_us / us, 1),
               "accepted": round(float(accepted.mean()), 3), "differ": differ,
               "false_free": false_free}
        rows.append(row)
        print(f"{name:>15} {len(starts):>8} {us:>12.1f} {baseline_us:>12.1f} "
              f"{row['speedup']:>8.1f}x {row['accepted']:>9.0%} {differ:>7} {false_free:>11}")
    total = sum(r["motions"] for r in rows)
    print(f"\n{total} motions: {sum(r['differ'] for r in rows)} answers differ, "
          f"{sum(r['false_free'] for r in rows)} accepted that the dense check rejects")
    print(json.dumps({"benchmark": "segment_check", "machine": platform.machine(),
                      "python": platform.python_version(),
                      "first_spacing_rad": collision._FIRST_SPACING, "rows": rows}))


if __name__ == "__main__":
    main()
