"""The bench's records and how they are scored: one `RunRecord` per run of a method on a task.

Scoring: on a task that has a path, a run succeeds when it reaches the target on a certified
path. On a task with no path (the reference proves it on its map and no method found a
certified path), a run succeeds when it proves that there is none (status ``no_path``); a run
that only timed out or gave up is "undecided". A method that cannot run on the task's arm is
``not_applicable``: shown, never counted.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.spacetime import least_clearance
from ..core.statistics import describe
from ..core.torus import euclidean_length, path_length

__all__ = ["COMPARED", "NOT_APPLICABLE", "REFERENCE", "REFERENCE_IN_TIME", "SCORING", "RunRecord",
           "dynamic_comparison", "higher_dimensional_comparison", "higher_dimensional_tasks",
           "method_label",
           "method_summary", "not_applicable", "run_record", "score", "table1"]

#: The method every ratio is taken against (read from the planner registry, `planners.PLANNERS`),
#: and among moving obstacles the earliest arrival over cells x time steps.
REFERENCE = "optimal"
REFERENCE_IN_TIME = "optimal-in-time"
#: The status of a method that cannot run on a task's arm: shown, never counted as a failure.
NOT_APPLICABLE = "not_applicable"
#: How a run is scored, as the table's caption says it.
SCORING = ("success: the target reached on a certified path; on a task with no path, a proof "
           "that there is none (a timeout there is undecided). Ratio: the path's length over a "
           "certified lower bound on every path of the task (never below 1; the optimum's is "
           "the bracket of the reference)")


#: The methods of the paper's question over the tasks of three or more links ("does the
#: three-dimensional C-space still help?"), in the order shown, with what each stands for.
COMPARED = {"simulated-wspace": "W-space: tip and joints (simulated)",
            "simulated-cspace-slice": "C-space: the slice only (simulated)",
            "simulated-cspace": "C-space: the slice and the overview (simulated)",
            "rrtconnect": "RRTConnect", "prm": "PRM", REFERENCE: "the optimum on the map"}


def method_label(method: str, information: str) -> str:
    """Return how tables and pictures name a method under an information model.

    Examples
    --------
    >>> method_label("bug1", "complete"), method_label("bug1", "tactile")
    ('bug1', 'bug1 [tactile]')
    """
    return method if information == "complete" else f"{method} [{information}]"


@dataclass(eq=False)
class RunRecord:
    """One run of a method on a task: what it did and how it scored.

    Parameters
    ----------
    task, task_id : str
        The task's label and key (`cspace_assist.apps.bench_suite.Task`).
    method : str
        A planner's name, ``simulated-cspace``, ``simulated-wspace`` or ``operator:<file>``.
    information : str
        The information model it ran under (`Information.label`).
    kind : str
        ``reference``, ``planner``, ``simulated`` or ``operator``.
    seed : int or None
    status : str
        The planner's status (``solved``, ``no_path``, ``timeout``, ``failed``), or
        `NOT_APPLICABLE`; for operators ``solved`` when the target was reached.
    valid : bool
        Whether the path passed the certified check.
    success : bool
        By the task's scoring (`score`).
    outcome : str
        ``success``, ``failure`` or ``undecided`` (`score`); for a method that cannot run,
        ``not applicable: <why>``.
    path_length, euclidean_length : float
        Radians (the paper's metric and the Euclidean one); NaN without a path.
    planning_time_s, duration_s : float or None
        A planner's time; an operator's motion time, seconds.
    validity_checks, refused_moves : int or None
    known_fraction : float or None
        Under incomplete information, the fraction of C-space known at the end.
    lower_bound, ratio_to_lower_bound : float
        The task's certified lower bound on every path's length, and the path's length over
        it (NaN unless the run succeeded on a path).
    arrival_time_s, struck, min_clearance : float, bool, float or None
        Among moving obstacles (None on a static task): when the run reached the target
        (seconds of the world; None if it did not), whether an obstacle struck the arm (a
        struck run never succeeds), and the least clearance measured along the run
        (`cspace_assist.core.spacetime.least_clearance`, scene units).
    """

    task: str
    task_id: str
    method: str
    information: str
    kind: str
    seed: int | None
    status: str
    valid: bool
    success: bool
    outcome: str
    path_length: float
    euclidean_length: float
    planning_time_s: float | None = None
    duration_s: float | None = None
    validity_checks: int | None = None
    refused_moves: int | None = None
    known_fraction: float | None = None
    lower_bound: float = math.nan
    ratio_to_lower_bound: float = math.nan
    arrival_time_s: float | None = None
    struck: bool | None = None
    min_clearance: float | None = None

    @property
    def label(self) -> str:
        """Return the method's label under its information model (`method_label`)."""
        return method_label(self.method, self.information)

    def as_dict(self) -> dict[str, Any]:
        """Return the record as a row of results.csv and results.json (field -> value)."""
        return dataclasses.asdict(self)


def run_record(task: Any, method: str, kind: str, *, seed: int | None, status: str,
               valid: bool, path: np.ndarray | None, planning_time_s: float | None = None,
               duration_s: float | None = None, checks: int | None = None,
               refused: int | None = None, information: str = "complete",
               known_fraction: float | None = None, times: np.ndarray | None = None,
               struck: bool = False) -> RunRecord:
    """Return the record of a run of ``method`` on ``task`` (a `Task`), its path measured.

    ``path`` is (N, n) unwrapped radians, or None; ``success`` is provisional until `score`.
    Among moving obstacles ``times`` (N,) gives when the arm was at each sample (seconds of
    the world) and ``struck`` whether an obstacle struck it: the record then has its arrival
    time (when it reached the target) and least clearance. A struck run is status
    ``"struck"``.
    """
    has_path = path is not None and len(path) > 1
    timed = {}
    if task.scene.moving:
        timed = {"struck": bool(struck), "arrival_time_s": None, "min_clearance": None}
        if times is not None and has_path:
            timed["min_clearance"] = least_clearance(task.scene, times, path)
            if status == "solved" and not struck:
                timed["arrival_time_s"] = float(times[-1])
        status = "struck" if struck else status
    return RunRecord(
        task=task.label, task_id=task.key, method=method, information=information, kind=kind,
        seed=seed, status=status, valid=bool(valid), success=bool(valid and status == "solved"),
        outcome="", path_length=path_length(path) if has_path else math.nan,
        euclidean_length=euclidean_length(path) if has_path else math.nan,
        planning_time_s=planning_time_s, duration_s=duration_s, validity_checks=checks,
        refused_moves=refused, known_fraction=known_fraction, **timed)


def not_applicable(task: Any, method: str, kind: str, why: str,
                   information: str = "complete") -> RunRecord:
    """Return the record of a method that cannot run on the task's arm (not a failure)."""
    record = run_record(task, method, kind, seed=None, status=NOT_APPLICABLE, valid=False,
                        path=None, information=information)
    record.outcome = f"not applicable: {why}"
    return record


def score(records: list[RunRecord], bound: float, reference: str = REFERENCE) -> None:
    """Score one task's records (see the module) and set their ratios to the lower ``bound``.

    ``reference`` is the method whose "no path" decides a task without one
    (`REFERENCE_IN_TIME` among moving obstacles).
    """
    found = any(r.valid and r.status == "solved" for r in records)
    no_path = not found and any(r.method == reference and r.status == "no_path"
                                for r in records)
    for r in records:
        r.lower_bound = bound
        if r.status == NOT_APPLICABLE:
            continue
        if no_path:
            r.success = r.status == "no_path"
            decided = r.success or (r.status == "solved" and not r.valid)
        else:
            r.success = bool(r.valid and r.status == "solved")
            decided = True
        r.outcome = "success" if r.success else "failure" if decided else "undecided"
        solved = r.success and r.status == "solved"
        r.ratio_to_lower_bound = (r.path_length / bound if solved and 0 < bound < math.inf
                                  else math.nan)


def method_summary(records: list[RunRecord]) -> dict[str, dict[str, float]]:
    """Per method and information model: runs, undecided runs, success rate, median ratio.

    Keyed by `method_label`; the median ratio is the median over tasks of the method's median.

    The ratio is to the task's certified lower bound (``ratio_to_lower_bound``).

    The success rate is over all runs that could run (see the module); undecided runs count
    as not successes; methods not applicable to a task's arm are left out there.
    """
    out: dict[str, dict[str, float]] = {}
    for method in dict.fromkeys(r.label for r in records):
        mine = [r for r in records if r.label == method and r.status != NOT_APPLICABLE]
        if not mine:
            continue
        per_task = []
        for task in dict.fromkeys(r.task_id for r in mine):
            ratios = [r.ratio_to_lower_bound for r in mine
                      if r.task_id == task and math.isfinite(r.ratio_to_lower_bound)]
            if ratios:
                per_task.append(float(np.median(ratios)))
        fractions = [r.known_fraction for r in mine if r.known_fraction is not None]
        out[method] = {"runs": len(mine),
                       "undecided": sum(r.outcome == "undecided" for r in mine),
                       "success_rate": sum(r.success for r in mine) / len(mine),
                       "median_ratio": float(np.median(per_task)) if per_task else math.nan,
                       "median_known_fraction": float(np.median(fractions)) if fractions
                       else math.nan}
    return out


def table1(records: list[RunRecord], method: str) -> dict[str, dict[str, float]]:
    """Return the paper's Table 1 for one method (a `method_label`).

    Mean, minimum, maximum and standard deviation of path length (rad) and of the motion's
    duration (s) over the method's runs that reached the target on a certified path
    (`cspace_assist.core.statistics.describe`).
    """
    mine = [r for r in records if r.label == method and r.success and r.status == "solved"]
    return {field: describe([getattr(r, field) for r in mine])
            for field in ("path_length", "duration_s")}


def higher_dimensional_tasks(tasks: list[Any]) -> list[Any]:
    """Return the tasks (`bench_suite.Task`) whose arms have three or more links."""
    return [t for t in tasks if t.scene.arm.dof >= 3]


def higher_dimensional_comparison(records: list[RunRecord],
                                  tasks: list[Any]) -> dict[str, dict[str, float]]:
    """Return the paper's question over the tasks of three or more links (`Task`s).

    Per method of `COMPARED` that ran on them (complete information): its `method_summary`
    row (runs, success rate, median ratio to the lower bound over tasks), the successful
    runs, the median over tasks of its median path length over the optimum's (the
    reference's certified path on the map: the bound of three links is weak), and ``what``
    the method stands for. Empty without such tasks.

    Examples
    --------
    >>> higher_dimensional_comparison([], [])
    {}
    """
    task_ids = {t.key for t in higher_dimensional_tasks(tasks)}
    mine = [r for r in records if r.task_id in task_ids and r.information == "complete"
            and r.method in COMPARED]
    summary = method_summary(mine)
    optimum = {r.task_id: r.path_length for r in mine if r.method == REFERENCE
               and r.success and r.status == "solved"}

    def to_optimum(method: str) -> float:
        per_task = [np.median([r.path_length / optimum[task] for r in mine
                               if r.method == method and r.task_id == task and r.success
                               and r.status == "solved"] or [math.nan]) for task in optimum]
        per_task = [v for v in per_task if math.isfinite(v)]
        return float(np.median(per_task)) if per_task else math.nan

    return {method: {"what": COMPARED[method], **summary[method],
                     "successes": sum(r.success for r in mine if r.method == method),
                     "median_ratio_to_optimum": to_optimum(method)}
            for method in COMPARED if method in summary}


def dynamic_comparison(records: list[RunRecord]) -> dict[str, dict[str, dict[str, Any]]]:
    """Return, per task among moving obstacles and per method, how the runs went in time.

    Keyed by task label, then method: runs, successes, struck runs, the median arrival time
    (s) of the successful runs and its ratio to the reference's (`REFERENCE_IN_TIME`, the
    earliest certified arrival on its map), and the median least clearance over all runs
    (scene units). Empty without such tasks.

    Examples
    --------
    >>> dynamic_comparison([])
    {}
    """
    out: dict[str, dict[str, dict[str, Any]]] = {}
    timed = [r for r in records if r.struck is not None]
    for task in dict.fromkeys(r.task for r in timed):
        mine = [r for r in timed if r.task == task and r.status != NOT_APPLICABLE]
        # A success without an arrival (a proof that no path exists) has no time to compare.
        best = [r.arrival_time_s for r in mine if r.method == REFERENCE_IN_TIME and r.success
                and r.arrival_time_s is not None]
        rows = {}
        for method in dict.fromkeys(r.method for r in mine):
            runs = [r for r in mine if r.method == method]
            arrivals = [r.arrival_time_s for r in runs
                        if r.success and r.arrival_time_s is not None]
            clear = [r.min_clearance for r in runs if r.min_clearance is not None]
            arrival = float(np.median(arrivals)) if arrivals else math.nan
            rows[method] = {"kind": runs[0].kind, "runs": len(runs),
                            "successes": sum(r.success for r in runs),
                            "struck": sum(bool(r.struck) for r in runs),
                            "median_arrival_s": arrival,
                            "median_arrival_to_optimum": arrival / best[0] if best else math.nan,
                            "median_min_clearance": float(np.median(clear)) if clear
                            else math.nan}
        out[task] = rows
    return out
