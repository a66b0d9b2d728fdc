"""The bench: operators against Bug1, OMPL's planners and the optimum, task by task.

This module runs the bench (`run_task`, `run_bench`, on processes or a Dask cluster) and
writes its results (`write_outputs`); the suites are `cspace_assist.apps.bench_suite`'s, the
records and their scoring `cspace_assist.apps.bench_scoring`'s, the OMPL logs
`cspace_assist.apps.ompl_log`'s and the pictures `cspace_assist.apps.bench_pictures`'s.

A suite is a folder of scene files (or the name of a built-in suite); each scene, with its
start and target, is a task. For every task the bench runs the optimal reference once, Bug1
once (it is deterministic), each chosen OMPL planner ``runs`` times with seeds ``0..runs-1``,
the simulated operators (`cspace_assist.operators.simulated`, always labelled "simulated",
each reading only the panes its console shows: ``simulated-cspace`` the C-space pane, for
three links the slice and its overview; ``simulated-cspace-slice``, for three links, the
slice alone; ``simulated-wspace`` steers in W-space) and the operator recordings that were
made on that task's scene. Over the tasks of three or more links the bench also answers the
paper's question, whether a C-space of more than two dimensions still helps
(`bench_scoring.higher_dimensional_comparison`). Every path is certified again; one that fails
counts as a failure and is shown as invalid.

A scene file of a suite that cannot be read is reported in one line (file and field) and left
out; the rest of the suite still runs. An operator recording that cannot be read stops the
bench before any computing; one that is not a run of its task (fewer than two samples, or a
first sample away from the task's start) is reported and left out.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import subprocess
import sys
import threading
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import InputError
from ..core.fileio import (
    atomic_write_text,
    csv_text,
    name_problem,
    parent_problem,
    replace_folder,
)
from ..core.path_io import path_metrics
from ..core.processes import end_with_parent
from ..core.scene import Information, is_reached
from ..core.scene_io import parse_information
from ..core.text import printable
from .bench_pictures import Drawn, write_pictures
from .bench_scoring import (
    REFERENCE,
    REFERENCE_IN_TIME,
    SCORING,
    RunRecord,
    dynamic_comparison,
    higher_dimensional_comparison,
    method_summary,
    not_applicable,
    run_record,
    score,
)
from .bench_suite import Task, file_stem
from .ompl_log import ompl_log, versions

__all__ = ["ALWAYS", "CLUSTER_CONNECT_TIMEOUT_S", "DYNAMIC_TIME_LIMIT_S", "MAX_INFORMATION_MODELS",
           "SENSOR_BASED_TIME_LIMIT_S", "Settings", "out_folder_problem", "run_bench",
           "run_on_cluster", "run_task", "write_outputs"]

#: The planners every bench runs besides those asked for, with the reference
#: (`cspace_assist.apps.bench_scoring.REFERENCE`).
ALWAYS = ("bug1",)
#: The time limit of the sensor-based planners, which are not anytime planners: seconds (or
#: the bench's time limit, if longer).
SENSOR_BASED_TIME_LIMIT_S = 10.0
#: Most information models one bench runs under (each runs every sensor-based planner and
#: the C-space simulated operator on every task again).
MAX_INFORMATION_MODELS = 16
#: The time limit of the planners in time among moving obstacles, seconds (or the bench's
#: time limit, if longer): OMPL's RRT over space-time needs a few seconds.
DYNAMIC_TIME_LIMIT_S = 3.0
#: The file in a results folder that marks it as the bench's own, so a later run may replace it.
_MARKER = "results.json"


@dataclass(frozen=True)
class Settings:
    """What the bench runs.

    Planners besides the reference and Bug1 (any names of `planners.PLANNERS`), runs of each
    seeded one, their time limit (s; the sensor-based planners get at least
    `SENSOR_BASED_TIME_LIMIT_S`) and how OMPL checks motions (see `planners.plan`),
    whether to run the simulated operators (and how many runs of each), the map resolution
    of the optimum and of Bug1 (None: 512 for two links, 128 for three), and the information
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


