"""Incomplete information: the known map's guarantees against shapely at every cell centre."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cspace_assist import load_scene
from cspace_assist.core.collision import are_free, link_clearances, segment_is_free
from cspace_assist.core.cspace_map import cell_centres, compute_cspace
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.scene import Information
from cspace_assist.core.sensing import KnownMap, sensed_at, stop_at_contact

from common import oracle_free


def centres_of(state, value):
    n = state.shape[0]
    return cell_centres(n)[np.argwhere(state == value)]


def walk(scene, rng, steps):
    """A random walk of certified moves from the start; a refused move stops at contact."""
    q = scene.start.config
    visited, touched = [q], []
    for _ in range(steps):
        goal = q + rng.uniform(-0.4, 0.4, scene.arm.dof)
        if segment_is_free(scene, q, goal):
            q = goal
            visited.append(q)
        else:
            contact = stop_at_contact(scene, q, goal)
            assert segment_is_free(scene, q, contact)
            visited.append(contact)
            touched.append(contact)
    return visited, touched


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(["tactile", "proximity:0.05",
                                                 "proximity:0.2"]))
def test_known_blocked_cells_collide_and_known_free_cells_are_free(seed, model):
    name, _, reach = model.partition(":")
    info = Information(name, float(reach) if reach else None)
    scene = random_scene(seed % 50, 10).replace(information=info)
    known = KnownMap(scene, 64)
    visited, touched = walk(scene, np.random.default_rng(seed), 60)
    for q in visited:
        known.visit(q)
    for q in touched:
        known.touch(q)
    blocked, free = centres_of(known.state, 1), centres_of(known.state, 0)
    assert len(free) > 0
    if len(blocked):
        assert not are_free(scene, blocked).any()
        assert not any(oracle_free(scene, q) for q in blocked[:50])
    assert are_free(scene, free).all()
    assert all(oracle_free(scene, q) for q in free[:50])
    assert known.sensed.is_empty or known.sensed.difference(scene.obstacle_union).area < 1e-12


def test_complete_information_knows_the_whole_map():
    scene = load_scene("paper-fig3")
    known = KnownMap(scene, 128)
    known.visit(scene.start.config)
    np.testing.assert_array_equal(known.state == 1, compute_cspace(scene, 128).occupied)


def test_proximity_senses_only_what_is_near_and_grows_with_the_range():
    scene = load_scene("cluttered")
    q = scene.start.config
    near = sensed_at(scene, q, Information("proximity", 0.05))
    far = sensed_at(scene, q, Information("proximity", 0.3))
    assert near.area <= far.area <= scene.obstacle_union.area
    assert sensed_at(scene, q, Information("tactile")).is_empty  # no contact, nothing felt
    small, large = KnownMap(scene, 64, Information("proximity", 0.05)), \
        KnownMap(scene, 64, Information("proximity", 0.3))
    small.visit(q)
    large.visit(q)
    assert 0 < small.known_fraction <= large.known_fraction < 1


@pytest.mark.parametrize("name", ["paper-fig3", "cluttered", "narrow-passage"])
def test_a_visit_senses_what_is_within_range_and_nothing_farther(name):
    """Visits farther than the range from every obstacle are passed over: they sense nothing."""
    scene = load_scene(name)
    information = Information("proximity", 0.1)
    qs = np.random.default_rng(3).uniform(0, 2 * np.pi, (600, 2))
    gap = link_clearances(scene, qs).min(axis=1)
    within = qs[(gap > 0.05) & (gap <= 0.1)][:10]
    beyond = qs[gap > 0.1][:10]
    assert len(within) and len(beyond)
    for q in within:
        known = KnownMap(scene, 64, information)
        known.visit(q)
        expected = sensed_at(scene, q, information)
        assert expected.area > 0
        assert known.sensed.symmetric_difference(expected).area < 1e-9 * expected.area
    assert all(sensed_at(scene, q, information).is_empty for q in beyond)


def test_a_touch_reveals_the_obstacle_at_the_contact():
    scene = load_scene("paper-fig3").replace(information=Information("tactile"))
    known = KnownMap(scene, 64)
    q = stop_at_contact(scene, scene.start.config, scene.start.config + [1.5, 0.0])
    known.visit(q)
    assert not (known.state == 1).any()  # nothing felt before the touch
    known.touch(q)
    assert (known.state == 1).any() and known.sensed.area > 0
    assert not are_free(scene, centres_of(known.state, 1)).any()


@pytest.mark.parametrize("resolution", [16])
def test_three_links_are_known_the_same_way(resolution):
    scene = load_scene("three-link-demo").replace(information=Information("proximity", 0.2))
    known = KnownMap(scene, resolution)
    visited, _ = walk(scene, np.random.default_rng(1), 20)
    for q in visited:
        known.visit(q)
    assert are_free(scene, centres_of(known.state, 0)).all()
    blocked = centres_of(known.state, 1)
    assert len(blocked) == 0 or not are_free(scene, blocked).any()


def test_the_session_knows_what_its_arm_sensed_and_still_refuses_collisions():
    from cspace_assist.operators.session import OperatorSession

    scene = load_scene("paper-fig3").replace(information=Information("proximity", 0.15))
    session = OperatorSession(scene, step=0.02, resolution=128)
    before = session.known.known_fraction
    assert 0 < before < 1
    for _ in range(40):
        session.request_config(session.config + [0.0, 0.3])
    assert session.known.known_fraction > before  # the fog lifts where the arm went
    moves = [session.request_config(session.config + [0.6, 0.0]) for _ in range(80)]
    assert any(not m.accepted for m in moves)  # the computer still refuses: it knows the world
    free, blocked = centres_of(session.known.state, 0), centres_of(session.known.state, 1)
    assert are_free(scene, free).all() and not are_free(scene, blocked).any()
    session.reset()
    assert session.known.known_fraction == pytest.approx(before)  # starting over forgets
    complete = OperatorSession(load_scene("paper-fig3"), resolution=128)
    np.testing.assert_array_equal(complete.known.state == 1, complete.cmap.occupied)
