"""The bench: operators against Bug1, OMPL's planners and the optimum, task by task.

A suite is a folder of scene files (or the name of a built-in suite); each scene, with its
start and target, is a task. For every task the bench runs the optimal reference once, Bug1
once (it is deterministic), each chosen OMPL planner ``runs`` times with seeds ``0..runs-1``,
the simulated operators (`cspace_assist.operators.simulated`, always labelled "simulated") and the
operator recordings that were made on that task's scene. Every path is certified again; one
that fails counts as a failure and is shown as invalid.

A task is its scene's content, not its name: two different scenes that share a name (a
recording of an edited scene, two random scenes made with other settings) are two tasks with
distinct labels, and files are named from a slug of the label and a hash of the content, never
from the raw name.

Scoring: on a task that has a path, a run succeeds when it reaches the target on a certified
path. On a task with no path (the reference proves it on its map and no method found a
certified path), a run succeeds when it proves that there is none (status ``no_path``); a run
that only timed out or gave up is "undecided".

A scene file of a suite that cannot be read is reported in one line (file and field) and left
out; the rest of the suite still runs. An operator recording that cannot be read stops the
bench before any computing; one that is not a run of its task (fewer than two samples, or a
first sample away from the task's start) is reported and left out.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import platform
import re
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import InputError, SceneError
from ..core.fileio import (
    InputFileError,
    atomic_write_bytes,
    atomic_write_text,
    csv_text,
    parent_problem,
    read_input_text,
    replace_folder,
)
from ..core.path_io import PathRecord, path_metrics, read_path, run_problem
from ..core.processes import end_with_parent
from ..core.scene import Information, Scene, is_reached
from ..core.scene_io import parse_information, scene_from_json, scene_key
from ..core.statistics import describe
from ..core.text import printable
from ..core.torus import euclidean_length, path_length

__all__ = [
    "ALWAYS",
    "BUILTIN_SUITES",
    "Drawn",
    "MAX_INFORMATION_MODELS",
    "MAX_SUITE_FILES",
    "NOT_APPLICABLE",
    "REFERENCE",
    "SCORING",
    "Settings",
    "Task",
    "file_stem",
    "load_suite",
    "match_recordings",
    "method_colours",
    "method_label",
    "method_summary",
    "out_folder_problem",
    "run_bench",
    "run_on_cluster",
    "run_task",
    "scene_difference",
    "table1",
    "write_outputs",
]

_SUITES = resources.files("cspace_assist") / "suites"
BUILTIN_SUITES: tuple[str, ...] = ("default",)
#: The method every ratio is taken against, and the planners every bench runs besides those
#: asked for (all read from the planner registry, `planners.PLANNERS`).
REFERENCE = "optimal"
ALWAYS = ("bug1",)
#: The status of a method that cannot run on a task's arm: shown, never counted as a failure.
NOT_APPLICABLE = "not_applicable"
#: The time limit of the sensor-based planners, which are not anytime planners: seconds (or
#: the bench's time limit, if longer).
SENSOR_BASED_TIME_LIMIT_S = 10.0
#: Most scene files read from a suite folder.
MAX_SUITE_FILES = 1000
#: Most information models one bench runs under (each runs every sensor-based planner and
#: the C-space simulated operator on every task again).
MAX_INFORMATION_MODELS = 16
#: How a run is scored, as the table's caption says it.
SCORING = ("success: the target reached on a certified path; on a task with no path, a proof "
           "that there is none (a timeout there is undecided). Ratio: the path's length over a "
           "certified lower bound on every path of the task (never below 1; the optimum's is "
           "the bracket of the reference)")
#: The file in a results folder that marks it as the bench's own, so a later run may replace it.
_MARKER = "results.json"


def file_stem(label: str, key: str) -> str:
    """Return a safe file name stem for a task: a slug of its label and its key.

    Only ASCII letters, digits, ``.``, ``_`` and ``-`` remain, so no label can name a path
    outside the results folder; the key keeps two tasks with similar labels apart.
    """
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", label).strip("-.")[:40] or "task"
    return f"{slug}-{key[:8]}"


@dataclass(frozen=True)
class Task:
    """One task of a suite: a scene (with its start and target) and where it came from.

    ``name`` is the scene's name; ``label`` tells tasks of one name apart (see `load_suite`);
    ``key`` is `scene_key` of the scene.
    """

    name: str
    scene: Scene
    source: str
    recordings: tuple[tuple[str, PathRecord], ...] = ()
    label: str = ""
    key: str = ""

    @classmethod
    def of(cls, scene: Scene, source: str) -> Task:
        """Return the task of a scene read from ``source``."""
        return cls(scene.name, scene, source, label=scene.name, key=scene_key(scene))


def _distinct_labels(tasks: list[Task]) -> list[Task]:
    """Label tasks that share a name but not a scene apart, saying what differs.

    The first task of a name keeps it; a later one is ``name (edited: <what differs from the
    first>; #key)``, e.g. ``paper-fig3 (edited: 5 obstacles, not 4; #1a2b3c)``.
    """
    first: dict[str, Task] = {}
    out = []
    for task in tasks:
        original = first.setdefault(task.name, task)
        label = task.name if original.key == task.key else (
            f"{task.name} (edited: {scene_difference(original.scene, task.scene)}; "
            f"#{task.key[:6]})")
        out.append(dataclasses.replace(task, label=label))
    return out


def scene_difference(first: Scene, other: Scene) -> str:
    """Return in a few words how ``other`` differs from ``first`` (scenes of one name).

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> fig3 = load_scene("paper-fig3")
    >>> scene_difference(fig3, fig3.replace(obstacles=fig3.obstacles[:3]))
    '3 obstacles, not 4'
    """
    parts = []
    if first.arm != other.arm:
        parts.append("another arm")
    a, b = len(first.obstacles), len(other.obstacles)
    changed = 0 if a != b else sum(not x.equals_exact(y, 0.0) for x, y in zip(
        first.obstacles, other.obstacles, strict=True))
    if a != b:
        parts.append(f"{b} obstacle{'s' if b != 1 else ''}, not {a}")
    elif changed:
        parts.append(f"{changed} obstacle{'s' if changed != 1 else ''} changed")
    for name in ("start", "target"):
        if getattr(first, name) != getattr(other, name):
            parts.append(f"another {name}")
    return ", ".join(parts) or "the same content, written otherwise"


@dataclass(frozen=True)
class Settings:
    """What the bench runs.

    Planners besides the reference and Bug1 (any names of `planners.PLANNERS`), runs of each
    seeded one, their time limit (s; the sensor-based planners get at least
    `SENSOR_BASED_TIME_LIMIT_S`) and how OMPL checks motions (see `planners.plan`),
    whether to run the simulated operators (and how many runs of each), the map resolution
    of the optimum and of Bug1 (None: 512 for two links, 64 for three), and the information
    models (`Information.label`: ``complete``, ``tactile``, ``proximity:R``).

    Under each information model run the sensor-based planners (Bug1, and Bug2 and replan
    when asked for or when a model is not complete) and the C-space simulated operator (with
    incomplete information, `cspace_assist.operators.simulated.sensing_operator`). The
    reference, the sampling planners and the W-space simulated operator, which do not depend on
    what is sensed, run once, as ``complete``; a recording, under its scene's model.
    """

    planners: tuple[str, ...] = ("rrt", "rrtconnect", "prm")
    runs: int = 5
    time_limit: float = 0.5
    motion_check: str = "certified"
    simulated: bool = True
    simulated_runs: int = 3
    resolution: int | None = None
    information: tuple[str, ...] = ("complete",)


@dataclass(frozen=True, eq=False)
class Drawn:
    """What the pictures show of one method on one task.

    Its first certified path (or None), and under incomplete information what its first run
    knew at the end (``state`` of a `cspace_assist.core.sensing.KnownMap`) and that run's path.
    """

    path: np.ndarray | None = None
    known: np.ndarray | None = None
    known_path: np.ndarray | None = None


def method_label(method: str, information: str) -> str:
    """Return how tables and pictures name a method under an information model."""
    return method if information == "complete" else f"{method} [{information}]"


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
        found = sorted(Path(text).glob("*.json"))
        if len(found) > MAX_SUITE_FILES:
            raise InputError(f"{text}: {len(found)} scene files; a suite holds at most "
                             f"{MAX_SUITE_FILES}")
        for f in found:
            try:
                files.append((str(f), read_input_text(f)))
            except InputFileError as exc:
                problems.append(f"{f}: {exc.field}: {exc}")
        label = text
    else:
        raise InputError(f"{text}: no such suite folder or built-in suite "
                         f"(built-in: {', '.join(BUILTIN_SUITES)})")
    tasks: list[Task] = []
    for name, body in files:
        try:
            scene = scene_from_json(body, name)
        except SceneError as exc:
            problems.extend(exc.lines())
            continue
        task = Task.of(scene, name)
        twin = next((t for t in tasks if t.key == task.key), None)
        if twin is not None:
            problems.append(f"{name}: the same scene as {twin.source}")
            continue
        tasks.append(task)
    if not tasks:
        raise InputError(f"{label}: no readable scene file in the suite")
    return _distinct_labels(tasks), problems


def match_recordings(tasks: list[Task], files: list[str | os.PathLike[str]]
                     ) -> tuple[list[Task], list[str]]:
    """Attach each operator recording to the task whose scene it embeds.

    A recording of a scene that is in no task adds that scene as a new task (labelled apart
    from a task of the same name). Returns the tasks and one line per recording left out
    because it is not a run of its task. Raises the `PathFormatError` of a file that cannot be
    read.
    """
    tasks = list(tasks)
    problems = []
    for file in files:
        record = read_path(file)
        why = run_problem(record.scene, record.theta)
        if why:
            problems.append(f"{os.fspath(file)}: samples: {why}")
            continue
        key = scene_key(record.scene)
        i = next((k for k, t in enumerate(tasks) if t.key == key), None)
        if i is None:
            tasks.append(Task.of(record.scene, os.fspath(file)))
            i = len(tasks) - 1
        task = tasks[i]
        tasks[i] = dataclasses.replace(
            task, recordings=(*task.recordings, (os.fspath(file), record)))
    return _distinct_labels(tasks), problems


def _record(task: Task, method: str, kind: str, *, seed: int | None, status: str, valid: bool,
            path: np.ndarray | None, planning_time_s: float | None = None,
            duration_s: float | None = None, checks: int | None = None,
            refused: int | None = None, information: str = "complete",
            known_fraction: float | None = None) -> dict[str, Any]:
    has_path = path is not None and len(path) > 1
    return {
        "task": task.label, "task_id": task.key, "method": method, "information": information,
        "kind": kind, "seed": seed,
        "status": status, "valid": bool(valid), "success": bool(valid and status == "solved"),
        "outcome": "", "path_length": path_length(path) if has_path else math.nan,
        "euclidean_length": euclidean_length(path) if has_path else math.nan,
        "planning_time_s": planning_time_s, "duration_s": duration_s,
        "validity_checks": checks, "refused_moves": refused, "known_fraction": known_fraction,
    }


def _not_applicable(task: Task, method: str, kind: str, why: str,
                    information: str = "complete") -> dict[str, Any]:
    """Return the record of a method that cannot run on the task's arm (not a failure)."""
    record = _record(task, method, kind, seed=None, status=NOT_APPLICABLE, valid=False,
                     path=None, information=information)
    record["outcome"] = f"not applicable: {why}"
    return record


def _score(records: list[dict[str, Any]]) -> None:
    """Set each record's ``success`` and ``outcome`` by the task's scoring (see `SCORING`)."""
    found = any(r["valid"] and r["status"] == "solved" for r in records)
    no_path = not found and any(r["method"] == REFERENCE and r["status"] == "no_path"
                                for r in records)
    for r in records:
        if r["status"] == NOT_APPLICABLE:
            continue
        if no_path:
            r["success"] = r["status"] == "no_path"
            decided = r["success"] or (r["status"] == "solved" and not r["valid"])
        else:
            r["success"] = bool(r["valid"] and r["status"] == "solved")
            decided = True
        r["outcome"] = "success" if r["success"] else "failure" if decided else "undecided"


def run_task(task: Task, settings: Settings) -> tuple[list[dict[str, Any]], dict[str, Drawn]]:
    """Run every method on one task, under each information model of the settings.

    Returns
    -------
    records : list of dict
        One per run: task (its label), task_id (`scene_key`), method, information (the
        model's label), kind ("reference", "planner", "simulated", "operator"), seed, status,
        valid, success and outcome ("success", "failure", "undecided"; see `SCORING`),
        path_length and euclidean_length (radians), lower_bound (the reference's certified
        bound on every path of the task) and ratio_to_lower_bound (never below 1),
        planning_time_s (planners), duration_s (operators: the motion's time), validity_checks
        (None for the optimum, whose work is its map), refused_moves, known_fraction (the part
        of C-space known at the end, under incomplete information).
    drawn : dict
        What the pictures show per method (`method_label`): a `Drawn`.
    """
    from planners import PLANNERS, plan

    from ..operators.simulated import cspace_operator, sensing_operator, wspace_operator

    scene, records, drawn = task.scene.replace(information=Information()), [], {}
    models = [parse_information(label) for label in settings.information]
    incomplete = any(m.model != "complete" for m in models)

    def keep(method: str, record: dict[str, Any], path: np.ndarray | None,
             known: Any = None) -> None:
        """Keep a run's record, and for the pictures what `Drawn` keeps of it."""
        records.append(record)
        label = method_label(method, record["information"])
        shown = drawn.get(label, Drawn())
        if record["valid"] and record["status"] == "solved" and shown.path is None:
            shown = dataclasses.replace(shown, path=path)
        if known is not None and record["information"] != "complete" and shown.known is None:
            shown = dataclasses.replace(shown, known=known.state, known_path=path)
        drawn[label] = shown

    common = {"time_limit": settings.time_limit, "resolution": settings.resolution,
              "motion_check": settings.motion_check}
    sensing = [n for n, p in PLANNERS.items() if p.family == "sensor-based"
               and (n in ALWAYS or n in settings.planners or incomplete)]
    once = [REFERENCE, *(n for n in settings.planners if n not in sensing)]
    runs = [(n, Information()) for n in once] + [(n, m) for m in models for n in sensing]
    bound = math.nan
    for name, model in runs:
        planner, label = PLANNERS[name], model.label
        kind = "reference" if name == REFERENCE else "planner"
        if not planner.takes(scene.arm.dof):
            records.append(_not_applicable(task, name, kind, f"{planner.arms()} arms only",
                                           label))
            continue
        limit = ({"time_limit": max(settings.time_limit, SENSOR_BASED_TIME_LIMIT_S)}
                 if planner.family == "sensor-based" else
                 {"time_limit": planner.options["time_limit"].default}
                 if kind == "reference" and "time_limit" in planner.options else {})
        for seed in range(settings.runs) if planner.seeded else [None]:
            options = planner.pick(**{**common, **limit},
                                   **({} if seed is None else {"seed": seed}))
            result = plan(scene.replace(information=model), name, **options)
            if kind == "reference":
                bound = result.details.get("lower_bound", math.nan)
            checks = None if kind == "reference" else result.validity_checks
            keep(name, _record(task, name, kind, seed=seed, status=result.status,
                               valid=result.valid, path=result.path,
                               planning_time_s=result.planning_time, checks=checks,
                               information=label,
                               known_fraction=result.details.get("known_fraction")),
                 result.path, result.known)
    if settings.simulated:
        operators = [("simulated-cspace", m, cspace_operator if m.model == "complete"
                      else sensing_operator) for m in models]
        operators.append(("simulated-wspace", Information(), wspace_operator))
        for name, model, operator in operators:
            if scene.arm.dof != 2:
                records.append(_not_applicable(task, name, "simulated", "two-link arms only",
                                               model.label))
                continue
            for seed in range(settings.simulated_runs):
                session = operator(scene.replace(information=model), seed).session
                t, theta = session.samples
                valid = path_metrics(scene, t, theta)["valid"]
                status = "solved" if session.reached else "no_path" if (
                    name == "simulated-cspace" and _sees_no_way(session)) else "failed"
                known = session.known if model.model != "complete" else None
                keep(name, _record(task, name, "simulated", seed=seed, status=status,
                                   valid=valid, path=theta, duration_s=float(t[-1] - t[0]),
                                   refused=session.moves_refused, information=model.label,
                                   known_fraction=known and known.known_fraction),
                     theta, known)
    for file, rec in task.recordings:
        metrics = path_metrics(scene, rec.t, rec.theta)
        reached = is_reached(scene, rec.theta[-1])
        name = f"operator:{Path(file).name}"
        keep(name, _record(task, name, "operator", seed=None,
                           status="solved" if reached else "failed", valid=metrics["valid"],
                           path=rec.theta, duration_s=metrics["duration_s"],
                           refused=rec.metrics.get("moves_refused"),
                           information=rec.scene.information.label), rec.theta)
    _score(records)
    for r in records:
        solved = r["success"] and r["status"] == "solved"
        r["lower_bound"] = bound
        r["ratio_to_lower_bound"] = (r["path_length"] / bound if solved and 0 < bound < math.inf
                                     else math.nan)
    return records, drawn


def _sees_no_way(session: Any) -> bool:
    """Return whether what a C-space operator knows proves that the target is out of reach.

    The operator's known map (the whole map with complete information) joins no way from
    where the arm stopped to the target: it stopped for that reason, and says so.
    """
    from planners.replanning import way_on_known

    from ..core.scene import target_configs

    return way_on_known(session.known, session.config, target_configs(session.scene)) is None


def _run_one(task: Task, settings: Settings) -> tuple[str, list[dict[str, Any]], dict]:
    records, drawn = run_task(task, settings)
    return task.key, records, drawn


def run_bench(tasks: list[Task], settings: Settings, *, workers: int = 1,
              progress: Callable[[str], None] | None = None, scheduler: str | None = None
              ) -> tuple[list[dict[str, Any]], dict[str, dict[str, Drawn]]]:
    """Run every task, in ``workers`` processes; call ``progress(task name)`` as each ends.

    With ``scheduler`` (the address of a Dask distributed scheduler, ``tcp://host:8786``) the
    tasks run on that cluster's workers instead (`run_on_cluster`). Returns the records of all
    tasks, in the tasks' order, and what the pictures show per task (by its key) and method
    (`method_label`): a `Drawn`. Local worker processes end with this process, however it
    ends. The same settings give the same records however the tasks are spread (each task's
    runs are seeded; only times differ).
    """
    from planners import warm_up

    if scheduler is not None:
        return run_on_cluster(tasks, settings, scheduler, progress)
    warm_up()  # compiled once here, inherited by every worker
    if workers <= 1:
        results = {}
        for task in tasks:
            key, records, drawn = _run_one(task, settings)
            results[key] = (records, drawn)
            if progress:
                progress(task.label)
        return _in_order(tasks, results)
    import multiprocessing

    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context,
                             initializer=end_with_parent, initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(_run_one, task, settings) for task in tasks]
        return _gather(tasks, as_completed(futures), progress)


