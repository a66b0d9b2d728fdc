"""The descriptive statistics of the paper's Table 1, one copy for the bench and the studies."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["describe"]


def describe(values: Sequence[float]) -> dict[str, float]:
    """Return the mean, minimum, maximum, sample standard deviation and count of ``values``.

    The standard deviation has ``n - 1`` in its denominator (0 for one value); no values give
    an empty dict (the table shows a dash).

    Examples
    --------
    >>> describe([2.0, 4.0, 6.0])
    {'mean': 4.0, 'min': 2.0, 'max': 6.0, 'std': 2.0, 'n': 3}
    >>> describe([])
    {}
    """
    a = np.asarray(values, dtype=float)
    if not len(a):
        return {}
    return {"mean": float(a.mean()), "min": float(a.min()), "max": float(a.max()),
            "std": float(a.std(ddof=1)) if len(a) > 1 else 0.0, "n": len(a)}
