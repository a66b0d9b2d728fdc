"""Robot trajectories: a certified path, timed under joint limits, as ROS's JointTrajectory.

The format ``cspace-assist/joint-trajectory@1`` is shaped as ``trajectory_msgs/JointTrajectory``
in JSON: ``joint_names`` and ``points``, each with ``positions``, ``velocities`` and
``accelerations`` (radians, per second, per second squared) and ``time_from_start`` as
``{"sec", "nanosec"}``. The path is first shortened inside the free space it certified
(`shorten`: each vertex joined to the farthest later one that a certified straight motion
reaches, so a grid path's staircase becomes a few long stretches), then followed exactly: it
is straight between its vertices in joint space, so the arm comes to rest at every corner and
runs each straight stretch (collinear vertices merged) with a trapezoidal profile, the fastest
one under the per-joint limits ``max_velocity`` and ``max_acceleration``. It starts and ends at
rest on the path's ends. Points are given at every change of phase and every
``sample_period`` seconds between; their number is bounded (`MAX_POINTS`) and checked before
anything is computed.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from .checks import check_configs
from .collision import path_is_free, segments_are_free
from .errors import InputError, PathFormatError, UnsafePathError
from .fileio import InputFileError, atomic_write_text, parse_json, read_input_text
from .scene import Scene

__all__ = ["MAX_JOINTS", "MAX_POINTS", "TRAJECTORY_FORMAT", "Trajectory", "point_count",
           "read_trajectory", "shorten", "shorten_by", "time_parameterize", "write_timed",
           "write_trajectory"]

TRAJECTORY_FORMAT = "cspace-assist/joint-trajectory@1"
#: Largest time stamp read, seconds (as path files).
MAX_TIME_S = 1e9
#: Most joints a trajectory file names (a real arm's every joint, held ones too).
MAX_JOINTS = 64
#: Most points written: about 18 MB of JSON for two joints, 83 minutes at the 0.05 s period.
MAX_POINTS = 100_000
#: Bytes of the JSON of one point per joint, and per point (the time stamp and brackets): an
#: upper bound on what `write_trajectory` writes (``indent=1``, floats of up to 24 characters).
_POINT_BYTES_PER_JOINT, _POINT_BYTES = 3 * 28, 120


class Trajectory:
    """A timed path: ``t`` (M,) seconds, ``positions``, ``velocities``, ``accelerations`` (M, n).

    ``as_planned_s``: the duration of the path before `shorten`, seconds (None if not known).
    """

    def __init__(self, t: np.ndarray, positions: np.ndarray, velocities: np.ndarray,
                 accelerations: np.ndarray, as_planned_s: float | None = None):
        self.t, self.positions = t, positions
        self.velocities, self.accelerations = velocities, accelerations
        self.as_planned_s = as_planned_s


def _limits(value: float | np.ndarray, dof: int, name: str) -> np.ndarray:
    limits = np.broadcast_to(np.asarray(value, dtype=float), (dof,)).copy()
    if not (np.isfinite(limits).all() and (limits > 0).all()):
        raise InputError(f"{name} must be positive and finite, one value or one per joint, "
                         f"got {np.asarray(value).tolist()}")
    return limits


def _stretches(path: np.ndarray) -> np.ndarray:
    """Return the path's vertices with zero-length steps dropped and collinear runs merged."""
    keep = [path[0]]
    for q in path[1:]:
        if np.abs(q - keep[-1]).max() > 1e-12:
            keep.append(q)
    out = [keep[0]]
    for k in range(1, len(keep)):
        if len(out) >= 2 and k < len(keep):
            a, b = out[-1] - out[-2], keep[k] - out[-1]
            if np.allclose(a / np.linalg.norm(a), b / np.linalg.norm(b), atol=1e-9):
                out[-1] = keep[k]
                continue
        out.append(keep[k])
    return np.array(out)


