"""The study's report: the paper's tables, paired tests between conditions, learning curves.

`read_trials` reads every participant's trials of a study folder (`cspace_assist.apps.study`);
`study_report` computes, over the scored trials (not practice):

- per condition the paper's Table 1: mean, minimum, maximum and standard deviation of path
  length (the paper's metric, rad) and of time (s), over the trials that reached the target on
  a certified path, over participants and tasks, with the success rate;
- Table 2-style rows, one per trial, with the ratio of its length to the task's certified
  lower bound (`planners.grid_optimum.lower_bound`, never below 1);
- for each pair of conditions the paired differences (participant and task matched, both
  trials successful) of length and time, with the Wilcoxon signed-rank test (scipy; two-sided)
  and the matched-pairs rank-biserial correlation as the effect size (-1 to 1: positive when
  the first condition's values are larger);
- the learning curve: per condition, the median length of the k-th scored trial.

Every figure is recomputed from the recorded samples against the protocol's own task, and
the clock is checked as the samples are: a trial file that cannot be read, is not a trial of
the participant's plan under this protocol, embeds another scene, is a copy of another, fails
the certified check, or whose times do not start at 0 and increase, move the arm faster than
the protocol's step rule allows or outlast the time limit, is reported in one line and left
out (`read_trials`). A trial run without a move, or with every move refused, is a scored
failure. A 3-D task's trials (``scene@3``) are read and checked alike: the path file embeds
the task's document, its motion is certified by the task's `Collider`, and its ratio is to
the certified 3-D bound (`planners.plan3d.lower_bound3d`).
"""

from __future__ import annotations

import itertools
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..core.collision3d import Collider
from ..core.cspace_map3d import is_reached3d
from ..core.errors import CspaceAssistError
from ..core.path_io import PathRecord, path_metrics, run_problem
from ..core.path_io3d import Path3DRecord, path3d_metrics, run3d_problem
from ..core.scene import REACH_TOLERANCE, is_reached
from ..core.scene3d import Scene3D
from ..core.scene_io import scene_key, shown
from ..core.statistics import describe
from ..core.study_io import (
    PARTICIPANT_ID,
    Protocol,
    Task,
    Trial,
    protocol_key,
    task_key,
    trial_plan,
)
from ..core.text import printable
from ..operators.moves import MAX_LEAD_S
from .study import PARTICIPANT_FILE, read_trial, recorded_position

__all__ = ["REPORT_FILES", "TRIAL_FILE", "paired_test", "read_trials", "report_figure",
           "report_folder_problem", "study_report", "write_report"]

#: The files a report writes (`write_report`).
REPORT_FILES = ("table1.csv", "trials.csv", "paired.csv", "learning.csv", "report.png")
#: The name of a trial's file in a participant's folder.
TRIAL_FILE = re.compile(r"\d{3}-(trial|practice)-[a-z-]+-task\d+\.json")
#: Most participants and trials read from a study folder, and entries of it looked at.
MAX_PARTICIPANTS, MAX_TRIALS, MAX_FOLDER_ENTRIES = 10_000, 100_000, 1_000_000
#: A trial's recording may end this long after its time limit: the arm still on its way to
#: its last sample (at most `cspace_assist.operators.session.MAX_LEAD_S` and a move) and the
#: last tick's lateness.
TRIAL_END_SLACK_S = MAX_LEAD_S + 1.0
#: Two recordings whose samples agree this closely (seconds and radians) are one: a copy.
COPY_TOLERANCE = 1e-6


