import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from cspace_assist import is_free, load_scene, path_is_free, read_path
from cspace_assist.core.arm import (
    configs_from_tip,
    elbow_of_config,
    joints_from_config,
    tip_from_config,
)
from cspace_assist.core.errors import InputError
from cspace_assist.core.torus import TWO_PI, short_difference
from cspace_assist.operators.session import OperatorSession
from planners import plan

from common import ARM, make_scene


def fake_clock():
    ticks = itertools.count()
    return lambda: next(ticks) * 0.1  # every reading of the clock is 0.1 s later


def test_a_cspace_request_moves_one_step_toward_it():
    scene = load_scene("open")
    session = OperatorSession(scene, step=0.05, clock=fake_clock())
    start = session.config
    move = session.request_config(start + [1.0, 0.0])
    assert move.accepted and np.allclose(move.config, start + [0.05, 0.0])
    t, theta = session.samples
    assert theta.shape == (2, 2) and t[1] > t[0]
    assert session.moves_requested == 1 and session.moves_refused == 0


def test_the_c_point_wraps_across_the_edge():
    scene = make_scene([box(2.5, 2.5, 3.0, 3.0)], start=(TWO_PI - 0.01, 0.5), target=(1, 1))
    session = OperatorSession(scene, step=0.05)
    session.request_config([0.02, 0.5])
    assert session.config[0] == pytest.approx(TWO_PI + 0.02)  # unwrapped: no jump back


def test_a_move_into_an_obstacle_is_refused_and_the_arm_waits():
    post = box(1.2, 0.3, 1.4, 0.5)
    scene = make_scene([post], start=(0.0, 0.0), target=(0.5, 0.0))
    session = OperatorSession(scene, step=0.05)
    moves = [session.request_config([0.5, 0.0]) for _ in range(20)]
    assert any(m.accepted for m in moves) and not moves[-1].accepted
    assert moves[-1].message == "would collide"
    assert session.config[0] < np.arctan2(0.3, 1.4)  # stopped before touching the post
    assert session.moves_refused >= 1
    assert path_is_free(scene, session.samples[1])


def test_assist_slides_along_the_obstacle():
    post = box(1.2, 0.3, 1.4, 0.5)
    scene = make_scene([post], start=(0.0, 0.0), target=(0.5, 0.0))
    plain = OperatorSession(scene, step=0.05)
    assisted = OperatorSession(scene, step=0.05, assist=True)
    goal = [0.6, 0.6]
    for _ in range(40):
        plain.request_config(goal)
        assisted.request_config(goal)
    distance = [np.abs(short_difference(s.config, goal)).sum() for s in (plain, assisted)]
    assert distance[1] < distance[0]
    assert path_is_free(scene, assisted.samples[1])


def test_executing_the_optimal_path_reaches_the_target_and_exports(tmp_path):
    scene = load_scene("paper-fig3")
    reference = plan(scene, "optimal")
    session = OperatorSession(scene, step=0.05, clock=fake_clock())
    moves = session.execute(reference.path)
    assert all(m.accepted for m in moves)
    assert session.reached
    assert session.path_length == pytest.approx(reference.path_length, rel=1e-9)
    record = session.export(tmp_path / "rec.json")
    back = read_path(tmp_path / "rec.json")
    assert back.source == "operator" and back.control_mode == "cspace"
    assert back.metrics["valid"] is True and back.metrics["reached"] is True
    assert back.metrics["moves_requested"] == session.moves_requested
    np.testing.assert_array_equal(back.theta, session.samples[1])
    assert record.metrics["duration_s"] > 0


def test_joint_mode_turns_each_link_toward_the_pointer():
    scene = load_scene("open")
    session = OperatorSession(scene, step=0.05, mode="joint")
    pointer = np.array([-0.3, 1.2])
    assert session.joint_near([0.01, 0.0]) == 1
    for _ in range(200):
        session.request_joint(1, pointer)
    elbow = joints_from_config(scene.arm, session.config)[1]
    np.testing.assert_allclose(elbow / np.linalg.norm(elbow), pointer / np.linalg.norm(pointer),
                               atol=1e-6)
    target = np.array([1.5, 1.5])
    for _ in range(200):
        session.request_joint(2, target)
    j = joints_from_config(scene.arm, session.config)
    link2 = (j[2] - j[1]) / np.linalg.norm(j[2] - j[1])
    np.testing.assert_allclose(link2, (target - j[1]) / np.linalg.norm(target - j[1]), atol=1e-6)
    with pytest.raises(InputError, match="joint must be one of 1 to 2, got 3"):
        session.request_joint(3, target)