def run_task(task: Task, settings: Settings) -> tuple[list[RunRecord], dict[str, Drawn]]:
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
    if task.scene.moving:
        return _run_dynamic_task(task, settings)
    from planners import PLANNERS, plan

    from ..operators.simulated import (
        SIMULATED_JOINTS,
        cspace_operator,
        sensing_operator,
        slice_operator,
    )
    from ..operators.simulated_wspace import wspace_operator

    scene, records, drawn = task.scene.replace(information=Information()), [], {}
    models = [parse_information(label) for label in settings.information]
    incomplete = any(m.model != "complete" for m in models)

    def keep(method: str, record: RunRecord, path: np.ndarray | None,
             known: Any = None) -> None:
        """Keep a run's record, and for the pictures what `Drawn` keeps of it."""
        records.append(record)
        label = record.label
        shown = drawn.get(label, Drawn())
        if record.valid and record.status == "solved" and shown.path is None:
            shown = dataclasses.replace(shown, path=path)
        if known is not None and record.information != "complete" and shown.known is None:
            shown = dataclasses.replace(shown, known=known.state, known_path=path)
        drawn[label] = shown

    common = {"time_limit": settings.time_limit, "resolution": settings.resolution,
              "motion_check": settings.motion_check}
    sensing = [n for n, p in PLANNERS.items() if p.family == "sensor-based" and not p.in_time
               and (n in ALWAYS or n in settings.planners or incomplete)]
    once = [REFERENCE, *(n for n in settings.planners if n not in sensing)]
    runs = [(n, Information()) for n in once] + [(n, m) for m in models for n in sensing]
    bound = math.nan
    for name, model in runs:
        planner, label = PLANNERS[name], model.label
        kind = "reference" if name == REFERENCE else "planner"
        if not planner.takes(scene.arm.dof):
            records.append(not_applicable(task, name, kind, f"{planner.arms()} arms only",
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
                bound = result.details.get("reach_lower_bound", math.nan)  # runs end near T
            checks = None if kind == "reference" else result.validity_checks
            keep(name, run_record(task, name, kind, seed=seed, status=result.status,
                                  valid=result.valid, path=result.path,
                                  planning_time_s=result.planning_time, checks=checks,
                                  information=label,
                                  known_fraction=result.details.get("known_fraction")),
                 result.path, result.known)
    if settings.simulated:
        operators = [("simulated-cspace", m, cspace_operator if m.model == "complete"
                      else sensing_operator) for m in models]
        if scene.arm.dof >= 3:  # two links: the slice is the whole map
            operators.append(("simulated-cspace-slice", Information(), slice_operator))
        operators.append(("simulated-wspace", Information(), wspace_operator))
        for name, model, operator in operators:
            if scene.arm.dof > SIMULATED_JOINTS:
                records.append(not_applicable(task, name, "simulated",
                                              "two- and three-link arms only", model.label))
                continue
            for seed in range(settings.simulated_runs):
                session = operator(scene.replace(information=model), seed).session
                t, theta = session.samples
                valid = path_metrics(scene, t, theta)["valid"]
                status = "solved" if session.reached else "no_path" if (
                    name == "simulated-cspace" and _sees_no_way(session)) else "failed"
                known = session.known if model.model != "complete" else None
                keep(name, run_record(task, name, "simulated", seed=seed, status=status,
                                      valid=valid, path=theta, duration_s=float(t[-1] - t[0]),
                                      refused=session.moves_refused, information=model.label,
                                      known_fraction=known and known.known_fraction),
                     theta, known)
    for file, rec in task.recordings:
        metrics = path_metrics(scene, rec.t, rec.theta)
        reached = is_reached(scene, rec.theta[-1])
        name = f"operator:{Path(file).name}"
        keep(name, run_record(task, name, "operator", seed=None,
                              status="solved" if reached else "failed", valid=metrics["valid"],
                              path=rec.theta, duration_s=metrics["duration_s"],
                              refused=rec.metrics.get("moves_refused"),
                              information=rec.scene.information.label), rec.theta)
    score(records, bound)
    return records, drawn


def _run_dynamic_task(task: Task, settings: Settings
                      ) -> tuple[list[RunRecord], dict[str, Drawn]]:
    """Run the methods in time on a task among moving obstacles (complete information).

    The earliest arrival (`REFERENCE_IN_TIME`) once, OMPL's RRT over space-time ``runs``
    times (at least `DYNAMIC_TIME_LIMIT_S` each), the simulated operators (C-space with and
    without the warning shade, W-space), and the recordings; every path certified again in
    space and time.
    """
    from planners import PLANNERS, plan

    from ..operators.simulated import SIMULATED_JOINTS
    from ..operators.simulated_moving import moving_operator
    from ..operators.simulated_wspace import wspace_operator

    scene, records, drawn = task.scene.replace(information=Information()), [], {}

    def keep(record: RunRecord, path: np.ndarray) -> None:
        records.append(record)
        if record.success and drawn.get(record.label, Drawn()).path is None:
            drawn[record.label] = Drawn(path=path)
        drawn.setdefault(record.label, Drawn())

    bound = math.nan
    names = [REFERENCE_IN_TIME, *(n for n in PLANNERS if PLANNERS[n].in_time
                                  and n != REFERENCE_IN_TIME)]
    for name in names:
        planner = PLANNERS[name]
        kind = "reference" if name == REFERENCE_IN_TIME else "planner"
        if not planner.takes(scene.arm.dof):
            records.append(not_applicable(task, name, kind, f"{planner.arms()} arms only"))
            continue
        limit = max(settings.time_limit, DYNAMIC_TIME_LIMIT_S)
        for seed in range(settings.runs) if planner.seeded else [None]:
            options = planner.pick(time_limit=limit, resolution=settings.resolution,
                                   **({} if seed is None else {"seed": seed}))
            result = plan(scene, name, **options)
            if kind == "reference":
                bound = result.details.get("reach_lower_bound", math.nan)  # runs end near T
            keep(run_record(task, name, kind, seed=seed, status=result.status,
                            valid=result.valid, path=result.path,
                            planning_time_s=result.planning_time, times=result.times,
                            checks=None if kind == "reference" else result.validity_checks),
                 result.path)
    if settings.simulated:
        operators = [("simulated-cspace", lambda s, k: moving_operator(s, k, shade=True)),
                     ("simulated-cspace-unshaded", lambda s, k: moving_operator(s, k,
                                                                                 shade=False)),
                     ("simulated-wspace", wspace_operator)]
        for name, operator in operators:
            if scene.arm.dof > SIMULATED_JOINTS or (name != "simulated-wspace"
                                                    and scene.arm.dof != 2):
                records.append(not_applicable(task, name, "simulated",
                                              "two-link arms among moving obstacles only"))
                continue
            for seed in range(settings.simulated_runs):
                session = operator(scene, seed).session
                t, theta = session.samples
                keep(run_record(task, name, "simulated", seed=seed,
                                status="solved" if session.reached else "failed",
                                valid=path_metrics(scene, t, theta)["valid"], path=theta,
                                duration_s=float(t[-1] - t[0]), refused=session.moves_refused,
                                times=t, struck=session.struck is not None), theta)
    for file, rec in task.recordings:
        metrics = path_metrics(scene, rec.t, rec.theta)  # certified again, in time
        name = f"operator:{Path(file).name}"
        keep(run_record(task, name, "operator", seed=None,
                        status="solved" if is_reached(scene, rec.theta[-1]) else "failed",
                        valid=metrics["valid"], path=rec.theta, duration_s=metrics["duration_s"],
                        refused=rec.metrics.get("moves_refused"), times=rec.t,
                        struck=bool(rec.metrics.get("struck"))), rec.theta)
    score(records, bound, REFERENCE_IN_TIME)
    return records, drawn


def _sees_no_way(session: Any) -> bool:
    """Return whether what a C-space operator knows proves that the target is out of reach.

    The operator's known map (the whole map with complete information) joins no way from
    where the arm stopped to the target: it stopped for that reason, and says so.
    """
    from planners.replanning import way_on_known

    from ..core.scene import target_configs

    return way_on_known(session.known, session.config, target_configs(session.scene)) is None


def _run_one(task: Task, settings: Settings) -> tuple[str, list[RunRecord], dict]:
    records, drawn = run_task(task, settings)
    return task.key, records, drawn


def run_bench(tasks: list[Task], settings: Settings, *, workers: int = 1,
              progress: Callable[[str], None] | None = None, scheduler: str | None = None
              ) -> tuple[list[RunRecord], dict[str, dict[str, Drawn]]]:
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
            ) -> tuple[list[RunRecord], dict[str, dict[str, Drawn]]]:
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
              ) -> tuple[list[RunRecord], dict[str, dict[str, Drawn]]]:
    """Return the records in the tasks' order, and what each task's pictures show."""
    records = [r for task in tasks for r in results[task.key][0]]
    return records, {task.key: results[task.key][1] for task in tasks}


