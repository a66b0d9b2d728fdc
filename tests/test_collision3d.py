"""Collision analysis in 3-D against an independent oracle: points drawn inside the links.

The oracle knows nothing of FCL: it draws points filling each link's capsules and cylinders
and asks whether any lies inside an obstacle (a box or a sphere, by their formulas). A
configuration with such a point must be refused; a motion certified free must have none at
any of its densely sampled instants (0 false accepts).
"""

import numpy as np
import pytest

from cspace_assist.core.collision3d import Collider
from cspace_assist.core.scene3d import SCENE3D_FORMAT, scene3d_from_dict
from cspace_assist.core.urdf import link_frames


def cage(padding=0.0):
    return scene3d_from_dict({
        "format": SCENE3D_FORMAT, "name": "cage",
        "arm": {"urdf": "elbow3", "joints": ["base", "shoulder", "elbow"], "padding": padding},
        "obstacles": [{"box": {"size": [0.2, 0.2, 0.6]}, "pose": {"xyz": [0.45, 0.0, 0.3],
                                                                  "rpy": [0, 0, 0.4]}},
                      {"sphere": {"radius": 0.12}, "pose": {"xyz": [-0.3, 0.35, 0.45]}},
                      {"box": {"size": [1.6, 1.6, 0.05]}, "pose": {"xyz": [0, 0, -0.3]}},
                      # FCL's share: a cylinder (the kernels take capsules, spheres, boxes)
                      {"cylinder": {"radius": 0.06, "length": 0.5},
                       "pose": {"xyz": [-0.35, -0.35, 0.4], "rpy": [0.3, 0, 0]}}],
        "start": {"theta": [3.0, 0.0, 0.0]}, "target": {"theta": [0.0, 0.0, 0.0]}})


def filling(shape, rng, count=300):
    """Points filling a capsule or cylinder (its link's frame)."""
    radius, length = shape.size
    along = rng.uniform(-length / 2, length / 2, count)
    angle, r = rng.uniform(0, 2 * np.pi, count), radius * np.sqrt(rng.uniform(0, 1, count))
    local = np.column_stack([r * np.cos(angle), r * np.sin(angle), along])
    return local @ shape.frame[:3, :3].T + shape.frame[:3, 3]


def inside_an_obstacle(scene, q, rng):
    """Whether a drawn point of a link lies inside an obstacle (the oracle)."""
    frames = link_frames(scene.chain, q, scene.fixed, scene.steered)
    for k, joint in enumerate(scene.chain):
        for shape in scene.robot.collisions.get(joint.child, ()):
            local = filling(shape, rng)
            world = local @ frames[k][:3, :3].T + frames[k][:3, 3]
            for obstacle in scene.obstacles:
                rel = (world - obstacle.frame[:3, 3]) @ obstacle.frame[:3, :3]
                if obstacle.kind == "box":
                    hit = (np.abs(rel) <= obstacle.size / 2).all(axis=1)
                elif obstacle.kind == "cylinder":
                    radius, length = obstacle.size
                    hit = (np.hypot(rel[:, 0], rel[:, 1]) <= radius) & (
                        np.abs(rel[:, 2]) <= length / 2)
                else:
                    hit = np.linalg.norm(rel, axis=1) <= obstacle.size[0]
                if hit.any():
                    return True
    return False


def test_a_configuration_with_a_link_inside_an_obstacle_is_refused():
    scene = cage()
    collider = Collider(scene)
    rng = np.random.default_rng(1)
    refused = hits = 0
    for q in rng.uniform(-2.5, 2.5, (300, 3)):
        oracle = inside_an_obstacle(scene, q, rng)
        free = collider.is_free(q)
        hits += oracle
        refused += not free
        assert not (oracle and free), q  # no false accept
    assert hits > 30 and refused >= hits  # the test met collisions, and refused them all


def test_a_certified_motion_has_no_instant_in_an_obstacle():
    scene = cage(padding=0.01)
    collider = Collider(scene)
    rng = np.random.default_rng(4)
    certified = 0
    for _ in range(120):
        a = rng.uniform(-2.5, 2.5, 3)
        b = a + rng.normal(0, 0.25, 3)
        if not (collider.is_free(a) and collider.segment_is_free(a, b)):
            continue
        certified += 1
        for t in np.linspace(0, 1, 25):
            assert not inside_an_obstacle(scene, a + t * (b - a), rng), (a, b, t)
    assert certified > 20  # the test checked something


