"""The bench: operators against Bug1, OMPL's planners and the optimum, task by task.

A suite is a folder of scene files (or the name of a built-in suite); each scene, with its
start and target, is a task. For every task the bench runs the optimal reference once, Bug1
once (it is deterministic), each chosen OMPL planner ``runs`` times with seeds ``0..runs-1``,
the simulated operators (`cspace_assist.simulated`, always labelled "simulated") and the
operator recordings that were made on that task's scene. Every path is certified again; one
that fails counts as a failure and is shown as invalid.

A scene file of a suite that cannot be read is reported in one line (file and field) and left
out; the rest of the suite still runs.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import platform
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError, SceneError
from .fileio import atomic_write_bytes, atomic_write_text
from .path_io import PathRecord, path_metrics, read_path
from .scene import Scene, target_distance
from .scene_io import scene_from_json, scene_to_dict
from .torus import euclidean_length, path_length

__all__ = [
    "BUILTIN_SUITES",
    "Settings",
    "Task",
    "load_suite",
    "match_recordings",
    "method_summary",
    "run_bench",
    "run_task",
    "table1",
    "write_outputs",
]

_SUITES = resources.files("cspace_assist") / "suites"
BUILTIN_SUITES: tuple[str, ...] = ("default",)
SIMULATED = ("simulated-cspace", "simulated-wspace")


@dataclass(frozen=True)
class Task:
    """One task of a suite: a scene (with its start and target) and where it came from."""

    name: str
    scene: Scene
    source: str
    recordings: tuple[tuple[str, PathRecord], ...] = ()


@dataclass(frozen=True)
class Settings:
    """What the bench runs.

    OMPL planners, runs of each, their time limit (s) and how they check motions (see
    `planners.plan`), whether to run the simulated operators (and how many runs of each), and
    the map resolution of the optimum and of Bug1.
    """

    planners: tuple[str, ...] = ("rrt", "rrtconnect", "prm")
    runs: int = 5
    time_limit: float = 0.5
    motion_check: str = "certified"
    simulated: bool = True
    simulated_runs: int = 3
    resolution: int = 512


def load_suite(suite: str | os.PathLike[str]) -> tuple[list[Task], list[str]]:
    """Return the tasks of a built-in suite or a folder, and one line per unreadable file.

    Raises
    ------
    InputError
        If ``suite`` is neither a built-in suite nor a folder, or holds no readable scene.
    """
    text = os.fspath(suite)
    if text in BUILTIN_SUITES:
        files = sorted((f.name, f.read_text(encoding="utf-8")) for f in
                       (_SUITES / text).iterdir() if f.name.endswith(".json"))
        label, problems = f"{text} (built-in)", []
    elif Path(text).is_dir():
        files, problems = [], []
        for f in sorted(Path(text).glob("*.json")):
            try:
                files.append((str(f), f.read_text(encoding="utf-8")))
            except (OSError, UnicodeDecodeError) as exc:
                problems.append(f"{f}: file: cannot be read: {getattr(exc, 'strerror', exc)}")
        label = text
    else:
        raise InputError(f"{text}: no such suite folder or built-in suite "
                         f"(built-in: {', '.join(BUILTIN_SUITES)})")
    tasks = []
    for name, body in files:
        try:
            scene = scene_from_json(body, name)
        except SceneError as exc:
            problems.extend(exc.lines())
            continue
        tasks.append(Task(scene.name, scene, name))
    if not tasks:
        raise InputError(f"{label}: no readable scene file in the suite")
    return tasks, problems


def match_recordings(tasks: list[Task],
                     files: list[str | os.PathLike[str]]) -> list[Task]:
    """Attach each operator recording to the task whose scene it embeds.

    A recording of a scene that is in no task adds that scene as a new task. Raises the
    `PathFormatError` of a file that cannot be read.
    """
    tasks = list(tasks)
    keys = [json.dumps(scene_to_dict(t.scene), sort_keys=True) for t in tasks]
    for file in files:
        record = read_path(file)
        key = json.dumps(scene_to_dict(record.scene), sort_keys=True)
        if key in keys:
            i = keys.index(key)
        else:
            tasks.append(Task(record.scene.name, record.scene, os.fspath(file)))
            keys.append(key)
            i = len(tasks) - 1
        task = tasks[i]
        tasks[i] = dataclasses.replace(
            task, recordings=(*task.recordings, (os.fspath(file), record)))
    return tasks


def _record(task: Task, method: str, kind: str, *, seed: int | None, status: str, valid: bool,
            path: np.ndarray | None, time_s: float, checks: int | None = None,
            refused: int | None = None) -> dict[str, Any]:
    has_path = path is not None and len(path) > 1
    return {
        "task": task.name, "method": method, "kind": kind, "seed": seed, "status": status,
        "valid": bool(valid), "success": bool(valid and status == "solved"),
        "path_length": path_length(path) if has_path else math.nan,
        "euclidean_length": euclidean_length(path) if has_path else math.nan,
        "time_s": float(time_s), "validity_checks": checks, "refused_moves": refused,
    }


def run_task(task: Task, settings: Settings) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run every method on one task.

    Returns
    -------
    records : list of dict
        One per run: task, method, kind ("reference", "planner", "simulated", "operator"),
        seed, status, valid, success, path_length and euclidean_length (radians),
        ratio_to_optimum, time_s (planning time, or the operator's elapsed time),
        validity_checks, refused_moves.
    paths : dict
        A path (N, 2) per method, for the pictures: its first success.
    """
    from planners import plan

    from .simulated import cspace_operator, wspace_operator

    scene, records, paths = task.scene, [], {}

    def keep(method: str, record: dict[str, Any], path: np.ndarray | None) -> None:
        records.append(record)
        if record["success"] and method not in paths:
            paths[method] = path

    runs = [("optimal", "reference", None), ("bug1", "planner", None)]
    runs += [(name, "planner", seed) for name in settings.planners
             for seed in range(settings.runs)]
    for name, kind, seed in runs:
        result = plan(scene, name, seed=seed or 0, time_limit=settings.time_limit,
                      resolution=settings.resolution, motion_check=settings.motion_check)
        keep(name, _record(task, name, kind, seed=seed, status=result.status,
                           valid=result.valid, path=result.path, time_s=result.planning_time,
                           checks=result.validity_checks), result.path)
    if settings.simulated:
        for name, operator in zip(SIMULATED, (cspace_operator, wspace_operator), strict=True):
            for seed in range(settings.simulated_runs):
                session = operator(scene, seed)
                t, theta = session.samples
                valid = path_metrics(scene, t, theta)["valid"]
                status = "solved" if session.reached else "failed"
                keep(name, _record(task, name, "simulated", seed=seed, status=status,
                                   valid=valid, path=theta, time_s=t[-1],
                                   refused=session.moves_refused), theta)
    for file, rec in task.recordings:
        metrics = path_metrics(scene, rec.t, rec.theta)
        reached = target_distance(scene, rec.theta[-1]) < 0.05
        name = f"operator:{Path(file).name}"
        keep(name, _record(task, name, "operator", seed=None,
                           status="solved" if reached else "failed", valid=metrics["valid"],
                           path=rec.theta, time_s=metrics["duration_s"],
                           refused=rec.metrics.get("moves_refused")), rec.theta)
    optimum = next((r["path_length"] for r in records if r["method"] == "optimal"
                    and r["success"]), math.nan)
    for r in records:
        r["ratio_to_optimum"] = r["path_length"] / optimum if r["success"] else math.nan
    return records, paths


