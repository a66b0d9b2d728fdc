"""The figure's layers: what changed, drawn into the blitted background without a full draw.

`BlitManager.draw_into_background` draws layers, ``(bbox, artists[, key])``, over the
background as it is. `Layers` makes them for the operator's figure: a pane as a full draw
would draw it (`Layers.pane`), a pane's title over an opaque strip (`Layers.title`), and the
digits of a `SlottedLine` that changed (`Layers.digits`). `StatusLine` is the status line,
drawn into the background when it is due.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.text import Text
from matplotlib.transforms import Bbox, IdentityTransform

from .plotting import WRAP_MARKS_GID, WRAP_MARKS_REACH_PT
from .slotted_line import SlottedLine, text_extent

__all__ = ["GLYPH_EM", "STATUS_FONT_PT", "STATUS_INTERVAL_S", "Layers", "StatusLine",
           "pane_artists", "status_text"]

#: While the arm moves, the status line's figures (time, length) are drawn at most this often,
#: seconds; a new message at once, and the line as it stands at the end of every drag.
#: Rendering its text took about 40% of a drag step (bench_figure).
STATUS_INTERVAL_S = 0.1
#: The status line's characters: its font's size (points) and a monospace glyph's width (em).
STATUS_FONT_PT, GLYPH_EM = 10, 0.6


def status_text(fields: Sequence[str], columns: int) -> str:
    """Return the status line's fields joined, the last (the message) shortened to fit.

    ``columns``: characters the line may take. The fields before the message are kept
    whole; a message that does not fit ends in an ellipsis (the figure prints it whole on
    the terminal).

    Examples
    --------
    >>> status_text(["mode cspace", "would collide"], 40)
    'mode cspace | would collide'
    >>> status_text(["mode cspace", "a very long message indeed"], 24)
    'mode cspace | a very lo…'
    """
    text = " | ".join(fields)
    if len(text) <= columns or len(fields) < 2:
        return text
    head = " | ".join(fields[:-1]) + " | "
    return head + fields[-1][:max(columns - len(head) - 1, 0)] + "…"


def pane_artists(ax: Any) -> list[Any]:
    """Return what a full draw draws inside the axes ``ax`` but the animated, in its order.

    The axes' background first (a full draw draws it first whatever its z-order), then the
    rest in z-order. A legend placed beside the axes (C-space's) is left out: a layer keeps
    the pixels inside the axes only, so drawing it there would be wasted.
    """
    legend = ax.get_legend()
    beside = legend is not None and legend.get_bbox_to_anchor().x0 >= ax.bbox.x1
    inside = (*ax.images, *ax.lines, *ax.texts, *ax.patches, *ax.collections,
              *ax.spines.values(), *([legend] if legend and not beside else []))
    return [ax.patch, *sorted((a for a in inside if a.get_visible() and not a.get_animated()),
                              key=lambda a: a.get_zorder())]


def _tick_marks(lines: tuple[Line2D, ...]) -> Line2D:
    """Return one line of markers that draws what the visible tick lines of an axis side do.

    Each tick line is a marker at one point; one line of them all is one marker drawing
    instead of one a tick.
    """
    shown = [line for line in lines if line.get_visible()]
    first = shown[0]
    points = np.concatenate([line.get_xydata() for line in shown])
    marks = Line2D(points[:, 0], points[:, 1], transform=first.get_transform(), ls="none",
                   marker=first.get_marker(), ms=first.get_markersize(),
                   mew=first.get_markeredgewidth(), color=first.get_color(),
                   antialiased=first.get_antialiased())
    marks.set_figure(first.get_figure())
    return marks


class Layers:
    """The layers of one figure, and what its slotted lines show on the canvas.

    Call `drawn` after each full draw: it notes the lines as drawn and forgets the panes'
    ticks (a full draw may have moved them).
    """

    def __init__(self, figure: Any, *lines: SlottedLine):
        self.figure = figure
        self._lines = lines
        #: The slotted lines' parts and texts as the canvas shows them.
        self._lines_drawn: dict[int, list[tuple[Text, str]]] = {}
        self._tick_marks: dict[int, list[tuple[float, Line2D]]] = {}  # `pane`'s, by axes
        self._title_spans: dict[int, tuple[float, float]] = {}  # columns titles covered

    def drawn(self) -> None:
        """Note the slotted lines as the canvas shows them; forget the panes' ticks."""
        for line in self._lines:
            self.note(line)
        self._tick_marks.clear()

    def note(self, line: SlottedLine) -> None:
        """Note a slotted line's parts and texts as the canvas now shows them."""
        self._lines_drawn[id(line)] = [(part, part.get_text()) for part in line.parts]

    def digits(self, line: SlottedLine,
               floor: float = -math.inf) -> list[tuple[Any, ...]] | None:
        """Return the layers that bring a slotted line on the canvas up to date, keyed.

        Its digits that changed since drawn, each over an opaque strip on its slot (from
        ``floor`` up, display pixels), keyed by line, slot, place and digit, so that a digit
        drawn once in its slot is put back from its pixels; None when its parts are others
        (its shape changed: the caller draws it whole). Notes the line as drawn.
        """
        drawn = self._lines_drawn.get(id(line))
        self.note(line)
        if drawn is None or [part for part, _ in drawn] != line.parts:
            return None
        layers: list[tuple[Any, ...]] = []
        for k, slot in line.digit_slots():
            digit = line.parts[k].get_text()
            if drawn[k][1] != digit:
                box, strip = self.strip(Bbox.from_extents(
                    slot.x0, max(slot.y0 - 1, floor), slot.x1, slot.y1 + 1))
                layers.append((box, [strip, line.parts[k]],
                               ("digit", id(line), k, slot.x0, slot.y0, digit)))
        return layers

    def pane(self, ax: Any) -> tuple[Any, list[Any]]:
        """Return a pane as a layer: what a full draw draws on the pixels the pane touches.

        The layer keeps every pixel the pane touches, so the image's last columns are new
        too; an opaque strip of the figure's colour over them first (what a full draw has
        beneath the pane), then the pane's artists, then the ends of its ticks: the pixels its
        edge covers in part are drawn once, as in a full draw, not again over what the
        background had (which darkened the spines' antialiased columns at every new slice).
        """
        box = ax.bbox
        touched = Bbox.from_extents(math.floor(box.x0), math.floor(box.y0), math.ceil(box.x1),
                                    math.ceil(box.y1))
        if id(ax) not in self._tick_marks:  # the ticks stay as they are until a full draw
            self._tick_marks[id(ax)] = [
                (axis.get_zorder(), _tick_marks(lines)) for axis in (ax.xaxis, ax.yaxis)
                if axis.get_visible() for lines in zip(*(
                    (tick.tick1line, tick.tick2line) for tick in axis.get_major_ticks()
                    if tick.get_visible()), strict=True)
                if any(line.get_visible() for line in lines)]
        ticks = self._tick_marks[id(ax)]
        patch, *rest = pane_artists(ax)
        drawn = sorted([(a.get_zorder(), a) for a in rest] + ticks, key=lambda za: za[0])
        return touched, [self.strip(touched)[1], patch, *(a for _, a in drawn)]

    def title(self, ax: Any, line: SlottedLine | None = None
              ) -> tuple[Any, list[Any], tuple[object, ...]]:
        """Return a pane's title (and the slotted ``line`` over its last line) as a layer.

        An opaque strip above the pane (not part of the figure, so a full draw never draws
        it) clears the old title's pixels, however long it was: from the lowest row a glyph on
        the title's last line reaches (clear of the pane's top spine and the wrap marks that
        stick out above it) to above the new title, and as wide as every title the pane has
        shown. Keyed by the pane, the strip and the text: a title drawn once is put back from
        its pixels (a glyph costs matplotlib about 0.15 ms).
        """
        box = ax.bbox  # display pixels
        texts = [ax.title, *(line.parts if line is not None else [])]
        extents = [text.get_window_extent() for text in texts if text.get_text()]
        left = min([box.x0, *(e.x0 - 1 for e in extents)])
        right = max([box.x1, *(e.x1 + 1 for e in extents)])
        if line is not None:
            span = self._title_spans.get(id(ax), (np.inf, -np.inf))
            left, right = min(left, span[0]), max(right, span[1])
            self._title_spans[id(ax)] = (left, right)
            self.note(line)
        floor = max(self.pane_top(ax) + 1, text_extent(ax.title, "|").y0 - 1)
        top = max([box.y1 + 0.06 * self.figure.bbox.height, *(e.y1 + 1 for e in extents)])
        box, strip = self.strip(Bbox.from_extents(left, floor, right, top))
        return box, [strip, *texts], ("title", id(ax), tuple(box.extents), *(
            text.get_text() for text in texts))

    def strip(self, box: Bbox) -> tuple[Bbox, Rectangle]:
        """Return a box of display pixels and an opaque rectangle of the figure's colour over it.

        Not part of the figure: a full draw never draws it.
        """
        strip = Rectangle((box.x0, box.y0), box.width, box.height,
                          transform=IdentityTransform(), facecolor=self.figure.get_facecolor(),
                          edgecolor="none")
        strip.set_figure(self.figure)
        return box, strip

    def pane_top(self, ax: Any) -> float:
        """Return the top display row of a pane and of what sticks out above it.

        What sticks out: the wrap marks' heads (`WRAP_MARKS_REACH_PT`) and their
        antialiased row.
        """
        marks = any(line.get_gid() == WRAP_MARKS_GID for line in ax.lines)
        reach = WRAP_MARKS_REACH_PT * self.figure.dpi / 72 if marks else 0.0
        return math.ceil(ax.bbox.y1 + reach) + 1


class StatusLine:
    """The status line under the panes: part of the background, drawn when it is due.

    An opaque strip and a `SlottedLine` over it, whose digits that changed are drawn alone.
    While the arm moves its figures are drawn at most every ``interval`` seconds; a new
    message at once.

    Attributes
    ----------
    line : SlottedLine
        The line's text.
    interval : float
        Seconds, `STATUS_INTERVAL_S` by default.
    """

    def __init__(self, figure: Any):
        self.figure = figure
        self.strip = figure.add_artist(Rectangle(
            (0.0, 0.02), 1.0, 0.05, transform=figure.transFigure,
            facecolor=figure.get_facecolor(), edgecolor="none", zorder=2.9))
        # Its numbers change every tick: a `SlottedLine` redraws the digits that changed.
        anchor = Text(0.06, 0.04, "", fontsize=STATUS_FONT_PT, family="monospace", zorder=3,
                      transform=figure.transFigure)
        anchor.set_figure(figure)
        self.line = SlottedLine(figure, anchor)
        self.interval = STATUS_INTERVAL_S
        self._drawn_at = -np.inf
        self.drawn: tuple[str, str] | None = None  # (text, message) drawn
        self._printed = ""  # the last message shortened on screen, printed whole

    def show(self, fields: Sequence[str], message: str) -> None:
        """Set the line to the fields for the figure's width; print a shortened message whole."""
        columns = int(0.92 * self.figure.get_figwidth() * 72 / (STATUS_FONT_PT * GLYPH_EM))
        text = status_text(fields, columns)
        if text.endswith("…") and message != self._printed:
            print(message, file=sys.stderr)
            self._printed = message
        self.line.set_text(text)

    def layers(self, layers: Layers, message: str, *, now: bool = False
               ) -> list[tuple[Any, ...]]:
        """Return the line as layers to draw into the background, when it is due.

        Due when its text differs from the one drawn and either a new message came, or
        ``now``, or `interval` seconds have passed since it was last drawn; none otherwise
        (the line holds the text all the same, for a full draw). The digits that changed
        (`Layers.digits`), or the whole line over its strip when its shape changed.
        """
        text = self.line.get_text()
        if self.drawn is not None and text == self.drawn[0]:
            return []
        clock = time.monotonic()
        fresh = self.drawn is None or message != self.drawn[1]
        if not (now or fresh) and clock - self._drawn_at < self.interval:
            return []
        self.drawn, self._drawn_at = (text, message), clock
        digits = layers.digits(self.line)
        if digits is not None:
            return digits
        return [(self.strip.get_window_extent(), [self.strip, *self.line.parts])]
