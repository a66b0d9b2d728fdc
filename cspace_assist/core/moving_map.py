"""The C-space map of a scene whose obstacles move: the fixed obstacles' part computed once.

A map of a moving world at time ``t`` is the fixed obstacles' cells (`MovingMap.fixed`, the
same at every instant) joined with the cells of the moving obstacles placed at ``t``
(`MovingMap.at`); only the latter are computed again, so a frame of the figure or a step of
a time-expanded search costs what the moving obstacles cost. Their boundary pieces
(`cspace_assist.core.cspace_map.pieces_of`) are made once and moved rigidly to each instant.
`MovingMap.swept` gives the cells that a moving obstacle may block at some instant of an
interval: each one's places at the interval's ends, grown by half the way its points can go
in the interval (its speed bound), hold every place between (a point moving at speed at most
``v`` for a time ``dt`` is within ``v dt / 2`` of where it began or where it ended), and so do
they grown by the motion's spread (`Motion.spread`: no point is ever farther than that from
itself at another time), whichever is less.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import shapely

from .cspace_map import (
    CSpaceMap,
    Pieces,
    check_resolution,
    default_resolution,
    occupied_by,
    occupied_by_pieces,
    pieces_of,
)
from .scene import Scene

__all__ = ["MovingMap"]


class MovingMap:
    """The maps of a scene's C-space at any instant, the fixed obstacles' cells kept.

    Parameters
    ----------
    scene : Scene
        Its motions move some obstacles; the others are fixed. A static scene is a world
        whose every instant has the same map.
    resolution : int, optional
        Cells per joint axis; the arm's default when omitted.

    Examples
    --------
    >>> from cspace_assist import compute_cspace, load_scene
    >>> scene = load_scene("moving-gate")
    >>> maps = MovingMap(scene, 64)
    >>> bool((maps.at(4.0).occupied == compute_cspace(scene.at(4.0), 64).occupied).all())
    True
    >>> bool((maps.swept(3.5, 4.5) >= maps.at(4.0).occupied).all())  # it holds every instant
    True
    """

    def __init__(self, scene: Scene, resolution: int | None = None):
        self.scene = scene
        self.resolution = check_resolution(
            default_resolution(scene.arm.dof) if resolution is None else resolution,
            scene.arm.dof)
        self._moving = tuple(m.obstacle for m in scene.motions)

    @cached_property
    def fixed(self) -> np.ndarray:
        """Return the cells the fixed obstacles occupy, shape (N,) * n bool."""
        moving = set(self._moving)
        return self._cells(tuple(o for k, o in enumerate(self.scene.obstacles)
                                 if k not in moving))

    def _cells(self, obstacles: tuple) -> np.ndarray:
        if not obstacles:
            return np.zeros((self.resolution,) * self.scene.arm.dof, dtype=bool)
        return occupied_by(self.scene, obstacles, self.resolution)

    @cached_property
    def _at_rest(self) -> list[Pieces]:
        """Return each moving obstacle's pieces where it is at rest (the motions' order)."""
        return [pieces_of(self.scene, (self.scene.obstacles[k],)) for k in self._moving]

    def at(self, t: float) -> CSpaceMap:
        """Return the map of the world at time ``t`` (seconds): fixed and moving obstacles."""
        world = self.scene.at(t)
        if not self._moving:
            return CSpaceMap(world, self.fixed)
        radius = self.scene.arm.link_radius
        base = shapely.Point(0.0, 0.0)
        placed = []
        for m, pieces in zip(self.scene.motions, self._at_rest, strict=True):
            if shapely.dwithin(world.obstacles[m.obstacle], base, radius):
                return CSpaceMap(world, np.ones_like(self.fixed))  # it covers the base
            placed.append(pieces.moved(*m.placement(t)))
        return CSpaceMap(world, self.fixed | occupied_by_pieces(
            self.scene, Pieces.joined(placed), self.resolution))

    def swept(self, t0: float, t1: float) -> np.ndarray:
        """Return the cells some obstacle occupies at some instant of ``[t0, t1]``, (N,) * n.

        The fixed cells and each moving obstacle's swept region (module docstring): a
        superset of every instant's map over the interval.
        """
        if not self._moving:
            return self.fixed
        regions = []
        for m in self.scene.motions:
            base = self.scene.obstacles[m.obstacle]
            # Within half the way its points go from the nearer end, and never farther than
            # the motion's spread from either (`Motion.spread`: a fast motion of small extent).
            reach = min(m.speed_bound(t0, t1) * (t1 - t0) / 2, m.spread)
            ends = shapely.union(m.moved(base, t0), m.moved(base, t1))
            regions.append(ends.buffer(reach, join_style="mitre", mitre_limit=2.0)
                           if reach > 0 else ends)
        return self.fixed | self._cells(tuple(regions))
