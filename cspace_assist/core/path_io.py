"""Export and import of paths: the ``cspace-assist/path@1`` JSON format and the CSV format.

Both formats are DESIGN.md contracts. A path is a sequence of timed, unwrapped configurations;
its metrics and its certified validity are computed when it is written, and a path that fails
the certified check is not written unless the caller asks for it explicitly (it is then marked
``"valid": false``), as the safety invariant requires.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .arm import tip_from_config
from .checks import check_configs
from .collision import path_is_free
from .errors import InputError, PathFormatError, SceneError, UnsafePathError
from .fileio import InputFileError, atomic_write_text, parse_json, read_input_text
from .scene import REACH_TOLERANCE, Scene
from .scene_io import scene_from_dict, scene_to_dict, shown, warn_unknown
from .torus import euclidean_length, path_length, torus_distance

__all__ = [
    "CSV_HEADER",
    "csv_header",
    "PATH_FORMAT",
    "PathRecord",
    "parse_metrics",
    "parse_samples",
    "path_metrics",
    "path_from_dict",
    "path_to_csv",
    "path_to_dict",
    "read_path",
    "read_path_csv",
    "run_problem",
    "write_path",
]

PATH_FORMAT = "cspace-assist/path@1"
CSV_HEADER = ("t", "theta1", "theta2", "x", "y")


def csv_header(dof: int) -> tuple[str, ...]:
    """Return the CSV header for an arm of ``dof`` joints: ``t,theta1,...,theta<dof>,x,y``."""
    return ("t", *(f"theta{k + 1}" for k in range(dof)), "x", "y")


#: The operator's control modes (the paper's C-space control, and W-space joint and tip modes).
CONTROL_MODES: tuple[str, ...] = ("cspace", "joint", "tip")
#: The top-level fields of a path file.
_PATH_FIELDS = {"format", "scene", "source", "control_mode", "samples", "metrics"}
#: Largest sample time in a path file, seconds (about 31 years).
MAX_TIME_S = 1e9
#: Largest magnitude of an unwrapped angle in a path file, radians: a path starts within the
#: scene's bound of 1e4 and may turn on for 150,000 turns; a float still resolves 1e-9 rad.
MAX_PATH_ANGLE = 1e6


@dataclass(frozen=True, eq=False)
class PathRecord:
    """A path through a scene, as it is exported.

    Parameters
    ----------
    scene : Scene
        The scene, embedded whole in the file.
    t : ndarray, shape (N,)
        Time of each sample in seconds, non-decreasing.
    theta : ndarray, shape (N, n)
        Unwrapped joint angles in radians, n the arm's joints: consecutive samples differ by
        the motion made.
    source : str
        Who made it: ``"operator"``, ``"bug1"``, ``"rrt"``, ...
    control_mode : str or None
        For operator paths, ``"cspace"``, ``"joint"`` or ``"tip"``.
    metrics : dict
        At least ``path_length`` and ``euclidean_length`` (radians), ``duration_s`` (seconds)
        and ``valid`` (certified collision-free).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("open")
    >>> file = pathlib.Path(tempfile.mkdtemp()) / "steps.json"
    >>> record = write_path(file, scene, [scene.start.config, scene.start.config + [0.0, 0.1]],
    ...                     [0.0, 0.5], source="example")
    >>> record.source, record.t.tolist(), record.metrics["duration_s"]
    ('example', [0.0, 0.5], 0.5)
    """

    scene: Scene
    t: np.ndarray
    theta: np.ndarray
    source: str
    control_mode: str | None
    metrics: dict[str, Any]


def path_metrics(scene: Scene, t: np.ndarray, theta: np.ndarray) -> dict[str, Any]:
    """Return the metrics of a path: lengths (radians), times (s) and certified validity.

    ``duration_s`` runs from the first sample to the last; ``first_move_s`` from the first
    sample to the start of the first motion (the last sample before the configuration first
    changes; None if it never does): a session records when the task was shown as its first
    sample, and (with a top speed, as in a study's trials) the arm's rest before each move,
    so that these are the time to complete the task and the time to the first move.

    Parameters
    ----------
    scene : Scene
    t : array_like, shape (N,)
    theta : array_like, shape (N, n)
        Unwrapped configurations. Among moving obstacles the path is certified in time: the
        arm moves linearly from each sample to the next over their times.
    """
    qs = check_configs(theta, scene.arm.dof)
    times = np.asarray(t, dtype=float)
    if scene.moving:  # certified in space and time: each segment over its samples' times
        from .spacetime import path_is_free_in_time

        valid = path_is_free_in_time(scene, times, qs)
    else:
        valid = path_is_free(scene, qs)
    return {
        "path_length": path_length(qs),
        "euclidean_length": euclidean_length(qs),
        "duration_s": float(times[-1] - times[0]) if len(times) else 0.0,
        "first_move_s": first_move_time(times, qs),
        "valid": valid,
    }


def first_move_time(t: np.ndarray, theta: np.ndarray) -> float | None:
    """Return the seconds from the first sample to the start of the first motion, or None.

    Parameters
    ----------
    t : ndarray, shape (N,)
    theta : ndarray, shape (N, n)

    Examples
    --------
    >>> first_move_time(np.array([0.0, 2.5, 2.6]), np.array([[0.0, 0.0], [0.0, 0.0], [0.1, 0.0]]))
    2.5
    """
    moved = np.flatnonzero(np.any(theta[1:] != theta[:-1], axis=1))
    return float(t[moved[0]] - t[0]) if len(moved) else None


def run_problem(scene: Scene, theta: np.ndarray) -> str | None:
    """Return why a recording is not a run of the scene's task, or None if it is one.

    A run has at least two samples and starts within `REACH_TOLERANCE` of the task's start.

    Parameters
    ----------
    scene : Scene
        The task's scene.
    theta : ndarray, shape (N, n)
        The recording's unwrapped configurations, radians.
    """
    if len(theta) < 2:
        return f"has {len(theta)} sample; a run has at least two"
    away = float(torus_distance(theta[0], scene.start.config))
    if away > REACH_TOLERANCE:
        return (f"starts {away:.3g} rad from the task's start (more than {REACH_TOLERANCE:g}): "
                "not a run of this task")
    return None


def _make_record(scene: Scene, theta: np.ndarray, t: np.ndarray | None, source: str,
                 control_mode: str | None, extra: dict[str, Any] | None = None) -> PathRecord:
    # What the reader (`path_from_dict`) refuses is never written: every check of it here.
    qs = check_configs(theta, scene.arm.dof)
    if not len(qs):
        raise InputError("a path has at least one sample, got none")
    times = np.zeros(len(qs)) if t is None else np.asarray(t, dtype=float)
    if times.shape != (len(qs),):
        raise InputError(f"t has shape {times.shape}, expected ({len(qs)},) to match theta")
    if not np.all(np.abs(times) <= MAX_TIME_S) or np.any(np.diff(times) < 0):
        raise InputError(f"t must be non-decreasing seconds within {MAX_TIME_S:g}")
    if not np.all(np.abs(qs) <= MAX_PATH_ANGLE):
        raise InputError(f"theta must be within {MAX_PATH_ANGLE:g} rad (unwrapped)")
    if len(qs) > 1 and np.abs(np.diff(qs, axis=0)).max() > np.pi:
        raise InputError("theta jumps by more than pi between two samples: it must be "
                         "unwrapped")
    if control_mode is not None and control_mode not in CONTROL_MODES:
        raise InputError(f"control_mode must be one of {CONTROL_MODES}, got {control_mode!r}")
    metrics = {**(extra or {}), **path_metrics(scene, times, qs)}
    return PathRecord(scene, times, qs, source, control_mode, metrics)


def path_to_dict(record: PathRecord) -> dict[str, Any]:
    """Return the record as a dictionary in the ``cspace-assist/path@1`` format."""
    out: dict[str, Any] = {
        "format": PATH_FORMAT,
        "scene": scene_to_dict(record.scene),
        "source": record.source,
    }
    if record.control_mode is not None:
        out["control_mode"] = record.control_mode
    out["samples"] = [{"t": float(t), "theta": [float(a) for a in angles]}
                      for t, angles in zip(record.t, record.theta, strict=True)]
    out["metrics"] = dict(record.metrics)
    return out


def path_to_csv(record: PathRecord) -> str:
    """Return the path as CSV text, header ``t,theta1,theta2[,theta3],x,y`` (floats lossless)."""
    tips = tip_from_config(record.scene.arm, record.theta)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(csv_header(record.scene.arm.dof))
    for t, angles, tip in zip(record.t, record.theta, tips, strict=True):
        writer.writerow([repr(float(v)) for v in (t, *angles, *tip)])
    return buf.getvalue()


def write_path(
    file: str | os.PathLike[str],
    scene: Scene,
    theta: np.ndarray,
    t: np.ndarray | None = None,
    *,
    source: str = "operator",
    control_mode: str | None = None,
    extra_metrics: dict[str, Any] | None = None,
    allow_invalid: bool = False,
) -> PathRecord:
    """Export a path atomically, as JSON or CSV by the file's suffix; return the record.

    Parameters
    ----------
    file : path-like
        Ends in ``.json`` (the full record) or ``.csv`` (samples and endpoint positions).
    scene : Scene
    theta : array_like, shape (N, n)
        Unwrapped configurations, radians, one angle per joint of the scene's arm.
    t : array_like, shape (N,), optional
        Sample times in seconds; zeros when omitted.
    source, control_mode
        See `PathRecord`.
    extra_metrics : dict, optional
        Further metrics to store (e.g. ``"refused_moves"``); the computed ones take precedence.
    allow_invalid : bool
        Write a path that fails the certified check, marked ``"valid": false``. Without it such
        a path raises `UnsafePathError` and nothing is written.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("open")
    >>> q = scene.start.config
    >>> file = pathlib.Path(tempfile.mkdtemp()) / "steps.json"
    >>> record = write_path(file, scene, [q, q + [0.1, 0.0]], source="example")
    >>> record.metrics["valid"], round(record.metrics["path_length"], 3)
    (True, 0.1)
    """
    suffix = Path(file).suffix.lower()
    if suffix not in (".json", ".csv"):
        given = suffix or "no suffix"
        raise InputError(f"{file}: a path is written as .json or .csv, not {given!r}")
    record = _make_record(scene, theta, t, source, control_mode, extra_metrics)
    if not record.metrics["valid"] and not allow_invalid:
        raise UnsafePathError(f"{file}: the path is not certified collision-free; not written")
    if suffix == ".json":
        atomic_write_text(file, json.dumps(path_to_dict(record), indent=1) + "\n")
    else:
        atomic_write_text(file, path_to_csv(record))
    return record


def _fail(file: str, field: str, message: str) -> PathFormatError:
    return PathFormatError(f"{file}: {field}: {message}")


def _within(value: Any, bound: float) -> bool:
    """Return whether ``value`` is a JSON number (not a bool) of magnitude at most ``bound``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value) and abs(value) <= bound
    except OverflowError:  # an int too large for a float
        return False


