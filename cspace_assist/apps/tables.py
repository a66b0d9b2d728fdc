"""The printed tables of results: the bench's and a study report's (rich tables).

The CLI prints them; the figures in them are the bench's records (`cspace_assist.apps.bench`)
and the study report's (`cspace_assist.apps.study_report`), computed there. Every name or
label from a file passes `cspace_assist.core.text.printable` before it is shown.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from rich.table import Table

from ..core.cspace_map import DEFAULT_RESOLUTION
from ..core.text import number_word, printable
from .bench import SENSOR_BASED_TIME_LIMIT_S, Settings
from .bench_scoring import (
    NOT_APPLICABLE,
    SCORING,
    RunRecord,
    dynamic_comparison,
    higher_dimensional_comparison,
    higher_dimensional_tasks,
    method_summary,
    table1,
)
from .bench_suite import Task

__all__ = ["bench_tables", "comparison_table", "fmt", "fold", "results_table", "study_tables"]

#: The fields of the results table given as medians over successful runs, with their decimals.
MEDIANS = (("path_length", 3), ("ratio_to_lower_bound", 2), ("euclidean_length", 3),
           ("planning_time_s", 3), ("duration_s", 1), ("validity_checks", 0),
           ("refused_moves", 0))


def _median(values: list[float | None]) -> float:
    """Return the median of the finite values (NaN without one)."""
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.median(finite)) if finite else float("nan")


def fmt(value: float, digits: int = 3) -> str:
    """Return ``value`` with ``digits`` decimals, or a dash if it is not finite."""
    return "-" if not np.isfinite(value) else f"{value:.{digits}f}"


def fold(table: Table, *names: str) -> None:
    """Wrap the named columns' long cells onto more lines instead of cutting them short."""
    for column in table.columns:
        if column.header in names:
            column.overflow = "fold"


def results_table(records: list[RunRecord], settings: Settings) -> Table:
    """Return the bench's table: per task and method, success and medians over successes."""
    n = settings.resolution
    finer = ", ".join(f"{cells}^{d} for {number_word(d)} links"
                      for d, cells in sorted(DEFAULT_RESOLUTION.items()) if d > 2)
    cells = f"{n} x {n} map" if n else f"{DEFAULT_RESOLUTION[2]} x {DEFAULT_RESOLUTION[2]} map " \
                                       f"({finer})"
    caption = (f"Sampling planners: seeds 0-{settings.runs - 1}, {settings.time_limit:g} s, "
               f"{settings.motion_check} motion checks; the optimum and the sensor-based "
               f"planners: {cells} (these up to {SENSOR_BASED_TIME_LIMIT_S:g} s). "
               f"{SCORING[0].upper()}"
               f"{SCORING[1:]}. Planning: the planner's time; motion: the operator's time. "
               "Checks: collision queries (the optimum reads its map instead).")
    table = Table("task", "sensing", "method", "success", "length (rad)", "ratio to bound",
                  "euclidean", "planning (s)", "motion (s)", "checks", "refused", "known",
                  title="Operators against algorithms (medians over successful runs)",
                  caption=caption)
    fold(table, "task", "sensing", "method")
    for task in dict.fromkeys(r.task_id for r in records):
        groups = dict.fromkeys((r.information, r.method) for r in records
                               if r.task_id == task)
        models = list(dict.fromkeys(("complete", *settings.information)))
        for information, method in sorted(groups, key=lambda g: models.index(g[0])
                                          if g[0] in models else len(models)):
            mine = [r for r in records if r.task_id == task and r.method == method
                    and r.information == information]
            label = method + (" (simulated)" if mine[0].kind == "simulated" else "")
            if mine[0].status == NOT_APPLICABLE:
                table.add_row(mine[0].task, information, label, mine[0].outcome.replace(
                    "not applicable", "n/a"), *["-"] * 8)
                continue
            good = [r for r in mine if r.success]
            invalid = sum(1 for r in mine if r.status == "solved" and not r.valid)
            undecided = sum(1 for r in mine if r.outcome == "undecided")
            notes = [f"{invalid} invalid"] * bool(invalid) + [f"{undecided} undecided"] * bool(
                undecided)
            success = f"{len(good)}/{len(mine)}" + (f" ({', '.join(notes)})" if notes else "")
            fractions = [r.known_fraction for r in mine if r.known_fraction is not None]
            table.add_row(mine[0].task, information, label, success,
                          *(fmt(_median([getattr(r, key) for r in good]), digits)
                            for key, digits in MEDIANS),
                          f"{np.median(fractions):.0%}" if fractions else "-")
        table.add_section()
    return table


def comparison_table(records: list[RunRecord], tasks: list[Task]) -> Table | None:
    """Return the paper's question over the tasks of three or more links, or None without one.

    Per method of `bench_scoring.COMPARED`: successful runs, the median over tasks of its
    median ratio to the lower bound and of its median length over the optimum's.
    """
    higher = higher_dimensional_tasks(tasks)
    rows = higher_dimensional_comparison(records, tasks)
    if not rows:
        return None
    table = Table("control", "method", "success", "median ratio to the lower bound",
                  "median length / optimum",
                  title="Does a 3-D C-space still help? (the paper's immediate problem)",
                  caption=f"Over the {len(higher)} task(s) of three or more links: "
                          + ", ".join(printable(t.label) for t in higher) + ".")
    fold(table, "control", "method")
    for method, row in rows.items():
        table.add_row(row["what"], method, f"{row['successes']}/{row['runs']}",
                      fmt(row["median_ratio"], 2), fmt(row["median_ratio_to_optimum"], 2))
    return table


