"""The compiled boundary walk takes the same moves as the Python walk with the same sensor.

For Bug1, and for Bug2 (its leave rule and its walks in the mirror).
"""

import numpy as np
import pytest

from cspace_assist import Arm, load_scene
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.torus import TWO_PI
from planners import bug_walk
from planners.bug import bug1_path, bug2_path
from planners.bug_sensors import SceneSensor

SCENES = [load_scene(name) for name in ("paper-fig3", "narrow-passage", "no-path", "cluttered")]
SCENES += [random_scene(seed, 6) for seed in range(4)]
SCENES += [random_scene(seed, 6, arm=Arm(1.0, 0.8, 0.04)) for seed in range(4, 6)]


class PythonWalk:
    """The scene's sensor, seen through a plain `Sensor`: Bug then walks in Python."""

    def __init__(self, sensor: SceneSensor):
        self._sensor = sensor

    @property
    def queries(self) -> int:
        return self._sensor.queries

    def first_free(self, p, candidates):
        return self._sensor.first_free(p, candidates)

    def first_blocked(self, points):
        return self._sensor.first_blocked(points)


def both_walks(scene, bug=bug1_path, **limits):
    """Run a Bug with the compiled walk and with the Python walk; return both outcomes."""
    outcomes = []
    for wrap in (lambda s: s, PythonWalk):
        sensor = SceneSensor(scene)
        outcome = bug(wrap(sensor), scene.start.config, scene.target.config,
                      step=TWO_PI / 256, **limits)
        outcomes.append((outcome, sensor))
    return outcomes


def assert_same(compiled, python):
    (a, sensor_a), (b, sensor_b) = compiled, python
    assert a.status == b.status, (a.message, b.message)
    np.testing.assert_array_equal(a.path, b.path)
    assert [bd.winding for bd in a.boundaries] == [bd.winding for bd in b.boundaries]
    assert sensor_a.contacts == sensor_b.contacts
    assert 0 < sensor_a.queries


@pytest.mark.parametrize("bug", [bug1_path, bug2_path], ids=["bug1", "bug2"])
@pytest.mark.parametrize("scene", SCENES, ids=lambda s: s.name)
def test_the_compiled_walk_takes_the_python_walks_moves(scene, bug):
    compiled, python = both_walks(scene, bug)
    assert_same(compiled, python)


def test_a_walk_resumed_in_many_chunks_is_the_same_walk(monkeypatch):
    scene = load_scene("paper-fig3")
    whole = both_walks(scene)[0]
    monkeypatch.setattr(bug_walk, "CHUNK_STEPS", 7)
    chunked = both_walks(scene)[0]
    assert_same(chunked, whole)


def test_the_scenes_make_the_compiled_walk_leave_close_and_mirror(monkeypatch):
    """What the comparison above is for: walks that close, leave, and run in the mirror."""
    seen = []
    follow = SceneSensor.follow_boundary

    def recorded(self, hit, first_move, step, budget, line=None, flip=1.0):
        walked = follow(self, hit, first_move, step, budget, line, flip)
        seen.append((line is not None, flip, walked[2]))
        return walked

    monkeypatch.setattr(SceneSensor, "follow_boundary", recorded)
    for scene in SCENES:
        for bug in (bug1_path, bug2_path):
            bug(SceneSensor(scene), scene.start.config, scene.target.config, step=TWO_PI / 256)
    assert (False, 1.0, None) in seen  # Bug1 round a boundary
    assert (True, 1.0, "left") in seen  # Bug2 leaves on its M-line
    assert any(line and flip == -1.0 for line, flip, _ in seen)  # and walks in the mirror


def test_the_step_budget_ends_both_walks_at_the_same_step():
    compiled, python = both_walks(load_scene("paper-fig3"), max_steps=500)
    assert compiled[0].status == "failed"
    assert_same(compiled, python)
