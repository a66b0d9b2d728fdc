import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import box

from cspace_assist import Arm, clearance, is_free, path_is_free, segment_is_free
from cspace_assist.core.collision import (
    CONTACT_MARGIN,
    are_free,
    link_clearances,
    motion_checker,
    segments_are_free,
    state_checker,
)
from cspace_assist.core.errors import InputError
from cspace_assist.core.torus import TWO_PI

from common import ARM, SCENES, arm_body, make_scene, oracle_free


@pytest.mark.parametrize("name", ["four", "twenty", "hole", "multi"])
def test_is_free_agrees_with_an_independent_shapely_oracle(name):
    scene = SCENES[name]()
    rng = np.random.default_rng(0)
    qs = rng.uniform(0, TWO_PI, (400, 2))
    expected = [oracle_free(scene, q) for q in qs] if scene.arm.link_radius == 0 else None
    got = are_free(scene, qs)
    if expected is not None:
        assert got.tolist() == expected
    assert got.tolist() == [is_free(scene, q) for q in qs]
    assert 0 < got.mean() < 1


@pytest.mark.parametrize("name", ["four", "twenty", "hole", "multi", "thick", "empty", "many"])
def test_the_planners_callbacks_answer_as_is_free_and_segment_is_free(name):
    """The prepared callbacks of OMPL's checkers, also for scenes the kernels leave to shapely."""
    if name == "empty":
        scene = make_scene([])
    elif name == "many":  # more edges than the kernels take
        scene = make_scene([shapely.Point(1.2, 0.3).buffer(0.3, quad_segs=2048)])
    else:
        scene = SCENES[name]()
    rng = np.random.default_rng(2)
    qs = rng.uniform(0, TWO_PI, (300, 2))
    ends = qs + rng.normal(0, 0.1, qs.shape)
    free, motion_free = state_checker(scene), motion_checker(scene)
    assert [free(q) for q in qs] == [is_free(scene, q) for q in qs]
    assert [motion_free(a, b) for a, b in zip(qs, ends, strict=True)] == \
        segments_are_free(scene, qs, ends).tolist()


def test_thick_links_agree_with_the_capsule_away_from_contact():
    scene = SCENES["thick"]()
    rng = np.random.default_rng(1)
    qs = rng.uniform(0, TWO_PI, (400, 2))
    gap = np.array([min(arm_body(Arm(1.0, 0.8), q).distance(g) for g in scene.obstacles)
                    for q in qs]) - scene.arm.link_radius
    sure = np.abs(gap) > 1e-3
    assert sure.mean() > 0.9
    np.testing.assert_array_equal(are_free(scene, qs)[sure], gap[sure] > 0)


def test_validity_is_periodic_in_two_pi():
    scene = SCENES["twenty"]()
    rng = np.random.default_rng(2)
    qs = rng.uniform(0, TWO_PI, (300, 2))
    shifts = rng.integers(-3, 4, (300, 2)) * TWO_PI
    np.testing.assert_array_equal(are_free(scene, qs), are_free(scene, qs + shifts))


def test_clearance_is_the_distance_to_the_nearest_obstacle():
    scene = SCENES["four"]()
    rng = np.random.default_rng(3)
    for q in rng.uniform(0, TWO_PI, (50, 2)):
        expected = min(arm_body(scene.arm, q).distance(g) for g in scene.obstacles)
        assert clearance(scene, q) == pytest.approx(expected, abs=1e-12)
    c = link_clearances(scene, rng.uniform(0, TWO_PI, (10, 2)))
    assert c.shape == (10, 2)


def test_clearance_without_obstacles_is_infinite():
    assert clearance(make_scene([]), [0.1, 0.2]) == np.inf
    assert segment_is_free(make_scene([]), [0, 0], [10, -10])


def test_thin_obstacle_missed_by_sampling_is_caught():
    # A radial sliver 0.001 wide at angle 0.505: the stretched arm sweeps across it while
    # theta1 is in about [0.5050, 0.5058], between two samples 0.01 rad apart.
    sliver = shapely.Polygon([(1.3, 0.0), (1.9, 0.0), (1.9, 0.001), (1.3, 0.001)])
    sliver = affinity.rotate(sliver, 0.505, origin=(0, 0), use_radians=True)
    scene = make_scene([sliver])
    a, b = np.array([0.3, 0.0]), np.array([0.7, 0.0])
    samples = a + np.linspace(0, 1, 41)[:, None] * (b - a)  # every 0.01 rad
    assert are_free(scene, samples).all(), "the usual sampling misses the sliver"
    dense = a + np.linspace(0, 1, 200_001)[:, None] * (b - a)
    assert not are_free(scene, dense).all(), "the sliver is really in the way"
    assert not segment_is_free(scene, a, b)
    assert segment_is_free(scene, a, [0.45, 0.0])  # stopping short of it is fine


def test_grazing_motion_is_refused_and_a_clear_one_accepted():
    post = box(1.2, 0.3, 1.4, 0.5)
    scene = make_scene([post])
    # Stretched arm turning from 0 towards the post: at theta1 = atan2(0.3, 1.4) it would touch.
    touch = np.arctan2(0.3, 1.4)
    assert not segment_is_free(scene, [0.0, 0.0], [touch, 0.0])
    assert not segment_is_free(scene, [0.0, 0.0], [touch - 0.5 * CONTACT_MARGIN, 0.0])
    assert segment_is_free(scene, [0.0, 0.0], [touch - 0.01, 0.0])


def test_segments_across_the_wrap_follow_the_unwrapped_line():
    wall = box(-1.9, -0.02, -1.5, 0.02)  # reached only with the arm pointing left (theta1 = pi)
    scene = make_scene([wall], start=(0.1, 0.0))
    assert segment_is_free(scene, [0.5, 0.0], [-0.5, 0.0])  # through theta1 = 0
    assert not segment_is_free(scene, [0.5, 0.0], [TWO_PI - 0.5, 0.0])  # the long way, via pi


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_certified_segments_are_free_under_a_dense_check(seed):
    scene = SCENES["twenty"]()
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, TWO_PI, 2)
    b = a + rng.uniform(-0.6, 0.6, 2)
    dense = a + np.linspace(0, 1, 4001)[:, None] * (b - a)
    certified = segment_is_free(scene, a, b)
    if certified:
        assert are_free(scene, dense).all()
        assert clearance(scene, dense).min() > 0
    if not are_free(scene, dense).all():
        assert not certified


def test_vectorised_segments_match_single_calls_and_paths():
    scene = SCENES["four"]()
    rng = np.random.default_rng(7)
    a = rng.uniform(0, TWO_PI, (40, 2))
    b = a + rng.uniform(-0.4, 0.4, (40, 2))
    many = segments_are_free(scene, a, b)
    assert many.tolist() == [segment_is_free(scene, x, y) for x, y in zip(a, b, strict=True)]
    assert 0 < many.mean() < 1
    i = int(np.flatnonzero(many)[0])
    assert path_is_free(scene, np.array([a[i], b[i]]))
    assert path_is_free(scene, a[i][None]) == (clearance(scene, a[i]) >= CONTACT_MARGIN)


def test_bad_configuration_input():
    scene = SCENES["four"]()
    with pytest.raises(InputError, match=r"shape \(2,\)"):
        is_free(scene, [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="finite"):
        segment_is_free(scene, [np.nan, 0], [0, 0])
    with pytest.raises(InputError, match="differ in shape"):
        segments_are_free(scene, np.zeros((2, 2)), np.zeros((3, 2)))


def test_default_arm_is_used_by_common():
    assert ARM == Arm(1.0, 0.8, 0.0)
