import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cspace_assist.core.arm import (
    Arm,
    config_from_tip,
    config_from_tip_nearest,
    configs_from_tip,
    elbow_of_config,
    joints_from_config,
    tip_from_config,
)
from cspace_assist.core.errors import InputError, OutOfReachError
from cspace_assist.core.torus import short_difference

ARM = Arm(1.0, 0.8)


def test_forward_kinematics_matches_paper_equations():
    rng = np.random.default_rng(0)
    qs = rng.uniform(-10, 10, (50, 2))
    tips = tip_from_config(ARM, qs)
    x = ARM.l1 * np.cos(qs[:, 0]) + ARM.l2 * np.cos(qs[:, 0] + qs[:, 1])
    y = ARM.l1 * np.sin(qs[:, 0]) + ARM.l2 * np.sin(qs[:, 0] + qs[:, 1])
    np.testing.assert_allclose(tips, np.stack([x, y], axis=1), atol=1e-12)


def test_joints_shapes_and_known_pose():
    joints = joints_from_config(ARM, [np.pi / 2, -np.pi / 2])
    assert joints.shape == (3, 2)
    np.testing.assert_allclose(joints, [[0, 0], [0, 1], [0.8, 1]], atol=1e-12)
    assert joints_from_config(ARM, np.zeros((7, 2))).shape == (7, 3, 2)


def test_inverse_then_forward_returns_the_point_on_both_branches():
    rng = np.random.default_rng(1)
    radius = rng.uniform(0.2 + 1e-6, 1.8, 200)
    phi = rng.uniform(0, 2 * np.pi, 200)
    xy = np.stack([radius * np.cos(phi), radius * np.sin(phi)], axis=1)
    both = configs_from_tip(ARM, xy)
    assert both.shape == (200, 2, 2)
    for branch in range(2):
        np.testing.assert_allclose(tip_from_config(ARM, both[:, branch]), xy, atol=1e-9)
    assert np.all(np.sin(both[:, 0, 1]) >= -1e-12)  # "down": theta2 in [0, pi]
    assert np.all(np.sin(both[:, 1, 1]) <= 1e-12)


@given(st.floats(-20, 20), st.floats(-20, 20))
def test_forward_then_inverse_recovers_the_configuration(t1, t2):
    q = np.array([t1, t2])
    elbow = elbow_of_config(q)
    back = config_from_tip(ARM, tip_from_config(ARM, q), elbow)
    np.testing.assert_allclose(tip_from_config(ARM, back), tip_from_config(ARM, q), atol=1e-9)
    if abs(np.sin(t2)) > 1e-3:  # away from the singular stretched and folded poses
        np.testing.assert_allclose(short_difference(q, back), 0.0, atol=1e-6)


def test_nearest_branch_is_chosen_and_unwrapped_next_to_current():
    current = np.array([2 * np.pi * 3 + 0.3, -0.9])  # many turns, elbow "up"
    xy = tip_from_config(ARM, current + [0.01, 0.02])
    q = config_from_tip_nearest(ARM, xy, current)
    np.testing.assert_allclose(q, current + [0.01, 0.02], atol=1e-9)
    other = config_from_tip_nearest(ARM, xy, [0.5, 1.0])
    assert np.sin(other[1]) > 0


@pytest.mark.parametrize("point", [(2.0, 0.0), (0.1, 0.0), (0.0, -5.0)])
def test_out_of_reach_is_a_clear_error(point):
    with pytest.raises(OutOfReachError, match=r"out of reach: the arm reaches 0.2 <= r <= 1.8"):
        configs_from_tip(ARM, point)


def test_reach_boundary_is_accepted():
    np.testing.assert_allclose(tip_from_config(ARM, config_from_tip(ARM, [1.8, 0.0], "up")),
                               [1.8, 0.0], atol=1e-9)


@pytest.mark.parametrize("kwargs, message", [
    ({"l1": 0.0}, r"must be in \[0.01, 100\]"), ({"l2": -1.0}, r"must be in \[0.01, 100\]"),
    ({"l1": 1e3}, r"must be in \[0.01, 100\]"), ({"link_radius": -0.1}, r"in \[0, 0.8\]"),
    ({"link_radius": 0.9}, "the shortest link"), ({"l1": float("nan")}, "finite"),
    ({"l1": "1"}, "must be numbers"), ({"l1": True}, "must be numbers"),
])
def test_bad_arm_parameters(kwargs, message):
    with pytest.raises(InputError, match=message):
        Arm(**kwargs)


def test_bad_shapes_are_rejected():
    with pytest.raises(InputError, match=r"shape \(N, 2\)"):
        tip_from_config(ARM, np.zeros((3, 3)))
    with pytest.raises(InputError, match="elbow must be"):
        config_from_tip(ARM, [1.0, 0.0], "sideways")