def test_padding_takes_clearance_away_and_adjacent_links_are_not_checked():
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, 3)
    plain, padded = Collider(cage()), Collider(cage(padding=0.05))
    links, pairs = plain.clearances(q)
    grown_links, grown_pairs = padded.clearances(q)
    finite = np.isfinite(links)
    np.testing.assert_allclose(grown_links[finite], links[finite] - 0.05, atol=1e-9)
    np.testing.assert_allclose(grown_pairs, pairs - 0.1, atol=1e-9)
    # elbow3's shapes: the column (base_link, the root), the upper arm, the forearm; the turret
    # (no shape) between the column and the upper arm: the column faces both arms.
    assert len(pairs) == 2 and len(links) == len(plain.chain) + 1


@pytest.mark.parametrize("shape", ["box", "sphere"])
def test_the_distance_is_no_more_than_the_nearest_drawn_points(shape):
    """FCL's distance, against an upper bound the oracle can draw: points on both surfaces."""
    scene = scene3d_from_dict({
        "format": SCENE3D_FORMAT, "name": "one",
        "arm": {"urdf": "elbow3", "joints": ["base", "shoulder", "elbow"]},
        "obstacles": [{shape: {"size": [0.2, 0.2, 0.2]} if shape == "box" else
                       {"radius": 0.1}, "pose": {"xyz": [0.3, 0.3, 0.6]}}],
        "start": {"theta": [0.0, 0.0, 0.0]}, "target": {"theta": [1.0, 0.0, 0.0]}})
    collider = Collider(scene)
    links, _ = collider.clearances(np.zeros(3))
    frames = link_frames(scene.chain, np.zeros(3), scene.fixed, scene.steered)
    rng = np.random.default_rng(3)
    (capsule,) = scene.robot.collisions["forearm"]
    points = filling(capsule, rng, 4000) @ frames[2][:3, :3].T + frames[2][:3, 3]
    centre = scene.obstacles[0].frame[:3, 3]
    if shape == "box":
        nearest = np.clip(points, centre - 0.1, centre + 0.1)
    else:
        away = points - centre
        nearest = centre + 0.1 * away / np.linalg.norm(away, axis=1)[:, None]
    assert links[2] <= np.linalg.norm(points - nearest, axis=1).min() + 1e-9


BRANCHED = ('<robot name="branched"><link name="base"/>'
            '<link name="upper"><collision><origin xyz="0.25 0 0" rpy="0 1.5708 0"/><geometry>'
            '<capsule radius="0.03" length="0.5"/></geometry></collision></link>'
            '<link name="fore"><collision><origin xyz="0.2 0 0" rpy="0 1.5708 0"/><geometry>'
            '<capsule radius="0.03" length="0.4"/></geometry></collision></link>'
            '<link name="tool"/>'
            '<link name="camera"><collision><geometry><sphere radius="0.05"/></geometry>'
            '</collision></link>'
            '<link name="finger"><collision><geometry><box size="0.1 0.02 0.02"/></geometry>'
            '</collision></link>'
            '<joint name="pan" type="continuous"><parent link="base"/><child link="upper"/>'
            '<origin xyz="0 0 0.2"/><axis xyz="0 0 1"/></joint>'
            '<joint name="bend" type="continuous"><parent link="upper"/><child link="fore"/>'
            '<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/></joint>'
            '<joint name="tip" type="fixed"><parent link="fore"/><child link="tool"/>'
            '<origin xyz="0.4 0 0"/></joint>'
            '<joint name="mount" type="fixed"><parent link="upper"/><child link="camera"/>'
            '<origin xyz="0.25 0 0.3"/></joint>'
            '<joint name="slide" type="prismatic"><parent link="fore"/><child link="finger"/>'
            '<origin xyz="0.45 0 0"/><axis xyz="1 0 0"/>'
            '<limit lower="0" upper="0.04" effort="1" velocity="1"/></joint></robot>')