def read_trials(folder: str | Path, protocol: Protocol
                ) -> tuple[list[dict[str, Any]], list[str]]:
    """Return one row per trial of every participant in ``folder``, and one line per problem.

    Nothing a trial file says of itself is trusted: each file must be a trial of the
    participant's plan (`trial_plan` at the position of their ``participant.json``, enrolled
    with this protocol), named as that trial and saying so in its metrics (with this
    protocol's `protocol_key`), embedding the protocol's task (matched by content,
    `scene_key`), starting at the task's start at time 0, its times increasing, no motion
    faster than the protocol's top speed (``step * key_rate``, the paper's metric), its end
    within the time limit (`TRIAL_END_SLACK_S`), its motion certified collision-free along
    the whole path (in time among moving obstacles) against the task's scene, and not a copy
    of another file's samples (within `COPY_TOLERANCE`, simulated or not; recordings without
    a motion are alike by nature, and so are two simulated participants' of a model that is
    deterministic there). Whether it reached the target, its lengths and its times
    are computed again from the samples and must be what the file says (a file whose
    metrics disagree with its samples was edited). A file that fails any of this is one line
    of ``problems`` and left out. A trial of a single sample (the arm never moved) is a
    scored failure.

    Parameters
    ----------
    folder : path-like
        The study's folder (``study run --out``).
    protocol : Protocol
        The protocol the study ran.

    Returns
    -------
    rows : list of dict
        participant, condition, task, trial, practice, simulated, reached, valid (always
        True: an uncertified trial is left out), path_length and euclidean_length (rad),
        duration_s and first_move_s (s, None without a move), refused_moves (as recorded,
        or None), scene (the protocol's task).
    problems : list of str
    """
    rows: list[dict[str, Any]] = []
    problems: list[str] = []
    keys = [task_key(task) for task in protocol.tasks]
    colliders = {k: Collider(task) for k, task in enumerate(protocol.tasks)
                 if isinstance(task, Scene3D)}
    seen: dict[tuple, list[tuple[PathRecord, Path]]] = {}
    entries = list(itertools.islice(Path(folder).iterdir(), MAX_FOLDER_ENTRIES + 1))
    if len(entries) > MAX_FOLDER_ENTRIES:
        problems.append(f"{folder}: more than {MAX_FOLDER_ENTRIES} entries; the first "
                        f"{MAX_FOLDER_ENTRIES} looked at, the rest left out")
    participants = sorted(p for p in entries[:MAX_FOLDER_ENTRIES]
                          if (p / PARTICIPANT_FILE).exists())
    if len(participants) > MAX_PARTICIPANTS:
        problems.append(f"{folder}: {len(participants)} participants; the first "
                        f"{MAX_PARTICIPANTS} by name read, the rest left out")
    for person in participants[:MAX_PARTICIPANTS]:
        if not PARTICIPANT_ID.fullmatch(person.name):
            problems.append(f"{person}: not a participant's folder (the name is not an id)")
            continue
        try:
            position = recorded_position(protocol, person / PARTICIPANT_FILE, person.name)
        except CspaceAssistError as exc:
            problems.append(str(exc))
            continue
        plan = {t.file: t for t in trial_plan(protocol, position)}
        for file in sorted(f for f in person.iterdir() if TRIAL_FILE.fullmatch(f.name)):
            if len(rows) >= MAX_TRIALS:
                problems.append(f"{folder}: more than {MAX_TRIALS} trials; the rest left out")
                return rows, problems
            trial = plan.get(file.name)
            if trial is None:
                problems.append(f"{file}: not a trial of {person.name}'s plan under this "
                                "protocol")
                continue
            try:
                record = read_trial(protocol, trial, file)
            except CspaceAssistError as exc:
                problems.append(str(exc).splitlines()[0])
                continue
            row = _checked_row(protocol, trial, file, record, keys, seen,
                               colliders.get(trial.task))
            if isinstance(row, str):
                problems.append(row)
                continue
            rows.append({"participant": person.name, **row})
    return rows, problems


