"""The operator console of a 3-D scene: inputs in, a read-only `View3D` out, no matplotlib.

As the planar console (`cspace_assist.operators.console`) does for planar arms, it turns an
interface's inputs into requests of its session (`Session3D`) and says what to draw:

- a press and drag on the ``"cspace"`` pane sets the goal the C-point follows, one step a
  tick (the pane shows the map of the first two steered joints; for three, the slice at the
  third joint's angle, which the wheel turns, and the overview of the whole map);
- the arrow keys jog the tool along x and y, page up and page down along z (Cartesian
  jogging: `Session3D.request_tool`), a step a key press (a held key repeats);
- ``u`` undoes the last move, ``r`` starts over;
- the recording policy (`RecordingPolicy`, as the planar console's) autosaves the recording
  as it grows and writes the export set (JSON, CSV, the trajectory of every joint) when the
  interface closes (`Console3D.interface_closed`).

`Console3D.view` gives a `View3D`: the arm's link shapes where they are, the tool and the
target's tool point, the C-space pane's cells and points, the status line and the message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.cspace_map3d import axis_spans, cell_of, compute_cspace3d
from ..core.jogging import tool_point
from ..core.scene3d import Scene3D
from ..core.urdf import UrdfShape
from .recording import RecordingPolicy
from .session3d import Session3D
from .view import OVERVIEW_SLICES, OverviewPane

__all__ = ["JOG_KEYS", "MAP_RESOLUTION_3D", "Console3D", "View3D"]

#: The map's cells per steered joint: two joints, three.
MAP_RESOLUTION_3D = {2: 128, 3: 48}
#: The keys that jog the tool, and the unit direction each gives (x, y, z in the world).
JOG_KEYS = {"right": (1, 0, 0), "left": (-1, 0, 0), "up": (0, 1, 0), "down": (0, -1, 0),
            "pageup": (0, 0, 1), "pagedown": (0, 0, -1)}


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
    cells : ndarray of bool, shape (N, N)
        The C-space pane's cells, [first shown joint's cell, second's]: blocked True.
    extent : tuple of float
        The pane's (x0, x1, y0, y1), radians.
    point, target : ndarray, shape (2,)
        The C-point and the target on the pane (None without a target).
    trace : ndarray, shape (K, 2)
        The recorded path on the pane.
    third : float or None
        The third steered joint's angle, radians, at which the pane slices (three or more).
    overview : OverviewPane or None
        Three steered joints: the map's small multiples along the third joint's axis (angles
        over its span) and the strip of its blocked share; None for two.
    status : tuple of str
    message : str
    reached : bool
    """

    scene: Scene3D
    links: list[tuple[UrdfShape, np.ndarray]]
    joints: np.ndarray
    tool: np.ndarray
    target_tool: np.ndarray | None
    cells: np.ndarray
    extent: tuple[float, float, float, float]
    point: np.ndarray
    target: np.ndarray | None
    trace: np.ndarray
    third: float | None
    overview: OverviewPane | None
    status: tuple[str, ...]
    message: str
    reached: bool


