"""Path files of 3-D scenes (``cspace-assist/path@1`` with the steered joints' names).

A path of a ``scene@3`` scene is written as the planar ones are (`cspace_assist.core.path_io`):
JSON with the scene embedded (its document as read, and the file it came from), the source,
the samples and the metrics, or CSV; it also names the steered joints (``"joints"``, theta's
order) and gives the tool point. It is certified before it is written
(`Collider.segment_is_free` on every segment): an uncertified path raises `UnsafePathError`
and nothing is written. Files are written atomically.

CSV: a header ``t,<joint>,...,x,y,z`` (the steered joints' names; x, y, z the tool point in
metres) and one row a sample.

`read_path3d` reads a JSON path file of a 3-D scene back, every field checked; its embedded
scene stays a document (a path file's names never reach the file system: a reader compares
the document with a scene it loaded itself, `Path3DRecord.is_of`).
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .collision3d import Collider
from .cspace_map3d import short_change
from .errors import InputError, PathFormatError, SceneError, UnsafePathError
from .fileio import InputFileError, atomic_write_text, parse_json, read_input_text
from .path_io import (
    PATH_FORMAT,
    PathRecord,
    first_move_time,
    parse_metrics,
    parse_samples,
    path_from_dict,
)
from .scene import REACH_TOLERANCE
from .scene3d import MAX_STEERED, SCENE3D_FORMAT, Scene3D, read_scene3d, scene3d_from_dict
from .text import printable
from .trajectory import Trajectory, write_timed

__all__ = ["Path3DRecord", "path3d_from_dict", "path3d_metrics", "read_path3d", "read_recording",
           "run3d_problem", "scene_of_path3d", "write_path3d", "write_trajectory3d"]


@dataclass(frozen=True, eq=False)
class Path3DRecord:
    """A path of a 3-D scene as read from its file.

    Parameters
    ----------
    document : dict
        The scene's document embedded in the file (as read, not loaded).
    joints : tuple of str
        The steered joints' names, theta's order.
    t : ndarray, shape (N,)
        Seconds, non-decreasing.
    theta : ndarray, shape (N, m)
        The steered joints' unwrapped angles, radians.
    source : str
    metrics : dict
        As the file gives them (`path3d_metrics` computes them again).
    """

    document: dict
    joints: tuple[str, ...]
    t: np.ndarray
    theta: np.ndarray
    source: str
    metrics: dict

    def is_of(self, scene: Scene3D) -> bool:
        """Return whether the file embeds ``scene`` (its document) and steers its joints."""
        return self.document == scene.document and self.joints == scene.steered


def path3d_metrics(collider: Collider, theta: np.ndarray, t: np.ndarray) -> dict[str, Any]:
    """Return a path's metrics: its lengths, duration and whether it is certified.

    The lengths in radians (the paper's metric and the Euclidean), the duration and the time
    to the first motion in seconds (`cspace_assist.core.path_io.first_move_time`), ``valid``
    from the certified check of every segment. ``theta`` (N, m) radians, ``t`` (N,) seconds.
    """
    steps = np.diff(theta, axis=0)
    valid = collider.path_is_free(theta)
    return {"path_length": float(np.abs(steps).sum()),
            "euclidean_length": float(np.linalg.norm(steps, axis=1).sum()),
            "duration_s": float(t[-1] - t[0]) if len(t) else 0.0,
            "first_move_s": first_move_time(t, theta), "valid": valid}


def run3d_problem(scene: Scene3D, theta: np.ndarray) -> str | None:
    """Return why a recording (N, m) radians is not a run of the scene's task, or None.

    A run has at least two samples and starts within `REACH_TOLERANCE` of the task's start
    (the paper's metric, the short way round a continuous joint), as a planar one
    (`cspace_assist.core.path_io.run_problem`).
    """
    if len(theta) < 2:
        return f"has {len(theta)} sample; a run has at least two"
    away = float(np.abs(short_change(theta[0], scene.start, scene.limits)).sum())
    if away > REACH_TOLERANCE:
        return (f"starts {away:.3g} rad from the task's start (more than {REACH_TOLERANCE:g}): "
                "not a run of this task")
    return None


def write_path3d(file: str | os.PathLike[str], scene: Scene3D, theta: np.ndarray,
                 t: np.ndarray | None = None, *, source: str,
                 extra_metrics: dict[str, Any] | None = None,
                 collider: Collider | None = None) -> dict[str, Any]:
    """Write a path of ``scene`` atomically, JSON or CSV by the suffix; return its record.

    Parameters
    ----------
    file : path-like
        Ends in ``.json`` or ``.csv``.
    scene : Scene3D
    theta : array_like, shape (N, m)
        The steered joints' angles, radians (continuous: no jumps of 2 pi).
    t : array_like, shape (N,), optional
        Sample times in seconds; zeros when omitted.
    source : str
        Who made the path ("rrtconnect", "optimal", "operator", ...).
    extra_metrics : dict, optional
        Further metrics (the computed ones take precedence).

    Raises
    ------
    UnsafePathError
        If the path is not certified collision-free; nothing is written.
    """
    suffix = Path(file).suffix.lower()
    if suffix not in (".json", ".csv"):
        raise InputError(f"{file}: a path is written as .json or .csv, not "
                         f"{suffix or 'no suffix'!r}")
    theta = np.asarray(theta, dtype=float).reshape(-1, scene.dof)
    t = np.zeros(len(theta)) if t is None else np.asarray(t, dtype=float)
    collider = collider or Collider(scene)
    metrics = {**(extra_metrics or {}), **path3d_metrics(collider, theta, t)}
    if not metrics["valid"]:
        raise UnsafePathError(f"{file}: the path is not certified collision-free; not written")
    tool = collider.frames_many(theta)[:, len(scene.chain) - 1, :3, 3]
    record = {"format": PATH_FORMAT, "scene": scene.document, "scene_file": scene.source,
              "joints": list(scene.steered), "source": source,
              "samples": [{"t": float(ti), "theta": [float(v) for v in q]}
                          for ti, q in zip(t, theta, strict=True)],
              "metrics": metrics}
    if suffix == ".json":
        atomic_write_text(file, json.dumps(record, indent=1) + "\n")
    else:
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(["t", *scene.steered, "x", "y", "z"])
        for ti, q, p in zip(t, theta, tool, strict=True):
            writer.writerow([repr(float(ti)), *(repr(float(v)) for v in q),
                             *(repr(float(v)) for v in p)])
        atomic_write_text(file, out.getvalue())
    return record


def write_trajectory3d(file: str | os.PathLike[str], scene: Scene3D, theta: np.ndarray,
                       max_velocity: float | np.ndarray, max_acceleration: float | np.ndarray,
                       sample_period: float = 0.05,
                       collider: Collider | None = None) -> Trajectory:
    """Write a certified path of ``scene`` as a joint trajectory of every joint, atomically.

    `cspace_assist.core.trajectory.write_trajectory` for a URDF arm: the path (N, m) of the
    steered joints is shortened and timed under the limits (per steered joint, rad/s and
    rad/s^2), and the file names every moving joint of the URDF's chain in its order, the
    held ones constant at their scene angles and at rest, so a real controller can play it.

    Raises
    ------
    UnsafePathError
        If the path is not certified collision-free (nothing is written).
    """
    collider = collider or Collider(scene)
    theta = np.asarray(theta, dtype=float).reshape(-1, scene.dof)
    if not collider.path_is_free(theta):
        raise UnsafePathError(f"{file}: the path is not certified collision-free; not written")
    names = [joint.name for joint in scene.chain if joint.moves]
    held = np.array([scene.fixed.get(name, 0.0) for name in names])
    steered = np.array([names.index(name) for name in scene.steered])
    return write_timed(file, scene.name, names, theta, collider.motions_are_free,
                       collider.path_is_free, max_velocity, max_acceleration, sample_period,
                       held, steered)


_PATH3D_FIELDS = {"format", "scene", "scene_file", "joints", "source", "samples", "metrics"}


def read_path3d(file: str | os.PathLike[str]) -> Path3DRecord:
    """Read a JSON path file of a 3-D scene (`write_path3d`), checking every field.

    Raises
    ------
    PathFormatError
        Naming the file and the first bad field.
    """
    name = os.fspath(file)
    return path3d_from_dict(_parsed(name), name)


def read_recording(file: str | os.PathLike[str]) -> PathRecord | Path3DRecord:
    """Read a JSON path file of either kind, by its embedded scene's format, read once.

    A 3-D scene's (``scene@3``): `path3d_from_dict`; else `cspace_assist.core.path_io.
    path_from_dict`.

    Raises
    ------
    PathFormatError
        Naming the file and the first bad field.
    """
    name = os.fspath(file)
    data = _parsed(name)
    spatial = (isinstance(data, dict) and isinstance(data.get("scene"), dict)
               and data["scene"].get("format") == SCENE3D_FORMAT)
    return path3d_from_dict(data, name) if spatial else path_from_dict(data, name)


def _parsed(name: str) -> Any:
    """Return a path file's JSON, its reading's problem a `PathFormatError`."""
    try:
        return parse_json(read_input_text(name))
    except InputFileError as exc:
        raise PathFormatError(f"{name}: {exc.field}: {exc}") from None


def path3d_from_dict(data: Any, name: str = "<path>") -> Path3DRecord:
    """Build a `Path3DRecord` from a 3-D path file's parsed JSON, checking every field.

    Raises
    ------
    PathFormatError
        Naming the file (``name``) and the first bad field.
    """
    if not isinstance(data, dict) or data.get("format") != PATH_FORMAT:
        raise PathFormatError(f"{name}: format: expected {PATH_FORMAT!r}")
    extra = sorted(set(data) - _PATH3D_FIELDS, key=str)
    if extra:
        raise PathFormatError(f"{name}: {printable(str(extra[0]))[:40]}: not a field of a "
                              "3-D path file")
    joints = data.get("joints")
    if (not isinstance(joints, list) or not 0 < len(joints) <= MAX_STEERED
            or not all(isinstance(j, str) and 0 < len(j) <= 200 for j in joints)):
        raise PathFormatError(f"{name}: joints: must be a list of 1 to {MAX_STEERED} joint "
                              "names")
    if not isinstance(data.get("scene"), dict):
        raise PathFormatError(f"{name}: scene: must be the scene's document (an object)")
    source = data.get("source")
    if not isinstance(source, str) or not 0 < len(source) <= 200:
        raise PathFormatError(f"{name}: source: must be a string of 1 to 200 characters")
    t, theta = parse_samples(data.get("samples"), len(joints), name)
    return Path3DRecord(data["scene"], tuple(joints), t, theta, source,
                        parse_metrics(data.get("metrics"), name))


def scene_of_path3d(record: Path3DRecord, file: str | os.PathLike[str],
                    scene: str | os.PathLike[str] | None = None) -> Scene3D:
    """Return the scene of a 3-D path file: ``scene``, or the document it embeds.

    Given ``scene`` (a built-in 3-D scene's name or a ``scene@3`` file), the recording must
    embed it (`Path3DRecord.is_of`). Without, the embedded document is read as a scene file
    beside the recording would be (its URDF a bundled arm or a file in the recording's
    folder: a path file's names reach no other place).

    Raises
    ------
    SceneError
        If the scene is invalid (the embedded one: one line per problem, naming the file and
        the field under ``scene``).
    InputError
        If the recording is not of ``scene``.
    """
    if scene is not None:
        loaded = read_scene3d(scene)
        if not record.is_of(loaded):
            raise InputError(f"{file}: scene: not a recording of {os.fspath(scene)!r} (the "
                             "document it embeds, or its joints, differ)")
        return loaded
    try:
        return scene3d_from_dict(record.document, os.fspath(file), Path(file).parent)
    except SceneError as exc:  # the fields of the path file's embedded scene
        raise SceneError(os.fspath(file), [(f"scene.{field}" if field else "scene", message)
                                           for field, message in exc.problems]) from None
