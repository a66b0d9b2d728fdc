"""The compiled 3-D distance kernels against FCL (the oracle) and the URDF's own kinematics.

The UR5's capsules among random boxes (turned every way), spheres and capsules: each link's
clearance and each checked pair's distance, from the kernels, equal FCL's distances between
the same shapes placed by `urdf.link_frames` (an independent forward kinematics), within
FCL's own accuracy (its GJK overestimates by up to 0.4 mm) and never above them; the segment
kernels against dense points, to the points' spacing.
"""

import fcl
import numpy as np
import pytest

from cspace_assist.core.collision3d import FCL_MARGIN, Collider
from cspace_assist.core.kernels3d import segment_box_distance, segment_segment_distance
from cspace_assist.core.scene3d import SCENE3D_FORMAT, scene3d_from_dict
from cspace_assist.core.urdf import link_frames

UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]


def _random_scene(rng, padding=0.0):
    obstacles = []
    for _ in range(8):
        pose = {"xyz": rng.uniform(-0.7, 0.7, 3).tolist(), "rpy": rng.uniform(-3, 3, 3).tolist()}
        kind = rng.choice(["box", "box", "sphere", "capsule"])
        size = ({"size": rng.uniform(0.05, 0.4, 3).tolist()} if kind == "box" else
                {"radius": float(rng.uniform(0.02, 0.15))} if kind == "sphere" else
                {"radius": float(rng.uniform(0.02, 0.1)), "length": float(rng.uniform(0.1, 0.5))})
        obstacles.append({kind: size, "pose": pose})
    return scene3d_from_dict({
        "format": SCENE3D_FORMAT, "name": "random",
        "arm": {"urdf": "ur5", "joints": UR5_JOINTS, "padding": padding},
        "obstacles": obstacles, "start": {"theta": [0.0] * 6}, "target": {"theta": [0.0] * 6}})


def _fcl_object(shape, frame):
    geometry = {"box": lambda s: fcl.Box(*s), "sphere": lambda s: fcl.Sphere(s[0]),
                "capsule": lambda s: fcl.Capsule(s[0], s[1])}[shape.kind](shape.size)
    return fcl.CollisionObject(geometry, fcl.Transform(frame[:3, :3], frame[:3, 3]))


def _fcl_distance(a, b):
    return max(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()), 0.0)


@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_the_kernels_clearances_are_fcls_distances(padding):
    rng = np.random.default_rng(7)
    scene = _random_scene(rng, padding)
    collider = Collider(scene)
    owners = [joint.child for joint in scene.chain] + [scene.robot.root]
    obstacles = [_fcl_object(o, o.frame) for o in scene.obstacles]
    q = rng.uniform(-np.pi, np.pi, (60, 6))
    links, pairs = collider.clearances_many(q)
    assert pairs.shape[1] > 0 and np.isfinite(links[:, :-2]).all()
    compared = 0
    for m in range(len(q)):
        frames = np.concatenate([link_frames(scene.chain, q[m], scene.fixed, scene.steered),
                                 np.eye(4)[None]])
        placed = {k: [_fcl_object(s, frames[k] @ s.frame)
                      for s in scene.robot.collisions.get(link, ())]
                  for k, link in enumerate(owners)}
        for k, shapes in placed.items():
            if shapes:
                expected = min(_fcl_distance(s, o) for s in shapes for o in obstacles)
                if expected > 1e-6:  # in contact FCL gives no distance, the kernel at most 0
                    assert expected - FCL_MARGIN <= links[m, k] + padding <= expected + 1e-9
                else:
                    assert links[m, k] <= 1e-6 - padding
                compared += 1
        flat = [s for k in sorted(placed) for s in placed[k]]
        for p, (a, b) in enumerate(collider._pairs):
            expected = _fcl_distance(flat[a], flat[b])
            if expected > 1e-6:
                assert expected - FCL_MARGIN <= pairs[m, p] + 2 * padding <= expected + 1e-9
    assert compared == 60 * 7  # the six moving links and the base


