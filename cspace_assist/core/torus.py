"""Arithmetic on the C-space torus ``T^n = [0, 2pi)^n``, n the number of joints.

A path is stored *unwrapped*: a sequence of configurations in the plane whose consecutive
samples differ by the motion actually made, with no jumps of 2pi. Between samples the arm
moves on the straight line in that plane.
"""

from __future__ import annotations

import numpy as np

from .checks import check_config, check_configs

__all__ = [
    "TWO_PI",
    "arc_lengths",
    "euclidean_length",
    "path_length",
    "short_difference",
    "straight_displacements",
    "subdivide",
    "torus_distance",
    "unwrap_path",
    "wrap",
    "wrapped_polyline",
]

TWO_PI = 2.0 * np.pi


def wrap(theta: np.ndarray) -> np.ndarray:
    """Return angles wrapped to ``[0, 2pi)``, same shape as ``theta``."""
    out = np.mod(np.asarray(theta, dtype=float), TWO_PI)
    # np.mod can return exactly 2pi for tiny negative inputs.
    return np.where(out >= TWO_PI, 0.0, out)


def short_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the signed short way ``b - a`` round each circle, in ``[-pi, pi)``.

    ``a`` and ``b`` broadcast; shapes (n,) or (N, n) for configurations, or any shape of angles.
    """
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    return np.mod(d + np.pi, TWO_PI) - np.pi


def torus_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the paper's distance ``sum_k |dtheta_k|`` (each the short way), shape (...)."""
    return np.abs(short_difference(a, b)).sum(axis=-1)


def unwrap_path(path: np.ndarray) -> np.ndarray:
    """Return a sampled path of shape (N, n) with every step taken the short way.

    The first sample is kept as it is; each later one is moved by a multiple of 2pi so that it
    differs from its predecessor by less than pi in each joint.
    """
    qs = check_configs(path)
    steps = short_difference(qs[:-1], qs[1:])
    return np.concatenate([qs[:1], qs[:1] + np.cumsum(steps, axis=0)])


def path_length(path: np.ndarray) -> float:
    """Return the paper's path length of an (N, n) path, in radians.

    The sum over segments of ``sum_k |dtheta_k|``, each difference the short way round.
    This equals OMPL's distance in a compound of n SO2 spaces with unit weights.
    """
    qs = check_configs(path)
    return float(torus_distance(qs[:-1], qs[1:]).sum())


def arc_lengths(path: np.ndarray) -> np.ndarray:
    """Return the paper's length along an (N, n) path up to each sample, radians, shape (N,).

    The cumulative sums of `path_length`'s terms, from 0 at the first sample.

    Examples
    --------
    >>> arc_lengths(np.array([[0.0, 0.0], [0.1, 0.2], [0.1, 0.0]])).round(3).tolist()
    [0.0, 0.3, 0.5]
    """
    qs = check_configs(path)
    return np.concatenate([[0.0], np.cumsum(torus_distance(qs[:-1], qs[1:]))])


def euclidean_length(path: np.ndarray) -> float:
    """Return the Euclidean length on the flat torus of an (N, n) path, in radians."""
    qs = check_configs(path)
    return float(np.linalg.norm(short_difference(qs[:-1], qs[1:]), axis=-1).sum())


def subdivide(path: np.ndarray, step: float) -> np.ndarray:
    """Return an (N, n) path with every segment cut into equal pieces of at most ``step``.

    The largest joint's change of each piece is at most ``step`` radians; the vertices are
    kept, so the course is unchanged. Returns (M, n), M >= N, at most N + L / step for a path
    whose segments' largest changes sum to L.
    """
    qs = check_configs(path)
    d = np.diff(qs, axis=0)
    k = np.maximum(1, np.ceil(np.abs(d).max(axis=1, initial=0.0) / step)).astype(int)
    segment = np.repeat(np.arange(len(d)), k)
    fraction = (np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k) + 1) / np.repeat(k, k)
    return np.concatenate([qs[:1], qs[segment] + fraction[:, None] * d[segment]])


def straight_displacements(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the ``2^n`` straight C-space motions from ``a`` to ``b`` across the wrap.

    On the torus each joint can turn to ``b`` either the short way or the long way round, so
    ``2^n`` straight lines join two configurations (for two joints the paper's "four such
    paths"). Each is given as a displacement ``d``, so the line runs from ``a`` to ``a + d``.

    Parameters
    ----------
    a, b : array_like, shape (n,)

    Returns
    -------
    ndarray, shape (2^n, n)
        The displacements, shortest first in the paper's metric (ties by Euclidean length).
        Row 0 is the short way in every joint.
    """
    short = short_difference(check_config(a), check_config(b))
    long = short - np.where(short >= 0, TWO_PI, -TWO_PI)
    choices = np.array(np.meshgrid(*[[0, 1]] * len(short), indexing="ij")).reshape(len(short), -1).T
    cand = np.where(choices == 0, short, long)
    order = np.lexsort((np.linalg.norm(cand, axis=1), np.abs(cand).sum(axis=1)))
    return cand[order]


def wrapped_polyline(path: np.ndarray) -> np.ndarray:
    """Return an unwrapped path drawn in the square ``[0, 2pi]^n``, broken at the edges.

    Where the path crosses an edge of the square, the crossing point ends the line on that
    edge, a row of NaN breaks it, and the crossing point on the opposite edge starts it again;
    one matplotlib line can draw the result, and splitting it at the NaN rows gives the pieces
    that each lie in one copy of the square. Vectorised: it runs on every redraw of a trace.

    Parameters
    ----------
    path : array_like, shape (N, n)
        Unwrapped configurations, radians; consecutive samples less than 2pi apart. The
        figures pass the two angles they draw.

    Returns
    -------
    ndarray, shape (M, n)
    """
    qs = check_configs(path)
    if len(qs) == 1:
        return wrap(qs)
    a, d = qs[:-1], np.diff(qs, axis=0)
    # Each segment crosses at most one grid line per axis: where floor(theta / 2pi) changes.
    ka, kb = np.floor(a / TWO_PI), np.floor(qs[1:] / TWO_PI)
    line = np.maximum(ka, kb) * TWO_PI
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ka != kb, (line - a) / d, np.inf)  # (N - 1, n)
    seg = np.concatenate([np.arange(len(qs)), np.repeat(np.arange(len(a)), qs.shape[1])])
    par = np.concatenate([np.zeros(len(qs)), s.ravel()])
    keep = np.isfinite(par)
    seg, par = seg[keep], par[keep]
    order = np.lexsort((par, seg))
    seg, par = seg[order], par[order]
    pts = np.where((seg < len(a))[:, None],
                   qs[np.minimum(seg, len(a) - 1)] + par[:, None] * d[np.minimum(seg, len(a) - 1)],
                   qs[-1])
    cell = np.floor((pts[:-1] + pts[1:]) / 2 / TWO_PI) * TWO_PI  # the copy of each stretch
    starts = pts[:-1] - cell
    breaks = np.flatnonzero(np.any(cell[1:] != cell[:-1], axis=1)) + 1
    ends = pts[breaks] - cell[breaks - 1]
    dims = qs.shape[1]
    nan = np.full((len(breaks), dims), np.nan)
    pieces = np.insert(starts, np.repeat(breaks, 2), np.stack([ends, nan], 1).reshape(-1, dims),
                       axis=0)
    return np.concatenate([pieces, (pts[-1] - cell[-1])[None]])
