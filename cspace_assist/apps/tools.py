"""The tools of the operator's figure: one object per way of using the mouse and keyboard.

The figure passes its mouse events and the keys it does not answer itself to the active
tool; every tool's handlers are a few lines behind early returns (matplotlib's
``poly_editor.py``), and `Tool.leave` is the clean way out of each: it forgets the tool's
clicks and clears its marks. The rules (what moves, what is refused, what is offered) are the
session's; a tool only turns events into session calls and asks the figure to draw.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import shapely

from ..core.torus import short_difference, unwrap_path, wrap

if TYPE_CHECKING:
    from ..operators.session import Offer
    from .figure import OperatorFigure

__all__ = ["EditTool", "PolygonTool", "SketchTool", "SteerTool", "Tool"]

#: Updates made for one pointer event while dragging: the arm keeps up with a moving pointer,
#: each update still at most one step.
UPDATES_PER_EVENT = 8
#: Colours of a sketch's marks.
_STROKE, _OFFER = "#fdae61", "#1a9641"


class Tool:
    """The base of the tools: ignores everything; `name` is what the status line calls it."""

    name = "steer"

    def __init__(self, ui: OperatorFigure):
        self.ui = ui

    def press(self, event: Any, point: np.ndarray) -> None:
        """Take a button press at ``point`` (data coordinates of ``event.inaxes``)."""

    def motion(self, event: Any, point: np.ndarray) -> None:
        """Take a pointer motion while a button is down."""

    def release(self, event: Any) -> None:
        """Take a button release."""

    def key(self, key: str) -> bool:
        """Take a key the figure does not answer itself; return whether it was taken."""
        return False

    def leave(self) -> None:
        """Forget the tool's clicks and clear its marks."""

    def interrupt(self) -> bool:
        """Stop what the tool is doing by itself, if anything; return whether it stopped."""
        return False


class SteerTool(Tool):
    """Steer the arm: drag the C-point, turn a joint, drag the tip; shift-click sets a target."""

    name = "steer"

    def __init__(self, ui: OperatorFigure):
        super().__init__(ui)
        self._drag: str | None = None
        self._joint = 1

    def press(self, event: Any, point: np.ndarray) -> None:
        """Start a drag: the C-point, the tip, or the joint nearest the pointer."""
        session = self.ui.session
        if event.inaxes is self.ui.ax_c:
            if not self.ui.allows("cspace"):
                return
            session.set_mode("cspace")
            self._drag = "cspace"
        elif event.key == "shift":
            if self.ui.trial is not None:
                self.ui.say("not during a trial")
                return
            self.ui.set_target(point)
            return
        elif event.button == 2 or (event.button == 1 and session.mode == "tip"):
            if not self.ui.allows("tip"):
                return
            session.set_mode("tip")
            self._drag = "tip"
        elif event.button == 1:
            if not self.ui.allows("joint"):
                return
            session.set_mode("joint")
            self._joint = session.joint_near(point)
            self._drag = "joint"
        if self._drag:
            self._follow(point)

    def motion(self, event: Any, point: np.ndarray) -> None:
        """Move the arm toward the pointer, in the pane the drag began in."""
        if self._drag is None:
            return
        expected = self.ui.ax_c if self._drag == "cspace" else self.ui.ax_w
        if event.inaxes is expected:
            self._follow(point)

    def release(self, event: Any) -> None:
        """End the drag."""
        self._drag = None

    def _follow(self, point: np.ndarray) -> None:
        session, message = self.ui.session, ""
        for _ in range(UPDATES_PER_EVENT):
            if self._drag == "cspace":  # the slice's (theta1, theta2), the arm's other angles
                move = session.request_config(np.concatenate([point, session.config[2:]]))
            elif self._drag == "tip":
                move = session.request_tip(point)
            else:
                move = session.request_joint(self._joint, point)
            message = move.message
            if not move.accepted:
                break
        self.ui.say(message)


