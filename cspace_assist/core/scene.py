"""The scene model: an arm, its obstacles and the task (start and target).

A `Scene` holds shapely geometry and plain numbers; it knows nothing of files (see
`cspace_assist.core.scene_io` for the JSON format).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .arm import Arm, Elbow, configs_from_tip
from .checks import check_config
from .errors import InputError
from .motion import Motion
from .torus import torus_distance, wrap

__all__ = ["INFORMATION_MODELS", "REACH_TOLERANCE", "Information", "Pose", "Scene", "is_reached",
           "target_configs", "target_distance"]

#: A task is reached when the configuration is within this distance, in the paper's metric
#: (radians), of any of the target's configurations: the one definition of the session, the
#: bench and the planners' goal.
REACH_TOLERANCE = 0.05


@dataclass(frozen=True)
class Pose:
    """A start or a target of the task.

    Parameters
    ----------
    theta : tuple of float
        The configuration, one angle per joint, radians.
    xy : tuple of float or None
        The endpoint position the pose was given by, if it was given in work space.
    elbow : {"up", "down"} or None
        The elbow branch chosen with ``xy``.
    phi : float or None
        For a three-link arm given by ``xy``: the tip's orientation (the absolute angle of
        link 3), radians.

    Examples
    --------
    >>> Pose.at([0.5, 1.0]).theta
    (0.5, 1.0)
    """

    theta: tuple[float, ...]
    xy: tuple[float, float] | None = None
    elbow: Elbow | None = None
    phi: float | None = None

    @property
    def config(self) -> np.ndarray:
        """Return the configuration as a float64 array of shape (n,)."""
        return np.array(self.theta, dtype=float)

    @classmethod
    def at(cls, q: np.ndarray) -> Pose:
        """Return the pose of configuration ``q`` (shape (n,), radians)."""
        return cls(tuple(float(v) for v in np.asarray(q, dtype=float)))


#: What the arm's sensors tell the operator and the sensor-based planners (DESIGN.md).
INFORMATION_MODELS: tuple[str, ...] = ("complete", "tactile", "proximity")


@dataclass(frozen=True)
class Information:
    """The information model of a scene: ``complete``, ``tactile``, or ``proximity`` with a range.

    Parameters
    ----------
    model : {"complete", "tactile", "proximity"}
    range : float or None
        The proximity sensors' range (scene units), for ``proximity`` only.
    """

    model: str = "complete"
    range: float | None = None

    @property
    def label(self) -> str:
        """Return ``"complete"``, ``"tactile"`` or ``"proximity:R"`` (as the bench writes it)."""
        return f"proximity:{self.range:g}" if self.model == "proximity" else self.model


@dataclass(frozen=True)
class Scene:
    """A planar arm of two or three links among fixed obstacles, with a start and a target.

    Parameters
    ----------
    name : str
    arm : Arm
    obstacles : tuple of shapely Polygon or MultiPolygon
        The work-space obstacles; polygons may have holes. Each entry counts as one
        W-space obstacle.
    start, target : Pose
    information : Information
        What the arm senses (`Information`); complete by default.
    motions : tuple of Motion
        The obstacles that move (`cspace_assist.core.motion.Motion`, at most one each);
        none by default: a static scene. ``obstacles`` are then their geometry before any
        motion; `Scene.at` gives the obstacles where they are at a time.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("paper-fig3")
    >>> scene.start.theta, scene.target.theta
    ((4.0068, 0.3866), (0.0, 0.0))
    >>> len(scene.replace(obstacles=scene.obstacles[:1]).obstacles)
    1
    """

    name: str
    arm: Arm
    obstacles: tuple[BaseGeometry, ...]
    start: Pose
    target: Pose
    information: Information = Information()
    motions: tuple[Motion, ...] = ()

    @property
    def moving(self) -> bool:
        """Return whether any obstacle moves."""
        return bool(self.motions)

    def at(self, t: float) -> Scene:
        """Return the static scene of the obstacles where they are at time ``t`` (seconds).

        Examples
        --------
        >>> from cspace_assist.core.motion import Keyframe, Motion
        >>> post = shapely.box(1.0, 0.0, 1.2, 0.2)
        >>> slide = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
        ...                             Keyframe(1.0, (0.0, 1.0), 0.0)], "hold")
        >>> scene = Scene("s", Arm(), (post,), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
        ...               motions=(slide,))
        >>> scene.at(0.5).obstacles[0].bounds
        (1.0, 0.5, 1.2, 0.7)
        """
        if not math.isfinite(t):
            raise InputError(f"a time of the moving world must be a finite number of seconds, "
                             f"got {t}")
        if not self.motions:
            return self
        obstacles = list(self.obstacles)
        for motion in self.motions:
            obstacles[motion.obstacle] = motion.moved(obstacles[motion.obstacle], t)
        return self.replace(obstacles=tuple(obstacles), motions=())

    def fixed_part(self) -> Scene:
        """Return the scene of the fixed obstacles alone (those no motion moves), static.

        Every collision-free motion among moving obstacles is one among the fixed ones, so
        what this scene rules out (a lower bound, an unreachable target) holds in time too.
        """
        moving = {m.obstacle for m in self.motions}
        return self.replace(obstacles=tuple(o for k, o in enumerate(self.obstacles)
                                            if k not in moving), motions=())

    def require_static(self, what: str) -> None:
        """Refuse a time-blind use of a scene whose obstacles move, saying ``what`` it was.

        Raises
        ------
        InputError
            If the scene has motions (the safety invariant holds in time: a static check of
            moving obstacles would certify what may collide).
        """
        if self.motions:
            moving = ", ".join(f"O{m.obstacle + 1}" for m in self.motions)
            raise InputError(f"scene {self.name!r} has moving obstacles ({moving}): {what} "
                             "would ignore their motion; check it at a time or over an "
                             "interval, or plan it with a planner in time")

    @cached_property
    def obstacle_edges(self) -> np.ndarray:
        """Return the edges of `obstacle_union`'s rings, shape (E, 4), for the compiled checks."""
        from .kernels import edges_of

        return edges_of(self.obstacle_union)

    @cached_property
    def timed_arrays(self) -> tuple[np.ndarray, ...] | None:
        """Return the obstacles and motions as the compiled check in time takes them.

        See `cspace_assist.core.spacetime.timed_arrays`; computed once per scene.
        """
        from .spacetime import timed_arrays

        return timed_arrays(self)

    @cached_property
    def obstacle_union(self) -> BaseGeometry:
        """Return all obstacles as one prepared geometry (empty if there are none)."""
        union = shapely.union_all(self.obstacles) if self.obstacles else shapely.Polygon()
        shapely.prepare(union)
        return union

    def replace(self, **changes: object) -> Scene:
        """Return a copy with some fields replaced, e.g. ``scene.replace(obstacles=...)``."""
        return dataclasses.replace(self, **changes)

    def starting_at(self, q: np.ndarray) -> Scene:
        """Return a copy whose start is configuration ``q`` (shape (n,), radians), wrapped."""
        return self.replace(start=Pose.at(wrap(check_config(q, self.arm.dof))))


def target_configs(scene: Scene) -> np.ndarray:
    """Return the target's configurations: both elbows if it was given as (x, y).

    Returns
    -------
    ndarray, shape (K, n)
        ``K`` is 1 for a target given by angles, 2 for one given by an endpoint position
        (with its ``phi`` for a three-link arm).
    """
    if scene.target.xy is None:
        return scene.target.config[None, :]
    return configs_from_tip(scene.arm, np.asarray(scene.target.xy), scene.target.phi)


def target_distance(scene: Scene, q: np.ndarray) -> float:
    """Return the paper's distance (radians) from configuration ``q`` to the nearest target.

    A target given as (x, y) counts with either elbow (`target_configs`).
    """
    return float(torus_distance(target_configs(scene), q).min())



def is_reached(scene: Scene, q: np.ndarray) -> bool:
    """Return whether configuration ``q`` reaches the task: within `REACH_TOLERANCE` of a target.

    Any of `target_configs` counts (both elbows for a target given as x, y).
    """
    return target_distance(scene, q) <= REACH_TOLERANCE
