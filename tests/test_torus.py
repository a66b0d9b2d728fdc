import numpy as np
import pytest

from cspace_assist.errors import InputError
from cspace_assist.torus import (
    TWO_PI,
    euclidean_length,
    path_length,
    short_difference,
    straight_displacements,
    torus_distance,
    unwrap_path,
    wrap,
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
        path_length(np.zeros((4, 3)))