def _profile(d: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> tuple[float, float, float]:
    """Return the trapezoid of a straight stretch ``d``: (top speed, acceleration, duration).

    Speed and acceleration of the stretch's parameter ``s`` in [0, 1]; joint ``i`` moves
    ``d_i s``, so its speed is ``|d_i| s'`` and its acceleration ``|d_i| s''``.
    """
    moving = np.abs(d) > 0
    speed = float(np.min(vmax[moving] / np.abs(d[moving])))
    accel = float(np.min(amax[moving] / np.abs(d[moving])))
    if speed * speed / accel >= 1.0:  # a triangle: the top speed is never reached
        ramp = math.sqrt(1.0 / accel)
        return accel * ramp, accel, 2 * ramp
    return speed, accel, 2 * speed / accel + (1.0 - speed * speed / accel) / speed


def shorten(scene: Scene, path: np.ndarray) -> np.ndarray:
    """Return the path with its corners cut where a certified straight motion allows.

    From each kept vertex the path jumps to the farthest later vertex that a straight motion
    reaches collision-free (`segments_are_free`, the certified check; one batch of motions
    per kept vertex). Each jump replaces a piece of the path by a straight motion between two
    of its points, so neither length grows (the triangle inequality), and the result is
    certified wherever the input was.

    Parameters
    ----------
    scene : Scene
    path : array_like, shape (K, n)
        Unwrapped configurations, radians; certified collision-free.

    Returns
    -------
    ndarray, shape (M, n)
        A subsequence of the path's vertices, M <= K, with the same ends.
    """
    return shorten_by(check_configs(path, scene.arm.dof),
                      lambda a, b: segments_are_free(scene, a, b))


def shorten_by(path: np.ndarray,
               motions_are_free: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """Return `shorten`'s path of ``path`` (K, n), motions certified by ``motions_are_free``.

    ``motions_are_free(a, b)``: (M, n) starts and ends, (M,) whether each straight motion is
    certified.
    """
    qs = np.asarray(path, dtype=float)
    kept = [0]
    while kept[-1] < len(qs) - 1:
        i = kept[-1]
        ahead = np.arange(i + 1, len(qs))
        free = motions_are_free(np.repeat(qs[i:i + 1], len(ahead), axis=0), qs[ahead])
        kept.append(int(ahead[np.flatnonzero(free)[-1]]) if np.any(free) else i + 1)
    return qs[kept]


def _phases(vertices: np.ndarray, vmax: np.ndarray, amax: np.ndarray
            ) -> list[tuple[float, float, float]]:
    """Return each stretch's trapezoid (`_profile`) between consecutive vertices."""
    return [_profile(b - a, vmax, amax) for a, b in zip(vertices[:-1], vertices[1:],
                                                         strict=True)]


def point_count(phases: list[tuple[float, float, float]], sample_period: float) -> int:
    """Return the number of points a timing of these stretches gives (an upper bound)."""
    return 1 + sum(math.ceil(total / sample_period) + 3 for _, _, total in phases)


def time_parameterize(path: np.ndarray, max_velocity: float | np.ndarray,
                      max_acceleration: float | np.ndarray,
                      sample_period: float = 0.05) -> Trajectory:
    """Time a path (K, n) under per-joint limits; see the module docstring.

    Parameters
    ----------
    path : array_like, shape (K, n)
        Unwrapped configurations, radians.
    max_velocity, max_acceleration : float or array_like of shape (n,)
        Per-joint limits, rad/s and rad/s^2.
    sample_period : float
        Seconds between points within a phase (points also at every change of phase).
    """
    qs = check_configs(path)
    dof = qs.shape[1]
    vmax = _limits(max_velocity, dof, "max velocity")
    amax = _limits(max_acceleration, dof, "max acceleration")
    if not 0 < sample_period < math.inf:
        raise InputError(f"sample period must be positive, got {sample_period}")
    vertices = _stretches(qs)
    stretches = _phases(vertices, vmax, amax)
    count = point_count(stretches, sample_period)
    if count > MAX_POINTS:
        duration = sum(total for _, _, total in stretches)
        size = count * (_POINT_BYTES + _POINT_BYTES_PER_JOINT * dof)
        raise InputError(f"the trajectory would take {duration:.4g} s: {count:.3g} points "
                         f"(about {size / 1e6:.3g} MB) at a point every {sample_period:g} s, "
                         f"more than the {MAX_POINTS} allowed; raise the velocity or "
                         "acceleration limit")
    times, positions, velocities, accelerations = [0.0], [vertices[0]], [np.zeros(dof)], \
        [np.zeros(dof)]
    clock = 0.0
    for a, b, (top, accel, total) in zip(vertices[:-1], vertices[1:], stretches, strict=True):
        d = b - a
        ramp = top / accel
        phases = sorted({0.0, ramp, total - ramp, total})
        local = np.unique(np.concatenate([np.arange(lo, hi, sample_period) for lo, hi in zip(
            phases[:-1], phases[1:], strict=True)] + [np.array([total])]))
        # Drop the stretch's start (the last point already) and times a rounding apart.
        local = local[np.diff(local, prepend=0.0) > 1e-9 * max(1.0, total)]
        local[-1] = total  # the stretch ends at rest on its vertex, whatever the rounding
        for u in local:
            if u <= ramp:  # speeding up
                s, ds, dds = 0.5 * accel * u * u, accel * u, accel
            elif u < total - ramp:  # cruising
                s, ds, dds = 0.5 * accel * ramp * ramp + top * (u - ramp), top, 0.0
            else:  # slowing down to rest
                left = total - u
                s, ds, dds = 1.0 - 0.5 * accel * left * left, accel * left, -accel
            if u >= total:
                s, ds, dds = 1.0, 0.0, 0.0
            times.append(clock + u)
            positions.append(b if s >= 1.0 else a + s * d)
            velocities.append(ds * d)
            accelerations.append(dds * d)
        clock += total
    return Trajectory(np.array(times), np.array(positions), np.array(velocities),
                      np.array(accelerations))


def _stamp(t: float) -> dict[str, int]:
    sec = int(math.floor(t))
    return {"sec": sec, "nanosec": min(999_999_999, int(round((t - sec) * 1e9)))}


def write_trajectory(file: str | os.PathLike[str], scene: Scene, path: np.ndarray,
                     max_velocity: float | np.ndarray, max_acceleration: float | np.ndarray,
                     sample_period: float = 0.05) -> Trajectory:
    """Write a certified path as a joint trajectory, atomically; return the trajectory.

    The path is shortened first (`shorten`); the file gives the trajectory's duration and the
    duration of the path as planned (``duration_s``, ``duration_as_planned_s``) and the
    corners at which the arm stops in each.

    Raises
    ------
    UnsafePathError
        If the path is not certified collision-free (nothing is written).
    """
    qs = check_configs(path, scene.arm.dof)
    _limits(max_velocity, scene.arm.dof, "max velocity")
    _limits(max_acceleration, scene.arm.dof, "max acceleration")
    if not path_is_free(scene, qs):
        raise UnsafePathError(f"{file}: the path is not certified collision-free; not written")
    return write_timed(file, scene.name, [f"joint{k + 1}" for k in range(scene.arm.dof)], qs,
                       lambda a, b: segments_are_free(scene, a, b),
                       lambda short: path_is_free(scene, short), max_velocity,
                       max_acceleration, sample_period)


def write_timed(file: str | os.PathLike[str], scene_name: str, joint_names: list[str],
                path: np.ndarray,
                motions_are_free: Callable[[np.ndarray, np.ndarray], np.ndarray],
                path_is_certified: Callable[[np.ndarray], bool],
                max_velocity: float | np.ndarray, max_acceleration: float | np.ndarray,
                sample_period: float = 0.05, held: np.ndarray | None = None,
                steered: np.ndarray | None = None) -> Trajectory:
    """Shorten, time and write a certified ``path`` (K, n) of ``joint_names``' angles.

    `write_trajectory` for any arm: ``motions_are_free`` certifies `shorten_by`'s motions and
    ``path_is_certified`` the shortened path (checked again, as every export). When
    ``joint_names`` names more joints than the path steers, ``held`` (J,) gives every joint's
    angle and ``steered`` (n,) the columns the path's joints take (the others constant, at
    rest).
    """
    dof = path.shape[1]
    vmax = _limits(max_velocity, dof, "max velocity")
    amax = _limits(max_acceleration, dof, "max acceleration")
    short = shorten_by(path, motions_are_free)
    if not path_is_certified(short):  # certified by construction; checked as every export
        raise UnsafePathError(f"{file}: the shortened path is not certified; not written")
    trajectory = time_parameterize(short, vmax, amax, sample_period)
    planned = _stretches(path)
    trajectory.as_planned_s = sum(total for _, _, total in _phases(planned, vmax, amax))
    positions, velocities, accelerations = (trajectory.positions, trajectory.velocities,
                                            trajectory.accelerations)
    if held is not None:
        positions, velocities, accelerations = (
            np.repeat(np.asarray(base, dtype=float)[None], len(trajectory.t), axis=0)
            for base in (held, np.zeros(len(held)), np.zeros(len(held))))
        positions[:, steered] = trajectory.positions
        velocities[:, steered] = trajectory.velocities
        accelerations[:, steered] = trajectory.accelerations
    document = {
        "format": TRAJECTORY_FORMAT,
        "scene": scene_name,
        "joint_names": list(joint_names),
        "limits": {"max_velocity": vmax.tolist(), "max_acceleration": amax.tolist()},
        "duration_s": float(trajectory.t[-1]),
        "duration_as_planned_s": trajectory.as_planned_s,
        "corners": {"as_planned": len(planned) - 2, "shortened": len(_stretches(short)) - 2},
        "points": [{"positions": p.tolist(), "velocities": v.tolist(),
                    "accelerations": a.tolist(), "time_from_start": _stamp(float(t))}
                   for t, p, v, a in zip(trajectory.t, positions, velocities, accelerations,
                                         strict=True)],
    }
    atomic_write_text(file, json.dumps(document, indent=1) + "\n")
    return trajectory


def read_trajectory(file: str | os.PathLike[str]) -> Trajectory:
    """Read a joint trajectory file, checking its fields.

    Raises
    ------
    PathFormatError
        Naming the file and the first bad field.
    """
    name = os.fspath(file)

    def fail(field: str, message: str) -> PathFormatError:
        return PathFormatError(f"{name}: {field}: {message}")

    try:
        data = parse_json(read_input_text(name))
    except InputFileError as exc:
        raise fail(exc.field, str(exc)) from None
    if not isinstance(data, dict) or data.get("format") != TRAJECTORY_FORMAT:
        raise fail("format", f"expected {TRAJECTORY_FORMAT!r}")
    names, points = data.get("joint_names"), data.get("points")
    if (not isinstance(names, list) or not 0 < len(names) <= MAX_JOINTS
            or not all(isinstance(n, str) and 0 < len(n) <= 100 and n.isprintable()
                       for n in names) or len(set(names)) != len(names)):
        raise fail("joint_names", f"must be a list of 1 to {MAX_JOINTS} distinct names "
                                  "(printable strings of 1 to 100 characters)")
    if not isinstance(points, list) or not 0 < len(points) <= MAX_POINTS:
        raise fail("points", f"must be a list of 1 to {MAX_POINTS} points")
    rows: dict[str, list[Any]] = {"positions": [], "velocities": [], "accelerations": []}
    stamps: list[tuple[int, int]] = []
    for i, point in enumerate(points):
        if not isinstance(point, dict):
            raise fail(f"points[{i}]", "must be an object")
        for key, values in rows.items():
            value = point.get(key)
            if not (isinstance(value, list) and len(value) == len(names) and all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                    for v in value)):
                raise fail(f"points[{i}].{key}", f"must be {len(names)} finite numbers")
            values.append(value)
        stamp = point.get("time_from_start")
        sec, nanosec = (stamp.get("sec"), stamp.get("nanosec")) if isinstance(
            stamp, dict) else (None, None)
        if not (type(sec) is int and type(nanosec) is int and 0 <= sec <= MAX_TIME_S
                and 0 <= nanosec < 10**9):
            raise fail(f"points[{i}].time_from_start", f"must be {{sec, nanosec}} integers, "
                                                       f"sec from 0 to {MAX_TIME_S:g}")
        if stamps and (sec, nanosec) < stamps[-1]:  # compared exactly, not in float seconds
            raise fail(f"points[{i}].time_from_start", "times must not decrease")
        stamps.append((sec, nanosec))
    times = [sec + nanosec * 1e-9 for sec, nanosec in stamps]
    return Trajectory(np.array(times), *(np.array(v, dtype=float) for v in rows.values()))