def test_tip_mode_keeps_the_elbow_and_refuses_points_out_of_reach():
    scene = load_scene("open")
    session = OperatorSession(scene, tip_step=0.02, mode="tip")
    elbow = elbow_of_config(session.config)
    tip = tip_from_config(scene.arm, session.config)
    goal = tip + np.array([0.1, -0.05])
    for _ in range(6):  # 0.112 away: five steps of 0.02 and one of 0.012
        before = tip_from_config(scene.arm, session.config)
        move = session.request_tip(goal)
        assert move.accepted
        assert np.linalg.norm(tip_from_config(scene.arm, session.config) - before) <= 0.02 + 1e-9
    np.testing.assert_allclose(tip_from_config(scene.arm, session.config), goal, atol=1e-9)
    assert elbow_of_config(session.config) == elbow
    for _ in range(200):  # toward the base, inside the inner reach circle
        far = session.request_tip([0.0, 0.0])
        if not far.accepted:
            break
    assert not far.accepted and far.message.startswith("out of reach")


def test_undo_goes_back_and_reset_starts_over():
    scene = load_scene("open")
    session = OperatorSession(scene, step=0.05)
    start = session.config
    session.request_config(start + [0.3, 0.0])
    session.undo()
    np.testing.assert_allclose(session.config, start)
    assert len(session.samples[0]) == 3  # the way back is recorded too
    again = session.undo()
    assert not again.accepted and again.message == "nothing to undo"
    session.reset()
    assert len(session.samples[0]) == 1 and session.moves_requested == 0


def test_a_target_given_in_work_space_counts_with_either_elbow():
    scene = load_scene("open")
    session = OperatorSession(scene, step=0.05)
    tip = tip_from_config(scene.arm, session.config)
    session.set_target_xy(tip, elbow="down" if elbow_of_config(session.config) == "up" else "up")
    assert session.reached  # the other elbow's solution is where the arm already is
    with pytest.raises(InputError, match="out of reach"):
        session.set_target_xy([5.0, 0.0])


def test_a_target_where_one_elbow_collides_takes_the_other_and_one_in_an_obstacle_is_refused():
    point = np.array([1.2, 0.6])
    down, up = configs_from_tip(ARM, point)
    elbow_up = joints_from_config(ARM, up)[1]
    post = box(*(elbow_up - 0.05), *(elbow_up + 0.05))  # blocks the elbow-up arm only
    scene = make_scene([post], start=(0.0, -1.0))
    assert not is_free(scene, up) and is_free(scene, down)
    session = OperatorSession(scene)
    session.set_target_xy(point, elbow="up")
    target = session.scene.target
    assert target.elbow == "down" and is_free(scene, target.config)
    np.testing.assert_allclose(tip_from_config(ARM, target.config), point, atol=1e-9)
    with pytest.raises(InputError, match="collides there with either elbow"):
        session.set_target_xy(elbow_up)  # inside the post: the endpoint is in it either way
    assert session.scene.target == target


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["cspace", "joint1", "joint2", "tip"]),
                          st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)), min_size=1, max_size=40),
       st.booleans())
def test_every_recorded_motion_is_certified(requests, assist):
    scene = load_scene("cluttered")
    session = OperatorSession(scene, step=0.1, tip_step=0.1, assist=assist)
    for kind, a, b in requests:
        if kind == "cspace":
            session.request_config(session.config + [a, b])
        elif kind == "tip":
            session.request_tip([a, b])
        else:
            session.request_joint(int(kind[-1]), [a, b])
    _, theta = session.samples
    assert np.abs(np.diff(theta, axis=0)).max(initial=0.0) < np.pi
    assert path_is_free(scene, theta)
    assert session.moves_refused <= session.moves_requested


@pytest.mark.parametrize("radius", [1.799, 1.79, 1.785])
def test_tip_moves_along_the_edge_of_the_reach_do_not_zigzag(radius):
    """Pointer positions rounded to pixels (0.005 units) along the outer edge of the reach."""
    scene = load_scene("open")
    session = OperatorSession(scene, step=0.02, tip_step=0.02, mode="tip")
    session.execute(np.array([[session.config[0], 0.05]]))  # nearly stretched
    angle = float(np.arctan2(*tip_from_config(scene.arm, session.config)[::-1]))
    for _ in range(20):
        session.request_tip(radius * np.array([np.cos(angle), np.sin(angle)]))
    before = session.sample_count
    for a in np.linspace(angle, angle + 0.3, 60):
        pointer = np.round(radius * np.array([np.cos(a), np.sin(a)]) / 0.005) * 0.005
        for _ in range(3):
            session.request_tip(pointer)
    theta = session.samples[1][before - 1:]
    elbow_path = np.abs(np.diff(theta[:, 1])).sum()
    assert theta[-1, 0] - theta[0, 0] == pytest.approx(0.3, abs=0.01)  # the shoulder followed
    assert elbow_path < 0.05, elbow_path  # before: 0.6 to 1.7 rad of elbow zigzag
    assert np.abs(np.diff(theta, axis=0)).max() <= session.tip_joint_bound + 1e-12


def test_undo_says_how_far_it_went_back():
    session = OperatorSession(load_scene("open"), step=0.02)
    for _ in range(3):
        session.request_config(session.config + [0.1, 0.0])
    move = session.undo()
    assert move.accepted and move.message == "undo: back 0.020 rad (2 more moves to undo; hold u)"
    session.undo()
    assert session.undo().message.endswith("(0 more moves to undo; hold u)")
    assert session.undo().message == "nothing to undo"


