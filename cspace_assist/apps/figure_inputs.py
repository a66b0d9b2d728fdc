"""The operator figure's inputs: matplotlib's events turned into a console's inputs.

`FigureInputs` connects a figure's canvas to an operator console: a press, a drag, a release
or a turn of the wheel on a named pane with the point there in the pane's coordinates, keys
(the target box's while it is typed in), the buttons' commands, the ticks of the console's
clock from a canvas timer that runs while the view asks for ticks, and the window's closing
(`Console.interface_closed`). After each input it calls the figure's ``draw``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..operators import commands
from ..operators.console import Console
from ..operators.replay import ReplayConsole
from ..operators.view import View
from .widgets import TextEntry

__all__ = ["FigureInputs"]

#: Key names a backend gives otherwise on release than on press (Tk: "]" pressed, released as
#: "bracketright"): the console gets the press's name both times, or a held key would stick.
_KEY_NAMES = {"bracketright": "]", "bracketleft": "[", " ": "space"}


def _stamp(event: Any) -> int | None:
    """Return the window system's time of a key event (ms), or None for one made by hand."""
    return getattr(getattr(event, "guiEvent", None), "time", None)


class FigureInputs:
    """The inputs of one figure's panes, buttons, target box and timer, for one console.

    Parameters
    ----------
    console : Console or ReplayConsole
    figure : matplotlib Figure
    panes : dict of str to Axes
        The axes of the panes by the console's names (``"wspace"``, ``"cspace"``).
    target_entry : TextEntry
        The target box.
    draw : callable
        ``draw(now=False, settle=False)``: draw the console's view after an input (``now``:
        the end of a drag, drawn whole; ``settle``: a key let go, the status line drawn
        within its interval).

    Attributes
    ----------
    buttons : list of matplotlib Button
        Under the panes, each a command of the console (none for a replay).
    timer : matplotlib timer
        Ticks the console at its `Console.key_rate` while `ticking`.
    """

    def __init__(self, console: Console | ReplayConsole, figure: Any, panes: dict[str, Any],
                 target_entry: TextEntry, draw: Callable[..., None]):
        self.console = console
        self.figure = figure
        self.panes = panes
        self.target_entry = target_entry
        self._draw = draw
        self._own_keys_only(figure)
        self.buttons = self._make_buttons() if isinstance(console, Console) else []
        canvas = figure.canvas
        canvas.inaxes = self.axes_under  # every event asks it: see `axes_under`
        self.timer = canvas.new_timer(interval=int(1000 / console.key_rate))
        self.timer.add_callback(self.tick)
        self.ticking = False
        self._released: tuple[str, int | None] | None = None  # the last key let go, and when
        self._connections = [
            canvas.mpl_connect("button_press_event", self.on_press),
            canvas.mpl_connect("motion_notify_event", self.on_motion),
            canvas.mpl_connect("button_release_event", self.on_release),
            canvas.mpl_connect("key_press_event", self.on_key),
            canvas.mpl_connect("key_release_event", self.on_key_release),
            canvas.mpl_connect("scroll_event", self.on_scroll),
        ]
        if isinstance(console, Console):  # a closed window ends the console's interface
            self._connections.append(canvas.mpl_connect(
                "close_event", lambda event: console.interface_closed()))

    @staticmethod
    def _own_keys_only(figure: Any) -> None:
        """Disconnect matplotlib's key handler from this figure (nothing process-wide changes)."""
        manager = getattr(figure.canvas, "manager", None)
        handler = getattr(manager, "key_press_handler_id", None)
        if handler is not None:
            figure.canvas.mpl_disconnect(handler)
            manager.key_press_handler_id = None

    def _make_buttons(self) -> list[Any]:
        """Make the buttons under the panes: each calls a command of the console."""
        from matplotlib.widgets import Button

        console = self.console
        actions = [("C-space", lambda: console.set_mode("cspace")),
                   ("Joint", lambda: console.set_mode("joint")),
                   ("Tip", lambda: console.set_mode("tip")),
                   ("Undo", lambda: commands.undo(console)),
                   ("Reset", lambda: commands.reset(console)), ("Export", console.export)]
        buttons = []
        for i, (label, action) in enumerate(actions):
            button = Button(self.figure.add_axes((0.06 + 0.1 * i, 0.09, 0.09, 0.05)), label)
            button.on_clicked(lambda _, act=action: (act(), self._draw()))
            buttons.append(button)
        return buttons

    def keep_ticking(self, view: View) -> None:
        """Run the timer that ticks the console while the view asks for ticks."""
        if view.ticking and not self.ticking:
            self.timer.start()
        elif not view.ticking and self.ticking:
            self.timer.stop()
        self.ticking = view.ticking

    def stop(self) -> None:
        """Stop the timer (the figure closes)."""
        self.timer.stop()
        self.ticking = False

    def pane_at(self, event: Any) -> tuple[str | None, np.ndarray | None]:
        """Return the pane under a mouse event and the point there, in the pane's coordinates.

        A hidden pane counts (the console says why a press there does nothing); the point is
        matplotlib's where it has one (finer than the event's whole pixels).
        """
        for pane, ax in self.panes.items():
            if event.inaxes is ax and event.xdata is not None:
                return pane, np.array([event.xdata, event.ydata])
            if event.x is not None and ax.bbox.contains(event.x, event.y):
                return pane, ax.transData.inverted().transform((event.x, event.y))
        return None, None

    def on_press(self, event: Any) -> None:
        """Give the keyboard to the target box on a click in it; else press on the pane."""
        in_box = event.inaxes is self.target_entry.ax and self.target_entry.ax.get_visible()
        self.target_entry.click(in_box)
        toolbar = getattr(self.figure.canvas, "toolbar", None)
        if in_box or (toolbar is not None and toolbar.mode):
            return  # typing, or the toolbar's pan or zoom has the mouse
        pane, point = self.pane_at(event)
        if pane is not None:
            self.console.press(pane, point, button=int(event.button or 1),
                               shift=event.key == "shift")
            self._draw()

    def on_motion(self, event: Any) -> None:
        """Pass a pointer motion with a button down over a pane on to the console."""
        if event.button is None:
            return
        pane, point = self.pane_at(event)
        if pane is not None:
            self.console.drag(pane, point, shift=event.key == "shift")
            self._draw()

    def on_scroll(self, event: Any) -> None:
        """Pass a turn of the scroll wheel over a pane on to the console (theta3)."""
        pane, _ = self.pane_at(event)
        if pane is not None and event.step:
            self.console.scroll(pane, int(round(event.step)))
            self._draw()

    def on_release(self, event: Any) -> None:
        """Pass a release on to the console (also off the panes: that ends a drag there).

        What became known during the drag, and the status line as it stands, are drawn now.
        """
        self.console.release(self.pane_at(event)[0])
        self._draw(now=True)

    def on_key(self, event: Any) -> None:
        """Give a key to the target box while it is typed in; else to the console."""
        if event.key is None or self.target_entry.key(event.key):
            return
        key = _KEY_NAMES.get(event.key, event.key)  # the console's names ("]", "space")
        pane, point = self.pane_at(event)
        if (key, _stamp(event)) == self._released and self.ticking:
            # X's autorepeat: a release and a press of the same instant, 25 times a second.
            # The key stays held and the clock steers and draws, at the console's rate.
            self.console.key(key, pane, point, repeat=True)
            return
        self.console.key(key, pane, point)
        self._draw()

    def on_key_release(self, event: Any) -> None:
        """Let the console know a key was let go.

        In a window, while the clock runs, the next tick draws (a release may be the first
        half of an autorepeat); events made by hand (no window's event) draw at once. The
        status line as it stands is drawn by then, or once its interval is over (``settle``).
        """
        if event.key is not None:
            key = _KEY_NAMES.get(event.key, event.key)
            self.console.key_release(key)
            self._released = (key, _stamp(event))
            if _stamp(event) is None or not self.ticking:
                self._draw(settle=True)

    def axes_under(self, xy: tuple[float, float]) -> Any:
        """Return the topmost visible axes whose box holds the pixel ``xy``, or None.

        What matplotlib's ``FigureCanvasBase.inaxes`` answers for every mouse and key event,
        found by each axes' bounding box instead of its background patch through its full
        transform: the same answer for this figure's axes (rectangles all), and about a
        hundredth of the time; with the overview's nine axes and the buttons' it was about
        4 ms an event (ties go to the last, as matplotlib's).
        """
        x, y = xy
        hits = [a for a in self.figure.get_axes() if a.get_visible() and a.bbox.contains(x, y)]
        return max(reversed(hits), key=lambda a: a.get_zorder()) if hits else None

    def tick(self) -> None:
        """Give the console a tick of its clock and draw what it says.

        The timer waits its interval after each tick has run, so the interval is the period
        less the tick's own time: the ticks keep to the console's rate while a frame takes
        less than a period.
        """
        began = time.monotonic()
        self.console.tick()
        self._draw()
        spent_ms = 1000 * (time.monotonic() - began)
        self.timer.interval = max(1, int(1000 / self.console.key_rate - spent_ms))

    def type_target(self, text: str) -> None:
        """Give the target box's text to the console (Enter in the box)."""
        commands.type_target(self.console, text)
        self._draw()
