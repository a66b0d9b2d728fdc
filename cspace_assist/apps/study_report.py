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

A trial file that cannot be read is reported in one line and left out.
"""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import CspaceAssistError
from ..core.path_io import read_path

__all__ = ["TRIAL_FILE", "paired_test", "read_trials", "study_report", "write_report"]

#: The name of a trial's file in a participant's folder.
TRIAL_FILE = re.compile(r"\d{3}-(trial|practice)-[a-z-]+-task\d+\.json")
#: Most participants and trials read from a study folder.
MAX_PARTICIPANTS, MAX_TRIALS = 1000, 10_000


def read_trials(folder: str | Path) -> tuple[list[dict[str, Any]], list[str]]:
    """Return one row per trial of every participant in ``folder``, and one line per problem."""
    rows, problems = [], []
    participants = sorted(p for p in Path(folder).iterdir() if (p / "participant.json").is_file())
    for person in participants[:MAX_PARTICIPANTS]:
        for file in sorted(f for f in person.iterdir() if TRIAL_FILE.fullmatch(f.name)):
            if len(rows) >= MAX_TRIALS:
                problems.append(f"{folder}: more than {MAX_TRIALS} trials; the rest left out")
                return rows, problems
            try:
                record = read_path(file)
            except CspaceAssistError as exc:
                problems.append(str(exc).splitlines()[0])
                continue
            m = record.metrics
            if not (isinstance(m.get("condition"), str) and isinstance(m.get("task"), str)
                    and isinstance(m.get("trial"), int) and not isinstance(m["trial"], bool)
                    and isinstance(m.get("practice"), bool)):
                problems.append(f"{file}: metrics: not a trial of a study (condition, task, "
                                "trial and practice of their types)")
                continue
            rows.append({"participant": person.name, "condition": m["condition"][:40],
                         "task": m["task"][:255], "trial": m["trial"],
                         "practice": m["practice"], "simulated": m.get("simulated") is True,
                         "reached": bool(m.get("reached")), "valid": bool(m["valid"]),
                         "path_length": float(m["path_length"]),
                         "duration_s": float(m["duration_s"]),
                         "refused_moves": m.get("moves_refused"), "scene": record.scene})
    return rows, problems


def _success(row: dict[str, Any]) -> bool:
    return row["reached"] and row["valid"]


def _describe(values: list[float]) -> dict[str, float]:
    if not values:
        return {}
    a = np.array(values)
    return {"mean": float(a.mean()), "min": float(a.min()), "max": float(a.max()),
            "std": float(a.std(ddof=1)) if len(a) > 1 else 0.0, "n": len(a)}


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
    from planners.grid_optimum import lower_bound

    from .bench import scene_key

    scored = [r for r in rows if not r["practice"]]
    bounds: dict[str, float] = {}
    for r in scored:
        key = scene_key(r["scene"])
        if key not in bounds:
            bounds[key] = lower_bound(r["scene"])
        bound = bounds[key]
        r["ratio_to_lower_bound"] = (r["path_length"] / bound if _success(r)
                                     and 0 < bound < math.inf else math.nan)
    conditions = list(dict.fromkeys(r["condition"] for r in scored))
    tables = {}
    for c in conditions:
        mine = [r for r in scored if r["condition"] == c]
        good = [r for r in mine if _success(r)]
        tables[c] = {"trials": len(mine), "success_rate": len(good) / len(mine),
                     "path_length": _describe([r["path_length"] for r in good]),
                     "duration_s": _describe([r["duration_s"] for r in good])}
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
    for c in conditions:
        order: dict[int, list[float]] = {}
        for person in dict.fromkeys(r["participant"] for r in scored):
            mine = sorted((r for r in scored if r["condition"] == c
                           and r["participant"] == person), key=lambda r: r["trial"])
            for k, r in enumerate(mine, start=1):
                if _success(r):
                    order.setdefault(k, []).append(r["path_length"])
        learning[c] = {k: float(np.median(v)) for k, v in sorted(order.items())}
    return {"conditions": conditions, "table1": tables, "trials": scored, "paired": paired,
            "learning": learning}


def write_report(out: str | Path, report: dict[str, Any]) -> list[Path]:
    """Write table1.csv, trials.csv, paired.csv, learning.csv and report.png into ``out``."""
    from matplotlib.figure import Figure

    from ..core.fileio import atomic_write_bytes, atomic_write_text, csv_text

    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    table1 = [{"condition": c, "trials": t["trials"], "success_rate": t["success_rate"],
               "variable": v, **t[v]} for c, t in report["table1"].items()
              for v in ("path_length", "duration_s") if t[v]]
    trials = [{k: v for k, v in r.items() if k != "scene"} for r in report["trials"]]
    paired = [{**p, "conditions": " - ".join(p["conditions"])} for p in report["paired"]]
    learning = [{"condition": c, "scored_trial": k, "median_path_length": v}
                for c, points in report["learning"].items() for k, v in points.items()]
    written = []
    for name, rows in (("table1.csv", table1), ("trials.csv", trials),
                       ("paired.csv", paired), ("learning.csv", learning)):
        if rows:
            written.append(atomic_write_text(root / name, csv_text(rows)))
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
        ax_curve.plot(list(points), list(points.values()), "o-", label=c)
    ax_curve.set_xlabel("scored trial of the condition")
    ax_curve.set_ylabel("median path length (rad)")
    ax_curve.set_title("Learning curve")
    ax_curve.legend()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    written.append(atomic_write_bytes(root / "report.png", buf.getvalue()))
    return written
