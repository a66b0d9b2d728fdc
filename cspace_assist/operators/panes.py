"""The panes of a console's view, computed from its session and kept while they hold.

`PaneCache.panes` gives what each pane shown draws (`cspace_assist.operators.view`): the
C-space pane's slice through the arm (the map, or what is known, and the warning shade among
moving obstacles: `PaneCache.warning_cells`), the overview's small multiples, W-space's
obstacles and arm, and the target's configurations. A pane is computed again only when what
it shows changed: the map (a new object on every edit, and every instant among moving
obstacles), the slice's pair or the cells of the joints it goes through, what became known.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..core.arm import joints_from_config
from ..core.cspace_map import MAX_MAP_JOINTS
from ..core.scene import target_configs
from .session import OperatorSession
from .slicing import Slice
from .view import (
    CSpacePane,
    OverviewPane,
    WorldPane,
    cspace_pane,
    cspace_what,
    overview_pane,
    sensed_title,
)
from .world import WARNING_HORIZON_S, WarningShade

__all__ = ["PaneCache"]


class PaneCache:
    """The panes of one session's view, kept between views while their inputs hold."""

    def __init__(self) -> None:
        self._kept: dict[str, tuple[Any, Any]] = {}  # pane -> (key, pane)
        self._shade = WarningShade()

    def _get(self, name: str, key: Any, make: Any) -> Any:
        kept = self._kept.get(name)
        if kept is None or kept[0] != key:
            kept = self._kept[name] = (key, make())
        return kept[1]

    def panes(self, session: OperatorSession, slice_: Slice, shows: Any, *,
              shade: bool = True, at: np.ndarray | None = None
              ) -> tuple[CSpacePane | None, OverviewPane | None, WorldPane | None, np.ndarray]:
        """Return the C-space pane, the overview, W-space and the targets (K, n).

        ``shows(pane)`` tells which panes are shown (None for the others); ``shade``
        whether the C-space pane carries the warning shade among moving obstacles; ``at``
        the configuration the arm is drawn at and the slices go through (radians, (n,);
        the session's by default: a replay's is the sample shown).
        """
        scene = session.scene
        q = session.config if at is None else np.asarray(at, dtype=float)
        cspace = overview = None
        mapped = scene.arm.dof <= MAX_MAP_JOINTS  # five or six links: no map to show
        if shows("cspace") and mapped:
            cspace = self._cspace(session, slice_, q, shade and scene.moving)
        if shows("overview") and mapped and slice_.turned is not None:
            # What the C-space pane shows: the map, or what is known blocked of it.
            incomplete = scene.information.model != "complete"
            source = session.known if incomplete else session.cmap
            hidden = _hidden_cells(source.resolution, q, (*slice_.shown, slice_.turned))
            overview = self._get(
                "overview", (id(source), getattr(source, "updates", 0), slice_.shown, hidden),
                lambda: overview_pane(source.state == 1 if incomplete else source.occupied, q,
                                      slice_.shown, slice_.turned))
        world = self._world(session, q) if shows("wspace") else None
        targets = self._get("targets", id(scene), lambda: target_configs(scene))
        return cspace, overview, world, targets

    def _cspace(self, session: OperatorSession, slice_: Slice, q: np.ndarray,
                shade: bool) -> CSpacePane:
        scene = session.scene
        incomplete = scene.information.model != "complete"
        source = session.known if incomplete else session.cmap
        cells = source.state if incomplete else source.occupied
        key = (id(source), getattr(source, "updates", 0), slice_.shown,
               _hidden_cells(cells.shape[0], q, slice_.shown), session.elapsed if shade else 0)
        return self._get("cspace", key, lambda: cspace_pane(
            cells, q, slice_.shown, shade=self.warning_cells(session) if shade else None,
            what=functools.partial(cspace_what, session.cmap,
                                   session.known if incomplete else None, moving=scene.moving)))

    def warning_cells(self, session: OperatorSession) -> np.ndarray:
        """Return the free cells a moving obstacle may block within `WARNING_HORIZON_S`.

        Shape (N,) * n bool, on the session's map of now (`WarningShade.cells`).
        """
        cmap = session.cmap
        return self._shade.cells(session.scene, session.elapsed, WARNING_HORIZON_S,
                                 cmap.resolution, cmap.occupied)

    def _world(self, session: OperatorSession, q: np.ndarray) -> WorldPane:
        joints = joints_from_config(session.scene.arm, q)
        if session.scene.information.model != "complete":
            known = session.known
            obstacles, title = self._get("sensed", (id(known), known.updates), lambda: (
                (known.sensed,), sensed_title(session.scene, known)))
            return WorldPane(obstacles, (), joints, title)
        world = session.world
        return WorldPane(tuple(world.obstacles), tuple(session.obstacle_names), joints)


def _hidden_cells(resolution: int, q: np.ndarray, shown: tuple[int, ...]) -> tuple[int, ...]:
    """Return the cells of the joints a slice of ``shown`` goes through at ``q``."""
    h = 2 * np.pi / resolution
    return tuple(int(np.floor(np.mod(q[k], 2 * np.pi) / h)) % resolution
                 for k in range(len(q)) if k not in shown)
