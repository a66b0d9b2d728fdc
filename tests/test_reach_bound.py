"""No ratio below 1: the lower bound bounds every run that counts as reached.

A run is reached within `REACH_TOLERANCE` of the target, so it may stop short of T; the bound
the bench and the study report divide by is of every collision-free path into that region.
Oracles: a straight run stopped just inside the tolerance (the shortest there can be), and
every operator and planner on seeded random scenes.
"""

import numpy as np
import pytest

from cspace_assist import load_scene, path_is_free
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.scene import REACH_TOLERANCE, is_reached, target_configs
from cspace_assist.core.torus import path_length, short_difference
from cspace_assist.operators.simulated import cspace_operator
from cspace_assist.operators.simulated_wspace import wspace_operator
from planners import plan
from planners.grid_optimum import lower_bound


def test_a_straight_run_that_stops_short_of_the_target_is_not_below_the_bound():
    scene = load_scene("open")
    start, target = scene.start.config, target_configs(scene)[0]
    way = short_difference(start, target)
    end = start + way * (1 - 0.99 * REACH_TOLERANCE / np.abs(way).sum())
    run = np.array([start, end])
    assert is_reached(scene, end) and path_is_free(scene, run)
    assert path_length(run) < lower_bound(scene)  # the bound to T itself would give < 1
    assert path_length(run) >= lower_bound(scene, within=REACH_TOLERANCE)


@pytest.mark.parametrize("seed", range(4))
def test_every_reached_run_on_random_scenes_is_at_least_the_bound(seed):
    scene = random_scene(seed, obstacles=6)
    bound = lower_bound(scene, within=REACH_TOLERANCE)
    assert bound <= lower_bound(scene)
    runs = [cspace_operator(scene, seed, max_time=40.0).session.samples[1],
            wspace_operator(scene, seed, max_time=40.0).session.samples[1]]
    runs += [plan(scene, name, seed=seed).path for name in ("rrtconnect", "optimal", "bug1")]
    checked = 0
    for theta in runs:
        if theta is None or not len(theta) or not is_reached(scene, theta[-1]):
            continue
        assert path_is_free(scene, theta)
        assert path_length(theta) >= bound
        checked += 1
    assert checked >= 3
