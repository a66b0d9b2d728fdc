"""A text box for the operator's figure that takes the keyboard only while it is typed in."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["TextEntry"]


class TextEntry:
    """A one-line text box that takes the keyboard between a click on it and enter or escape.

    While typing, its text and frame are moving artists of the figure's `BlitManager`, so a
    keystroke shows at once instead of redrawing the figure (matplotlib's ``TextBox`` redraws
    the whole figure per key: 0.4 to 0.6 s a key under Xvfb).

    Parameters
    ----------
    ax : Axes
        The box.
    label : str
        Written left of the box.
    on_submit : callable
        Called with the text when enter is pressed.
    blit : BlitManager
    """

    def __init__(self, ax: Any, label: str, on_submit: Callable[[str], None], blit: Any):
        from matplotlib.patches import Rectangle

        self.ax = ax
        self.on_submit = on_submit
        self.active = False
        self._blit = blit
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_navigate(False)
        ax.text(-0.03, 0.5, label, transform=ax.transAxes, ha="right", va="center")
        self.frame = ax.add_patch(Rectangle((0, 0), 1, 1, transform=ax.transAxes, fill=False,
                                            lw=2, ec="none"))
        self.shown = ax.text(0.5, 0.5, "", transform=ax.transAxes, ha="center", va="center",
                             family="monospace")

    @property
    def text(self) -> str:
        """Return the text typed, without the cursor."""
        return self.shown.get_text().rstrip("|")

    def set_text(self, text: str) -> None:
        """Show ``text`` (with a cursor while typing)."""
        self.shown.set_text(text + ("|" if self.active else ""))

    def click(self, inside: bool) -> None:
        """Start typing on a click in the box; stop on a click elsewhere.

        Starting and stopping move the text and frame between the moving artists and the
        static background, which is redrawn once.
        """
        if inside == self.active:
            return
        text = self.text
        self.active = inside
        self.frame.set_edgecolor("#2b83ba" if inside else "none")
        self.set_text(text)
        if inside:
            self._blit.add(self.frame, self.shown)
        else:
            self._blit.remove(self.frame, self.shown)
        self.ax.figure.canvas.draw_idle()

    def key(self, key: str | None) -> bool:
        """Take a key while typing; return whether it was taken."""
        if not self.active or key is None:
            return False
        text = self.text
        if key in ("enter", "escape"):
            self.click(False)
            if key == "enter":
                self.on_submit(text)
            return True
        if key == "backspace":
            text = text[:-1]
        elif len(key) == 1 and key.isprintable() and len(text) < 40:
            text += key
        self.set_text(text)
        self._blit.update()
        return True