class SketchTool(Tool):
    """Sketch a path in C-space (a stroke, or clicked waypoints and enter); enter follows it."""

    name = "sketch"

    def __init__(self, ui: OperatorFigure):
        super().__init__(ui)
        self._stroke: list[np.ndarray] | None = None
        self.waypoints: list[np.ndarray] = []
        self.offer: Offer | None = None
        #: The offered path's waypoints not yet reached while it is played, (K, n) or None.
        self.playing: np.ndarray | None = None
        self._timer = ui.figure.canvas.new_timer(interval=int(1000 / ui.key_rate))
        self._timer.add_callback(self.tick)

    def press(self, event: Any, point: np.ndarray) -> None:
        """Begin a stroke (or a click) in C-space."""
        if event.inaxes is self.ui.ax_c:
            self._stroke = [point]

    def motion(self, event: Any, point: np.ndarray) -> None:
        """Extend the stroke."""
        if self._stroke is not None and event.inaxes is self.ui.ax_c:
            self._stroke.append(point)

    def release(self, event: Any) -> None:
        """Check a drawn stroke at once; a click adds a waypoint."""
        if self._stroke is None:
            return
        stroke, self._stroke = np.array(self._stroke), None
        if np.abs(stroke - stroke[0]).max() > 2 * self.ui.session.cmap.cell_size:  # drawn
            self.waypoints = []
            self.check(stroke)
        else:  # a click: one more waypoint
            self.add_waypoint(stroke[0])

    def key(self, key: str) -> bool:
        """Enter checks the waypoints, or follows the offer."""
        if key != "enter":
            return False
        if self.waypoints:
            way = np.array([wrap(self.ui.session.config), *self.waypoints])
            self.waypoints = []
            self.check(way)
        elif self.offer is not None and self.offer.path is not None:
            self.execute()
        return True

    def check(self, stroke: np.ndarray) -> Offer:
        """Ask the session for an offer on a stroke (K, n); mark it and its collisions."""
        offer = self.ui.session.sketch_offer(stroke)
        self.offer = offer
        self.ui.clear_overlays("stroke", "offer")
        self.ui.set_overlay("stroke", offer.stroke, _STROKE)
        if len(offer.collisions):
            self.ui.set_overlay("stroke", offer.collisions, "collision")
        if offer.path is not None:
            self.ui.set_overlay("offer", offer.path, _OFFER)
        self.ui.redraw(offer.message)
        return offer

    def add_waypoint(self, point: np.ndarray) -> None:
        """Add a clicked C-space point and draw the way through the waypoints."""
        self.waypoints.append(np.asarray(point, dtype=float))
        self.offer = None
        self.ui.clear_overlays("stroke", "offer")
        way = unwrap_path(np.array([wrap(self.ui.session.config), *self.waypoints]))
        self.ui.set_overlay("stroke", way, _STROKE)
        self.ui.redraw(f"sketch: {len(self.waypoints)} waypoints (enter checks the way)")

    def execute(self) -> None:
        """Follow the offered path under the session's rules, at the operator's step rate.

        One update per tick of a timer at the figure's `key_rate` (as a held arrow key), so
        the recording's time is the time a person would take; the marks go. Any key or a
        press in a pane stops it where it is.
        """
        self.playing = np.atleast_2d(self.offer.path)
        self.offer = None
        self.ui.clear_overlays("stroke", "offer")
        self.ui.redraw("following the offered path (any key stops)")
        self._timer.start()

    def tick(self) -> None:
        """Make the next update of the offered path; stop at its end or at a refusal."""
        if self.playing is None:
            return
        session = self.ui.session
        while len(self.playing) and np.abs(short_difference(session.config,
                                                            self.playing[0])).max() <= 1e-12:
            self.playing = self.playing[1:]
        if not len(self.playing):
            self.stop("followed the offered path")
            return
        move = session.request_config(self.playing[0])
        if not move.accepted:
            self.stop(move.message)
        else:
            self.ui.say(move.message or "following the offered path (any key stops)")

    def interrupt(self) -> bool:
        """Stop playing the offered path (a key or a press came); return whether it played."""
        if self.playing is None:
            return False
        self.stop("stopped following the offered path")
        return True

    def stop(self, message: str) -> None:
        """Stop playing the offered path where the arm is."""
        self._timer.stop()
        self.playing = None
        self.ui.say(message)

    def leave(self) -> None:
        """Forget the stroke, the waypoints and the offer; clear their marks."""
        if self.playing is not None:
            self._timer.stop()
        self._stroke, self.waypoints, self.offer, self.playing = None, [], None, None
        self.ui.clear_overlays("stroke", "offer")


class PolygonTool(Tool):
    """Add an obstacle: click its vertices in W-space, enter adds it."""

    name = "polygon"

    def __init__(self, ui: OperatorFigure):
        super().__init__(ui)
        self.vertices: list[np.ndarray] = []

    def press(self, event: Any, point: np.ndarray) -> None:
        """Add a vertex."""
        if event.inaxes is not self.ui.ax_w:
            return
        self.vertices.append(point)
        self.ui.say(f"polygon: {len(self.vertices)} vertices (enter adds it)")

    def key(self, key: str) -> bool:
        """Enter adds the polygon (the session refuses one on the arm)."""
        if key != "enter":
            return False
        vertices, self.vertices = self.vertices, []
        polygon = shapely.Polygon(vertices) if len(vertices) >= 3 else None
        self.ui.use("steer", announce=False)
        self.ui.edit(lambda s: s.add_obstacle(polygon))
        return True

    def leave(self) -> None:
        """Forget the vertices."""
        self.vertices = []


class EditTool(Tool):
    """Drag an obstacle in W-space; dropped off the pane, it is deleted."""

    name = "edit"

    def __init__(self, ui: OperatorFigure):
        super().__init__(ui)
        self._grab: tuple[int, np.ndarray] | None = None

    def press(self, event: Any, point: np.ndarray) -> None:
        """Grab the obstacle under the pointer."""
        if event.inaxes is not self.ui.ax_w:
            return
        index = self.ui.obstacle_at(point)
        if index is not None:
            self._grab = (index, point)
            self.ui.begin_drag(index)

    def motion(self, event: Any, point: np.ndarray) -> None:
        """Move the grabbed obstacle with the pointer."""
        if self._grab is None or event.inaxes is not self.ui.ax_w:
            return
        index, grabbed = self._grab
        if self.ui.drag_obstacle(index, point - grabbed):
            self._grab = (index, point)

    def release(self, event: Any) -> None:
        """Drop the obstacle; off the pane it is deleted."""
        if self._grab is None:
            return
        index, self._grab = self._grab[0], None
        self.ui.end_drag()
        if event.inaxes is not self.ui.ax_w:  # dragged off the pane: deleted
            self.ui.edit(lambda s: s.delete_obstacle(index))
        else:
            self.ui.redraw(self.ui.message)

    def leave(self) -> None:
        """Let go of a grabbed obstacle."""
        if self._grab is not None:
            self._grab = None
            self.ui.end_drag()
