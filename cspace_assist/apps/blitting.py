"""Blitting: redraw only what moves (matplotlib's blitting tutorial, ``BlitManager``)."""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

__all__ = ["CACHED_LAYERS", "BlitManager"]

#: The most layers whose pixels `BlitManager.draw_into_background` keeps (a digit in its slot
#: of a title or the status line, a pane's title: at most about 0.1 MB each).
CACHED_LAYERS = 256


class BlitManager:
    """Own a figure's background and its moving artists, and redraw those alone.

    The background (everything not animated) is copied after each full draw; `update`
    restores it and draws the moving artists on top. Where the canvas cannot blit (a closed
    window, a file backend), `update` asks for a full redraw instead.

    Parameters
    ----------
    figure : matplotlib Figure
    artists : artists
        The moving artists; each is made animated.
    """

    def __init__(self, figure: Any, *artists: Any):
        self.figure = figure
        self._artists: list[Any] = []
        self._background = None
        self._cached: OrderedDict[Any, Any] = OrderedDict()
        self.add(*artists)
        self._connection = figure.canvas.mpl_connect("draw_event", self._on_draw)

    def add(self, *artists: Any) -> None:
        """Make ``artists`` moving: animated, drawn by `update`."""
        for artist in artists:
            if artist not in self._artists:
                artist.set_animated(True)
                self._artists.append(artist)

    def remove(self, *artists: Any) -> None:
        """Put ``artists`` back into the static background (drawn by the next full draw)."""
        for artist in artists:
            if artist in self._artists:
                artist.set_animated(False)
                self._artists.remove(artist)

    def _on_draw(self, event: Any) -> None:
        canvas = self.figure.canvas
        self._cached.clear()  # a full draw may have moved or changed anything
        if getattr(canvas, "supports_blit", False):
            self._background = canvas.copy_from_bbox(self.figure.bbox)
        self._draw_artists()

    def _draw_artists(self) -> None:
        # In z-order, as a full draw would (stable: equal orders keep the order added).
        for artist in sorted(self._artists, key=lambda a: a.get_zorder()):
            if artist.figure is not None:
                self.figure.draw_artist(artist)

    def draw_into_background(self, *layers: tuple[Any, ...]) -> None:
        """Draw static artists that changed into the background, without a full draw; blit.

        Each layer is ``(bbox, artists)`` or ``(bbox, artists, key)``: the artists are drawn
        over the background as it is, in the order given, and only the pixels within ``bbox``
        (display coordinates; None: anywhere) are kept. Right for what covers what it replaces
        (an opaque image with the artists above it, in its axes' bbox) or only grows (sensed
        obstacle parts). A layer with a key (its text, say) is drawn once: its pixels are kept
        (the last `CACHED_LAYERS` keys, until the next full draw) and put back when the same
        key comes again.
        """
        canvas = self.figure.canvas
        if self._background is None or not getattr(canvas, "supports_blit", False):
            canvas.draw_idle()
            return
        canvas.restore_region(self._background)  # without the moving artists
        kept: list[Any] = []  # the layers' pixels so far, put back after each layer's spill
        for bbox, artists, *key in layers:
            if key and key[0] in self._cached:
                self._cached.move_to_end(key[0])
                kept.append(self._cached[key[0]])
                canvas.restore_region(kept[-1])
                continue
            for artist in artists:
                self.figure.draw_artist(artist)
            if bbox is None:  # everything drawn is kept
                kept, self._background = [], canvas.copy_from_bbox(self.figure.bbox)
                continue
            kept.append(canvas.copy_from_bbox(bbox))
            canvas.restore_region(self._background)
            for region in kept:
                canvas.restore_region(region)
            if key:
                self._cached[key[0]] = kept[-1]
                while len(self._cached) > CACHED_LAYERS:
                    self._cached.popitem(last=False)
        self._background = canvas.copy_from_bbox(self.figure.bbox)
        self._draw_artists()
        canvas.blit(self.figure.bbox)

    def update(self) -> None:
        """Redraw the moving artists over the background (or the whole figure if it cannot)."""
        canvas = self.figure.canvas
        if self._background is None or not getattr(canvas, "supports_blit", False):
            canvas.draw_idle()  # also after the window closed: the canvas is then a plain one
            return
        canvas.restore_region(self._background)
        self._draw_artists()
        canvas.blit(self.figure.bbox)