def _gather(tasks: list[Task], done: Any, progress: Callable[[str], None] | None
            ) -> tuple[list[dict[str, Any]], dict[str, dict[str, Drawn]]]:
    """Collect the futures of `_run_one` as they complete (local or Dask): see `run_bench`."""
    labels = {task.key: task.label for task in tasks}
    results = {}
    for future in done:
        key, records, drawn = future.result()
        results[key] = (records, drawn)
        if progress:
            progress(labels[key])
    return _in_order(tasks, results)


def _in_order(tasks: list[Task], results: dict[str, tuple[list, dict]]
              ) -> tuple[list[dict[str, Any]], dict[str, dict[str, Drawn]]]:
    """Return the records in the tasks' order, and what each task's pictures show."""
    records = [r for task in tasks for r in results[task.key][0]]
    return records, {task.key: results[task.key][1] for task in tasks}


#: Seconds to wait for a Dask scheduler to answer.
CLUSTER_CONNECT_TIMEOUT_S = 20.0


def run_on_cluster(tasks: list[Task], settings: Settings, scheduler: str,
                   progress: Callable[[str], None] | None = None
                   ) -> tuple[list[dict[str, Any]], dict[str, dict[str, Drawn]]]:
    """Run every task on the workers of a Dask distributed cluster; as `run_bench`.

    Needs the optional extra ``cluster`` (``pip install 'cspace-assist[cluster]'``) here and
    cspace-assist on every worker. Each worker compiles (or loads) the kernels once first.

    Raises
    ------
    InputError
        If Dask is not installed, the address is not tcp://HOST:PORT, or no Dask scheduler
        answers there within `CLUSTER_CONNECT_TIMEOUT_S` (`_connect`).
    """
    try:
        from distributed import Client
        from distributed import as_completed as completed
    except ImportError as exc:
        raise InputError("--scheduler needs Dask: pip install 'cspace-assist[cluster]'") from exc
    from planners import warm_up

    client = _connect(Client, scheduler)
    with client:
        client.run(warm_up)
        futures = [client.submit(_run_one, task, settings, pure=False) for task in tasks]
        return _gather(tasks, completed(futures), progress)


