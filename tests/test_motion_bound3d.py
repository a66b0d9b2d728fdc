"""The bound on how far a spatial arm's links move, against dense sampling of the motion."""

import numpy as np
import pytest

from cspace_assist.core.motion_bound3d import link_motion_bound, reach_table, shape_extent
from cspace_assist.core.urdf import BUNDLED_ARMS, UrdfShape, link_frames, read_urdf


def surface_points(shape, rng, count=60):
    """Points on a shape, in its link's frame (the oracle's: drawn, not reasoned)."""
    if shape.kind == "box":  # on its faces, its corners among them
        local = rng.choice([-0.5, 0.5], (count, 3)) * shape.size
        face = rng.integers(3, size=count)
        local[np.arange(count), face] *= rng.uniform(-1.0, 1.0, count)
    elif shape.kind == "mesh":
        local = shape.hull
    else:
        radius = shape.size[0]
        half = 0.0 if shape.kind == "sphere" else shape.size[1] / 2
        along = np.column_stack([np.zeros(count), np.zeros(count),
                                 rng.uniform(-half, half, count)])
        away = rng.normal(size=(count, 3))
        if shape.kind == "cylinder":
            away[:, 2] = 0.0
        local = along + radius * away / np.linalg.norm(away, axis=1)[:, None]
    return local @ shape.frame[:3, :3].T + shape.frame[:3, 3]


@pytest.mark.parametrize("arm", ["elbow3", "ur5"])
def test_no_point_of_a_link_moves_farther_than_its_bound(arm):
    robot = read_urdf(BUNDLED_ARMS[arm])
    chain = robot.chain()
    reach = reach_table(chain, robot.collisions, padding=0.01)
    moving = [j for j in chain if j.moves]
    rng = np.random.default_rng(9)
    points = {k: np.vstack([surface_points(s, rng) for s in robot.collisions.get(j.child, ())]
                           or [np.zeros((1, 3))])
              for k, j in enumerate(chain)}
    worst = 0.0
    for _ in range(40):
        a = rng.uniform(-np.pi, np.pi, len(moving))
        b = a + rng.normal(0, 0.3, len(moving))
        bound = link_motion_bound(reach, b - a)
        start = link_frames(chain, a)
        for t in np.linspace(0.0, 1.0, 41)[1:]:
            frames = link_frames(chain, a + t * (b - a))
            for k, local in points.items():
                here = local @ frames[k][:3, :3].T + frames[k][:3, 3]
                was = local @ start[k][:3, :3].T + start[k][:3, 3]
                moved = float(np.linalg.norm(here - was, axis=1).max())
                assert moved <= bound[k] + 1e-12, (arm, k, moved, bound[k])
                worst = max(worst, moved / bound[k]) if bound[k] > 0 else worst
    assert worst > 0.2  # the bound is not vacuous: some point moves a good part of it


def test_a_link_before_a_joint_does_not_move_with_it():
    robot = read_urdf(BUNDLED_ARMS["ur5"])
    reach = reach_table(robot.chain(), robot.collisions)
    bound = link_motion_bound(reach, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.5]))  # wrist 3
    assert (bound[:5] == 0).all() and (bound[5:] > 0).all()


def test_a_shape_s_extent_holds_its_points():
    rng = np.random.default_rng(2)
    frame = np.eye(4)
    frame[:3, 3] = [0.1, -0.2, 0.3]
    for kind, size in (("box", [0.1, 0.2, 0.3]), ("sphere", [0.05]),
                       ("cylinder", [0.05, 0.4]), ("capsule", [0.05, 0.4])):
        shape = UrdfShape(kind, frame, np.array(size))
        farthest = np.linalg.norm(surface_points(shape, rng, 2000), axis=1).max()
        assert 0.9 * shape_extent(shape) <= farthest <= shape_extent(shape) + 1e-12, kind
