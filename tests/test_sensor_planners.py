"""The sensor-based planners under incomplete information: Bug1, Bug2 and replanning."""

import numpy as np
import pytest

from cspace_assist import load_scene
from cspace_assist.core.collision import are_free
from cspace_assist.core.cspace_map import cell_centres
from cspace_assist.core.scene import Information, is_reached
from cspace_assist.core.sensing import sensing_samples
from cspace_assist.core.torus import path_length, torus_distance
from planners import PLANNERS, plan

from common import oracle_free

MODELS = [Information("tactile"), Information("proximity", 0.15)]
SENSOR_BASED = ("bug2", "replan")


def assert_known_map_holds(scene, known, samples=400, blocked_known=True):
    """Known-free cell centres are free and known-blocked ones collide (shapely decides).

    ``blocked_known``: some cell must be known blocked (else there may be none).
    """
    rng = np.random.default_rng(0)
    centres = cell_centres(known.resolution)
    for value, free in ((0, True), (1, False)):
        cells = np.argwhere(known.state == value)
        if value == 1 and not blocked_known and not len(cells):
            continue
        assert len(cells), value
        picked = cells[rng.choice(len(cells), min(samples, len(cells)), replace=False)]
        assert (are_free(scene, centres[picked]) == free).all(), value


@pytest.mark.parametrize("information", MODELS, ids=lambda i: i.label)
@pytest.mark.parametrize("name", ["paper-fig3", "narrow-passage", "cluttered"])
@pytest.mark.parametrize("planner", SENSOR_BASED)
def test_sensor_based_planners_reach_the_target_with_certified_paths(planner, name, information):
    scene = load_scene(name).replace(information=information)
    result = plan(scene, planner, time_limit=10.0)
    assert result.status == "solved" and result.valid, result.details
    assert is_reached(scene, result.path[-1])
    np.testing.assert_allclose(result.path[0], scene.start.config)
    dense = sensing_samples(result.path, 0.01)
    assert all(oracle_free(scene, q) for q in dense[:: max(1, len(dense) // 300)])
    known = result.known
    assert 0 < result.details["known_fraction"] == known.known_fraction < 1
    assert known.information == information
    # A way longer than the straight one was turned by something known blocked.
    straight = path_length(result.path) <= torus_distance(result.path[0], result.path[-1]) + 1e-9
    assert_known_map_holds(scene, known, blocked_known=not straight)


@pytest.mark.parametrize("information", MODELS, ids=lambda i: i.label)
@pytest.mark.parametrize("planner", ("bug1", *SENSOR_BASED))
def test_no_path_is_reported_where_the_sensed_map_proves_it(planner, information):
    scene = load_scene("no-path").replace(information=information)
    result = plan(scene, planner, time_limit=10.0)
    assert result.status == "no_path" and len(result.path) == 0, result.details
    assert result.details["known_fraction"] > 0


def test_with_complete_information_the_known_map_is_the_map_and_replan_is_near_optimal():
    scene = load_scene("narrow-passage")
    replanned = plan(scene, "replan")
    optimum = plan(scene, "optimal")
    assert replanned.known.known_fraction == 1.0
    assert replanned.succeeded and replanned.details["rounds"] >= 1
    bound = optimum.details["lower_bound"]
    assert bound <= replanned.path_length <= 1.1 * optimum.path_length


def test_more_sensing_knows_more():
    scene = load_scene("paper-fig3")
    fractions = [plan(scene.replace(information=Information("proximity", r)), "bug2")
                 .details["known_fraction"] for r in (0.05, 0.3)]
    assert fractions[0] < fractions[1]


@pytest.mark.parametrize("information", MODELS, ids=lambda i: i.label)
@pytest.mark.parametrize("resolution", [24, 32, 40])
def test_replan_plans_for_three_links(information, resolution):
    """Coarse maps: obstacles inside the arm's own cell; every contact must teach something."""
    scene = load_scene("three-link-demo").replace(information=information)
    result = plan(scene, "replan", resolution=resolution, time_limit=10.0)
    assert result.succeeded and is_reached(scene, result.path[-1]), result.details
    assert result.known.state.shape == (resolution,) * 3


def test_the_registry_lists_them_as_sensor_based():
    assert {p.name for p in PLANNERS.values() if p.family == "sensor-based"} >= {
        "bug1", "bug2", "replan"}
    assert PLANNERS["bug2"].dofs == (2,) and 3 in PLANNERS["replan"].dofs
