"""The console's tools: one small state machine per way of using the pointer, headless.

A tool takes the pane events the console passes on (press, drag and release at a point on a
named pane: ``"wspace"`` or ``"cspace"``), the keys the console does not answer itself, and
the console's ticks. Every handler is a few lines behind early returns (matplotlib's
``poly_editor.py``), and `Tool.leave` is the clean way out of each: it forgets the tool's
clicks and takes its overlays away. The rules (what moves, what is refused, what is offered)
are the session's; a tool turns inputs into session calls and tells the console what to show.

- `SteerTool`: drag the C-point, turn the joint nearest the press, drag the tip; a press with
  shift in W-space sets the target there.
- `SketchTool`: a stroke, or clicked waypoints and enter, is checked by the session; enter
  follows the offered path at the console's key rate, one update per tick.
- `PolygonTool`: clicked W-space vertices; enter adds the obstacle.
- `EditTool`: drag an obstacle; released off W-space, it is deleted.
"""

from __future__ import annotations

import numpy as np

from ..core.arm import tip_from_config
from ..core.text import counted
from ..core.torus import short_difference, unwrap_path, wrap
from .environment import Offer, obstacle_at
from .moves import Move
from .tool_host import ToolHost

__all__ = ["TOOLS", "UPDATES_PER_EVENT", "EditTool", "PolygonTool", "SketchTool", "SteerTool",
           "Tool"]


#: Updates made for one pointer event while dragging: the arm keeps up with a moving pointer,
#: each update still at most one step.
UPDATES_PER_EVENT = 8


class Tool:
    """The base of the tools: ignores everything; `name` is what the status line calls it.

    Parameters
    ----------
    console : ToolHost
        Whose session the tool drives and whose view it changes (a `Console`).

    Examples
    --------
    >>> sorted(TOOLS)
    ['edit', 'polygon', 'sketch', 'steer']
    """

    name = "steer"

    def __init__(self, console: ToolHost):
        self.console = console

    def press(self, pane: str, point: np.ndarray, button: int, shift: bool) -> Move | None:
        """Take a press of ``button`` (1 left, 2 middle, 3 right) at ``point`` on ``pane``.

        ``point`` is in the pane's coordinates: (x, y) scene units in W-space, the slice's
        (theta1, theta2) radians in C-space. Returns the last update made, if any.
        """
        return None

    def drag(self, pane: str, point: np.ndarray, shift: bool = False) -> Move | None:
        """Take a pointer motion with a button down (``shift`` held or not).

        Returns the last update made, if any.
        """
        return None

    def release(self, pane: str | None) -> None:
        """Take the release of the button, on ``pane`` or off every pane (None)."""

    def key(self, key: str) -> bool:
        """Take a key the console does not answer itself; return whether it was taken."""
        return False

    def tick(self) -> None:
        """Take a tick of the console's clock (a tool that plays something moves on)."""

    def leave(self) -> None:
        """Forget the tool's clicks and take its overlays away."""

    def interrupt(self) -> bool:
        """Stop what the tool is doing by itself, if anything; return whether it stopped."""
        return False

    @property
    def busy(self) -> bool:
        """Return whether the tool needs the console's ticks (it plays something)."""
        return False


