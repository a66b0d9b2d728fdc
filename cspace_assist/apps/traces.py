"""Traces of a growing path, drawn again for the samples added since the last redraw.

The figure draws the tip's path in W-space and the C-point's in the C-space square at every
move. Computed whole, both cost in proportion to the recording (about 8 ms a redraw at 10,000
samples, 44 ms at an hour's 72,000); a `GrowingTrace` keeps what it drew and computes the new
samples' part alone while the path only grows, which gives the same points as computing it
whole (tested), and computes it whole when the path is another.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

import numpy as np

from ..core.torus import TWO_PI

__all__ = ["GrowingTrace"]


class GrowingTrace:
    """The trace of a path that grows, kept between redraws.

    Parameters
    ----------
    draw : callable
        ``draw(path) -> points``: the trace of a path (K, n) as points (M, d), NaN rows
        breaking the line.
    pointwise : bool
        True when each sample gives one point of its own (the tip's forward kinematics): the
        new samples' points follow the old. False for a polyline broken where it crosses the
        square's edges (`cspace_assist.core.torus.wrapped_polyline`): the new part is drawn
        from the last old sample on and joined at it, where it lies inside the square's copy
        both stretches beside it lie in; a last sample on an edge (a coordinate a multiple of
        2pi: where the whole trace may break) has the trace computed whole.
    """

    def __init__(self, draw: Callable[[np.ndarray], np.ndarray], *, pointwise: bool):
        self._draw = draw
        self._pointwise = pointwise
        self._points: np.ndarray | None = None
        self._path: tuple[Hashable, int, np.ndarray, np.ndarray] | None = None  # key, K, ends

    def of(self, path: np.ndarray, key: Hashable = None) -> np.ndarray:
        """Return the trace of ``path`` (K, n); ``key`` names what the path is of (the joints).

        The path is taken as the one drawn before, grown, when the key is the same and its
        first sample and the one that was last are as they were.
        """
        count = len(path)
        grown = (self._path is not None and self._points is not None
                 and self._path[0] == key and count >= self._path[1]
                 and np.array_equal(path[0], self._path[2])
                 and np.array_equal(path[self._path[1] - 1], self._path[3]))
        if grown and not self._pointwise:  # joined at the last old sample: not on an edge
            last = self._path[3]
            grown = not np.any(np.floor(last / TWO_PI) * TWO_PI == last)
        if not grown:
            points = self._draw(path)
        elif count == self._path[1]:
            points = self._points
        elif self._pointwise:
            points = np.concatenate([self._points, self._draw(path[self._path[1]:])])
        else:
            points = np.concatenate([self._points, self._draw(path[self._path[1] - 1:])[1:]])
        self._points = points
        self._path = (key, count, path[0].copy(), path[-1].copy())
        return points
