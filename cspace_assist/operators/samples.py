"""A session's recorded samples, kept in arrays that grow, with their length as they come.

Each sample also keeps the control mode of the move that ended at it (None for the arm at
rest), from which the export names the mode used most (`Samples.control_mode`).

An operator's recording grows by one sample a move for as long as a trial lasts (an hour at
the console's 20 moves a second is 72,000 samples). Kept as Python lists, every redraw turned
them into arrays and summed the path again (about 65 ms a step at 72,000 samples); here the
arrays grow by doubling, so a sample costs the same at any length, and the path length is the
sum of the segments' lengths kept as they were recorded: the same sum, bit for bit, as
`cspace_assist.core.torus.path_length` of the samples.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from ..core.path_io import CONTROL_MODES
from ..core.torus import torus_distance
from .moves import move_times

__all__ = ["Recorded", "Samples"]


class Samples:
    """Times and configurations of a recording, appended one at a time.

    Parameters
    ----------
    start : array_like, shape (n,)
        The first configuration, radians, recorded at time 0.

    Examples
    --------
    >>> samples = Samples([0.0, 0.0])
    >>> samples.append(0.5, [0.1, -0.2])
    >>> len(samples), samples.last_time, round(samples.path_length, 6)
    (2, 0.5, 0.3)
    """

    def __init__(self, start: np.ndarray):
        start = np.asarray(start, dtype=float)
        self._times = np.zeros(16)
        self._configs = np.zeros((16, len(start)))
        self._steps = np.zeros(16)  # the length of the segment ending at each sample
        self._configs[0] = start
        self._count = 1
        self._modes: list[str | None] = [None]  # the first sample: the start

    def __len__(self) -> int:
        return self._count

    def append(self, t: float, q: np.ndarray, mode: str | None = None) -> None:
        """Record configuration ``q`` (n,) radians at time ``t`` seconds.

        ``mode``: the control mode of the move that ends there (None: the arm at rest).
        """
        if self._count == len(self._times):  # double the room
            self._times = np.concatenate([self._times, np.zeros_like(self._times)])
            self._configs = np.concatenate([self._configs, np.zeros_like(self._configs)])
            self._steps = np.concatenate([self._steps, np.zeros_like(self._steps)])
        k = self._count
        self._times[k] = t
        self._configs[k] = q
        self._steps[k] = torus_distance(self._configs[k - 1], self._configs[k])
        self._modes.append(mode)
        self._count += 1

    def append_move(self, new: np.ndarray, now: float, speed: float | None,
                    mode: str | None) -> None:
        """Record the move from the last configuration to ``new`` (n,), requested at ``now``.

        At its times (`moves.move_times`, ``speed`` the top speed in rad/s or None): with a
        top speed, the arm at rest until the move starts first. ``mode``: as `append`.
        """
        q, last = self.last_config.copy(), self.last_time
        start, end = move_times(q, new, now, last, speed)
        if start > last:
            self.append(start, q)  # the arm at rest until the move starts
        self.append(end, new, mode)

    @property
    def times(self) -> np.ndarray:
        """Return the times, shape (N,), seconds (a copy)."""
        return self._times[:self._count].copy()

    @property
    def configs(self) -> np.ndarray:
        """Return the configurations, shape (N, n), unwrapped radians (a copy)."""
        return self._configs[:self._count].copy()

    @property
    def last_time(self) -> float:
        """Return the last sample's time, seconds."""
        return float(self._times[self._count - 1])

    @property
    def last_config(self) -> np.ndarray:
        """Return the last configuration, shape (n,), radians (a view: copy to keep)."""
        return self._configs[self._count - 1]

    @property
    def path_length(self) -> float:
        """Return the recorded path's length in the paper's metric, radians."""
        return float(self._steps[1:self._count].sum())

    @property
    def modes_used(self) -> list[str]:
        """Return the modes of the recorded moves, sorted (``"evade"`` among them)."""
        return sorted({m for m in self._modes if m is not None})

    def control_mode(self, default: str) -> str:
        """Return the control mode used for most moves, or ``default`` if none was."""
        steered = Counter(m for m in self._modes if m in CONTROL_MODES)
        return steered.most_common(1)[0][0] if steered else default


class Recorded:
    """What a session's recording says (its `Samples` in ``_samples``), for every session.

    The sessions of planar arms and of 3-D scenes share these: the configuration now, the
    samples, their count and the path's length.
    """

    _samples: Samples

    @property
    def config(self) -> np.ndarray:
        """Return the current configuration, shape (n,), unwrapped radians."""
        return self._samples.last_config.copy()

    @property
    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the recording: times (N,) in seconds and configurations (N, n) unwrapped."""
        return self._samples.times, self._samples.configs

    @property
    def sample_count(self) -> int:
        """Return the number of recorded samples (without building the arrays)."""
        return len(self._samples)

    @property
    def path_length(self) -> float:
        """Return the recorded path's length in the paper's metric, radians."""
        return self._samples.path_length
