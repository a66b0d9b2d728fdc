"""Validators that turn user input into canonical float64 arrays, or raise `InputError`."""

from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = ["MAX_SEED", "check_config", "check_configs"]

#: Seeds are 0 to this, everywhere (OMPL takes a 32-bit seed and is given ``seed + 1``).
MAX_SEED = 2**31 - 2


def _wanted(dof: int | None) -> str:
    return f"({dof},)" if dof is not None else "(n,)"


def _floats(values: object, what: str) -> np.ndarray:
    """Return ``values`` as a float64 array, or raise `InputError` saying ``what`` they were."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what} must be numbers (radians), got {str(values)[:60]}: "
                         f"{exc}") from None


def check_config(q: object, dof: int | None = None) -> np.ndarray:
    """Return ``q`` as a finite float64 configuration of shape (dof,), or raise `InputError`.

    Parameters
    ----------
    q : array_like
        One angle per joint, radians.
    dof : int, optional
        The number of joints; any positive number when omitted.
    """
    arr = _floats(q, "a configuration")
    if arr.ndim != 1 or len(arr) == 0 or (dof is not None and len(arr) != dof):
        raise InputError(f"a configuration has shape {_wanted(dof)}, one angle per joint, "
                         f"got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError(f"a configuration must be finite, got {arr.tolist()}")
    return arr


def check_configs(qs: object, dof: int | None = None) -> np.ndarray:
    """Return ``qs`` as a finite float64 batch of shape (N, dof), or raise `InputError`.

    A single configuration of shape (dof,) becomes a batch of one. ``dof`` as in
    `check_config`.
    """
    arr = _floats(qs, "a batch of configurations")
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] == 0 or (dof is not None and arr.shape[1] != dof):
        raise InputError(f"a batch of configurations has shape (N, {dof or 'n'}), got shape "
                         f"{arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError("configurations must be finite")
    return arr
