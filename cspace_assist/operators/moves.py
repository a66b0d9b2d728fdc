"""What one update of the arm did (`Move`), and when a move takes place in time.

With a top speed (a study's step rule, or among moving obstacles) a move takes its length
over the speed: `move_times` says when it starts and ends, and a request while the
recording runs more than `MAX_LEAD_S` ahead of the clock waits for the arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_LEAD_S", "Move", "move_times"]

#: How far (seconds) the recording of a session with a top speed may run ahead of its clock:
#: the arm still on its way to the last sample. A request beyond it waits for the arm.
MAX_LEAD_S = 0.25


@dataclass(frozen=True)
class Move:
    """What one update did.

    Parameters
    ----------
    accepted : bool
        Whether the arm moved.
    config : ndarray, shape (n,)
        The configuration after the update (unwrapped, radians).
    message : str
        Why a request was refused ("would collide", "out of reach: ..."), or "".
    slid : bool
        Whether the assist replaced a refused step by a slide along the obstacle.
    waited : bool
        Whether the request waits for the arm, still on its way to its last sample (a
        session with a top speed): not refused, to be asked again.
    """

    accepted: bool
    config: np.ndarray
    message: str = ""
    slid: bool = False
    waited: bool = False


def move_times(a: np.ndarray, b: np.ndarray, now: float, last: float,
               speed: float | None) -> tuple[float, float]:
    """Return when the motion from ``a`` to ``b`` (n,), requested at ``now``, starts and ends.

    Seconds. ``last`` is the recording's last time. Without a top speed (``speed`` None):
    from the last sample to now (the arm moved since). With one (rad/s in the paper's
    metric): it starts now, or when the arm arrives from the last move, and takes its length
    over the speed, and some time however short.

    Examples
    --------
    >>> move_times(np.zeros(2), np.array([0.2, 0.2]), now=1.0, last=1.5, speed=0.4)
    (1.5, 2.5)
    """
    if speed is None:
        return last, max(now, last)
    start = max(now, last)
    end = start + float(np.abs(b - a).sum()) / speed
    return start, max(end, math.nextafter(start, math.inf))
