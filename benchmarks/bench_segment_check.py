"""Benchmark: the certified segment check, one motion per call as OMPL's motion validator calls it.

For paper-fig3, the narrow passage and the cluttered scene it draws 400 random straight motions
(0.05 to 1.2 rad long, both ends free) and times `segment_is_free` on each, as it is and with
its first samples at the two ends only (how it started, the baseline), and a dense sampled check
(the exact point test every 0.002 rad) as the oracle. It prints microseconds per motion (median
of 3 passes), the speed-up over the baseline, the share of motions accepted, and how many
motions the certified check accepts that the dense check rejects (must be 0); the last line is
one JSON object with the same figures.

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
MOTIONS = 400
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


def time_per_motion_us(scene, starts: np.ndarray, ends: np.ndarray) -> tuple[float, np.ndarray]:
    passes, accepted = [], None
    for _ in range(3):
        began = time.perf_counter()
        accepted = np.array([segment_is_free(scene, a, b) for a, b in zip(starts, ends,
                                                                         strict=True)])
        passes.append(1e6 * (time.perf_counter() - began) / len(starts))
    return statistics.median(passes), accepted


def main() -> None:
    rows = []
    default_spacing = collision._FIRST_SPACING
    print(f"{'scene':>15} {'certified us':>13} {'ends only us':>13} {'speed-up':>9} "
          f"{'accepted':>9} {'false free':>11}")
    for name in SCENES:
        scene = load_scene(name)
        starts, ends = random_motions(scene, np.random.default_rng(0))
        collision._FIRST_SPACING = np.inf  # the baseline: start from the two ends
        baseline_us, baseline = time_per_motion_us(scene, starts, ends)
        collision._FIRST_SPACING = default_spacing
        us, accepted = time_per_motion_us(scene, starts, ends)
        dense = np.array([dense_free(scene, a, b) for a, b in zip(starts, ends, strict=True)])
        false_free = int((accepted & ~dense).sum()) + int((baseline & ~dense).sum())
        row = {"scene": name, "motions": len(starts), "certified_us": round(us, 1),
               "ends_only_us": round(baseline_us, 1), "speedup": round(baseline_us / us, 2),
               "accepted": round(float(accepted.mean()), 3),
               "same_answers": bool((accepted == baseline).all()), "false_free": false_free}
        rows.append(row)
        print(f"{name:>15} {us:>13.1f} {baseline_us:>13.1f} {row['speedup']:>8.2f}x "
              f"{row['accepted']:>9.0%} {false_free:>11}")
    print(json.dumps({"benchmark": "segment_check", "machine": platform.machine(),
                      "python": platform.python_version(),
                      "first_spacing_rad": default_spacing, "rows": rows}))


if __name__ == "__main__":
    main()