#: Seconds to wait for a Dask scheduler to answer.
CLUSTER_CONNECT_TIMEOUT_S = 20.0


def run_on_cluster(tasks: list[Task], settings: Settings, scheduler: str,
                   progress: Callable[[str], None] | None = None
                   ) -> tuple[list[RunRecord], dict[str, dict[str, Drawn]]]:
    """Run every task on the workers of a Dask distributed cluster; as `run_bench`.

    Needs the optional extra ``cluster`` (``pip install 'cspace-assist[cluster]'``) here and
    cspace-assist on every worker. Each worker compiles (or loads) the kernels once first.

    Raises
    ------
    InputError
        If Dask is not installed, the address is not tcp://HOST:PORT, no Dask scheduler
        answers there within `CLUSTER_CONNECT_TIMEOUT_S` (`_connect`), or no worker comes to
        it within as long.
    """
    try:
        from distributed import Client
        from distributed import as_completed as completed
    except ImportError as exc:
        raise InputError("--scheduler needs Dask: pip install 'cspace-assist[cluster]'") from exc
    from planners import warm_up

    client = _connect(Client, scheduler)
    with client:
        try:  # a scheduler without workers would hold the tasks for ever
            client.wait_for_workers(1, timeout=CLUSTER_CONNECT_TIMEOUT_S)
        except TimeoutError:
            raise InputError(f"--scheduler {scheduler}: no worker came to the scheduler within "
                             f"{CLUSTER_CONNECT_TIMEOUT_S:g} s; start one (dask worker "
                             f"{scheduler})") from None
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