# -- the rules the session owns, headless -----------------------------------------------------

def test_edits_of_the_environment_are_the_sessions_and_keep_names():
    from shapely.geometry import box

    scene = load_scene("paper-fig3")
    session = OperatorSession(scene, resolution=64)
    before = session.cmap.occupied.copy()
    joints = joints_from_config(scene.arm, session.config)
    on_arm = box(*(joints[1] - 0.02), *(joints[1] + 0.02))
    refused = session.add_obstacle(on_arm)
    assert not refused.accepted and refused.message == "refused: the obstacle would hit the arm"
    assert len(session.scene.obstacles) == 4 and session.obstacle_names == ["O1", "O2", "O3", "O4"]
    added = session.add_obstacle(box(-1.2, 0.8, -1.0, 1.0))
    assert added.accepted and added.message == "O5 added"
    assert session.cmap.occupied.sum() > before.sum()  # the map follows the edit
    assert session.delete_obstacle(1).message == "obstacle O2 deleted"
    assert session.obstacle_names == ["O1", "O3", "O4", "O5"]
    assert session.move_obstacle(1, np.array([0.0, 0.01])).message == "obstacle O3 moved"
    assert not session.add_obstacle(None).accepted


def test_the_sketch_offer_and_plan_from_here_are_the_sessions():
    from cspace_assist.core.torus import wrap

    scene = load_scene("paper-fig3")
    session = OperatorSession(scene, resolution=128)
    reference = session.plan_from_here("optimal")
    assert reference.succeeded and reference.details["resolution"] == 128
    offer = session.sketch_offer(wrap(reference.path + [0.04, -0.03]))
    assert offer.path is not None and path_is_free(scene, offer.path)
    assert offer.message.endswith("enter follows the offered path")
    np.testing.assert_allclose(offer.path[0], session.config)
    through = session.sketch_offer(np.array([session.config, session.config + [1.6, 0.0]]))
    assert len(through.collisions) == 0 or "collides at" in through.message


def test_reached_is_one_definition_for_any_target_configuration():
    from cspace_assist.core.scene import REACH_TOLERANCE, is_reached

    scene = load_scene("open")
    session = OperatorSession(scene)
    assert not session.reached
    near = scene.target.config + [0.6 * REACH_TOLERANCE, 0.3 * REACH_TOLERANCE]
    assert is_reached(scene, near) and not is_reached(scene, near + [REACH_TOLERANCE, 0.0])
    session.scene = scene.starting_at(near)
    session.reset()
    assert session.reached


def test_a_three_link_session_steers_and_takes_a_target():
    from cspace_assist import Arm, Pose, Scene
    from cspace_assist.core.arm import tip_from_config

    scene = Scene("three", Arm(links=(1.0, 0.7, 0.5)), (), Pose((0.2, 0.3, 0.4)),
                  Pose((1.0, 1.0, 1.0)))
    session = OperatorSession(scene, resolution=16)
    assert session.request_config([0.2, 0.3, 0.6]).accepted and session.config.shape == (3,)
    assert session.request_joint(3, [0.0, 2.0]).accepted
    session.set_target_xy([1.2, 0.9])
    target = session.scene.target
    np.testing.assert_allclose(tip_from_config(scene.arm, target.config), [1.2, 0.9])
    assert target.phi == pytest.approx(float(session.config.sum()))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 300))
def test_the_recorded_samples_grow_and_keep_the_length_of_the_path(seed, count):
    """The samples' arrays as appended (past their first rooms), and the length kept as they
    come the same, bit for bit, as the length of the path they make."""
    from cspace_assist.core.torus import path_length
    from cspace_assist.operators.samples import Samples

    rng = np.random.default_rng(seed)
    start = rng.uniform(-4, 4, 3)
    qs = np.concatenate([start[None], start + np.cumsum(rng.normal(0, 0.3, (count, 3)), 0)])
    ts = np.concatenate([[0.0], np.cumsum(rng.uniform(0, 0.1, count))])
    samples = Samples(start)
    for t, q in zip(ts[1:], qs[1:], strict=True):
        samples.append(t, q)
    assert len(samples) == count + 1 and samples.last_time == ts[-1]
    np.testing.assert_array_equal(samples.configs, qs)
    np.testing.assert_array_equal(samples.times, ts)
    assert samples.path_length == path_length(qs)
    samples.configs[0] += 1.0  # a copy: the recording is unchanged
    np.testing.assert_array_equal(samples.configs, qs)


def test_a_long_session_keeps_every_move_and_the_length_of_its_path():
    """Thousands of moves (the samples past many doublings of their room): every one is
    recorded, the arm stands at the last, and the length is that of the path recorded."""
    from cspace_assist.core.torus import path_length

    session = OperatorSession(load_scene("open"), step=0.02)
    for k in range(3000):
        session.request_direction(np.array([np.cos(k / 40), 1.0]))
    t, theta = session.samples
    assert len(theta) == session.sample_count == 3001 and (np.diff(t) >= 0).all()
    np.testing.assert_array_equal(theta[-1], session.config)
    assert session.path_length == path_length(theta) > 0