def dynamic_table(records: list[RunRecord]) -> Table | None:
    """Return the runs among moving obstacles in time, or None without such a task.

    Per task and method (`bench_scoring.dynamic_comparison`): successes, struck runs, the
    median arrival time and its ratio to the earliest certified one, the median least
    clearance.
    """
    rows = dynamic_comparison(records)
    if not rows:
        return None
    table = Table("task", "method", "success", "struck", "arrival (s)", "arrival / optimum",
                  "least clearance", title="Among moving obstacles (certified in space and time)",
                  caption="Arrival: median over successful runs, seconds of the world; the "
                          "optimum: the earliest certified arrival on its map at the arm's top "
                          "speed (0.4 rad/s). Least clearance: median over runs of the least "
                          "measured along each (scene units). A struck run never succeeds.")
    fold(table, "task", "method")
    for task, methods in rows.items():
        for method, row in methods.items():
            label = method + (" (simulated)" if row["kind"] == "simulated" else "")
            table.add_row(printable(task), label, f"{row['successes']}/{row['runs']}",
                          str(row["struck"]), fmt(row["median_arrival_s"], 2),
                          fmt(row["median_arrival_to_optimum"], 2),
                          fmt(row["median_min_clearance"], 3))
        table.add_section()
    return table


def bench_tables(records: list[RunRecord], settings: Settings,
                 tasks: list[Task] | None = None) -> list[Table]:
    """Return the bench's tables: the results, the summary per method, Table 1 per operator.

    Over the ``tasks`` of three or more links, also the paper's question (`comparison_table`).
    """
    summary = Table("method", "runs", "success", "undecided", "median ratio to the lower bound",
                    "median known", title="Summary over all tasks, per information model "
                                          "[in brackets; none: complete]")
    fold(summary, "method")
    methods = method_summary(records)
    for method, row in methods.items():
        known = row["median_known_fraction"]
        summary.add_row(method, str(row["runs"]), f"{row['success_rate']:.0%}",
                        str(row["undecided"]), fmt(row["median_ratio"], 2),
                        f"{known:.0%}" if math.isfinite(known) else "-")
    tables = [results_table(records, settings), summary]
    operators = [m for m in methods if m.startswith(("simulated", "operator"))]
    if operators:
        stats = Table("operator", "variable", "mean", "minimum", "maximum", "std. dev.",
                      title="Descriptive statistics (the paper's Table 1), successful runs")
        for method in operators:
            for field, label in (("path_length", "path length"), ("duration_s", "time (s)")):
                row = table1(records, method)[field]
                if row:
                    stats.add_row(method, label, *(f"{row[k]:.2f}" for k in
                                                   ("mean", "min", "max", "std")))
        tables.append(stats)
    comparison = comparison_table(records, tasks or [])
    if comparison is not None:
        tables.append(comparison)
    dynamic = dynamic_table(records)
    if dynamic is not None:
        tables.append(dynamic)
    return tables


def study_tables(report: dict[str, Any]) -> list[Table]:
    """Return a study report's tables (`cspace_assist.apps.study_report.study_report`).

    Table 1 per condition, the trials (the paper's Table 2), the paired tests, the learning
    curve.
    """
    table = Table("condition", "trials", "success", "variable", "mean", "minimum", "maximum",
                  "std. dev.", title="The paper's Table 1, per condition: successful scored "
                                     "trials, over participants and tasks")
    for c, row in report["table1"].items():
        for field, label in (("path_length", "path length (rad)"), ("duration_s", "time (s)")):
            d = row[field]
            table.add_row(printable(c), str(row["trials"]), f"{row['success_rate']:.0%}", label,
                          *(f"{d[k]:.2f}" for k in ("mean", "min", "max", "std")) if d
                          else ["-"] * 4)
    trials = Table("participant", "condition", "task", "trial", "length (rad)",
                   "ratio to bound", "time (s)", "reached", title="Trials (the paper's Table 2)")
    for r in report["trials"]:
        trials.add_row(r["participant"], printable(r["condition"]), printable(r["task"]),
                       str(r["trial"]),
                       f"{r['path_length']:.2f}", fmt(r["ratio_to_lower_bound"], 2),
                       f"{r['duration_s']:.1f}", "yes" if r["reached"] else "no")
    paired = Table("conditions", "variable", "pairs", "median difference", "Wilcoxon W", "p",
                   "effect (rank-biserial)", title="Paired differences (first minus second)")
    for p in report["paired"]:
        paired.add_row(printable(" - ".join(p["conditions"])), p["variable"], str(p["pairs"]),
                       fmt(p["median_difference"], 2), fmt(p["statistic"], 1),
                       fmt(p["p"], 4), fmt(p["effect"], 2))
    curve = Table("condition", "median length of scored trial 1, 2, ...",
                  title="Learning curve")
    for c, points in report["learning"].items():
        curve.add_row(printable(c), ", ".join(f"{v:.2f}" if v == v else "-"  # NaN: failed
                                              for v in points.values())
                      if any(v == v for v in points.values()) else "no successful trial")
    return [table, trials, paired, curve]
