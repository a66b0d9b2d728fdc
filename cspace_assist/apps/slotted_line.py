"""A line of text whose numbers change often, drawn as its digits and the runs between them.

matplotlib draws a text in about 0.7 ms and 0.15 ms more a glyph (it measures, lays out and
renders each anew), so a title line redrawn at every new slice of a turning theta3 costs more
than the slice. `SlottedLine` holds the line as texts of their own: each run of non-digits,
and each digit in a slot of the font's digit width (its digits are tabular). A new value then
redraws only the digits that changed, one glyph each; the figure keeps the pixels of a digit
drawn in its slot (`cspace_assist.apps.blitting.BlitManager` layers with keys) and puts them
back when the digit comes again.
"""

from __future__ import annotations

import re
from typing import Any

from matplotlib.text import Text
from matplotlib.transforms import Bbox, offset_copy

__all__ = ["SlottedLine", "text_extent"]

_PARTS = re.compile(r"\d|\D+")


class SlottedLine:
    """A line of text at an anchor text's place, aligned as it is, drawn as its parts.

    Parameters
    ----------
    figure : matplotlib Figure
        The parts are figure texts: a full draw draws them.
    anchor : matplotlib Text
        Its place (position and transform, the line's baseline), horizontal alignment and
        font are the line's (an axes' title: the line lies over the title's last line).
    """

    def __init__(self, figure: Any, anchor: Text):
        self.figure = figure
        self.anchor = anchor
        self.parts: list[Text] = []

    def get_text(self) -> str:
        """Return the line."""
        return "".join(part.get_text() for part in self.parts)

    def set_text(self, text: str) -> bool:
        """Show ``text``; return whether its shape (the line with zeros for digits) changed.

        The same shape keeps the parts and their places (only digits change); another is laid
        out anew.
        """
        pieces = _PARTS.findall(text)
        if _shape(pieces) == _shape([part.get_text() for part in self.parts]):
            for part, piece in zip(self.parts, pieces, strict=True):
                part.set_text(piece)
            return False
        for part in self.parts:
            part.remove()
        self.parts = [self.figure.text(0.0, 0.0, piece, ha="left", va="baseline",
                                       fontproperties=self.anchor.get_fontproperties(),
                                       zorder=self.anchor.get_zorder())
                      for piece in pieces]
        self.place()
        return True

    def place(self) -> None:
        """Lay the parts out along the anchor's baseline, each from a pixel's edge.

        Aligned as the anchor is: left, centre or right.
        """
        if not self.parts:
            return
        widths = [self._width(part.get_text()) for part in self.parts]
        at = self.anchor.get_transform().transform(self.anchor.get_position())[0]
        share = {"left": 0.0, "center": 0.5, "right": 1.0}[
            self.anchor.get_horizontalalignment()]
        left = round(at - share * sum(widths))
        for part, width in zip(self.parts, widths, strict=True):
            part.set_position(self.anchor.get_position())
            part.set_transform(offset_copy(self.anchor.get_transform(), fig=self.figure,
                                           x=left - at, y=0, units="dots"))
            left = round(left + width)

    def digit_slots(self) -> list[tuple[int, Bbox]]:
        """Return each digit part's index and its slot in display pixels (whole columns).

        A slot runs from the digit's place to the next part's, over the rows of the line's
        tallest glyphs.
        """
        rows = self._extent("0" + "".join(p.get_text() for p in self.parts if not _is_digit(p)))
        places = [self._place(part) for part in self.parts]
        ends = places[1:] + [places[-1] + round(self._width(self.parts[-1].get_text()))]
        return [(k, Bbox.from_extents(places[k], rows.y0, ends[k], rows.y1))
                for k, part in enumerate(self.parts) if _is_digit(part)]

    def _place(self, part: Text) -> float:
        """Return the display column where a part begins."""
        return float(part.get_transform().transform(part.get_position())[0])

    def _width(self, piece: str) -> float:
        """Return a piece's width in display pixels, digits as zeros."""
        return self._extent(re.sub(r"\d", "0", piece)).width

    def _extent(self, piece: str) -> Bbox:
        """Return the display extent of ``piece`` at the anchor's place and font."""
        return text_extent(self.anchor, piece)


#: `text_extent`'s measures: at most `_MEASURES` kept.
_measured: dict[tuple[object, ...], Bbox] = {}
_MEASURES = 256


def text_extent(anchor: Text, text: str) -> Bbox:
    """Return the display extent ``text`` would have from ``anchor``'s place, in its font.

    Left-aligned at the anchor's point on its baseline. Measured once a text, place, font and
    resolution (a text's layout costs about what its drawing does), with the figure's own
    renderer.
    """
    figure = anchor.get_figure(root=True)
    place = tuple(anchor.get_transform().transform(anchor.get_position()))
    key = (text, place, hash(anchor.get_fontproperties()), figure.dpi)
    if key not in _measured:
        if len(_measured) >= _MEASURES:  # many lines, places and resolutions: start again
            _measured.clear()
        probe = Text(*anchor.get_position(), text, transform=anchor.get_transform(),
                     ha="left", va="baseline", fontproperties=anchor.get_fontproperties())
        probe.set_figure(figure)
        _measured[key] = probe.get_window_extent()
    return _measured[key]


def _is_digit(part: Text) -> bool:
    return part.get_text().isdigit()


def _shape(pieces: list[str]) -> list[str]:
    """Return the pieces with zeros for digits: lines of one shape share their layout."""
    return [re.sub(r"\d", "0", piece) for piece in pieces]
