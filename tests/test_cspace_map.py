from collections import deque

import numpy as np
import pytest
from shapely.geometry import box

from cspace_assist import Pose, Scene, compute_cspace, load_scene
from cspace_assist.core.collision import are_free
from cspace_assist.core.cspace_map import cell_centres, label_on_torus
from cspace_assist.core.errors import InputError
from cspace_assist.core.torus import TWO_PI

from common import ARM, SCENES, make_scene


def all_cell_centres(n):
    c = cell_centres(n)
    return np.stack(np.meshgrid(c, c, indexing="ij"), axis=-1).reshape(-1, 2)


@pytest.mark.parametrize("name", sorted(SCENES))
@pytest.mark.parametrize("n", [64, 181])
def test_map_agrees_with_shapely_at_every_cell_centre(name, n):
    scene = SCENES[name]()
    cmap = compute_cspace(scene, n)
    assert cmap.occupied.shape == (n, n) and cmap.occupied.dtype == bool
    expected = ~are_free(scene, all_cell_centres(n)).reshape(n, n)
    np.testing.assert_array_equal(cmap.occupied, expected)
    assert 0 < cmap.occupied.mean() < 1


@pytest.mark.parametrize("name", ["paper-fig3", "narrow-passage", "no-path", "cluttered", "open"])
def test_builtin_maps_agree_with_shapely(name):
    scene = load_scene(name)
    cmap = compute_cspace(scene, 256)
    np.testing.assert_array_equal(cmap.occupied,
                                  ~are_free(scene, all_cell_centres(256)).reshape(256, 256))


def test_cell_centres_and_cell_of():
    c = cell_centres(8)
    np.testing.assert_allclose(c, (np.arange(8) + 0.5) * TWO_PI / 8)
    cmap = compute_cspace(SCENES["four"](), 8)
    assert cmap.cell_of([c[3], c[5]]) == (3, 5)
    assert cmap.cell_of([c[3] - TWO_PI, c[5] + 4 * TWO_PI]) == (3, 5)


def test_empty_scene_is_all_free_and_covered_base_all_occupied():
    assert not compute_cspace(make_scene([]), 32).occupied.any()
    covered = Scene("covered", ARM, (box(-0.1, -0.1, 0.1, 0.1),), Pose((0, 0)), Pose((0, 0)))
    assert compute_cspace(covered, 32).occupied.all()


def bfs_labels(mask, connectivity):
    """Brute-force oracle: breadth-first search on the torus."""
    n, m = mask.shape
    steps = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    if connectivity == 8:
        steps += [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    labels = np.zeros(mask.shape, dtype=int)
    count = 0
    for i in range(n):
        for j in range(m):
            if mask[i, j] and not labels[i, j]:
                count += 1
                labels[i, j] = count
                queue = deque([(i, j)])
                while queue:
                    a, b = queue.popleft()
                    for da, db in steps:
                        x, y = (a + da) % n, (b + db) % m
                        if mask[x, y] and not labels[x, y]:
                            labels[x, y] = count
                            queue.append((x, y))
    return labels


@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("density", [0.3, 0.45, 0.6])
def test_torus_labels_match_a_breadth_first_search(connectivity, density):
    rng = np.random.default_rng(int(density * 100) + connectivity)
    for _ in range(5):
        mask = rng.random((24, 31)) < density
        got, expected = label_on_torus(mask, connectivity), bfs_labels(mask, connectivity)
        np.testing.assert_array_equal(got, expected)


def test_wrapped_components_merge_across_the_edges():
    mask = np.zeros((10, 10), dtype=bool)
    mask[0, 4] = mask[9, 4] = True  # glued across theta1's edge
    mask[5, 0] = mask[5, 9] = True  # glued across theta2's edge
    mask[0, 0] = mask[9, 9] = True  # diagonal through the corner: joined only with 8 neighbours
    assert label_on_torus(mask, 4).max() == 4
    assert label_on_torus(mask, 8).max() == 3
    with pytest.raises(InputError, match="connectivity"):
        label_on_torus(mask, 6)


def test_two_posts_by_the_shoulder_cut_c_space_in_two():
    posts = [box(-0.05, 0.5, 0.05, 0.6), box(-0.05, -0.6, 0.05, -0.5)]
    scene = make_scene(posts, start=(np.pi, 0.0), target=(0.0, 0.0))
    cmap = compute_cspace(scene, 128)
    assert cmap.virtual_obstacle_count == 2
    assert cmap.free_component_count == 2
    assert not cmap.path_exists
    assert cmap.connects([0.1, 1.0], [-0.3, 4.0])


def test_a_free_configuration_in_an_occupied_cell_uses_its_neighbours():
    scene = load_scene("paper-fig3")
    cmap = compute_cspace(scene, 64)
    rng = np.random.default_rng(0)
    checked = 0
    for q in rng.uniform(0, TWO_PI, (4000, 2)):
        if are_free(scene, q)[0] and cmap.occupied[cmap.cell_of(q)]:
            labels = cmap.free_components_of(q)
            i, j = cmap.cell_of(q)
            near = cmap.free_labels[np.ix_(np.arange(i - 1, i + 2) % 64,
                                           np.arange(j - 1, j + 2) % 64)]
            assert labels == set(near[near > 0].tolist())
            checked += 1
    assert checked > 0


def test_bad_resolution():
    with pytest.raises(InputError, match="resolution"):
        compute_cspace(SCENES["four"](), 2)
    with pytest.raises(InputError, match="resolution"):
        compute_cspace(SCENES["four"](), 10.5)
