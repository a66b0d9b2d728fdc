"""Blitting: redraw only what moves (matplotlib's blitting tutorial, ``BlitManager``)."""

from __future__ import annotations

from typing import Any

__all__ = ["BlitManager"]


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
        if getattr(canvas, "supports_blit", False):
            self._background = canvas.copy_from_bbox(self.figure.bbox)
        self._draw_artists()

    def _draw_artists(self) -> None:
        # In z-order, as a full draw would (stable: equal orders keep the order added).
        for artist in sorted(self._artists, key=lambda a: a.get_zorder()):
            if artist.figure is not None:
                self.figure.draw_artist(artist)

    def draw_into_background(self, *layers: tuple[Any, list[Any]]) -> None:
        """Draw static artists that changed into the background, without a full draw; blit.

        Each layer is ``(bbox, artists)``: the artists are drawn over the background as it
        is, in the order given, and only the pixels within ``bbox`` (display coordinates; None:
        anywhere) are kept. Right for what covers what it replaces (an opaque image with the
        artists above it, in its axes' bbox) or only grows (sensed obstacle parts).
        """
        canvas = self.figure.canvas
        if self._background is None or not getattr(canvas, "supports_blit", False):
            canvas.draw_idle()
            return
        for bbox, artists in layers:
            canvas.restore_region(self._background)
            for artist in artists:
                self.figure.draw_artist(artist)
            if bbox is not None:  # keep the new pixels inside the box only
                inside = canvas.copy_from_bbox(bbox)
                canvas.restore_region(self._background)
                canvas.restore_region(inside)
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