class SteerTool(Tool):
    """Steer the arm: drag the C-point, turn a joint, drag the tip; shift-press sets a target.

    For three links the tip's drag holds its orientation phi; with shift held during it, link
    3 turns about the tip instead, pointing from the pointer to the tip.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators.console import Console
    >>> from cspace_assist.operators.session import OperatorSession
    >>> console = Console(OperatorSession(load_scene("open"), step=0.02, resolution=32))
    >>> q = console.session.config
    >>> _ = console.press("cspace", q)
    >>> _ = console.drag("cspace", q + [0.0, 0.05])  # followed: 0.05 rad in three steps
    >>> round(float(console.session.config[1] - q[1]), 3), console.session.sample_count
    (0.05, 4)
    """

    name = "steer"

    def __init__(self, console: ToolHost):
        super().__init__(console)
        #: What the drag moves: "cspace", "joint" or "tip", or None between drags.
        self.dragging: str | None = None
        self.joint = 1
        #: Where the pointer was (and whether it turned the tip) when the arm last had to
        #: wait for itself (a session with a top speed): the ticks follow it on.
        self._behind: tuple[np.ndarray, bool] | None = None

    def press(self, pane: str, point: np.ndarray, button: int, shift: bool) -> Move | None:
        """Start a drag: the C-point, the tip, or the joint nearest the pointer.

        Shift held: sets the target, except in tip mode for three links or more, where it
        turns the tip's orientation from the press on (as shift held during the drag does).
        """
        console, session = self.console, self.console.session
        turning = shift and session.mode == "tip" and session.scene.arm.dof >= 3
        if pane == "cspace":
            if not console.allows("cspace"):
                return None
            session.set_mode("cspace")
            self.dragging = "cspace"
        elif shift and not turning:
            console.set_target(point)
            return None
        elif button == 2 or (button == 1 and session.mode == "tip"):
            if not console.allows("tip"):
                return None
            session.set_mode("tip")
            self.dragging = "tip"
        elif button == 1:
            if not console.allows("joint"):
                return None
            session.set_mode("joint")
            self.joint = session.joint_near(point)
            self.dragging = "joint"
        return self._follow(point, turn=turning) if self.dragging else None

    def drag(self, pane: str, point: np.ndarray, shift: bool = False) -> Move | None:
        """Move the arm toward the pointer, in the pane the drag began in."""
        if self.dragging is None or pane != ("cspace" if self.dragging == "cspace" else "wspace"):
            return None
        return self._follow(point, turn=shift and self.dragging == "tip")

    def release(self, pane: str | None) -> None:
        """End the drag."""
        self.dragging = None
        self._behind = None

    def tick(self) -> None:
        """Follow the pointer on while the arm is behind it (it had to wait for itself)."""
        if self.dragging is not None and self._behind is not None:
            self._follow(*self._behind)

    @property
    def busy(self) -> bool:
        """Return whether a drag's arm is behind the pointer (the ticks then follow it)."""
        return self.dragging is not None and self._behind is not None

    def _follow(self, point: np.ndarray, turn: bool = False) -> Move:
        """Make up to `UPDATES_PER_EVENT` updates toward ``point``; stop at the first refusal.

        ``turn``: the tip's orientation toward the pointer instead (three links). An update
        that waits for the arm (`Move.waited`) leaves the rest to the next ticks.
        """
        session = self.console.session
        if turn and session.scene.arm.dof < 3:
            turn = False
        self._behind = None
        for _ in range(UPDATES_PER_EVENT):
            if self.dragging == "cspace":  # the slice's two joints, the other angles kept
                move = session.request_config(self.console.in_slice(point))
            elif turn:  # link 3 from the pointer to the tip
                tip = tip_from_config(session.scene.arm, session.config)
                move = session.request_phi(float(np.arctan2(*(tip - point)[::-1])))
            elif self.dragging == "tip":
                move = session.request_tip(point)
            else:
                move = session.request_joint(self.joint, point)
            if move.waited:
                self._behind = (point, turn)
            if not move.accepted:
                break
        self.console.say(move.message)
        return move


