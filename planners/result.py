"""The one result type that every planner returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from cspace_assist.core.collision import path_is_free
from cspace_assist.core.scene import Scene
from cspace_assist.core.sensing import KnownMap
from cspace_assist.core.spacetime import least_clearance, path_is_free_in_time
from cspace_assist.core.torus import euclidean_length, path_length, unwrap_path

__all__ = ["STATUSES", "PlanResult", "Status", "finish"]

Status = Literal["solved", "no_path", "timeout", "failed"]
STATUSES: tuple[str, ...] = ("solved", "no_path", "timeout", "failed")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What a planner did.

    Parameters
    ----------
    planner : str
        The planner's name, as given to `planners.plan`.
    status : {"solved", "no_path", "timeout", "failed"}
        ``"no_path"`` only from planners that can prove it at their resolution (Bug1 on its
        lattice, the optimal reference on its map: a passage narrower than about one step can
        be missed); sampling planners that find nothing within their time report
        ``"timeout"``.
    path : ndarray, shape (N, n)
        Unwrapped configurations in radians, start first; shape (0, n) without a path.
    planning_time : float
        Seconds spent planning (not counting the final certified check).
    validity_checks : int
        Collision queries the planner made: states and certified motions for OMPL (apart in
        ``details``), sensor readings for Bug1.
    valid : bool
        Whether ``path`` passed the certified segment check
        (`cspace_assist.core.collision.path_is_free`); False without a path.
    path_length, euclidean_length : float
        The paper's metric and the Euclidean length, radians; NaN without a path.
    seed : int or None
    details : dict
        Planner-specific figures, e.g. ``raw_path_length`` before simplification.
    known : KnownMap or None
        For the sensor-based planners, what their sensors made known by the end, under the
        scene's information model (`cspace_assist.core.sensing.KnownMap`); its
        ``known_fraction`` is also ``details["known_fraction"]``.
    times : ndarray, shape (N,), or None
        Among moving obstacles, when the arm is at each sample of ``path`` (seconds from the
        scene's time 0; linear between), and ``valid`` is certified in space and time
        (`cspace_assist.core.spacetime.path_is_free_in_time`); None for a static scene.
    """

    planner: str
    status: Status
    path: np.ndarray
    planning_time: float
    validity_checks: int
    valid: bool
    path_length: float
    euclidean_length: float
    seed: int | None = None
    details: dict[str, Any] = field(default_factory=dict)
    known: KnownMap | None = None
    times: np.ndarray | None = None

    @property
    def succeeded(self) -> bool:
        """Return whether the planner solved the task with a certified path."""
        return self.status == "solved" and self.valid

    def why_not(self, scene: Scene, resolution: int | None = None) -> str:
        """Say why the plan gave no certified path (for a result that did not succeed).

        A "no path" found on a map coarser than the arm's default (``resolution``) is checked
        on the default map: a way there means the coarse map could not decide. Among moving
        obstacles the map of the fixed ones is checked (where they separate S and T no path
        exists in any time); arms of more joints than a map takes are not checked.
        """
        from cspace_assist.core.cspace_map import MAX_MAP_JOINTS, compute_cspace, default_resolution

        if self.status == "no_path":
            finer = default_resolution(min(scene.arm.dof, MAX_MAP_JOINTS))
            if (resolution is not None and resolution < finer and not scene.moving
                    and scene.arm.dof <= MAX_MAP_JOINTS
                    and compute_cspace(scene, finer).path_exists):
                size = " x ".join([str(finer)] * scene.arm.dof)
                return (f"no path at resolution {resolution}, but the {size} map has one: the "
                        "resolution is too coarse to decide")
            return "no path exists"
        if self.status == "timeout" and "stopped" in self.details:
            return f"no path found in time: {self.details['stopped']}"
        return {"timeout": "no path found in time", "failed": "the planner failed"}.get(
            self.status, "the path failed the certified check")

    @property
    def metrics(self) -> dict[str, Any]:
        """Return what a path file of the result records of its planning (`extra_metrics`).

        Planning time (seconds), validity checks, status and seed, and how OMPL checked
        motions (for its planners).
        """
        return {"planning_time_s": self.planning_time, "validity_checks": self.validity_checks,
                "status": self.status, "seed": self.seed,
                **{k: self.details[k] for k in ("motion_check",) if k in self.details}}

    def summary(self) -> str:
        """Return one line: status, time, length, checks and validity."""
        length = "-" if np.isnan(self.path_length) else f"{self.path_length:.3f} rad"
        return (f"{self.planner}: {self.status}, {1000 * self.planning_time:.1f} ms, "
                f"length {length}, {self.validity_checks} checks, "
                f"{'valid' if self.valid else 'NOT valid'}")


def finish(scene: Scene, planner: str, status: Status, path: np.ndarray | None,
           planning_time: float, validity_checks: int, seed: int | None = None,
           known: KnownMap | None = None, times: np.ndarray | None = None,
           **details: Any) -> PlanResult:
    """Build a `PlanResult`: unwrap the path, measure it and certify it against ``scene``.

    With ``times`` (shape (N,), seconds; a scene with moving obstacles) the path is certified
    in space and time, and ``details`` gains ``arrival_time`` (the last sample's time) and
    ``min_clearance`` (`cspace_assist.core.spacetime.least_clearance`).
    """
    if path is None or len(path) == 0:
        qs = np.empty((0, scene.arm.dof))
        valid, length, euclid = False, float("nan"), float("nan")
        times = None if times is None else np.empty(0)
    else:
        qs = unwrap_path(np.asarray(path, dtype=float))
        if times is None:
            valid = path_is_free(scene, qs)
        else:
            times = np.asarray(times, dtype=float)
            valid = path_is_free_in_time(scene, times, qs)
            details["arrival_time"] = float(times[-1])
            details["min_clearance"] = least_clearance(scene, times, qs)
        length, euclid = path_length(qs), euclidean_length(qs)
    if known is not None:
        details["known_fraction"] = known.known_fraction
    return PlanResult(planner, status, qs, float(planning_time), int(validity_checks), valid,
                      length, euclid, seed, details, known, times)