class Console3D:
    """The console of one `Session3D`: inputs and ticks in, `View3D` out; see the module."""

    def __init__(self, session: Session3D, resolution: int | None = None,
                 recording: RecordingPolicy | None = None):
        self.session = session
        #: What becomes of the recording: autosaved as it grows, exported on close.
        self.recording = recording or RecordingPolicy()
        self._closed_down = False
        scene = session.scene
        n = MAP_RESOLUTION_3D[scene.dof] if resolution is None else resolution
        self.occupied = (compute_cspace3d(scene, n, session.collider)
                         if scene.dof in (2, 3) else None)
        spans = axis_spans(scene)
        self.extent = (*spans[0], *spans[1])
        self._goal: np.ndarray | None = None
        self._held = False
        self._slice: tuple[int, np.ndarray] | None = None  # (the third joint's cell, cells)
        self.message = ""
        self._target_tool = (None if scene.target is None
                              else tool_point(session.collider, scene.target))
        self.overview = None
        if self.occupied is not None and self.occupied.ndim == 3:
            low, high = spans[2]
            picks = np.arange(OVERVIEW_SLICES) * n // OVERVIEW_SLICES
            self.overview = OverviewPane(low + (picks + 0.5) * (high - low) / n,
                                         np.moveaxis(self.occupied[:, :, picks], 2, 0),
                                         self.occupied.mean(axis=(0, 1)), 2)

    # -- inputs -----------------------------------------------------------------------------

    def press(self, pane: str, point: np.ndarray, *, button: int = 1) -> None:
        """Take a press on ``pane`` at ``point``: on C-space with the left button, the goal."""
        if pane == "cspace" and button == 1:
            self._held = True
            self._aim(point)

    def drag(self, pane: str, point: np.ndarray) -> None:
        """Take the pointer dragged to ``point`` (the pane's radians): the goal, while held."""
        if self._held and pane == "cspace":
            self._aim(point)

    def release(self, pane: str | None = None) -> None:
        """Let go of the C-point: it stops where it is."""
        self._held, self._goal = False, None

    def _aim(self, point: np.ndarray) -> None:
        """Make the pane's ``point`` (2,) radians the goal of the first two steered joints."""
        point = np.asarray(point, dtype=float)
        if point.shape != (2,) or not np.isfinite(point).all():
            return
        q = self.session.config
        goal = q.copy()
        goal[:2] = self._unfolded(point, q[:2])
        self._goal = goal

    def key(self, key: str) -> None:
        """Take a key: jog the tool, undo, start over (see the module)."""
        session = self.session
        if key in JOG_KEYS:
            move = session.request_tool(np.array(JOG_KEYS[key], dtype=float)
                                        * session.tool_step)
            self._after(move.message)
        elif key == "u":
            self._after(session.undo().message)
        elif key == "r":
            session.reset()
            self.message = "started over"

    def scroll(self, pane: str, notches: int) -> None:
        """Turn the third steered joint by ``notches`` steps (three steered joints)."""
        session = self.session
        if pane != "cspace" or session.scene.dof < 3 or notches == 0:
            return
        for _ in range(min(abs(int(notches)), 20)):
            change = np.zeros(session.scene.dof)
            change[2] = np.sign(notches)
            move = session.request_direction(change)
            self._after(move.message)
            if not move.accepted:
                break

    def tick(self) -> None:
        """Advance the C-point one step toward the goal held by the pointer, if any."""
        if self._goal is not None:
            self._after(self.session.request_config(self._goal).message)

    @property
    def ticking(self) -> bool:
        """Return whether the console needs its ticks now (the pointer holds the C-point)."""
        return self._goal is not None

    def interface_closed(self) -> list:
        """Write the export set as the interface goes, once (`RecordingPolicy.at_close`).

        Returns the files written (certified again as they are).
        """
        if self._closed_down:
            return []
        self._closed_down = True
        files, self.message = self.recording.at_close(self.session)
        return files

    def _after(self, message: str) -> None:
        """Say ``message``, and save the recording when it is due (autosave)."""
        self.message = self.recording.after_change(self.session) or message

    # -- the view ---------------------------------------------------------------------------

    def view(self) -> View3D:
        """Return what to draw now."""
        session, scene = self.session, self.session.scene
        q = session.config
        frames = session.collider.frames_many(q[None])[0]  # the kinematics once a view
        joints = np.concatenate([np.zeros((1, 3)), frames[:-1, :3, 3]])
        tool = frames[len(scene.chain) - 1, :3, 3]
        shown = self._on_pane(session.samples[1][:, :2])
        return View3D(scene, session.collider.link_shapes(frames), joints, tool,
                      self._target_tool, self._cells(q), self.extent, shown[-1],
                      None if scene.target is None else self._on_pane(scene.target[None, :2])[0],
                      shown, float(q[2]) if scene.dof >= 3 else None, self.overview,
                      tuple(self.status_fields(tool)), self.message, session.reached)

    def status_fields(self, tool: np.ndarray) -> list[str]:
        """Return the status line's fields: time, length, refused moves, ``tool``, REACHED.

        ``tool``: the tool point now, (3,) metres.
        """
        s = self.session
        fields = [f"time {s.elapsed:6.1f} s", f"length {s.path_length:7.3f} rad",
                  f"refused {s.moves_refused}",
                  f"tool {tool[0]:+.3f} {tool[1]:+.3f} {tool[2]:+.3f} m"]
        if s.scene.dof >= 3:
            fields.append(f"{s.scene.steered[2]} {s.config[2]:.2f}")
        if s.reached:
            fields.append("REACHED")
        if self.message:
            fields.append(self.message)
        return fields

    def _cells(self, q: np.ndarray) -> np.ndarray:
        """Return the pane's cells: the map of two joints, or the slice at the third's cell.

        The same array while the slice holds (a new one for another slice).
        """
        if self.occupied is None:
            return np.zeros((2, 2), dtype=bool)
        if self.occupied.ndim == 2:
            return self.occupied
        k = cell_of(self.session.scene, q, self.occupied.shape[2])[2]
        if self._slice is None or self._slice[0] != k:
            self._slice = (k, np.ascontiguousarray(self.occupied[:, :, k]))
        return self._slice[1]

    def _on_pane(self, qs: np.ndarray) -> np.ndarray:
        """Return configurations' first two angles (K, 2) on the pane (a circle's 0 to 2 pi)."""
        shown = np.array(qs, dtype=float).reshape(-1, 2)
        for k, span in enumerate(self.session.scene.limits[:2]):
            if span is None:
                shown[:, k] = np.mod(shown[:, k], 2 * np.pi)
        return shown

    def _unfolded(self, point: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Return the pane's ``point`` as angles near ``q`` (a circle's the short way round)."""
        goal = point.copy()
        for k, span in enumerate(self.session.scene.limits[:2]):
            if span is None:
                goal[k] = q[k] + (point[k] - q[k] + np.pi) % (2 * np.pi) - np.pi
        return goal