class SketchTool(Tool):
    """Sketch a path in C-space (a stroke, or clicked waypoints and enter); enter follows it.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators.console import Console
    >>> from cspace_assist.operators.session import OperatorSession
    >>> console = Console(OperatorSession(load_scene("open"), resolution=64))
    >>> console.key("s")
    >>> q = console.session.config
    >>> for k in range(10):  # a stroke up the C-space pane
    ...     _ = (console.press if k == 0 else console.drag)("cspace", q + [0.0, 0.05 * k])
    >>> console.release("cspace")
    >>> console.message
    'sketch: enter follows the offered path'
    >>> console.key("enter")  # then the console's ticks follow it
    >>> console.tool.busy
    True
    """

    name = "sketch"

    def __init__(self, console: ToolHost):
        super().__init__(console)
        self._stroke: list[np.ndarray] | None = None
        #: The clicked waypoints, C-space points (2,) or (n,).
        self.waypoints: list[np.ndarray] = []
        #: The session's answer to the last sketch, or None.
        self.offer: Offer | None = None
        #: The offered path's waypoints not yet reached while it is played, (K, n) or None.
        self.playing: np.ndarray | None = None

    @property
    def busy(self) -> bool:
        """Return whether the offered path is being played."""
        return self.playing is not None

    def press(self, pane: str, point: np.ndarray, button: int, shift: bool) -> Move | None:
        """Begin a stroke (or a click) in C-space."""
        if pane == "cspace":
            self._stroke = [point]
        return None

    def drag(self, pane: str, point: np.ndarray, shift: bool = False) -> Move | None:
        """Extend the stroke."""
        if self._stroke is not None and pane == "cspace":
            self._stroke.append(point)
        return None

    def release(self, pane: str | None) -> None:
        """Check a drawn stroke at once; a click adds a waypoint."""
        if self._stroke is None:
            return
        stroke, self._stroke = np.array(self._stroke), None
        if np.abs(stroke - stroke[0]).max() > 2 * self.console.session.cmap.cell_size:  # drawn
            self.waypoints = []
            self.check(stroke)
        else:  # a click: one more waypoint
            self.add_waypoint(stroke[0])

    def key(self, key: str) -> bool:
        """Enter checks the waypoints, or follows the offer."""
        if key != "enter":
            return False
        if self.waypoints:
            way = np.array([wrap(self._here()), *self.waypoints])
            self.waypoints = []
            self.check(way)
        elif self.offer is not None and self.offer.path is not None:
            self.execute()
        return True

    def _here(self) -> np.ndarray:
        """Return the arm's configuration as the sketch's points give it: the slice's angles."""
        return self.console.session.config[list(self.console.shown)]

    def _full(self, points: np.ndarray) -> np.ndarray:
        """Return slice points (K, 2) as configurations (K, n): the arm's other angles kept."""
        return self.console.in_slice(points)

    def check(self, stroke: np.ndarray) -> Offer:
        """Ask the session for an offer on a stroke (K, 2) or (K, n); show it and its collisions."""
        stroke = np.asarray(stroke, dtype=float)
        offer = self.console.session.sketch_offer(self._full(stroke[:, :2]))
        self.offer = offer
        console = self.console
        console.clear_overlays("stroke", "offer", "collision")
        console.add_overlay("stroke", "stroke", offer.stroke)
        if len(offer.collisions):
            console.add_overlay("collision", "stroke", offer.collisions)
        if offer.path is not None:
            console.add_overlay("offer", "offer", offer.path)
        console.say(offer.message)
        return offer

    def add_waypoint(self, point: np.ndarray) -> None:
        """Add a clicked C-space point and show the way through the waypoints."""
        self.waypoints.append(np.asarray(point, dtype=float)[:2])
        self.offer = None
        console = self.console
        console.clear_overlays("stroke", "offer", "collision")
        way = unwrap_path(self._full(np.array([wrap(self._here()), *self.waypoints])))
        console.add_overlay("stroke", "stroke", way)
        console.say(f"sketch: {counted(len(self.waypoints), 'waypoint')} (enter checks the way)")

    def execute(self) -> None:
        """Follow the offered path under the session's rules, one update per tick.

        The console ticks at its `Console.key_rate` (as a held arrow key does), so the
        recording's time is the time a person would take; the marks go. Any key or a press in
        a pane stops it where it is.
        """
        self.playing = np.atleast_2d(self.offer.path)
        self.offer = None
        self.console.clear_overlays("stroke", "offer", "collision")
        self.console.say("following the offered path (any key stops)")

    def tick(self) -> None:
        """Make the next update of the offered path; stop at its end or at a refusal."""
        if self.playing is None:
            return
        session = self.console.session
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
            self.console.say(move.message or "following the offered path (any key stops)")

    def interrupt(self) -> bool:
        """Stop playing the offered path (a key or a press came); return whether it played."""
        if self.playing is None:
            return False
        self.stop("stopped following the offered path")
        return True

    def stop(self, message: str) -> None:
        """Stop playing the offered path where the arm is."""
        self.playing = None
        self.console.say(message)

    def leave(self) -> None:
        """Forget the stroke, the waypoints and the offer; take their overlays away."""
        self._stroke, self.waypoints, self.offer, self.playing = None, [], None, None
        self.console.clear_overlays("stroke", "offer", "collision")