#: The addresses ``--scheduler`` takes: Dask's TCP transport (tls:// needs certificates the
#: command line cannot pass, ucx:// a library the extra does not install).
SCHEDULER_ADDRESS = re.compile(r"tcp://[A-Za-z0-9.\-\[\]:]{1,255}:\d{1,5}")


def _connect(client_type: Any, scheduler: str) -> Any:
    """Return a client of the scheduler, within `CLUSTER_CONNECT_TIMEOUT_S` for everything.

    The connection, Dask's handshake and the scheduler's first answer are waited for in a
    thread, for at most the timeout in all: a peer that accepts the connection and never
    answers, or answers with frames that are not Dask's, is one `InputError`, not a hang or a
    traceback.
    """
    if not SCHEDULER_ADDRESS.fullmatch(scheduler):
        raise InputError(f"--scheduler {printable(scheduler)[:100]}: give a Dask scheduler's "
                         "address as tcp://HOST:PORT (tls:// and ucx:// are not supported)")
    done: dict[str, Any] = {}

    def connect() -> None:
        try:
            client = client_type(scheduler, timeout=CLUSTER_CONNECT_TIMEOUT_S)
            client.scheduler_info()  # its first answer
            done["client"] = client
        except BaseException as exc:  # whatever a foreign peer makes Dask raise
            done["error"] = exc

    thread = threading.Thread(target=connect, name="scheduler-connect", daemon=True)
    thread.start()
    thread.join(CLUSTER_CONNECT_TIMEOUT_S + 1.0)
    if thread.is_alive():
        raise InputError(f"--scheduler {scheduler}: no answer from a Dask scheduler within "
                         f"{CLUSTER_CONNECT_TIMEOUT_S:g} s (is that address one?)")
    if "error" in done:
        exc = done["error"]
        raise InputError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there "
                         f"({type(exc).__name__}: {printable(str(exc))[:200]})")
    return done["client"]