def _checked_row(protocol: Protocol, trial: Trial, file: Path,
                 record: PathRecord | Path3DRecord, keys: list[str],
                 seen: dict[tuple, list[tuple[PathRecord, Path]]],
                 collider: Collider | None = None) -> dict[str, Any] | str:
    """Return a trial's row, recomputed from its samples; or why it is left out.

    ``collider``: a 3-D task's collision analysis (its motion certified by it).
    """
    scene = protocol.tasks[trial.task]
    if record.metrics.get("protocol") != protocol_key(protocol):
        return (f"{file}: metrics.protocol: not recorded under this protocol (another study, "
                "or an earlier version of cspace-assist)")
    spatial = isinstance(scene, Scene3D)
    if (not record.is_of(scene)) if spatial else scene_key(record.scene) != keys[trial.task]:
        name = printable(protocol.task_names[trial.task])
        return f"{file}: scene: not the protocol's task {name!r} (its content differs)"
    theta = record.theta if len(record.theta) > 1 else np.repeat(record.theta, 2, axis=0)
    why = run3d_problem(scene, theta) if spatial else run_problem(scene, theta)  # one: no move
    why = why or clock_problem(protocol, record.t, record.theta)
    if why:
        return f"{file}: samples: {why}"
    copy = _copy_of(record, file, seen)
    if copy is not None:
        return f"{file}: samples: the same as {copy}'s (within {COPY_TOLERANCE:g}): a copy"
    if spatial:
        metrics = {**path3d_metrics(collider, record.theta, record.t),
                   "reached": is_reached3d(scene, record.theta[-1])}
    else:
        metrics = {**path_metrics(scene, record.t, record.theta),
                   "reached": is_reached(scene, record.theta[-1])}
    simulated = record.metrics.get("simulated") is True
    if not metrics["valid"]:
        return f"{file}: samples: the motion fails the certified collision check"
    for key, value in metrics.items():
        written = record.metrics.get(key)
        if not _agrees(written, value):
            return (f"{file}: metrics.{key}: says {shown(written)}, its samples give "
                    f"{shown(value)}: the file was edited")
    return {"condition": trial.condition, "task": protocol.task_names[trial.task],
            "trial": trial.number, "practice": trial.practice, "simulated": simulated,
            "reached": metrics["reached"], "valid": True,
            "path_length": metrics["path_length"],
            "euclidean_length": metrics["euclidean_length"],
            "duration_s": metrics["duration_s"], "first_move_s": metrics["first_move_s"],
            "refused_moves": record.metrics.get("moves_refused"), "scene": scene}


def clock_problem(protocol: Protocol, t: np.ndarray, theta: np.ndarray) -> str | None:
    """Return why a trial's times cannot be a run under the protocol's console, or None.

    The times start at 0 (when the task was shown) and increase; no motion is faster than
    the protocol's top speed (``step * key_rate`` rad/s in the paper's metric, a relative
    1e-9 for rounding); the recording ends within the time limit (`TRIAL_END_SLACK_S`).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Seconds.
    theta : ndarray, shape (N, n)
        Unwrapped radians.
    """
    if t[0] != 0.0:
        return f"starts at {t[0]:.6g} s; a trial's time starts at 0, when the task is shown"
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0)) + 1
        return f"t[{k}] = {t[k]:.9g} s does not come after t[{k - 1}] = {t[k - 1]:.9g} s"
    top = protocol.top_speed
    lengths = np.abs(np.diff(theta, axis=0)).sum(axis=1)
    fast = lengths > top * steps * (1 + 1e-9) + 1e-12
    if fast.any():
        k = int(np.argmax(fast))
        return (f"moves {lengths[k]:.4g} rad in {steps[k]:.4g} s from t = {t[k]:.4g} s, "
                f"faster than the protocol's top speed of {top:g} rad/s")
    if t[-1] > protocol.time_limit_s + TRIAL_END_SLACK_S:
        return (f"lasts {t[-1]:.4g} s, past the time limit of {protocol.time_limit_s:g} s")
    return None


def _copy_of(record: PathRecord, file: Path,
             seen: dict[tuple, list[tuple[PathRecord, Path]]]) -> Path | None:
    """Return the file ``record`` copies (within `COPY_TOLERANCE`), or None; note it seen.

    Recordings are grouped by their number of samples and their end time in cells of 0.01 s
    on two grids offset by half a cell (two times within the tolerance share a cell of one
    of them), and compared sample by sample within a group. One without a motion (the arm
    kept still) is no one's copy, and two simulated ones may be alike (a model that is
    deterministic on the task); a person's and a simulated one may not.
    """
    if not (record.theta[1:] != record.theta[:-1]).any():
        return None
    simulated = record.metrics.get("simulated") is True
    end = float(record.t[-1]) / 0.01
    groups = [seen.setdefault((len(record.t), record.theta.shape[1], grid,
                               math.floor(end + grid / 2)), []) for grid in (0, 1)]
    for other, where in itertools.chain(*groups):
        if simulated and other.metrics.get("simulated") is True:
            continue
        if (np.abs(other.t - record.t).max() <= COPY_TOLERANCE
                and np.abs(other.theta - record.theta).max() <= COPY_TOLERANCE):
            return where
    for group in groups:
        group.append((record, file))
    return None


