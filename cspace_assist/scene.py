"""The scene model: an arm, its obstacles and the task (start and target).

A `Scene` holds shapely geometry and plain numbers; it knows nothing of files (see
`cspace_assist.scene_io` for the JSON format).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .arm import Arm, Elbow, configs_from_tip
from .checks import check_config
from .torus import torus_distance, wrap

__all__ = ["Pose", "Scene", "target_configs", "target_distance"]


@dataclass(frozen=True)
class Pose:
    """A start or a target of the task.

    Parameters
    ----------
    theta : tuple of float
        The configuration ``(theta1, theta2)`` in radians.
    xy : tuple of float or None
        The endpoint position the pose was given by, if it was given in work space.
    elbow : {"up", "down"} or None
        The elbow branch chosen with ``xy``.
    """

    theta: tuple[float, float]
    xy: tuple[float, float] | None = None
    elbow: Elbow | None = None

    @property
    def config(self) -> np.ndarray:
        """Return the configuration as a float64 array of shape (2,)."""
        return np.array(self.theta, dtype=float)


@dataclass(frozen=True)
class Scene:
    """A planar two-link arm among fixed obstacles, with a start and a target.

    Parameters
    ----------
    name : str
    arm : Arm
    obstacles : tuple of shapely Polygon or MultiPolygon
        The work-space obstacles; polygons may have holes. Each entry counts as one
        W-space obstacle.
    start, target : Pose
    """

    name: str
    arm: Arm
    obstacles: tuple[BaseGeometry, ...]
    start: Pose
    target: Pose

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
        """Return a copy whose start is configuration ``q`` (shape (2,), radians), wrapped."""
        here = wrap(check_config(q))
        return self.replace(start=Pose((float(here[0]), float(here[1]))))


def target_configs(scene: Scene) -> np.ndarray:
    """Return the target's configurations: both elbows if it was given as (x, y).

    Returns
    -------
    ndarray, shape (K, 2)
        ``K`` is 1 for a target given by angles, 2 for one given by an endpoint position.
    """
    if scene.target.xy is None:
        return scene.target.config[None, :]
    return configs_from_tip(scene.arm, np.asarray(scene.target.xy))


def target_distance(scene: Scene, q: np.ndarray) -> float:
    """Return the paper's distance (radians) from configuration ``q`` to the nearest target.

    A target given as (x, y) counts with either elbow (`target_configs`).
    """
    return float(torus_distance(target_configs(scene), q).min())