def path_from_dict(data: Any, source: str = "<path>") -> PathRecord:
    """Build a `PathRecord` from a ``cspace-assist/path@1`` dictionary, checking every field.

    The metrics are kept as the file gives them; `path_metrics` recomputes them.

    Raises
    ------
    PathFormatError
        Naming the file and the first bad field.
    """
    if not isinstance(data, dict):
        raise _fail(source, "path", "must be a JSON object")
    if data.get("format") != PATH_FORMAT:
        raise _fail(source, "format", f"expected {PATH_FORMAT!r}, got {data.get('format')!r}")
    for key in ("scene", "source", "samples", "metrics"):
        if key not in data:
            raise _fail(source, key, "missing")
    warn_unknown(data, _PATH_FIELDS, source)
    try:
        scene = scene_from_dict(data["scene"], source)
    except SceneError as exc:
        field, message = exc.problems[0]
        raise _fail(source, "scene" if field == "scene" else f"scene.{field}", message) from None
    if not isinstance(data["source"], str) or not data["source"] or len(data["source"]) > 200:
        raise _fail(source, "source", f"must be a string of 1 to 200 characters, got "
                                      f"{shown(data['source'])}")
    mode = data.get("control_mode")
    if mode is not None and mode not in CONTROL_MODES:
        raise _fail(source, "control_mode", f"must be one of {', '.join(CONTROL_MODES)}")
    times, thetas = parse_samples(data["samples"], scene.arm.dof, source)
    metrics = parse_metrics(data["metrics"], source)
    return PathRecord(scene, times, thetas, data["source"], mode, metrics)


