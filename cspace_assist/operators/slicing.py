"""The C-space pane's slice of a C-space of any number of joints, after napari's ``Dims``.

The pane shows two joints' angles (the slice's pair); the other joints keep the angles of the
configuration the slice goes through (the arm's, or a replay's sample shown). For three
joints or more the wheel and ``[`` ``]`` turn the joint after the pair. Both consoles hold
one `Slice`; a view carries its pair and turned joint.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Slice"]


class Slice:
    """Which two joints the C-space pane shows, and which one the wheel turns.

    Parameters
    ----------
    dof : int
        The arm's joints, 2 or more.

    Examples
    --------
    >>> s = Slice(3)
    >>> s.shown, s.turned
    ((0, 1), 2)
    >>> s.next(), s.shown, s.turned
    (True, (1, 2), 0)
    >>> s.configurations(np.array([0.5, 0.6]), through=np.array([1.0, 2.0, 3.0])).tolist()
    [1.0, 0.5, 0.6]
    """

    def __init__(self, dof: int):
        self.dof = int(dof)
        #: The joints shown (0-based), the pane's horizontal then vertical axis.
        self.shown: tuple[int, int] = (0, 1)

    @property
    def turned(self) -> int | None:
        """Return the joint the wheel and ``[`` ``]`` turn: the one after the pair, or None.

        None for two joints (the slice is the whole C-space).
        """
        return (self.shown[1] + 1) % self.dof if self.dof >= 3 else None

    @property
    def steered(self) -> tuple[int, int, int]:
        """Return the joints the steering keys drive: right-left, up-down, ``]``-``[``."""
        return (*self.shown, self.turned if self.turned is not None else 2)

    def next(self) -> bool:
        """Show the next pair of joints: (1, 2), (2, 3), ..., (n, 1); False for two joints."""
        if self.dof < 3:
            return False
        first = (self.shown[0] + 1) % self.dof
        self.shown = (first, (first + 1) % self.dof)
        return True

    def configurations(self, points: np.ndarray, through: np.ndarray) -> np.ndarray:
        """Return points of the slice as configurations.

        Parameters
        ----------
        points : ndarray, shape (2,) or (K, 2)
            The pair's angles, radians.
        through : ndarray, shape (n,)
            The configuration the slice goes through: the other joints' angles.

        Returns
        -------
        ndarray, shape (n,) or (K, n)
        """
        points = np.asarray(points, dtype=float)
        q = np.array(np.broadcast_to(np.asarray(through, dtype=float),
                                     (*points.shape[:-1], self.dof)))
        q[..., list(self.shown)] = points[..., :2]
        return q
