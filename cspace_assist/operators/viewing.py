"""A console's view as it is made: what changed for each of its readers, the panes kept.

`ViewMaker` keeps a console's `ChangeLog` (what changed, and when, for any number of readers)
and its panes (`PaneCache`), and makes the `View` of the console's state on request; the
console marks its changes here (`ViewMaker.mark`). It reads only the console's public state,
so that the console keeps its decisions and this module the view's assembly.
"""

from __future__ import annotations

from typing import Any

from ..core.study_io import PANES
from .panes import PaneCache
from .view import ChangeLog, View

__all__ = ["ViewMaker"]


class ViewMaker:
    """The view of one console, and what changed since each reader's last one.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators import Console, OperatorSession
    >>> console = Console(OperatorSession(load_scene("open"), resolution=16))
    >>> sorted(console.viewing.view(console, since=0).changed)
    ['overlays', 'pose', 'scene', 'status']
    """

    def __init__(self) -> None:
        self._log = ChangeLog("scene", "overlays", "pose", "status")
        self._own_token = 0  # the token of the reader that passes none to `view`
        self._viewed: tuple[int, tuple[str, ...]] | None = None  # (samples, status) viewed
        self._panes = PaneCache()

    def mark(self, *what: str) -> None:
        """Note what changed for the next views (of `cspace_assist.operators.view.CHANGES`)."""
        self._log.mark(*what)

    def view(self, console: Any, since: int | None = None) -> View:
        """Return the console's `View`, and what changed since the reader's last view.

        ``since``: the reader's token, `View.token` of its last view (0 for a new reader);
        None is the console's own reader's. The arm's pose and the status line are marked
        changed when they differ from those last viewed.
        """
        session = console.session
        status = tuple(console.status_fields())
        viewed = (session.sample_count, status)
        if self._viewed is None or viewed[0] != self._viewed[0]:
            self._log.mark("pose")
        if self._viewed is None or viewed[1] != self._viewed[1]:
            self._log.mark("status")
        self._viewed = viewed
        changed, token = self._log.since(self._own_token if since is None else since)
        if since is None:
            self._own_token = token
        tool = console.tool
        cspace, overview, world, targets = self._panes.panes(session, console.slice,
                                                              console.shows, shade=console.shade)
        return View(
            theta=console.theta(), status=status, message=console.message,
            message_left_s=console.line.left_s, instruction=console.instruction,
            panes=tuple(p for p in PANES if console.shows(p)), controls=console.trial is None,
            overlays=tuple(console.overlays), tool=tool.name, target_text=console.target_text,
            dragged=getattr(tool, "dragged", None), ticking=console.ticking,
            closed=console.closed, changed=changed, token=token, shown=console.shown,
            turned=console.turned, cspace=cspace, overview=overview, world=world,
            targets=targets, mode=session.mode, reached=session.reached,
            struck=session.struck is not None, over=console.run.over, scene=session.scene,
            waiting=console.waiting)
