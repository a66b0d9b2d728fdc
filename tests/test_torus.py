import numpy as np
import pytest

from cspace_assist.core.errors import InputError
from cspace_assist.core.torus import (
    TWO_PI,
    euclidean_length,
    path_length,
    short_difference,
    straight_displacements,
    torus_distance,
    unwrap_path,
    wrap,
    wrapped_polyline,
)


def test_wrap_range_and_periodicity():
    x = np.linspace(-30, 30, 1001)
    w = wrap(x)
    assert np.all((w >= 0) & (w < TWO_PI))
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    assert wrap(-1e-18) == 0.0


def test_short_difference_is_the_short_way():
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-20, 20, (2, 500))
    d = short_difference(a, b)
    assert np.all((d >= -np.pi) & (d < np.pi))
    np.testing.assert_allclose(np.cos(a + d), np.cos(b), atol=1e-9)
    np.testing.assert_allclose(np.sin(a + d), np.sin(b), atol=1e-9)
    assert short_difference(0.1, TWO_PI - 0.1) == pytest.approx(-0.2)


def test_path_length_across_the_wrap_is_the_short_way():
    path = np.array([[TWO_PI - 0.1, 0.05], [0.1, TWO_PI - 0.05]])
    assert path_length(path) == pytest.approx(0.3)
    assert euclidean_length(path) == pytest.approx(np.hypot(0.2, 0.1))


def test_unwrap_removes_jumps_and_keeps_lengths():
    rng = np.random.default_rng(1)
    steps = rng.uniform(-0.3, 0.3, (300, 2))
    true = np.cumsum(steps, axis=0) + 5.0
    wrapped = wrap(true)
    unwrapped = unwrap_path(wrapped)
    assert np.abs(np.diff(unwrapped, axis=0)).max() < np.pi
    np.testing.assert_allclose(unwrapped - unwrapped[0], true - true[0], atol=1e-9)
    assert path_length(wrapped) == pytest.approx(np.abs(steps[1:]).sum())


def test_the_four_straight_lines_end_at_the_target():
    a, b = np.array([0.3, 6.0]), np.array([5.9, 0.4])
    d = straight_displacements(a, b)
    assert d.shape == (4, 2)
    assert len({tuple(np.round(row, 9)) for row in d}) == 4
    np.testing.assert_allclose(wrap(a + d), np.broadcast_to(b, (4, 2)), atol=1e-9)
    lengths = np.abs(d).sum(axis=1)
    assert np.all(np.diff(lengths) >= -1e-12)
    assert lengths[0] == pytest.approx(torus_distance(a, b))


def test_bad_path_shape():
    with pytest.raises(InputError, match="shape"):
        path_length(np.zeros((4, 0)))
    with pytest.raises(InputError, match="shape"):
        path_length(np.zeros((4, 3, 2)))


def test_three_joint_lengths_and_the_eight_straight_ways():
    path = np.array([[0.0, 0.0, 0.0], [0.1, -0.2, 6.2], [0.3, -0.2, 6.0]])
    short_third = 6.2 - 2 * np.pi  # the third joint goes the short way round
    assert path_length(path) == pytest.approx(0.1 + 0.2 + abs(short_third) + 0.2 + 0.2)
    d = straight_displacements([0.1, 0.2, 0.3], [1.0, 5.0, 0.2])
    assert d.shape == (8, 3) and len({tuple(np.round(r, 9)) for r in d}) == 8
    np.testing.assert_allclose(wrap(np.array([0.1, 0.2, 0.3]) + d),
                               np.broadcast_to([1.0, 5.0, 0.2], (8, 3)), atol=1e-9)


def wrapped_pieces(path):
    line = wrapped_polyline(path)
    cuts = np.flatnonzero(np.isnan(line[:, 0]))
    return [p[~np.isnan(p[:, 0])] for p in np.split(line, cuts)]


def test_wrapped_pieces_stay_in_the_square_and_keep_the_course():
    rng = np.random.default_rng(4)
    path = np.cumsum(rng.uniform(-0.4, 1.0, (60, 2)), axis=0) + 3.0  # drifts across edges
    pieces = wrapped_pieces(path)
    assert len(pieces) > 3
    for piece in pieces:
        assert piece.min() >= -1e-9 and piece.max() <= TWO_PI + 1e-9
    total = sum(np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in pieces)
    assert total == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    for a, b in zip(pieces[:-1], pieces[1:], strict=True):  # leave on one edge, enter opposite
        np.testing.assert_allclose(np.cos(a[-1]), np.cos(b[0]), atol=1e-9)
        np.testing.assert_allclose(np.sin(a[-1]), np.sin(b[0]), atol=1e-9)
    np.testing.assert_allclose(pieces[0][0], wrap(path[0]), atol=1e-9)


def test_wrapped_pieces_of_a_path_inside_the_square_is_the_path():
    path = np.array([[1.0, 1.0], [2.0, 1.5], [3.0, 0.5]])
    pieces = wrapped_pieces(path)
    assert len(pieces) == 1
    np.testing.assert_allclose(pieces[0], path)