def _agrees(written: Any, computed: bool | float | None) -> bool:
    """Return whether a metric as a file wrote it is the one computed again from its samples."""
    if computed is None or written is None:
        return written is computed
    if isinstance(computed, bool) or isinstance(written, bool):
        return written is computed
    return (isinstance(written, (int, float)) and math.isfinite(written)
            and math.isclose(written, computed, rel_tol=1e-9, abs_tol=1e-9))


def _success(row: dict[str, Any]) -> bool:
    return row["reached"] and row["valid"]


def paired_test(differences: list[float]) -> dict[str, float]:
    """Return the Wilcoxon signed-rank test of paired differences and its effect size.

    ``statistic`` and ``p`` are scipy's (two-sided; NaN with fewer than two non-zero
    differences); ``effect`` is the matched-pairs rank-biserial correlation of the non-zero
    differences (their positive rank sum less their negative one, over the total).
    """
    from scipy.stats import rankdata, wilcoxon

    d = np.array([x for x in differences if x != 0.0])
    out = {"pairs": len(differences), "median_difference": float(np.median(differences))
           if differences else math.nan, "statistic": math.nan, "p": math.nan,
           "effect": math.nan}
    if len(d) >= 2:
        test = wilcoxon(d)
        out["statistic"], out["p"] = float(test.statistic), float(test.pvalue)
    if len(d):
        ranks = rankdata(np.abs(d))
        out["effect"] = float((ranks[d > 0].sum() - ranks[d < 0].sum()) / ranks.sum())
    return out