def parse_samples(samples: Any, dof: int, source: str = "<path>"
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Return a path file's samples, checked: times (N,) seconds and angles (N, dof) radians.

    Each sample is ``{"t": seconds, "theta": [dof angles]}``: times within `MAX_TIME_S` and
    not decreasing, angles within `MAX_PATH_ANGLE`, unwrapped (no jump above pi).

    Raises
    ------
    PathFormatError
        Naming the file and the first bad sample.
    """
    if not isinstance(samples, list) or not samples:
        raise _fail(source, "samples", "must be a non-empty list")
    times: list[float] = []
    thetas: list[list[float]] = []
    for i, sample in enumerate(samples):
        field = f"samples[{i}]"
        if not isinstance(sample, dict) or "t" not in sample or "theta" not in sample:
            raise _fail(source, field, 'must be {"t": seconds, "theta": [one angle per '
                                       'joint]}')
        theta = sample["theta"]
        if not _within(sample["t"], MAX_TIME_S):
            raise _fail(source, f"{field}.t", f"must be a number of seconds within "
                                              f"{MAX_TIME_S:g}, got {shown(sample['t'])}")
        if not (isinstance(theta, list) and len(theta) == dof
                and all(_within(v, MAX_PATH_ANGLE) for v in theta)):
            raise _fail(source, f"{field}.theta", f"must be a list of {dof} numbers (the arm's "
                                                  f"joints) within {MAX_PATH_ANGLE:g} rad, got "
                                                  f"{shown(theta)}")
        if times and sample["t"] < times[-1]:
            raise _fail(source, f"{field}.t", "times must not decrease")
        if thetas and max(abs(a - b) for a, b in zip(theta, thetas[-1], strict=True)) > np.pi:
            raise _fail(source, f"{field}.theta",
                        "jumps by more than pi from the previous sample: theta must be unwrapped")
        times.append(float(sample["t"]))
        thetas.append([float(v) for v in theta])
    return np.array(times), np.array(thetas).reshape(-1, dof)


def parse_metrics(metrics: Any, source: str = "<path>") -> dict[str, Any]:
    """Return a path file's metrics object, its ``moves_refused`` checked to be a count.

    The other metrics are kept as the file gives them (a reader computes them again).
    """
    if not isinstance(metrics, dict):
        raise _fail(source, "metrics", "must be an object")
    refused = metrics.get("moves_refused")
    if refused is not None and (isinstance(refused, bool) or not isinstance(refused, int)
                                or not 0 <= refused <= 10**12):
        raise _fail(source, "metrics.moves_refused", f"must be a count, got {shown(refused)}")
    return metrics


def read_path(file: str | os.PathLike[str]) -> PathRecord:
    """Read a path JSON file; see `path_from_dict` for the checks.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("open")
    >>> file = pathlib.Path(tempfile.mkdtemp()) / "steps.json"
    >>> _ = write_path(file, scene, [scene.start.config, scene.start.config + [0.0, 0.1]])
    >>> record = read_path(file)
    >>> record.scene.name, record.theta.shape
    ('open', (2, 2))
    """
    name = os.fspath(file)
    try:
        data = parse_json(read_input_text(name))
    except InputFileError as exc:
        raise _fail(name, exc.field, str(exc)) from None
    return path_from_dict(data, name)


def read_path_csv(file: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a path CSV file of any number of joints (the header says how many).

    Returns
    -------
    t : ndarray, shape (N,)
    theta : ndarray, shape (N, n)
    tip : ndarray, shape (N, 2)
        The endpoint positions ``(x, y)``.
    """
    name = os.fspath(file)
    try:
        rows = list(csv.reader(read_input_text(name).splitlines()))
    except InputFileError as exc:
        raise _fail(name, exc.field, str(exc)) from None
    header = tuple(rows[0]) if rows else ()
    dof = len(header) - 3
    if dof < 1 or header != csv_header(dof):
        raise _fail(name, "header", f"expected {','.join(CSV_HEADER)} (or with theta3)")
    try:
        values = np.array([[float(v) for v in row] for row in rows[1:]], dtype=float)
    except ValueError as exc:
        raise _fail(name, "rows", f"not numbers: {exc}") from None
    values = values.reshape(-1, len(header)) if values.size else np.empty((0, len(header)))
    if values.ndim != 2 or values.shape[1] != len(header):
        raise _fail(name, "rows", f"each row needs {len(header)} values")
    return values[:, 0], values[:, 1:1 + dof], values[:, 1 + dof:]
