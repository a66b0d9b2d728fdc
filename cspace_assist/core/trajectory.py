"""Robot trajectories: a certified path, timed under joint limits, as ROS's JointTrajectory.

The format ``cspace-assist/joint-trajectory@1`` is shaped as ``trajectory_msgs/JointTrajectory``
in JSON: ``joint_names`` and ``points``, each with ``positions``, ``velocities`` and
``accelerations`` (radians, per second, per second squared) and ``time_from_start`` as
``{"sec", "nanosec"}``. The path is followed exactly: it is straight between its vertices in
joint space (the path every check certified), so the arm comes to rest at every corner and
runs each straight stretch (collinear vertices merged) with a trapezoidal profile, the fastest
one under the per-joint limits ``max_velocity`` and ``max_acceleration``. It starts and ends at
rest on the path's ends. Points are given at every change of phase and every
``sample_period`` seconds between.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np

from .checks import check_configs
from .collision import path_is_free
from .errors import InputError, PathFormatError, UnsafePathError
from .fileio import InputFileError, atomic_write_text, parse_json, read_input_text
from .scene import Scene

__all__ = ["TRAJECTORY_FORMAT", "Trajectory", "read_trajectory", "time_parameterize",
           "write_trajectory"]

TRAJECTORY_FORMAT = "cspace-assist/joint-trajectory@1"
#: Most points written (a bound on the file a sample period can make).
MAX_POINTS = 1_000_000


class Trajectory:
    """A timed path: ``t`` (M,) seconds, ``positions``, ``velocities``, ``accelerations`` (M, n)."""

    def __init__(self, t: np.ndarray, positions: np.ndarray, velocities: np.ndarray,
                 accelerations: np.ndarray):
        self.t, self.positions = t, positions
        self.velocities, self.accelerations = velocities, accelerations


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
    times, positions, velocities, accelerations = [0.0], [vertices[0]], [np.zeros(dof)], \
        [np.zeros(dof)]
    clock = 0.0
    for a, b in zip(vertices[:-1], vertices[1:], strict=True):
        d = b - a
        top, accel, total = _profile(d, vmax, amax)
        ramp = top / accel
        phases = sorted({0.0, ramp, total - ramp, total})
        count = sum(math.ceil((hi - lo) / sample_period) for lo, hi in zip(
            phases[:-1], phases[1:], strict=True))
        if len(times) + count > MAX_POINTS:
            raise InputError(f"the trajectory would have more than {MAX_POINTS} points; use a "
                             "longer sample period")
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

    Raises
    ------
    UnsafePathError
        If the path is not certified collision-free (nothing is written).
    """
    qs = check_configs(path, scene.arm.dof)
    vmax = _limits(max_velocity, scene.arm.dof, "max velocity")
    amax = _limits(max_acceleration, scene.arm.dof, "max acceleration")
    if not path_is_free(scene, qs):
        raise UnsafePathError(f"{file}: the path is not certified collision-free; not written")
    trajectory = time_parameterize(qs, vmax, amax, sample_period)
    document = {
        "format": TRAJECTORY_FORMAT,
        "scene": scene.name,
        "joint_names": [f"joint{k + 1}" for k in range(scene.arm.dof)],
        "limits": {"max_velocity": vmax.tolist(), "max_acceleration": amax.tolist()},
        "points": [{"positions": p.tolist(), "velocities": v.tolist(),
                    "accelerations": a.tolist(), "time_from_start": _stamp(float(t))}
                   for t, p, v, a in zip(trajectory.t, trajectory.positions,
                                         trajectory.velocities, trajectory.accelerations,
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
    if not isinstance(names, list) or not names:
        raise fail("joint_names", "must be a non-empty list")
    if not isinstance(points, list) or not points:
        raise fail("points", "must be a non-empty list")
    rows: dict[str, list[Any]] = {"positions": [], "velocities": [], "accelerations": []}
    times = []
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
        if not (isinstance(stamp, dict) and isinstance(stamp.get("sec"), int)
                and isinstance(stamp.get("nanosec"), int) and 0 <= stamp["nanosec"] < 10**9):
            raise fail(f"points[{i}].time_from_start", "must be {sec, nanosec} integers")
        times.append(stamp["sec"] + stamp["nanosec"] * 1e-9)
    return Trajectory(np.array(times), *(np.array(v, dtype=float) for v in rows.values()))