def study_report(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the report's figures (see the module docstring) from `read_trials` rows."""
    scored = [r for r in rows if not r["practice"]]
    bounds: dict[str, float] = {}
    for r in scored:
        key = task_key(r["scene"])
        if key not in bounds:
            bounds[key] = _lower_bound(r["scene"])
        bound = bounds[key]
        r["ratio_to_lower_bound"] = (r["path_length"] / bound if _success(r)
                                     and 0 < bound < math.inf else math.nan)
    conditions = list(dict.fromkeys(r["condition"] for r in scored))
    tables = {}
    for c in conditions:
        mine = [r for r in scored if r["condition"] == c]
        good = [r for r in mine if _success(r)]
        tables[c] = {"trials": len(mine), "success_rate": len(good) / len(mine),
                     "path_length": describe([r["path_length"] for r in good]),
                     "duration_s": describe([r["duration_s"] for r in good]),
                     "first_move_s": describe([r["first_move_s"] for r in good])}
    paired = []
    for a, b in itertools.combinations(conditions, 2):
        first = {(r["participant"], r["task"]): r for r in scored if r["condition"] == a}
        second = {(r["participant"], r["task"]): r for r in scored if r["condition"] == b}
        both = [(first[k], second[k]) for k in first if k in second
                and _success(first[k]) and _success(second[k])]
        for field in ("path_length", "duration_s"):
            paired.append({"conditions": (a, b), "variable": field,
                           **paired_test([x[field] - y[field] for x, y in both])})
    learning = {}
    for c in conditions:  # every place of a scored trial: NaN where none of them succeeded
        order: dict[int, list[float]] = {}
        for person in dict.fromkeys(r["participant"] for r in scored):
            mine = sorted((r for r in scored if r["condition"] == c
                           and r["participant"] == person), key=lambda r: r["trial"])
            for k, r in enumerate(mine, start=1):
                order.setdefault(k, [])
                if _success(r):
                    order[k].append(r["path_length"])
        learning[c] = {k: float(np.median(v)) if v else math.nan
                       for k, v in sorted(order.items())}
    return {"conditions": conditions, "table1": tables, "trials": scored, "paired": paired,
            "learning": learning}


def _lower_bound(task: Task) -> float:
    """Return a lower bound on the length of every run of ``task`` that counts as reached.

    The certified grid bound, radians in the paper's metric: planar
    (`planners.grid_optimum.lower_bound`), among moving obstacles too, or 3-D
    (`planners.plan3d.lower_bound3d`).
    """
    from planners.grid_optimum import lower_bound
    from planners.plan3d import lower_bound3d

    if isinstance(task, Scene3D):
        return lower_bound3d(task, within=REACH_TOLERANCE)
    return lower_bound(task.fixed_part(), within=REACH_TOLERANCE)


def report_folder_problem(out: str | os.PathLike[str]) -> str | None:
    """Return why a report cannot be written as folder ``out``, or None if it can.

    The folder may be missing (its parent must exist), empty, or hold an earlier report's
    files (`REPORT_FILES`) only; any other folder is left alone.
    """
    from ..core.fileio import name_problem, parent_problem

    root = Path(out)
    if problem := name_problem(root):
        return problem
    if not root.exists():
        return parent_problem(root)
    if not root.is_dir():
        return "exists and is not a folder"
    stray = sorted(p.name for p in root.iterdir() if p.name not in REPORT_FILES)
    return f"holds other files ({stray[0]}, ...); name a new or empty folder" if stray else None


def write_report(out: str | Path, report: dict[str, Any]) -> list[Path]:
    """Write table1.csv, trials.csv, paired.csv, learning.csv and report.png as folder ``out``.

    The set is written whole and swapped in (`cspace_assist.core.fileio.replace_folder`): an
    earlier report in ``out`` is replaced, never mixed with this one.
    """
    from ..core.fileio import replace_folder

    return replace_folder(out, lambda root: _write_report_set(root, report))


def _write_report_set(root: Path, report: dict[str, Any]) -> list[Path]:
    from ..core.fileio import atomic_write_bytes, atomic_write_text, csv_text

    table1 = [{"condition": c, "trials": t["trials"], "success_rate": t["success_rate"],
               "variable": v, **t[v]} for c, t in report["table1"].items()
              for v in ("path_length", "duration_s", "first_move_s") if t[v]]
    trials = [{k: v for k, v in r.items() if k != "scene"} for r in report["trials"]]
    paired = [{**p, "conditions": " - ".join(p["conditions"])} for p in report["paired"]]
    learning = [{"condition": c, "scored_trial": k, "median_path_length": v}
                for c, points in report["learning"].items() for k, v in points.items()
                if math.isfinite(v)]
    written = []
    for name, rows in (("table1.csv", table1), ("trials.csv", trials),
                       ("paired.csv", paired), ("learning.csv", learning)):
        if rows:
            written.append(atomic_write_text(root / name, csv_text(rows)))
    from .plotting import png_bytes

    written.append(atomic_write_bytes(root / "report.png", png_bytes(report_figure(report), 90)))
    return written


def report_figure(report: dict[str, Any]) -> Any:
    """Return the report's picture: lengths per condition (box plots) and the learning curve.

    The learning curve's axis counts scored trials (integer ticks); a condition with no
    successful trial keeps its legend entry, saying so.
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    fig = Figure(figsize=(11, 4.5), layout="constrained")
    ax_box, ax_curve = fig.subplots(1, 2)
    conditions = report["conditions"]
    data = [[r["path_length"] for r in report["trials"] if r["condition"] == c
             and _success(r)] for c in conditions]
    shown = [(c, d) for c, d in zip(conditions, data, strict=True) if d]
    if shown:
        ax_box.boxplot([d for _, d in shown], tick_labels=[c for c, _ in shown])
    ax_box.set_ylabel("path length (rad, the paper's metric)")
    ax_box.set_title("Successful scored trials per condition")
    for c, points in report["learning"].items():
        succeeded = any(math.isfinite(v) for v in points.values())
        ax_curve.plot(list(points), list(points.values()), "o-",
                      label=c if succeeded else f"{c} (no successful trial)")
    ax_curve.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax_curve.set_xlabel("scored trial of the condition")
    ax_curve.set_ylabel("median path length (rad)")
    ax_curve.set_title("Learning curve")
    ax_curve.legend()
    return fig
