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
    if name == "no-path":
        assert bound == np.inf and result.status == "no_path"
        return
    assert result.succeeded and 0 < bound <= result.path_length <= 1.02 * bound
    for planner in ("bug1", "bug2", "replan", "rrtconnect", "prm"):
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
