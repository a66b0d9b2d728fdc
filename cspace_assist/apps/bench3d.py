"""The bench of the 3-D scenes: ``cspace-assist bench --suite 3d``.

On every built-in 3-D scene (`cspace_assist.core.scene3d.builtin_scene3d_names`) it runs the
optimum on the map, OMPL's planners over the steered joints (`planners.plan3d`, seeds 0 to
K-1) and the simulated operators of a 3-D scene (`cspace_assist.operators.simulated3d`: the
C-space operator and the Cartesian jogger, seeds 0 to K-1, on a simulated clock), certifies
every path, and tabulates each method per scene: how often it succeeded (a certified path
that reaches the target's configuration), the median path length in the paper's metric, the
median time (planning time for a planner, the task's time for an operator) and the refused
moves. ``results.json`` and ``results.csv`` hold every run.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
from rich.table import Table

from ..core.collision3d import Collider
from ..core.fileio import atomic_write_text, replace_folder
from ..core.scene3d import Scene3D, builtin_scene3d_names, read_scene3d

__all__ = ["FIELDS_3D", "bench3d_table", "run_bench3d", "write_bench3d"]

#: The columns of results.csv, the keys of each run's record.
FIELDS_3D = ("scene", "method", "kind", "seed", "succeeded", "path_length", "time_s",
             "refused", "valid")


def run_bench3d(planners: tuple[str, ...], runs: int, time_limit: float, simulated: bool,
                max_time: float = 60.0, progress: Any = None,
                scenes: list[Scene3D] | None = None) -> list[dict[str, Any]]:
    """Run every method on every 3-D scene; return one record a run (keys `FIELDS_3D`).

    ``planners``: OMPL's, besides the optimum (which runs once: it is deterministic);
    ``runs``: seeds 0 to K-1 of each sampling planner and each simulated operator;
    ``max_time``: seconds of a simulated operator's task; ``progress(name)`` after each scene.
    """
    from planners.plan3d import PLANNERS_3D, plan3d

    from ..operators.simulated3d import OPERATORS_3D

    records = []
    for scene in scenes if scenes is not None else [read_scene3d(n) for n in
                                                     builtin_scene3d_names()]:
        collider = Collider(scene)
        methods = [("optimal", 0)] + [(p, seed) for p in planners if p in PLANNERS_3D
                                      and p != "optimal" for seed in range(runs)]
        for method, seed in methods:
            result = plan3d(scene, method, seed=seed, time_limit=time_limit,
                            collider=collider)
            records.append(_record(scene, method, "planner", seed, result.succeeded,
                                   result.path_length, result.planning_time, 0, result.valid))
        for name, operator in OPERATORS_3D.items() if simulated else ():
            for seed in range(runs):
                session = operator(scene, seed, max_time=max_time).session
                valid = collider.path_is_free(session.samples[1])
                records.append(_record(scene, name, "simulated", seed,
                                       session.reached and valid, session.path_length,
                                       session.elapsed, session.moves_refused, valid))
        if progress is not None:
            progress(scene.name)
    return records


def _record(scene: Scene3D, method: str, kind: str, seed: int, succeeded: bool, length: float,
            seconds: float, refused: int, valid: bool) -> dict[str, Any]:
    return {"scene": scene.name, "method": method, "kind": kind, "seed": seed,
            "succeeded": bool(succeeded), "path_length": float(length),
            "time_s": float(seconds), "refused": int(refused), "valid": bool(valid)}


def bench3d_table(records: list[dict[str, Any]]) -> Table:
    """Return the table of the runs: per scene and method, successes and medians."""
    table = Table("scene", "method", "succeeded", "length (rad, median)", "time (s, median)",
                  "refused (median)", title="3-D scenes: planners and simulated operators "
                                            "(lengths of the successful runs)",
                  highlight=False)
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["scene"], r["method"]), []).append(r)
    for (scene, method), runs in groups.items():
        good = [r for r in runs if r["succeeded"]]
        length = f"{np.median([r['path_length'] for r in good]):.3f}" if good else "-"
        table.add_row(scene, method, f"{len(good)}/{len(runs)}", length,
                      f"{np.median([r['time_s'] for r in runs]):.2f}",
                      f"{np.median([r['refused'] for r in runs]):.0f}")
    return table


def write_bench3d(out: str | os.PathLike[str], records: list[dict[str, Any]]) -> list[Path]:
    """Write results.json and results.csv into the folder ``out``, as a whole (atomically)."""

    def write_set(folder: Path) -> list[Path]:
        atomic_write_text(folder / "results.json", json.dumps(
            {"suite": "3d", "runs": records}, indent=1) + "\n")
        text = io.StringIO()
        writer = csv.DictWriter(text, FIELDS_3D, lineterminator="\n")
        writer.writeheader()
        writer.writerows(records)
        atomic_write_text(folder / "results.csv", text.getvalue())
        return [folder / "results.json", folder / "results.csv"]

    return replace_folder(out, write_set)
