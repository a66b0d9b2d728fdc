"""The built-in scenes have the properties their names promise, at several resolutions."""

import numpy as np
import pytest

from cspace_assist import compute_cspace, is_free, load_scene, segment_is_free
from cspace_assist.core.cspace_map import label_on_torus
from cspace_assist.core.torus import straight_displacements

RESOLUTIONS = (256, 512, 1024)


def straight_lines_free(scene):
    a, b = scene.start.config, scene.target.config
    return [segment_is_free(scene, a, a + d) for d in straight_displacements(a, b)]


@pytest.mark.parametrize("name", ["paper-fig3", "open", "narrow-passage", "no-path", "cluttered"])
def test_start_and_target_are_free(name):
    scene = load_scene(name)
    assert is_free(scene, scene.start.config) and is_free(scene, scene.target.config)


def test_paper_fig3_four_obstacles_one_virtual_obstacle():
    scene = load_scene("paper-fig3")
    assert len(scene.obstacles) == 4
    assert scene.target.theta == (0.0, 0.0)
    for n in RESOLUTIONS:
        cmap = compute_cspace(scene, n)
        assert cmap.virtual_obstacle_count == 1, n
        assert cmap.path_exists, n
    assert not any(straight_lines_free(scene))


def test_open_scene_is_nearly_empty_and_straight():
    scene = load_scene("open")
    assert len(scene.obstacles) == 1
    assert compute_cspace(scene, 256).occupied.mean() < 0.1
    assert straight_lines_free(scene)[0]


def test_narrow_passage_is_the_only_way():
    scene = load_scene("narrow-passage")
    for n in RESOLUTIONS:
        assert compute_cspace(scene, n).path_exists, n
    cmap = compute_cspace(scene, 512)
    width = cmap.free_distance()
    wide = label_on_torus(width >= 5)
    start, target = cmap.cell_of(scene.start.config), cmap.cell_of(scene.target.config)
    assert wide[start] and wide[target]
    assert wide[start] != wide[target]  # cells 5 or more from obstacles do not join them
    assert not any(straight_lines_free(scene))


def test_no_path_scene_is_cut_in_two():
    scene = load_scene("no-path")
    for n in RESOLUTIONS:
        cmap = compute_cspace(scene, n)
        assert not cmap.path_exists, n
        assert cmap.free_component_count == 2, n


def test_cluttered_scene_has_twenty_polygons_and_a_way_through():
    scene = load_scene("cluttered")
    assert len(scene.obstacles) == 20
    for n in RESOLUTIONS:
        assert compute_cspace(scene, n).path_exists, n
    assert not any(straight_lines_free(scene))


def test_free_distance_on_a_tiny_map():
    cmap = compute_cspace(load_scene("paper-fig3"), 64)
    dist = cmap.free_distance()
    assert np.all(dist[cmap.occupied] == 0)
    i, j = np.unravel_index(np.argmax(dist), dist.shape)
    occ = np.argwhere(cmap.occupied)
    di = np.minimum(np.abs(occ[:, 0] - i), 64 - np.abs(occ[:, 0] - i))
    dj = np.minimum(np.abs(occ[:, 1] - j), 64 - np.abs(occ[:, 1] - j))
    assert dist[i, j] == pytest.approx(np.hypot(di, dj).min())
