"""A session's C-space map, kept while its obstacles hold, and what the operator knows of it.

`SessionMaps` computes the map once per change of the obstacles (among moving obstacles one
map an instant: the fixed obstacles' cells kept, `cspace_assist.core.moving_map.MovingMap`),
and keeps the known map under the scene's information model: the configurations the arm
took are sensed when it is next read, the contacts of refused motions felt.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..core.cspace_map import CSpaceMap, compute_cspace
from ..core.moving_map import MovingMap
from ..core.scene import Scene
from ..core.sensing import KnownMap, stop_at_contact

__all__ = ["SessionMaps"]


class SessionMaps:
    """The map of a session's scene and its known map (see the module docstring).

    Parameters
    ----------
    resolution : int, optional
        Cells per axis (None: the arm's default).
    """

    def __init__(self, resolution: int | None = None):
        self.resolution = resolution
        self._cmap: CSpaceMap | None = None
        self._cmap_at = math.nan  # among moving obstacles: the world's time of `_cmap`
        self._moving_map: MovingMap | None = None
        self.forget(None)

    def obstacles_changed(self) -> None:
        """Compute the map afresh when next asked (an edit, another scene or resolution)."""
        self._cmap = None

    def cmap(self, scene: Scene, now: float) -> CSpaceMap:
        """Return the map of ``scene``; among moving obstacles, where they are at ``now``."""
        if scene.moving:
            if self._cmap is None:  # a new scene or resolution: the fixed cells afresh
                self._moving_map = MovingMap(scene, self.resolution)
            if self._cmap is None or self._cmap_at != now:  # one map an instant
                self._cmap, self._cmap_at = self._moving_map.at(now), now
            return self._cmap
        if self._cmap is None:
            self._cmap = compute_cspace(scene, self.resolution)
        elif self._cmap.scene is not scene:
            self._cmap = dataclasses.replace(self._cmap, scene=scene)
        return self._cmap

    def forget(self, q: np.ndarray | None) -> None:
        """Forget what was sensed; sense at ``q`` (n,) when the known map is next read."""
        self._known: KnownMap | None = None
        self._unsensed: list[np.ndarray] = [] if q is None else [q]
        self._contacts: list[tuple[np.ndarray, np.ndarray]] = []

    def visited(self, q: np.ndarray) -> None:
        """Note that the arm took configuration ``q`` (n,): sensed at the next reading."""
        self._unsensed.append(np.asarray(q, dtype=float))

    def touched(self, q: np.ndarray, new: np.ndarray) -> None:
        """Note a refused motion from ``q`` to ``new``: its contact is felt (tactile)."""
        if not self._contacts or not np.array_equal(self._contacts[-1][1], new):
            self._contacts.append((q, new))

    def known(self, scene: Scene, now: float) -> KnownMap:
        """Return what the operator knows of ``scene``'s C-space, brought up to date.

        A `cspace_assist.core.sensing.KnownMap`: the configurations taken since the last
        reading are sensed in one update (a drag's updates between two redraws cost one),
        and each refused motion's contact is felt.
        """
        if self._known is None:
            cmap = self.cmap(scene, now)
            self._known = KnownMap(scene, cmap.resolution, occupied=cmap.occupied)
        known = self._known
        if self._unsensed:
            known.visit_all(np.array(self._unsensed))
            self._unsensed = []
        for q, new in self._contacts:
            known.touch(stop_at_contact(scene, q, new))
        self._contacts = []
        return known
