"""The bench's runs in the log format of OMPL's Benchmark class, one experiment per task.

``ompl_benchmark_statistics`` (in the ompl package) reads the logs into the SQLite database
that Planner Arena opens; every method (planners, simulated operators, recordings) is one of
its "planners", every run one of its runs.
"""

from __future__ import annotations

import math
import platform
import re
import socket
import time
from typing import TYPE_CHECKING, Any

from ..core.text import printable
from .bench_scoring import RunRecord
from .bench_suite import Task, file_stem

if TYPE_CHECKING:
    from .bench import Settings

__all__ = ["ompl_log", "versions"]

def versions() -> dict[str, str]:
    """Return the versions of Python and of the packages a result depends on."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("cspace-assist", "ompl", "numpy", "shapely", "scipy", "matplotlib"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "unknown"
    return out


def ompl_log(task: Task, records: list[RunRecord], settings: Settings,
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
    methods = list(dict.fromkeys(r.label for r in records))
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
        mine = [r for r in records if r.label == method]
        kind = mine[0].kind
        lines += [printable(re.sub(r"[\s\[\]]+", "_", method).strip("_")),
                  "1 common properties", f"kind = {kind}",
                  f"{len(props)} properties for each run"]
        lines += [f"{name} {kind_}" for name, kind_, _ in props]
        lines.append(f"{len(mine)} runs")
        lines += ["; ".join(value(_log_field(r, key)) for _, _, key in props) + "; "
                  for r in mine]
        lines.append(".")
    return "\n".join(lines) + "\n"


def _log_field(record: RunRecord, key: str) -> Any:
    """Return a record's field for the OMPL log; "time" is planning time, or the duration."""
    if key == "time_s":
        planning = record.planning_time_s
        return planning if planning is not None else record.duration_s
    return getattr(record, key)
