"""The 3-D operator's session: Cartesian jogging checked against the forward kinematics (the
Jacobian against finite differences, a jog against where the tool went), the collision rule
and the joint limits, and the recording exported certified."""

import json

import numpy as np
import pytest

from cspace_assist.core.collision3d import Collider
from cspace_assist.core.jogging import jog_step, tool_jacobian, tool_point
from cspace_assist.core.scene3d import SCENE3D_FORMAT, read_scene3d, scene3d_from_dict
from cspace_assist.operators.session3d import Session3D

UR5 = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
       "wrist_2_joint", "wrist_3_joint"]


def _open_ur5():
    return scene3d_from_dict({
        "format": SCENE3D_FORMAT, "name": "open", "arm": {"urdf": "ur5", "joints": UR5},
        "obstacles": [], "start": {"theta": [0.3, -1.2, 1.1, -1.4, -1.5, 0.2]},
        "target": {"theta": [0.0] * 6}})


def test_the_tool_jacobian_is_the_forward_kinematics_derivative():
    collider = Collider(_open_ur5())
    rng = np.random.default_rng(5)
    for q in rng.uniform(-np.pi, np.pi, (20, 6)):
        point, jacobian = tool_jacobian(collider, q)
        np.testing.assert_allclose(point, tool_point(collider, q))
        h = 1e-6
        numeric = np.array([(tool_point(collider, q + h * e) - tool_point(collider, q - h * e))
                            / (2 * h) for e in np.eye(6)]).T
        np.testing.assert_allclose(jacobian, numeric, atol=1e-6)


def test_a_jog_moves_the_tool_where_it_was_asked_and_jogging_reaches_a_point():
    scene = _open_ur5()
    session = Session3D(scene, step=0.05, tool_step=0.01, clock=lambda: 0.0)
    before = session.tool
    move = session.request_tool(np.array([0.0, 0.0, 0.01]))
    assert move.accepted
    moved = session.tool - before
    assert np.linalg.norm(moved - [0.0, 0.0, 0.01]) < 0.1 * 0.01  # FK: where it went
    goal = tool_point(session.collider, np.array([0.5, -1.0, 1.2, -1.2, -1.5, 0.0]))
    for _ in range(400):
        if np.linalg.norm(session.tool - goal) < 1e-3:
            break
        assert session.request_tool_to(goal).accepted
    assert np.linalg.norm(session.tool - goal) < 1e-3
    steps = np.diff(session.samples[1], axis=0)
    assert np.abs(steps).max() <= 0.05 + 1e-12  # no joint more than a step an update


def test_a_jog_into_the_shelf_is_refused_and_the_recording_is_certified(tmp_path):
    scene = read_scene3d("ur5-shelf")
    session = Session3D(scene, clock=lambda: 0.0)
    for _ in range(400):  # C-space steps toward the target: some refused near the shelf
        session.request_config(scene.target)
    refused_before = session.moves_refused
    down = [session.request_tool(np.array([0.0, 0.0, -0.01])) for _ in range(60)]
    assert not down[-1].accepted and down[-1].message == "would collide"
    assert session.moves_refused > refused_before
    waiting = session.config  # refused: the arm waits where it is
    assert not session.request_tool(np.array([0.0, 0.0, -0.01])).accepted
    np.testing.assert_array_equal(session.config, waiting)
    assert Collider(scene).path_is_free(session.samples[1])
    record = session.export(tmp_path / "run.json")
    assert record["metrics"]["valid"] and record["joints"] == list(scene.steered)
    assert json.loads((tmp_path / "run.json").read_text())["source"] == "operator"


def test_a_limited_joint_is_not_pushed_past_its_limit():
    scene = read_scene3d("elbow3-cage")
    session = Session3D(scene, step=0.2, clock=lambda: 0.0)
    results = [session.request_direction(np.array([0.0, 0.0, 1.0])) for _ in range(30)]
    assert any(not r.accepted for r in results)
    assert session.config[2] <= 2.6
    assert any(r.message in ("at the joint's limit", "would collide") for r in results)


@pytest.mark.parametrize("bad", [np.zeros(3), np.array([np.nan, 0.0, 0.0])])
def test_a_jog_of_nothing_or_not_a_number_does_not_move(bad):
    session = Session3D(_open_ur5(), clock=lambda: 0.0)
    assert not session.request_tool(bad).accepted
    assert session.moves_requested == 0
    assert jog_step(session.collider, session.config, np.zeros(3), 0.1).tolist() == [0.0] * 6
