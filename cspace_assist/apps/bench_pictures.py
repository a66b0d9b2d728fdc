"""The bench's pictures: every method's path on each task, what each knew, the ratios.

Each method has one colour and line style in every picture of a bench (`method_colours`);
its legend entry says its successful runs ("RRT (3/5)"), also when it drew no path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.fileio import (
    atomic_write_bytes,
)
from ..core.scene import Information
from ..core.scene_io import parse_information
from ..core.text import plain, slug
from .bench_scoring import NOT_APPLICABLE, RunRecord, higher_dimensional_comparison
from .bench_suite import Task

__all__ = ["PATH_OFFSET_PT", "Drawn", "comparison_chart", "method_colours", "ratio_chart",
           "save_png", "success_counts", "write_pictures"]

#: Points between the paths of two methods in a bench picture (equal paths side by side).
PATH_OFFSET_PT = 0.8


@dataclass(frozen=True, eq=False)
class Drawn:
    """What the pictures show of one method on one task.

    Its first certified path (or None), and under incomplete information what its first run
    knew at the end (``state`` of a `cspace_assist.core.sensing.KnownMap`) and that run's path.
    """

    path: np.ndarray | None = None
    known: np.ndarray | None = None
    known_path: np.ndarray | None = None


def method_colours(methods: list[str]) -> dict[str, tuple[str, str]]:
    """Return a colour and a line style per method, the same in every picture of a bench.

    The colours avoid the start's green, the target's red and the obstacles' grey; after ten
    methods the colours repeat with another line style.
    """
    colours = ["#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf",
               "#393b79", "#e7ba52", "#637939"]
    styles = ["-", "--", "-.", ":"]
    return {m: (colours[i % len(colours)], styles[(i // len(colours)) % len(styles)])
            for i, m in enumerate(methods)}


def success_counts(records: list[RunRecord]) -> dict[str, tuple[int, int]]:
    """Return, per method label in order of appearance, its successful runs and its runs."""
    counts: dict[str, tuple[int, int]] = {}
    for r in records:
        if r.status == NOT_APPLICABLE:
            continue
        good, total = counts.get(r.label, (0, 0))
        counts[r.label] = (good + bool(r.success), total + 1)
    return counts


def save_png(fig: Any, path: Path) -> Path:
    """Write the figure as a PNG to ``path`` atomically; return the path."""
    from .plotting import png_bytes

    return atomic_write_bytes(path, png_bytes(fig, dpi=90))


def ratio_chart(records: list[RunRecord]) -> Any:
    """Return a box plot of the ratios to the lower bound of every successful run, by method."""
    from matplotlib.figure import Figure

    methods = list(dict.fromkeys(r.method for r in records))
    data = [[r.ratio_to_lower_bound for r in records if r.method == m
             and math.isfinite(r.ratio_to_lower_bound)] for m in methods]
    fig = Figure(figsize=(max(6, 1.1 * len(methods)), 4.5), layout="constrained")
    ax = fig.subplots()
    shown = [(m, d) for m, d in zip(methods, data, strict=True) if d]
    if shown:
        ax.boxplot([d for _, d in shown], tick_labels=[plain(m) for m, _ in shown])
    ax.axhline(1.0, color="#1a9641", ls="--", lw=1, label="lower bound: no path is shorter")
    ax.set_ylabel("path length / lower bound (paper's metric)")
    ax.set_title("Ratio to the certified lower bound, every successful run of every task")
    ax.tick_params(axis="x", labelrotation=30)
    ax.legend()
    return fig


def comparison_chart(records: list[RunRecord], tasks: list[Task]) -> Any | None:
    """Return the paper's question as bars, or None without a task of three or more links.

    Per method of `bench_scoring.COMPARED`: its share of successful runs (left) and its
    median path length over the optimum's (right), over the tasks of three or more links.
    """
    from matplotlib.figure import Figure

    rows = higher_dimensional_comparison(records, tasks)
    if not rows:
        return None
    fig = Figure(figsize=(10, 0.5 * len(rows) + 1.8), layout="constrained")
    left, right = fig.subplots(1, 2, sharey=True)
    labels = [plain(row["what"]) for row in rows.values()]
    y = np.arange(len(rows))[::-1]
    colours = ["#1f77b4" if m.startswith("simulated") else "#8c8c8c" for m in rows]
    shares = [100 * row["success_rate"] for row in rows.values()]
    left.barh(y, shares, color=colours)
    for k, share, row in zip(y, shares, rows.values(), strict=True):  # the count beside its bar
        inside = share > 80
        left.text(share - 2 if inside else share + 2, k, f"{row['successes']}/{row['runs']}",
                  va="center", ha="right" if inside else "left", fontsize=8,
                  color="white" if inside else "black")
    left.set_yticks(y, labels)
    left.set_xlim(0, 100)
    left.set_xlabel("successful runs (%)")
    ratios = [row["median_ratio_to_optimum"] for row in rows.values()]
    right.barh(y, [r if math.isfinite(r) else 0.0 for r in ratios], color=colours)
    right.axvline(1.0, color="#1a9641", ls="--", lw=1, label="the optimum")
    right.set_xlabel("median length / the optimum's (rad / rad)")
    right.legend(loc="lower right", fontsize=8)
    fig.suptitle("Does a 3-D C-space still help? Tasks of three or more links "
                 "(blue: simulated operators)")
    return fig


def write_pictures(folder: Path, tasks: list[Task], records: list[RunRecord],
                   drawn: dict[str, dict[str, Drawn]], information: tuple[str, ...],
                   resolution: int | None, stems: dict[str, str],
                   left_out: list[str] | None = None) -> list[Path]:
    """Write a bench's pictures into ``folder``; return the files.

    A picture that cannot be made (a C-space of five or six joints has no map to draw) is
    left out, a line saying so appended to ``left_out``: the results are never lost to it.

    Per task (``<stem>.png``, the stems by task key), W-space and C-space with every method's
    first certified path (among moving obstacles, `plotting.moving_cspace_figure` over the
    runs' time); per task and information model that is not complete, what each
    method knew at the end of its first run (``<stem>-known-<model>.png``); the ratios of all
    runs (``ratio-to-lower-bound.png``); over the tasks of three or more links, the paper's
    question (``higher-dimensional.png``, `comparison_chart`).
    """
    from ..core.cspace_map import MAX_MAP_JOINTS, compute_cspace
    from .plotting import (
        cspace_figure,
        figure_slices,
        known_figure,
        moving_cspace_figure,
        plot_path_on_figure,
    )

    folder.mkdir()
    written = []
    styles = method_colours(list(dict.fromkeys(r.label for r in records)))
    for task in tasks:
        scene = task.scene.replace(information=Information())
        if scene.arm.dof > MAX_MAP_JOINTS:
            if left_out is not None:
                left_out.append(f"{plain(task.label)}: no picture (a C-space of "
                                f"{scene.arm.dof} joints has no map; up to {MAX_MAP_JOINTS})")
            continue
        if scene.moving:  # the C-space of the runs' time: blocked throughout, and at times
            until = max([r.duration_s or 0.0 for r in records if r.task_id == task.key]
                        + [r.arrival_time_s or 0.0 for r in records if r.task_id == task.key]
                        + [1.0])
            fig = moving_cspace_figure(scene, until, title=task.label)
        else:
            fig = cspace_figure(compute_cspace(scene, resolution), title=task.label)
        shown = drawn.get(task.key, {})
        legend_ax = figure_slices(fig)[-1]
        runs = success_counts([r for r in records if r.task_id == task.key])
        for k, (method, (good, total)) in enumerate(runs.items()):
            colour, style = styles[method]
            label = f"{plain(method)} ({good}/{total})"
            what = shown.get(method)
            if what is not None and what.path is not None:  # shifted apart: equal paths show
                plot_path_on_figure(fig, scene, what.path, colour=colour, linestyle=style,
                                    label=label, offset=PATH_OFFSET_PT * (k - len(runs) / 2))
            else:  # no certified path: its entry stays, saying so
                legend_ax.plot([], [], style, color=colour, label=label)
        legend_ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7,
                         borderaxespad=0)
        written.append(save_png(fig, folder / f"{stems[task.key]}.png"))
        for label in information:
            model = parse_information(label).label
            knew = {m: w for m, w in shown.items() if w.known is not None
                    and m.endswith(f"[{model}]")}
            if knew:
                picture = f"{stems[task.key]}-known-{slug(model, 'known')}.png"
                written.append(save_png(known_figure(scene, knew, f"{task.label}: {model}"),
                                        folder / picture))
    written.append(save_png(ratio_chart(records), folder / "ratio-to-lower-bound.png"))
    comparison = comparison_chart(records, tasks)
    if comparison is not None:
        written.append(save_png(comparison, folder / "higher-dimensional.png"))
    return written