def _label(record: dict[str, Any]) -> str:
    return method_label(record["method"], record["information"])


def method_summary(records: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per method and information model: runs, undecided runs, success rate, median ratio.

    Keyed by `method_label`; the median ratio is the median over tasks of the method's median.

    The ratio is to the task's certified lower bound (``ratio_to_lower_bound``).

    The success rate is over all runs that could run (see `SCORING`); undecided runs count as
    not successes; methods not applicable to a task's arm are left out there.
    """
    out: dict[str, dict[str, float]] = {}
    for method in dict.fromkeys(_label(r) for r in records):
        mine = [r for r in records if _label(r) == method and r["status"] != NOT_APPLICABLE]
        if not mine:
            continue
        per_task = []
        for task in dict.fromkeys(r["task_id"] for r in mine):
            ratios = [r["ratio_to_lower_bound"] for r in mine
                      if r["task_id"] == task and math.isfinite(r["ratio_to_lower_bound"])]
            if ratios:
                per_task.append(float(np.median(ratios)))
        fractions = [r["known_fraction"] for r in mine if r["known_fraction"] is not None]
        out[method] = {"runs": len(mine),
                       "undecided": sum(r["outcome"] == "undecided" for r in mine),
                       "success_rate": sum(r["success"] for r in mine) / len(mine),
                       "median_ratio": float(np.median(per_task)) if per_task else math.nan,
                       "median_known_fraction": float(np.median(fractions)) if fractions
                       else math.nan}
    return out


def table1(records: list[dict[str, Any]], method: str) -> dict[str, dict[str, float]]:
    """Return the paper's Table 1 for one method (a `method_label`).

    Mean, minimum, maximum and standard deviation of path length (rad) and of the motion's
    duration (s) over the method's runs that reached the target on a certified path.
    """
    mine = [r for r in records if _label(r) == method and r["success"]
            and r["status"] == "solved"]
    return {field: describe([r[field] for r in mine]) for field in ("path_length", "duration_s")}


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
    from .. import __version__

    lines = [f"cspace-assist version {__version__}",
             f"Experiment {file_stem(task.label, task.key)}",
             "0 experiment properties",
             f"Running on {socket.gethostname().split()[0] or 'localhost'}",
             f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S')}",
             "<<<|", printable(f"scene {task.label} from {task.source}"), "|>>>",
             "<<<|", platform.processor() or platform.machine(), "|>>>",
             "0 is the random seed",
             f"{settings.time_limit} seconds per run",
             "0 MB per run",
             f"{settings.runs} runs per planner",
             f"{total_s:.3f} seconds spent to collect the data",
             "0 enum types"]
    methods = list(dict.fromkeys(_label(r) for r in records))
    lines.append(f"{len(methods)} planners")
    props = [("time", "REAL", "time_s"), ("solved", "BOOLEAN", "success"),
             ("valid", "BOOLEAN", "valid"), ("path length", "REAL", "path_length"),
             ("euclidean length", "REAL", "euclidean_length"),
             ("ratio to lower bound", "REAL", "ratio_to_lower_bound"),
             ("validity checks", "INTEGER", "validity_checks"),
             ("refused moves", "INTEGER", "refused_moves"), ("seed", "INTEGER", "seed")]

    def value(v: Any) -> str:
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return "nan"
        return str(int(v)) if isinstance(v, bool) else repr(v)

    for method in methods:
        mine = [r for r in records if _label(r) == method]
        kind = mine[0]["kind"]
        lines += [printable(re.sub(r"[\s\[\]]+", "_", method).strip("_")),
                  "1 common properties", f"kind = {kind}",
                  f"{len(props)} properties for each run"]
        lines += [f"{name} {kind_}" for name, kind_, _ in props]
        lines.append(f"{len(mine)} runs")
        lines += ["; ".join(value(_log_field(r, key)) for _, _, key in props) + "; "
                  for r in mine]
        lines.append(".")
    return "\n".join(lines) + "\n"


def _log_field(record: dict[str, Any], key: str) -> Any:
    """Return a record's field for the OMPL log; "time" is planning time, or the duration."""
    if key == "time_s":
        planning = record["planning_time_s"]
        return planning if planning is not None else record["duration_s"]
    return record[key]


def out_folder_problem(out: str | os.PathLike[str]) -> str | None:
    """Return why the bench cannot write its results to folder ``out``, or None if it can.

    The folder may be missing (its parent must exist and be writable), empty, or hold an
    earlier run's results (it has ``results.json``); any other folder is left alone.
    """
    root = Path(out)
    if root.exists() and not root.is_dir():
        return "exists and is not a folder"
    problem = parent_problem(root)
    if problem:
        return problem
    if root.is_dir() and any(root.iterdir()) and not (root / _MARKER).is_file():
        return "holds files that are not bench results; name an empty or a new folder"
    return None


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


def write_outputs(out: str | os.PathLike[str], tasks: list[Task], records: list[dict[str, Any]],
                  drawn: dict[str, dict[str, Drawn]], settings: Settings,
                  total_s: float) -> list[Path]:
    """Write results.csv, results.json, OMPL logs and their SQLite database, and pictures.

    The pictures: per task, W-space and C-space with every method's first certified path;
    per task and information model that is not complete, what each method knew at the end of
    its first run (``<task>-known-<model>.png``); the ratios of all runs.

    The whole set is written into a staging folder beside ``out`` and then put in the place
    of ``out`` (`cspace_assist.core.fileio.replace_folder`), so a reader never sees two runs
    mixed and a killed bench leaves the earlier results whole. File names come from
    `file_stem`, never from raw names. Returns the files written, under ``out``.

    Raises
    ------
    OSError
        If ``out`` cannot be written (see `out_folder_problem`) or OMPL's script fails.
    """
    problem = out_folder_problem(out)
    if problem:
        raise OSError(problem)
    return replace_folder(out, lambda staging: _write_set(staging, tasks, records, drawn,
                                                          settings, total_s))


def _write_set(root: Path, tasks: list[Task], records: list[dict[str, Any]],
               drawn: dict[str, dict[str, Drawn]], settings: Settings,
               total_s: float) -> list[Path]:
    from ..core.cspace_map import compute_cspace
    from .plotting import cspace_figure, known_figure, plot_path_on_figure

    (root / "ompl").mkdir()
    (root / "pictures").mkdir()
    stems = {t.key: file_stem(t.label, t.key) for t in tasks}
    written = [atomic_write_text(root / "results.csv", csv_text(records))]
    document = {"settings": dataclasses.asdict(settings), "versions": _versions(),
                "scoring": SCORING,
                "tasks": [{"name": t.name, "label": t.label, "id": t.key, "source": t.source,
                           "files": stems[t.key],
                           "recordings": [f for f, _ in t.recordings]} for t in tasks],
                "summary": method_summary(records), "records": records}
    logs = []
    for task in tasks:
        mine = [r for r in records if r["task_id"] == task.key]
        logs.append(atomic_write_text(root / "ompl" / f"{stems[task.key]}.log",
                                      _ompl_log(task, mine, settings, total_s)))
    database = root / "benchmark.db"
    made = subprocess.run([sys.executable, "-m", "ompl.ompl_benchmark_statistics", "-d",
                           str(database), *map(str, logs)], capture_output=True, text=True)
    if made.returncode != 0:
        last = (made.stderr.strip().splitlines() or ["no message"])[-1]
        raise OSError(f"ompl_benchmark_statistics could not read the logs: {last}")
    written += [*logs, database]
    styles = method_colours(list(dict.fromkeys(_label(r) for r in records)))
    for task in tasks:
        scene = task.scene.replace(information=Information())
        fig = cspace_figure(compute_cspace(scene, settings.resolution), title=task.label)
        shown = drawn.get(task.key, {})
        runs = _success_counts([r for r in records if r["task_id"] == task.key])
        for k, (method, (good, total)) in enumerate(runs.items()):
            colour, style = styles[method]
            label = f"{method} ({good}/{total})"
            what = shown.get(method)
            if what is not None and what.path is not None:  # shifted apart: equal paths show
                plot_path_on_figure(fig, scene, what.path, colour=colour, linestyle=style,
                                    label=label, offset=PATH_OFFSET_PT * (k - len(runs) / 2))
            else:  # no certified path: its entry stays, saying so
                fig.axes[-1].plot([], [], style, color=colour, label=label)
        fig.axes[-1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7,
                         borderaxespad=0)
        written.append(_save(fig, root / "pictures" / f"{stems[task.key]}.png"))
        for label in settings.information:
            model = parse_information(label).label
            knew = {m: w for m, w in shown.items() if w.known is not None
                    and m.endswith(f"[{model}]")}
            if knew:
                slug = re.sub(r"[^A-Za-z0-9.]+", "-", model)
                written.append(_save(known_figure(scene, knew, f"{task.label}: {model}"),
                                     root / "pictures" / f"{stems[task.key]}-known-{slug}.png"))
    written.append(_save(_ratio_chart(records), root / "pictures" / "ratio-to-lower-bound.png"))
    # results.json last: it marks the folder as the bench's own (see out_folder_problem).
    written.append(atomic_write_text(root / _MARKER,
                                     json.dumps(document, indent=1, default=str) + "\n"))
    return written


#: Points between the paths of two methods in a bench picture (equal paths side by side).
PATH_OFFSET_PT = 0.8


def _success_counts(records: list[dict[str, Any]]) -> dict[str, tuple[int, int]]:
    """Return, per method label in order of appearance, its successful runs and its runs."""
    counts: dict[str, tuple[int, int]] = {}
    for r in records:
        if r["status"] == NOT_APPLICABLE:
            continue
        good, total = counts.get(_label(r), (0, 0))
        counts[_label(r)] = (good + bool(r["success"]), total + 1)
    return counts


def _save(fig: Any, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return atomic_write_bytes(path, buf.getvalue())


def _ratio_chart(records: list[dict[str, Any]]) -> Any:
    from matplotlib.figure import Figure

    methods = list(dict.fromkeys(r["method"] for r in records))
    data = [[r["ratio_to_lower_bound"] for r in records if r["method"] == m
             and math.isfinite(r["ratio_to_lower_bound"])] for m in methods]
    fig = Figure(figsize=(max(6, 1.1 * len(methods)), 4.5), layout="constrained")
    ax = fig.subplots()
    shown = [(m, d) for m, d in zip(methods, data, strict=True) if d]
    if shown:
        ax.boxplot([d for _, d in shown], tick_labels=[m for m, _ in shown])
    ax.axhline(1.0, color="#1a9641", ls="--", lw=1, label="lower bound: no path is shorter")
    ax.set_ylabel("path length / lower bound (paper's metric)")
    ax.set_title("Ratio to the certified lower bound, every successful run of every task")
    ax.tick_params(axis="x", labelrotation=30)
    ax.legend()
    return fig

