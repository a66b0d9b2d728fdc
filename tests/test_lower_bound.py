"""The reference as a bracket: a certified lower bound below every certified path, within 2%.

The oracle for the bound is every certified path any planner finds (none may be shorter); for
the cells it rests on, shapely at sampled configurations of each cell called blocked.
"""

import numpy as np
import pytest

from cspace_assist import load_scene
from cspace_assist.apps.bench_suite import load_suite
from cspace_assist.core.collision import are_free
from cspace_assist.core.cspace_map import blocked_cells, cell_centres, compute_cspace
from planners import PLANNERS, plan
from planners.grid_optimum import lower_bound

BUILTIN = ["paper-fig3", "open", "narrow-passage", "cluttered"]
SUITE = {t.label: t.scene for t in load_suite("default")[0]}


@pytest.mark.parametrize("name", ["paper-fig3", "cluttered", "three-link-demo"])
def test_every_configuration_of_a_blocked_cell_collides(name):
    scene = load_scene(name)
    n = 128 if scene.arm.dof == 2 else 64
    blocked = blocked_cells(scene, n)
    assert blocked.sum() > 0 and (blocked <= compute_cspace(scene, n).occupied).all()
    cells = np.argwhere(blocked)
    cells = cells[np.random.default_rng(0).choice(len(cells), min(800, len(cells)),
                                                  replace=False)]
    h = 2 * np.pi / n
    grid = np.linspace(-0.5, 0.5, 4)
    offsets = np.stack(np.meshgrid(*[grid] * scene.arm.dof, indexing="ij"), -1)
    offsets = offsets.reshape(-1, scene.arm.dof) * h  # the cell's corners and inside
    qs = (cell_centres(n)[cells][:, None, :] + offsets[None]).reshape(-1, scene.arm.dof)
    assert not are_free(scene, qs).any()


@pytest.mark.parametrize("name", [*BUILTIN, *sorted(SUITE)])
def test_no_certified_path_is_shorter_than_the_bound_and_the_bracket_is_tight(name):
    scene = load_scene(name) if name in BUILTIN else SUITE[name]
    result = plan(scene, "optimal")
    bound = result.details["lower_bound"]
    if name.endswith("no-path"):
        assert bound == np.inf and result.status == "no_path"
        return
    # Tight for two links; for three, half a cell's motion erodes the thin obstacles away.
    tight = 1.02 if scene.arm.dof == 2 else 4.0
    assert result.succeeded and 0 < bound <= result.path_length <= tight * bound
    for planner in ("bug1", "bug2", "replan", "rrtconnect", "prm"):
        if not PLANNERS[planner].takes(scene.arm.dof):
            continue
        for seed in (0, 1) if PLANNERS[planner].family == "sampling" else (0,):
            other = plan(scene, planner, **PLANNERS[planner].pick(seed=seed, time_limit=0.5))
            if other.succeeded:
                assert other.path_length >= bound - 1e-9, (planner, seed)


def test_no_path_is_proved_by_the_bound():
    assert lower_bound(load_scene("no-path"), 256) == np.inf


def test_the_bound_takes_either_elbow_and_three_links():
    three = load_scene("three-link-demo")
    result = plan(three, "optimal")
    assert 0 < result.details["lower_bound"] <= result.path_length
    fig3 = load_scene("paper-fig3")
    assert lower_bound(fig3, 256) <= plan(fig3, "optimal", resolution=256).path_length


@pytest.mark.parametrize("shape", [(9, 7), (6, 5, 4)])
def test_the_corner_search_finds_the_distances_of_a_plain_breadth_first_search(shape):
    """The compiled search over the corners against scipy's, on a graph built here cell by
    cell from random free cells (each edge walked when a cell beside it is free)."""
    import itertools

    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import shortest_path

    from planners.grid_optimum import corner_edges
    from planners.grid_search import edge_distances

    rng = np.random.default_rng(len(shape))
    possible = rng.random(shape) < 0.35
    size, dims = possible.size, len(shape)
    rows, cols = [], []
    for corner in itertools.product(*map(range, shape)):
        for axis in range(dims):
            others = [b for b in range(dims) if b != axis]
            beside = [tuple((corner[b] - (b in others and shift[others.index(b)])) % shape[b]
                            for b in range(dims))
                      for shift in itertools.product((0, 1), repeat=len(others))]
            if any(possible[cell] for cell in beside):
                after = list(corner)
                after[axis] = (after[axis] + 1) % shape[axis]
                rows.append(np.ravel_multi_index(corner, shape))
                cols.append(np.ravel_multi_index(tuple(after), shape))
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(size, size)).tocsr()
    # A cell's corners (as the bound asks), scattered corners, and more sources than one
    # search takes at once (16) with a sink among them.
    cell = np.ravel_multi_index(tuple((np.array(list(itertools.product((0, 1), repeat=dims)))
                                       + 2).T % np.array(shape)[:, None]), shape)
    for sources in (cell, rng.choice(size, 4, replace=False), rng.choice(size, 21,
                                                                         replace=False)):
        sinks = np.concatenate([rng.choice(size, 5, replace=False), sources[:1]])
        oracle = shortest_path(graph, directed=False, unweighted=True, indices=sources)[:, sinks]
        found = edge_distances(corner_edges(possible), sources, sinks).astype(float)
        found[found < 0] = np.inf
        np.testing.assert_array_equal(found, oracle)
