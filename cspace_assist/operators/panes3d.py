"""What the interfaces of a 3-D scene draw beside the arm: `View3D` and the panes it holds.

`Panes3D` keeps, for one scene, the C-space pane's map of the first two steered joints (for
three, the map of all three and the slice at the third's angle), the overview's small
multiples along the third joint, the pane's axes and the target's tool point, and makes the
`View3D` of a configuration and a trace: the live console's (`Console3D`) and the replay's
(`cspace_assist.operators.replay3d`) alike. A pane the interface does not show is not made.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.collision3d import Collider
from ..core.cspace_map3d import axis_spans, cell_of, compute_cspace3d
from ..core.jogging import tool_point
from ..core.scene3d import Scene3D
from ..core.study_io import PANES
from ..core.urdf import UrdfShape
from .view import OVERVIEW_SLICES, OverviewPane

__all__ = ["MAP_RESOLUTION_3D", "Panes3D", "View3D"]

#: The map's cells per steered joint: two joints, three.
MAP_RESOLUTION_3D = {2: 128, 3: 48}


@dataclass(frozen=True, eq=False)
class View3D:
    """What an interface draws of a 3-D scene's console (read-only).

    Parameters
    ----------
    scene : Scene3D
        The scene: its obstacles (in the world), names and steered joints.
    links : list of (UrdfShape, ndarray (4, 4))
        Each link shape and its frame in the world, now.
    joints : ndarray, shape (J + 1, 3)
        The root's origin and each link's, metres (the arm's skeleton).
    tool, target_tool : ndarray, shape (3,)
        The tool point now and at the target (metres; None without a target's angles).
    cells : ndarray of bool, shape (N, N), or None
        The C-space pane's cells, [first shown joint's cell, second's]: blocked True (None,
        as every field of the pane, when the pane is not shown).
    extent : tuple of float
        The pane's (x0, x1, y0, y1), radians.
    point, target : ndarray, shape (2,), or None
        The C-point and the target on the pane (the target None without a target).
    trace : ndarray, shape (K, 2), or None
        The recorded path on the pane.
    third : float or None
        The third steered joint's angle, radians, at which the pane slices (three or more).
    overview : OverviewPane or None
        Three steered joints: the map's small multiples along the third joint's axis (angles
        over its span) and the strip of its blocked share; None for two, or not shown.
    status : tuple of str
    message : str
    reached : bool
    instruction : str
        A trial's instruction (and once it ended, how); "" outside a trial.
    waiting : bool
        Whether the arm is still on its way to its last sample (under a top speed): an
        input now waits, it is not refused.
    controls : bool
        Whether the C-point is steered (False: a replay's, played back).
    """

    scene: Scene3D
    links: list[tuple[UrdfShape, np.ndarray]]
    joints: np.ndarray
    tool: np.ndarray
    target_tool: np.ndarray | None
    cells: np.ndarray | None
    extent: tuple[float, float, float, float]
    point: np.ndarray | None
    target: np.ndarray | None
    trace: np.ndarray | None
    third: float | None
    overview: OverviewPane | None
    status: tuple[str, ...]
    message: str
    reached: bool
    instruction: str = ""
    waiting: bool = False
    controls: bool = True


class Panes3D:
    """The panes of one 3-D scene beside the arm (see the module).

    Parameters
    ----------
    scene : Scene3D
    collider : Collider
        The scene's collision analysis (the map, the kinematics).
    resolution : int, optional
        Cells per steered joint (`MAP_RESOLUTION_3D` by default).
    panes : tuple of str
        The panes shown (of `PANES`).
    """

    def __init__(self, scene: Scene3D, collider: Collider, resolution: int | None = None,
                 panes: tuple[str, ...] = PANES):
        self.scene, self.collider, self.panes = scene, collider, tuple(panes)
        n = MAP_RESOLUTION_3D.get(scene.dof, 16) if resolution is None else resolution
        self.occupied = (compute_cspace3d(scene, n, collider)
                         if scene.dof in (2, 3) and "cspace" in self.panes else None)
        spans = axis_spans(scene)
        self.extent = (*spans[0], *spans[1])
        self._slice: tuple[int, np.ndarray] | None = None  # (the third joint's cell, cells)
        self.target_tool = (None if scene.target is None
                            else tool_point(collider, scene.target))
        self.overview = None
        if self.occupied is not None and self.occupied.ndim == 3 and "overview" in self.panes:
            low, high = spans[2]
            picks = np.arange(OVERVIEW_SLICES) * n // OVERVIEW_SLICES
            self.overview = OverviewPane(low + (picks + 0.5) * (high - low) / n,
                                         np.moveaxis(self.occupied[:, :, picks], 2, 0),
                                         self.occupied.mean(axis=(0, 1)), 2)

    def view(self, q: np.ndarray, trace: np.ndarray,
             status: Callable[[np.ndarray], tuple[str, ...]], message: str, reached: bool,
             instruction: str = "", waiting: bool = False, controls: bool = True
             ) -> View3D:
        """Return the view of the arm at ``q`` (m,) radians with the recorded ``trace`` (K, m).

        ``status(tool)`` gives the status line from the tool point (3,) metres; ``controls``
        False for a replay (`View3D.controls`).
        """
        scene = self.scene
        frames = self.collider.frames_many(np.asarray(q, dtype=float)[None])[0]
        joints = np.concatenate([np.zeros((1, 3)), frames[:-1, :3, 3]])  # kinematics once
        tool = frames[len(scene.chain) - 1, :3, 3]
        links = self.collider.link_shapes(frames)
        third = float(q[2]) if scene.dof >= 3 else None
        if "cspace" not in self.panes:
            return View3D(scene, links, joints, tool, self.target_tool, None, self.extent,
                          None, None, None, third, None, status(tool), message, reached,
                          instruction, waiting, controls)
        shown = self.on_pane(trace[:, :2])
        target = None if scene.target is None else self.on_pane(scene.target[None, :2])[0]
        return View3D(scene, links, joints, tool, self.target_tool, self.cells(q), self.extent,
                      shown[-1], target, shown, third, self.overview, status(tool), message,
                      reached, instruction, waiting, controls)

    def cells(self, q: np.ndarray) -> np.ndarray:
        """Return the pane's cells: the map of two joints, or the slice at the third's cell.

        The same array while the slice holds (a new one for another slice).
        """
        if self.occupied is None:
            return np.zeros((2, 2), dtype=bool)
        if self.occupied.ndim == 2:
            return self.occupied
        k = cell_of(self.scene, q, self.occupied.shape[2])[2]
        if self._slice is None or self._slice[0] != k:
            self._slice = (k, np.ascontiguousarray(self.occupied[:, :, k]))
        return self._slice[1]

    def on_pane(self, qs: np.ndarray) -> np.ndarray:
        """Return configurations' first two angles (K, 2) on the pane (a circle's 0 to 2 pi)."""
        shown = np.array(qs, dtype=float).reshape(-1, 2)
        for k, span in enumerate(self.scene.limits[:2]):
            if span is None:
                shown[:, k] = np.mod(shown[:, k], 2 * np.pi)
        return shown

    def unfolded(self, point: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Return the pane's ``point`` (2,) as angles near ``q`` (a circle's the short way)."""
        goal = np.array(point, dtype=float)
        for k, span in enumerate(self.scene.limits[:2]):
            if span is None:
                goal[k] = q[k] + (point[k] - q[k] + np.pi) % (2 * np.pi) - np.pi
        return goal