def out_folder_problem(out: str | os.PathLike[str]) -> str | None:
    """Return why the bench cannot write its results to folder ``out``, or None if it can.

    The folder may be missing (its parent must exist and be writable), empty, or hold an
    earlier run's results (it has ``results.json``); any other folder is left alone.
    """
    root = Path(out)
    problem = name_problem(root)
    if problem:
        return problem
    if root.exists() and not root.is_dir():
        return "exists and is not a folder"
    problem = parent_problem(root)
    if problem:
        return problem
    if root.is_dir() and any(root.iterdir()) and not (root / _MARKER).is_file():
        return "holds files that are not bench results; name an empty or a new folder"
    return None


def write_outputs(out: str | os.PathLike[str], tasks: list[Task], records: list[RunRecord],
                  drawn: dict[str, dict[str, Drawn]], settings: Settings,
                  total_s: float, left_out: list[str] | None = None) -> list[Path]:
    """Write results.csv, results.json, OMPL logs and their SQLite database, and pictures.

    The pictures: per task, W-space and C-space with every method's first certified path;
    per task and information model that is not complete, what each method knew at the end of
    its first run (``<task>-known-<model>.png``); the ratios of all runs.

    The whole set is written into a staging folder beside ``out`` and then put in the place
    of ``out`` (`cspace_assist.core.fileio.replace_folder`), so a reader never sees two runs
    mixed and a killed bench leaves the earlier results whole. File names come from
    `file_stem`, never from raw names. Returns the files written, under ``out``; a picture
    that cannot be made is a line of ``left_out`` (and of results.json's ``left_out``).

    Raises
    ------
    OSError
        If ``out`` cannot be written (see `out_folder_problem`) or OMPL's script fails.
    """
    problem = out_folder_problem(out)
    if problem:
        raise OSError(problem)
    notes = left_out if left_out is not None else []
    return replace_folder(out, lambda staging: _write_set(staging, tasks, records, drawn,
                                                          settings, total_s, notes))


def _write_set(root: Path, tasks: list[Task], records: list[RunRecord],
               drawn: dict[str, dict[str, Drawn]], settings: Settings,
               total_s: float, left_out: list[str]) -> list[Path]:
    (root / "ompl").mkdir()
    stems = {t.key: file_stem(t.label, t.key) for t in tasks}
    rows = [r.as_dict() for r in records]
    written = [atomic_write_text(root / "results.csv", csv_text(rows))]
    document = {"settings": dataclasses.asdict(settings), "versions": versions(),
                "scoring": SCORING,
                "tasks": [{"name": t.name, "label": t.label, "id": t.key, "source": t.source,
                           "files": stems[t.key],
                           "recordings": [f for f, _ in t.recordings]} for t in tasks],
                "summary": method_summary(records),
                "higher_dimensional": higher_dimensional_comparison(records, tasks),
                "dynamic": dynamic_comparison(records),
                "records": rows}
    logs = []
    for task in tasks:
        mine = [r for r in records if r.task_id == task.key]
        logs.append(atomic_write_text(root / "ompl" / f"{stems[task.key]}.log",
                                      ompl_log(task, mine, settings, total_s)))
    database = root / "benchmark.db"
    made = subprocess.run([sys.executable, "-m", "ompl.ompl_benchmark_statistics", "-d",
                           str(database), *map(str, logs)], capture_output=True, text=True)
    if made.returncode != 0:
        last = (made.stderr.strip().splitlines() or ["no message"])[-1]
        raise OSError(f"ompl_benchmark_statistics could not read the logs: {last}")
    written += [*logs, database]
    written += write_pictures(root / "pictures", tasks, records, drawn, settings.information,
                              settings.resolution, stems, left_out)
    document["left_out"] = left_out
    # results.json last: it marks the folder as the bench's own (see out_folder_problem).
    written.append(atomic_write_text(root / _MARKER,
                                     json.dumps(document, indent=1, default=str) + "\n"))
    return written