def test_links_off_the_chain_move_with_the_link_they_hang_from(tmp_path):
    """A camera above the upper arm and a finger past the tool are checked too (held at 0)."""
    (tmp_path / "arm.urdf").write_text(BRANCHED)
    where = {"camera": [0.25, 0.0, 0.5], "finger": [0.95, 0.0, 0.2]}  # at q = 0, by hand
    for link, xyz in where.items():
        scene = scene3d_from_dict({
            "format": SCENE3D_FORMAT, "name": link,
            "arm": {"urdf": "arm.urdf", "joints": ["pan", "bend"], "tool": "tool"},
            "obstacles": [{"sphere": {"radius": 0.02}, "pose": {"xyz": xyz}}],
            "start": {"theta": [1.0, 0.0]}, "target": {"theta": [1.0, 0.5]}}, "s", tmp_path)
        collider = Collider(scene)
        assert not collider.is_free(np.zeros(2)), link  # only the branch's shape is there
        assert collider.is_free(np.array([1.0, 0.0]))  # turned away with the arm
        # The branch turns with its link: at pan = 1 its shape is where the turn puts it.
        turned = np.array([[np.cos(1.0), -np.sin(1.0), 0], [np.sin(1.0), np.cos(1.0), 0],
                           [0, 0, 1]]) @ np.array(xyz)
        moved = scene3d_from_dict({**scene.document, "obstacles": [
            {"sphere": {"radius": 0.02}, "pose": {"xyz": turned.tolist()}}]}, "s", tmp_path)
        assert not Collider(moved).is_free(np.array([1.0, 0.0])), link


def test_a_prismatic_joint_on_the_arms_chain_is_refused_in_one_line(tmp_path):
    from cspace_assist.core.errors import SceneError

    (tmp_path / "arm.urdf").write_text(BRANCHED)
    with pytest.raises(SceneError) as caught:
        scene3d_from_dict({
            "format": SCENE3D_FORMAT, "name": "finger tool",
            "arm": {"urdf": "arm.urdf", "joints": ["pan", "bend"], "tool": "finger"},
            "start": {"theta": [0.0, 0.0]}, "target": {"theta": [1.0, 0.5]}}, "s", tmp_path)
    assert caught.value.lines() == [
        f"s: arm.urdf: {tmp_path / 'arm.urdf'}: joint 'slide': prismatic joints are not taken "
        "on the arm's chain (revolute, continuous and fixed are; one off it, a gripper's "
        "finger, is held at 0)"]


def test_links_joined_by_fixed_joints_are_one_body_never_checked_against_itself(tmp_path):
    """A hand two fixed joints past the forearm overlaps it: one rigid body, no collision."""
    hand = BRANCHED.replace(
        '<link name="tool"/>',
        '<link name="tool"/><link name="mid"/><link name="hand"><collision><origin '
        'xyz="-0.05 0 0"/><geometry><box size="0.1 0.08 0.08"/></geometry></collision></link>'
    ).replace(
        '<joint name="tip" type="fixed">',
        '<joint name="flange" type="fixed"><parent link="fore"/><child link="mid"/>'
        '<origin xyz="0.2 0 0"/></joint><joint name="wrist" type="fixed"><parent link="mid"/>'
        '<child link="hand"/><origin xyz="0.2 0 0"/></joint><joint name="tip" type="fixed">')
    (tmp_path / "arm.urdf").write_text(hand)
    scene = scene3d_from_dict({
        "format": SCENE3D_FORMAT, "name": "hand",
        "arm": {"urdf": "arm.urdf", "joints": ["pan", "bend"], "tool": "hand"},
        "start": {"theta": [0.0, 0.0]}, "target": {"theta": [1.0, 0.5]}}, "s", tmp_path)
    collider = Collider(scene)
    assert collider.is_free(np.array([0.0, 0.5]))  # the hand's box in the forearm's capsule
    # The hand is still checked against the world: a ball on its box, clear of the forearm.
    touched = scene3d_from_dict({**scene.document, "obstacles": [
        {"sphere": {"radius": 0.003}, "pose": {"xyz": [0.85, 0.0, 0.236]}}]}, "s", tmp_path)
    assert not Collider(touched).is_free(np.zeros(2))
    assert Collider(touched).is_free(np.array([1.0, 0.0]))