class PolygonTool(Tool):
    """Add an obstacle: press its vertices in W-space, enter adds it.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators.console import Console
    >>> from cspace_assist.operators.session import OperatorSession
    >>> console = Console(OperatorSession(load_scene("open"), resolution=32))
    >>> console.key("o")
    >>> for vertex in [(1.2, 1.2), (1.5, 1.2), (1.4, 1.5)]:
    ...     _ = console.press("wspace", vertex)
    >>> console.key("enter")
    >>> console.message, len(console.session.scene.obstacles)
    ('O2 added', 2)
    """

    name = "polygon"

    def __init__(self, console: ToolHost):
        super().__init__(console)
        #: The vertices pressed so far, W-space points (2,).
        self.vertices: list[np.ndarray] = []

    def press(self, pane: str, point: np.ndarray, button: int, shift: bool) -> Move | None:
        """Add a vertex."""
        if pane == "wspace":
            self.vertices.append(np.asarray(point, dtype=float))
            self.console.say(f"polygon: {counted(len(self.vertices), 'vertex', 'vertices')} "
                             "(enter adds it)")
        return None

    def key(self, key: str) -> bool:
        """Enter adds the polygon (the session refuses one on the arm)."""
        import shapely

        if key != "enter":
            return False
        vertices, self.vertices = self.vertices, []
        polygon = shapely.Polygon(vertices) if len(vertices) >= 3 else None
        self.console.use("steer", announce=False)
        self.console.edit(lambda s: s.add_obstacle(polygon))
        return True

    def leave(self) -> None:
        """Forget the vertices."""
        self.vertices = []


class EditTool(Tool):
    """Drag an obstacle in W-space; released off the pane, it is deleted.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators.console import Console
    >>> from cspace_assist.operators.session import OperatorSession
    >>> console = Console(OperatorSession(load_scene("paper-fig3"), resolution=32))
    >>> console.key("m")
    >>> centre = console.session.scene.obstacles[0].representative_point().coords[0]
    >>> _ = console.press("wspace", centre)
    >>> console.release(None)  # dropped off every pane: deleted
    >>> console.message
    'obstacle O1 deleted'
    """

    name = "edit"

    def __init__(self, console: ToolHost):
        super().__init__(console)
        self._grab: tuple[int, np.ndarray] | None = None

    @property
    def dragged(self) -> int | None:
        """Return the index of the obstacle being dragged, or None."""
        return None if self._grab is None else self._grab[0]

    def press(self, pane: str, point: np.ndarray, button: int, shift: bool) -> Move | None:
        """Grab the obstacle under the pointer."""
        if pane != "wspace":
            return None
        index = obstacle_at(self.console.session.scene, point)
        if index is not None:
            self._grab = (index, np.asarray(point, dtype=float))
            self.console.changed("obstacle")
        return None

    def drag(self, pane: str, point: np.ndarray, shift: bool = False) -> Move | None:
        """Move the grabbed obstacle with the pointer (the session refuses it onto the arm)."""
        if self._grab is None or pane != "wspace":
            return None
        index, grabbed = self._grab
        done = self.console.session.move_obstacle(index, np.asarray(point) - grabbed)
        self.console.say(done.message)
        if done.accepted:
            self._grab = (index, np.asarray(point, dtype=float))
            self.console.changed("obstacle")
        return None

    def release(self, pane: str | None) -> None:
        """Drop the obstacle; off W-space it is deleted."""
        if self._grab is None:
            return
        index, self._grab = self._grab[0], None
        self.console.changed("obstacle")
        if pane != "wspace":  # dragged off the pane: deleted
            self.console.edit(lambda s: s.delete_obstacle(index))
        else:
            self.console.changed("scene")

    def leave(self) -> None:
        """Let go of a grabbed obstacle."""
        if self._grab is not None:
            self._grab = None
            self.console.changed("obstacle", "scene")


#: The tools by name, in the order of the status line's help.
TOOLS: dict[str, type[Tool]] = {tool.name: tool for tool in (SteerTool, SketchTool,
                                                              PolygonTool, EditTool)}
