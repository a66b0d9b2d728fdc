"""The check in time at the resolution of time: intervals of 0, a few ulps and seconds.

Oracle: the dense sampling of `common.collides_densely` (shapely, the arm every 1e-4 rad and
the obstacles every 1e-4 s along the motion's fraction, so a motion over an ulp is sampled
along its whole sweep). A certified motion the oracle finds colliding is a false accept.
"""

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cspace_assist import is_free, load_scene, read_path, segment_is_free, write_path
from cspace_assist.core.errors import UnsafePathError
from cspace_assist.core.kernels import MAX_KERNEL_EDGES

from common import collides_densely, random_moving_scene

#: Link 1 of moving-gate sweeps across the fixed post below the base (theta1 about -pi/2).
ACROSS_THE_POST = (np.array([-math.pi / 2 + 0.5, 0.0]), np.array([-math.pi / 2 - 0.5, 0.0]))


def ulps_after(t, count):
    for _ in range(count):
        t = np.nextafter(t, math.inf)
    return float(t)


def gate_with_a_round_post():
    """moving-gate with its fixed post a disc of more edges than the compiled check takes."""
    scene = load_scene("moving-gate")
    post = shapely.Point(0.0, -0.6).buffer(0.08, quad_segs=MAX_KERNEL_EDGES // 3)
    assert len(post.exterior.coords) > MAX_KERNEL_EDGES
    obstacles = list(scene.obstacles)
    obstacles[1] = post
    return scene.replace(obstacles=tuple(obstacles))


@pytest.mark.parametrize("make", [lambda: load_scene("moving-gate"), gate_with_a_round_post],
                         ids=["compiled", "shapely"])
@pytest.mark.parametrize("t0", [0.0, 1.0, 7.0, 1e3, 1e6, 1e9])
def test_a_sweep_through_a_post_is_refused_over_any_interval(make, t0):
    scene = make()
    a, b = ACROSS_THE_POST
    assert is_free(scene, a, t0) and is_free(scene, b, t0)
    assert collides_densely(scene, a, b, t0, ulps_after(t0, 1))
    for count in (0, 1, 2, 3):
        assert not segment_is_free(scene, a, b, t0, ulps_after(t0, count)), count
    assert not segment_is_free(scene, a, b, t0, t0 + 1.0)


def test_the_arm_at_rest_over_an_instant_or_an_ulp_is_checked_there():
    scene = load_scene("moving-gate")
    a = ACROSS_THE_POST[0]
    for t0 in (0.0, 1.0, 1e6):
        assert segment_is_free(scene, a, a, t0, t0)
        assert segment_is_free(scene, a, a, t0, ulps_after(t0, 2))


def test_no_file_is_written_valid_that_the_check_in_time_refuses(tmp_path):
    scene = load_scene("moving-gate")
    a, b = ACROSS_THE_POST
    theta, t = np.array([a, a, b]), np.array([0.0, 1.0, ulps_after(1.0, 1)])
    with pytest.raises(UnsafePathError, match="not certified"):
        write_path(tmp_path / "p.json", scene, theta, t, source="operator")
    assert not (tmp_path / "p.json").exists()
    write_path(tmp_path / "p.json", scene, theta, t, source="operator", allow_invalid=True)
    assert read_path(tmp_path / "p.json").metrics["valid"] is False


INTERVALS = st.one_of(st.just(0), st.integers(1, 4),
                      st.floats(1e-3, 2.0)).map(lambda v: ("ulps", v) if isinstance(v, int)
                                                 else ("seconds", v))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), t0=st.sampled_from([0.0, 0.7, 1.0, 7.0, 1e3, 1e6]),
       interval=INTERVALS, thin=st.booleans(), rest=st.booleans(), small=st.booleans())
def test_certified_motions_over_any_interval_are_free_under_the_dense_oracle(seed, t0, interval,
                                                                           thin, rest, small):
    rng = np.random.default_rng(seed)
    scene = random_moving_scene(rng, thin, small)
    a = rng.uniform(0, 2 * np.pi, 2)
    b = a if rest else a + rng.normal(0, 0.3, 2)
    kind, value = interval
    t1 = ulps_after(t0, value) if kind == "ulps" else t0 + value
    if segment_is_free(scene, a, b, t0, t1):
        assert not collides_densely(scene, a, b, t0, t1), (a, b, t0, t1)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), t0=st.sampled_from([0.0, 1.0, 1e3]),
       seconds=st.floats(1e-3, 1.0), rest=st.booleans())
def test_the_shapely_check_certifies_fast_small_motions_soundly_too(seed, t0, seconds, rest):
    """The fallback for obstacles of many edges takes the spread's certificate as the kernel
    does: what it certifies the dense oracle finds free."""
    rng = np.random.default_rng(seed)
    scene = random_moving_scene(rng, False, small=True, many_edges=True)
    assert scene.timed_arrays is None  # shapely measures
    a = rng.uniform(0, 2 * np.pi, 2)
    b = a if rest else a + rng.normal(0, 0.3, 2)
    if segment_is_free(scene, a, b, t0, t0 + seconds):
        assert not collides_densely(scene, a, b, t0, t0 + seconds), (a, b, t0, seconds)


def test_a_fast_small_wobble_is_planned_round_not_called_impassable():
    """A box of open wobbling 90 um with a 2 us period at 90 units/s: its swept region is the
    box grown by 90 um (`Motion.spread`), not the whole reach; the way is found, certified."""
    from cspace_assist.core.motion import Keyframe, Motion
    from cspace_assist.core.spacetime import path_is_free_in_time
    from planners import plan

    scene = load_scene("open")
    frames = [Keyframe(0.0, (0.0, 0.0), 0.0), Keyframe(1e-6, (9e-5, 0.0), 0.0),
              Keyframe(2e-6, (0.0, 0.0), 0.0)]
    wobble = Motion.of(scene.obstacles[0], 0, frames, "loop")
    assert wobble.top_speed == pytest.approx(90.0) and wobble.spread == pytest.approx(9e-5)
    scene = scene.replace(motions=(wobble,))
    result = plan(scene, "optimal-in-time", resolution=64)
    assert result.status == "solved" and result.valid
    assert path_is_free_in_time(scene, result.times, result.path)
    first, last = result.path[0], result.path[-1]
    assert np.allclose(first, scene.start.config) and is_free(scene, last, result.times[-1])