def _run_one(task: Task, settings: Settings) -> tuple[str, list[dict[str, Any]], dict]:
    records, paths = run_task(task, settings)
    return task.name, records, paths


def run_bench(tasks: list[Task], settings: Settings, *, workers: int = 1,
              progress: Callable[[str], None] | None = None
              ) -> tuple[list[dict[str, Any]], dict[str, dict[str, np.ndarray]]]:
    """Run every task, in ``workers`` processes; call ``progress(task name)`` as each ends.

    Returns the records of all tasks, in the tasks' order, and the paths per task and method.
    """
    results: dict[str, tuple[list, dict]] = {}
    if workers <= 1:
        for task in tasks:
            name, records, paths = _run_one(task, settings)
            results[name] = (records, paths)
            if progress:
                progress(name)
    else:
        import multiprocessing

        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = [pool.submit(_run_one, task, settings) for task in tasks]
            for future in as_completed(futures):
                name, records, paths = future.result()
                results[name] = (records, paths)
                if progress:
                    progress(name)
    records = [r for task in tasks for r in results[task.name][0]]
    return records, {task.name: results[task.name][1] for task in tasks}


def method_summary(records: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per method: runs, success rate and the median over tasks of its median ratio."""
    out: dict[str, dict[str, float]] = {}
    for method in dict.fromkeys(r["method"] for r in records):
        mine = [r for r in records if r["method"] == method]
        per_task = []
        for task in dict.fromkeys(r["task"] for r in mine):
            ratios = [r["ratio_to_optimum"] for r in mine if r["task"] == task and r["success"]]
            if ratios:
                per_task.append(float(np.median(ratios)))
        out[method] = {"runs": len(mine),
                       "success_rate": sum(r["success"] for r in mine) / len(mine),
                       "median_ratio": float(np.median(per_task)) if per_task else math.nan}
    return out


def table1(records: list[dict[str, Any]], method: str) -> dict[str, dict[str, float]]:
    """Return the paper's Table 1 for one method.

    Mean, minimum, maximum and standard deviation of path length (rad) and time (s) over the
    method's successful runs.
    """
    mine = [r for r in records if r["method"] == method and r["success"]]
    out = {}
    for field in ("path_length", "time_s"):
        values = np.array([r[field] for r in mine], dtype=float)
        out[field] = ({"mean": float(values.mean()), "min": float(values.min()),
                       "max": float(values.max()), "std": float(values.std(ddof=1))
                       if len(values) > 1 else 0.0} if len(values) else {})
    return out


# -- outputs ------------------------------------------------------------------------------------

def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("cspace-assist", "ompl", "numpy", "shapely", "scipy", "matplotlib"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "unknown"
    return out


def _ompl_log(task: Task, records: list[dict[str, Any]], settings: Settings,
              total_s: float) -> str:
    """One experiment in the log grammar of OMPL's Benchmark, every method as a planner."""
    from . import __version__

    lines = [f"cspace-assist version {__version__}",
             f"Experiment {task.name.replace(' ', '_')}",
             "0 experiment properties",
             f"Running on {socket.gethostname().split()[0] or 'localhost'}",
             f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S')}",
             "<<<|", f"scene {task.source}", "|>>>",
             "<<<|", platform.processor() or platform.machine(), "|>>>",
             "0 is the random seed",
             f"{settings.time_limit} seconds per run",
             "0 MB per run",
             f"{settings.runs} runs per planner",
             f"{total_s:.3f} seconds spent to collect the data",
             "0 enum types"]
    methods = list(dict.fromkeys(r["method"] for r in records))
    lines.append(f"{len(methods)} planners")
    props = [("time", "REAL", "time_s"), ("solved", "BOOLEAN", "success"),
             ("valid", "BOOLEAN", "valid"), ("path length", "REAL", "path_length"),
             ("euclidean length", "REAL", "euclidean_length"),
             ("ratio to optimum", "REAL", "ratio_to_optimum"),
             ("validity checks", "INTEGER", "validity_checks"),
             ("refused moves", "INTEGER", "refused_moves"), ("seed", "INTEGER", "seed")]

    def value(v: Any) -> str:
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return "nan"
        return str(int(v)) if isinstance(v, bool) else repr(v)

    for method in methods:
        mine = [r for r in records if r["method"] == method]
        kind = mine[0]["kind"]
        lines += [method.replace(" ", "_"), "1 common properties", f"kind = {kind}",
                  f"{len(props)} properties for each run"]
        lines += [f"{name} {kind_}" for name, kind_, _ in props]
        lines.append(f"{len(mine)} runs")
        lines += ["; ".join(value(r[key]) for _, _, key in props) + "; " for r in mine]
        lines.append(".")
    return "\n".join(lines) + "\n"


def _csv(records: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(records[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(records)
    return buf.getvalue()


def write_outputs(out: str | os.PathLike[str], tasks: list[Task], records: list[dict[str, Any]],
                  paths: dict[str, dict[str, np.ndarray]], settings: Settings,
                  total_s: float) -> list[Path]:
    """Write results.csv, results.json, OMPL logs and their SQLite database, and pictures."""
    from .cspace_map import compute_cspace
    from .plotting import cspace_figure, plot_path

    root = Path(out)
    (root / "ompl").mkdir(parents=True, exist_ok=True)
    (root / "pictures").mkdir(parents=True, exist_ok=True)
    written = [atomic_write_text(root / "results.csv", _csv(records))]
    document = {"settings": dataclasses.asdict(settings), "versions": _versions(),
                "tasks": [{"name": t.name, "source": t.source,
                           "recordings": [f for f, _ in t.recordings]} for t in tasks],
                "summary": method_summary(records), "records": records}
    written.append(atomic_write_text(root / "results.json",
                                     json.dumps(document, indent=1, default=str) + "\n"))
    logs = []
    for task in tasks:
        mine = [r for r in records if r["task"] == task.name]
        logs.append(atomic_write_text(root / "ompl" / f"{task.name}.log",
                                      _ompl_log(task, mine, settings, total_s)))
    database = root / "benchmark.db"
    database.unlink(missing_ok=True)
    made = subprocess.run([sys.executable, "-m", "ompl.ompl_benchmark_statistics", "-d",
                           str(database), *map(str, logs)], capture_output=True, text=True)
    if made.returncode != 0:
        last = (made.stderr.strip().splitlines() or ["no message"])[-1]
        raise OSError(f"ompl_benchmark_statistics could not read the logs: {last}")
    written += [*logs, database]
    colours = ["#7b3294", "#008837", "#e66101", "#5e3c99", "#0571b0", "#ca0020", "#404040"]
    for task in tasks:
        fig = cspace_figure(compute_cspace(task.scene, settings.resolution))
        ax_w, ax_c = fig.axes
        for i, (method, path) in enumerate(paths.get(task.name, {}).items()):
            plot_path(task.scene, path, ax_w, ax_c, colour=colours[i % len(colours)],
                      label=method)
        ax_c.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, borderaxespad=0)
        written.append(_save(fig, root / "pictures" / f"{task.name}.png"))
    written.append(_save(_ratio_chart(records), root / "pictures" / "ratio-to-optimum.png"))
    return written


def _save(fig: Any, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return atomic_write_bytes(path, buf.getvalue())


def _ratio_chart(records: list[dict[str, Any]]) -> Any:
    from matplotlib.figure import Figure

    methods = [m for m in dict.fromkeys(r["method"] for r in records) if m != "optimal"]
    data = [[r["ratio_to_optimum"] for r in records if r["method"] == m and r["success"]]
            for m in methods]
    fig = Figure(figsize=(max(6, 1.1 * len(methods)), 4.5), layout="constrained")
    ax = fig.subplots()
    shown = [(m, d) for m, d in zip(methods, data, strict=True) if d]
    if shown:
        ax.boxplot([d for _, d in shown], tick_labels=[m for m, _ in shown])
    ax.axhline(1.0, color="#1a9641", ls="--", lw=1, label="optimum")
    ax.set_ylabel("path length / optimum (paper's metric)")
    ax.set_title("Ratio to the optimum, every successful run of every task")
    ax.tick_params(axis="x", labelrotation=30)
    ax.legend()
    return fig