@pytest.mark.parametrize("padding", [0.0, 0.003])  # the UR5's capsules: 7 mm apart at least
def test_the_maps_contact_test_is_the_distances_sign_and_fcls_contact(padding):
    """`free_many`'s compiled contact test (early exit, ball culling) against the exact
    distances of the same kernels and, without padding, FCL's contact test."""
    rng = np.random.default_rng(11)
    scene = _random_scene(rng, padding)
    collider = Collider(scene)
    q = rng.uniform(-np.pi, np.pi, (400, 6))
    free = collider.free_many(q)
    links, pairs = collider.clearances_many(q)
    np.testing.assert_array_equal(free, (links > 0).all(axis=1) & (pairs > 0).all(axis=1))
    assert 0.1 < free.mean() < 0.9  # both answers, many times
    if padding == 0.0:
        owners = [joint.child for joint in scene.chain] + [scene.robot.root]
        obstacles = [_fcl_object(o, o.frame) for o in scene.obstacles]
        request = fcl.CollisionRequest()
        for m in range(60):
            frames = np.concatenate([link_frames(scene.chain, q[m], scene.fixed,
                                                 scene.steered), np.eye(4)[None]])
            flat = [_fcl_object(s, frames[k] @ s.frame) for k, link in enumerate(owners)
                    for s in scene.robot.collisions.get(link, ())]
            touches = any(fcl.collide(s, o, request, fcl.CollisionResult())
                          for s in flat for o in obstacles) or any(
                fcl.collide(flat[a], flat[b], request, fcl.CollisionResult())
                for a, b in collider._pairs)
            assert free[m] == (not touches), m


def test_one_configuration_is_the_batchs():
    rng = np.random.default_rng(8)
    collider = Collider(_random_scene(rng))
    q = rng.uniform(-np.pi, np.pi, (20, 6))
    links, pairs = collider.clearances_many(q)
    for m in range(len(q)):
        one = collider.clearances(q[m])
        np.testing.assert_array_equal(one[0], links[m])
        np.testing.assert_array_equal(one[1], pairs[m])
    assert collider.free_many(q).tolist() == [collider.is_free(x) for x in q]


def test_the_segment_kernels_agree_with_dense_points():
    """Brute force: the nearest of 1,001 points along a segment (to a box by clipping, to a
    segment by the same points against 101 of its own)."""
    rng = np.random.default_rng(9)
    t = np.linspace(0.0, 1.0, 1001)[:, None]
    for _ in range(150):
        half, p, d = rng.uniform(0.05, 0.5, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        points = p + t * d
        brute = np.linalg.norm(points - np.clip(points, -half, half), axis=1).min()
        exact = segment_box_distance(p, d, half, np.empty(8))
        assert exact <= brute + 1e-12 and brute - exact <= np.linalg.norm(d) / 1000
        p2, q2 = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        other = p2 + t * (q2 - p2)
        brute = np.linalg.norm(points[:, None] - other[None, ::10], axis=2).min()
        exact = segment_segment_distance(p, p + d, p2, q2)
        assert exact <= brute + 1e-12
        assert brute - exact <= (np.linalg.norm(d) + 10 * np.linalg.norm(q2 - p2)) / 1000


def test_the_compiled_certified_check_is_the_rules_and_accepts_no_colliding_motion():
    """UR5 motions of 0.3 rad from free configurations among random shapes: the compiled
    check decides as the same rule run step by step with the measured clearances does, and
    no instant of an accepted motion (400 a motion) touches anything."""
    rng = np.random.default_rng(11)
    scene = _random_scene(rng)  # (the UR5's capsules keep some pairs 7 mm apart: no padding)
    collider = Collider(scene)
    assert collider.compiled_only

    class Measured(Collider):
        compiled_only = False  # the rule in Python, over `clearances`

    measured = Measured(scene)
    starts = rng.uniform(-np.pi, np.pi, (600, 6))
    starts = starts[collider.free_many(starts)][:150]
    steps = rng.standard_normal(starts.shape)
    steps *= 0.3 / np.linalg.norm(steps, axis=1)[:, None]
    accepted = 0
    for a, d in zip(starts, steps, strict=True):
        verdict = collider.segment_is_free(a, a + d)
        assert verdict == measured.segment_is_free(a, a + d)
        if verdict:
            accepted += 1
            instants = a + np.linspace(0.0, 1.0, 400)[:, None] * d
            assert collider.free_many(instants).all()
    assert 30 < accepted < 150  # some accepted, some refused
