"""Validators that turn user input into canonical float64 arrays, or raise `InputError`."""

from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = ["check_config", "check_configs"]


def check_config(q: object) -> np.ndarray:
    """Return ``q`` as a finite float64 configuration of shape (2,), or raise `InputError`."""
    arr = np.asarray(q, dtype=float)
    if arr.shape != (2,):
        raise InputError(f"a configuration has shape (2,), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError(f"a configuration must be finite, got {arr.tolist()}")
    return arr


def check_configs(qs: object) -> np.ndarray:
    """Return ``qs`` as a finite float64 batch of shape (N, 2), or raise `InputError`.

    A single configuration of shape (2,) becomes a batch of one.
    """
    arr = np.asarray(qs, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"a batch of configurations has shape (N, 2), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError("configurations must be finite")
    return arr
