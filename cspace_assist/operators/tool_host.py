"""What a tool asks of the console it serves: `ToolHost`, a protocol the console meets.

The tools (`cspace_assist.operators.tools`) are given their console as a `ToolHost`, so that
they import no console: the console owns the tools, not the other way round.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from .environment import Edit
from .session import OperatorSession

__all__ = ["ToolHost"]


class ToolHost(Protocol):
    """What a tool asks of the console it serves (`cspace_assist.operators.console.Console`).

    The session whose rules it uses, the slice, and the console's ways of showing: the
    message line, the changes of the view, the overlays, the target, an edit, another tool.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators import Console, OperatorSession
    >>> console = Console(OperatorSession(load_scene("open"), resolution=16))
    >>> asked = [n for n in vars(ToolHost) if not n.startswith("_")] + [*ToolHost.__annotations__]
    >>> [name for name in asked if not hasattr(console, name)]  # a console offers them all
    []
    """

    session: OperatorSession
    tool: Any  # the tool in use: a `cspace_assist.operators.tools.Tool`

    @property
    def shown(self) -> tuple[int, int]:
        """Return the joints the C-space slice shows."""

    def in_slice(self, points: np.ndarray) -> np.ndarray:
        """Return points of the slice, (2,) or (K, 2), as configurations (n,) or (K, n)."""

    def allows(self, mode: str) -> bool:
        """Return whether the control ``mode`` may be used now; if not, say why."""

    def say(self, message: str) -> None:
        """Put ``message`` in the status line."""

    def changed(self, *what: str) -> None:
        """Note what changed for the next view."""

    def add_overlay(self, kind: str, label: str, path: np.ndarray,
                    colour: str | None = None) -> None:
        """Show a path (K, n) over the panes."""

    def clear_overlays(self, *kinds: str) -> None:
        """Stop showing the overlays of these kinds."""

    def set_target(self, point: np.ndarray, phi: float | None = None) -> None:
        """Make the endpoint position ``point`` the target."""

    def edit(self, change: Callable[[OperatorSession], Edit]) -> bool:
        """Make an edit of the environment through the session; return if it was accepted."""

    def use(self, name: str, *, announce: bool = True) -> None:
        """Switch to the tool ``name``."""
