"""Every planner honours its time limit and takes a seed; the optimum's memory estimate holds."""

import time
import tracemalloc

import numpy as np
import pytest
from typer.testing import CliRunner

import cspace_assist.core.cspace_map as cspace_map
from cspace_assist import load_scene
from cspace_assist.apps.cli import app
from cspace_assist.core.errors import InputError
from planners import PLANNERS, plan
from planners.grid_optimum import memory_estimate, optimal


@pytest.mark.parametrize(("name", "planner", "n"), [
    ("paper-fig3", "optimal", 256), ("paper-fig3", "optimal", 512),
    ("paper-fig3", "optimal", 768), ("cluttered", "optimal-euclidean", 256),
    ("three-link-demo", "optimal", 40), ("four-link-demo", "optimal", 24),
    ("four-link-demo", "optimal-euclidean", 12),
])
def test_the_memory_estimate_covers_the_measured_peak(name, planner, n):
    scene = load_scene(name)
    plan(scene, planner, resolution=16)  # compiled and imported outside the measure
    tracemalloc.start()
    try:
        result = optimal(scene.replace(name=f"{name}-{n}"), resolution=n,
                         metric="l1" if planner == "optimal" else "euclidean")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert "lower_bound" in result.details  # the peak includes the lower bound
    estimate = memory_estimate(scene.arm.dof, n, result.details["metric"])
    assert peak <= estimate <= 1.6 * peak, (peak, estimate)


def test_a_computation_beyond_the_memory_available_is_refused_with_its_estimate(monkeypatch):
    monkeypatch.setattr(cspace_map, "_available_memory", lambda: 120 * 2**20)
    with pytest.raises(InputError, match=r"resolution 1024: optimal needs about 80 MiB and "
                                         r"120 MiB of memory is available"):
        plan(load_scene("paper-fig3"), "optimal", resolution=1024)


def test_the_optimum_stops_at_its_time_limit_and_its_time_includes_the_lower_bound():
    scene = load_scene("cluttered").replace(name="limits")
    began = time.perf_counter()
    result = plan(scene, "optimal", resolution=2048, time_limit=0.05)
    assert time.perf_counter() - began < 2.0
    assert result.status == "timeout" and "lower bound" in result.details["stopped"]
    full = plan(scene, "optimal", resolution=256)
    assert full.status == "solved"
    assert full.planning_time >= full.details["lower_bound_s"] > 0


def test_the_euclidean_optimum_in_three_dimensions_stops_before_a_long_dijkstra():
    began = time.perf_counter()
    result = plan(load_scene("three-link-demo"), "optimal-euclidean", resolution=192,
                  time_limit=0.5)
    assert time.perf_counter() - began < 10.0  # the map only; the search would take minutes
    assert result.status == "timeout" and "stopped" in result.details


def test_every_planner_takes_the_same_seed_and_time_limit():
    scene = load_scene("open")
    for name, record in PLANNERS.items():
        first = plan(scene, name, seed=7, time_limit=0.5)
        assert first.status == "solved" and first.valid, name
        assert first.seed == 7
        if not record.seeded:  # deterministic: the seed does not change the path
            again = plan(scene, name, seed=8, time_limit=0.5)
            assert np.array_equal(again.path, first.path), name


def test_the_planner_list_says_which_seeds_have_no_effect():
    result = CliRunner().invoke(app, ["plan", "open", "--planner", "list"])
    assert result.exit_code == 0
    deterministic = [name for name, record in PLANNERS.items() if not record.seeded]
    assert len(deterministic) == 7
    assert result.stdout.count("deterministic)") == len(deterministic)


def test_a_script_looping_over_the_planners_with_one_set_of_options_runs(tmp_path):
    for name in PLANNERS:
        result = CliRunner().invoke(app, ["plan", "open", "--planner", name, "--seed", "3",
                                          "--time-limit", "0.5", "--out",
                                          str(tmp_path / f"{name}.json")])
        assert result.exit_code == 0, (name, result.output)
