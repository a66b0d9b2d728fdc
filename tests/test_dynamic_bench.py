"""The bench among moving obstacles: the dynamic suite, its methods in time and their table.

Oracles: the dense check of tests/common.py (shapely at the obstacles' positions every 1e-4 s
and the arm's every 1e-4 rad) on the simulated operators' recorded runs; the struck runs
against the session's own strike; the table and results.json against the records.
"""

import json
import math

import pytest
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.apps.bench import Settings, run_task
from cspace_assist.apps.bench_scoring import REFERENCE_IN_TIME, dynamic_comparison
from cspace_assist.apps.bench_suite import BUILTIN_SUITES, Task, load_suite
from cspace_assist.apps.cli import app
from cspace_assist.core.scene_io import write_scene
from cspace_assist.operators.simulated_moving import moving_operator

from common import collides_densely


def test_the_dynamic_suite_holds_the_moving_built_ins():
    assert "dynamic" in BUILTIN_SUITES
    tasks, problems = load_suite("dynamic")
    assert problems == []
    assert sorted(t.name for t in tasks) == ["moving-gate", "sweeper"]
    assert all(t.scene.moving for t in tasks)


@pytest.mark.parametrize(("name", "shade"), [("moving-gate", True), ("sweeper", True),
                                             ("sweeper", False)])
def test_a_simulated_run_among_moving_obstacles_is_certified_under_the_dense_oracle(name, shade):
    scene = load_scene(name)
    session = moving_operator(scene, 1, shade=shade).session
    t, theta = session.samples
    assert session.reached or session.struck is not None
    for k in range(len(t) - 1):  # what the console accepted, the oracle finds free
        assert not collides_densely(scene, theta[k], theta[k + 1], t[k], t[k + 1]), k
    if session.struck is not None:  # the recording stops before the strike
        assert t[-1] < session.struck.t
        assert collides_densely(scene, theta[-1], theta[-1], t[-1], session.struck.t + 0.05)


def test_the_shade_helps_the_simulated_operator_out_of_the_wipers_way():
    scene = load_scene("sweeper")
    shaded = [moving_operator(scene, seed, shade=True).session for seed in range(3)]
    unshaded = [moving_operator(scene, seed, shade=False).session for seed in range(3)]
    assert sum(s.reached for s in shaded) > sum(s.reached for s in unshaded)
    assert all(s.struck is not None for s in unshaded if not s.reached)


def test_a_dynamic_task_runs_its_methods_in_time_and_scores_struck_runs_as_failures():
    task = Task.of(load_scene("moving-gate"), "moving-gate")
    records, drawn = run_task(task, Settings(runs=1, simulated_runs=2))
    methods = list(dict.fromkeys(r.method for r in records))
    assert methods == [REFERENCE_IN_TIME, "replan-in-time", "rrt-in-time", "simulated-cspace",
                       "simulated-cspace-unshaded", "simulated-wspace"]
    reference = records[0]
    assert reference.success and reference.arrival_time_s > 9.0
    for r in records:
        assert r.struck is not None and r.min_clearance is not None
        if r.struck:
            assert r.status == "struck" and not r.success and r.arrival_time_s is None
        if r.success:
            assert r.valid and r.arrival_time_s >= reference.arrival_time_s - 1e-9
            assert r.ratio_to_lower_bound >= 1.0
    rows = dynamic_comparison(records)["moving-gate"]
    assert rows[REFERENCE_IN_TIME]["median_arrival_to_optimum"] == 1.0
    assert sum(row["struck"] for row in rows.values()) == sum(bool(r.struck) for r in records)
    assert drawn[REFERENCE_IN_TIME].path is not None


def test_bench_on_a_dynamic_suite_prints_the_table_in_time_and_writes_it(tmp_path):
    suite = tmp_path / "suite"
    suite.mkdir()
    write_scene(load_scene("moving-gate"), suite / "moving-gate.json")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--out", str(out),
                                      "--runs", "1", "--no-simulated"])
    assert result.exit_code == 0, result.output
    assert "Among moving obstacles (certified in space and time)" in result.stdout
    document = json.loads((out / "results.json").read_text())
    rows = document["dynamic"]["moving-gate"]
    assert set(rows) == {REFERENCE_IN_TIME, "replan-in-time", "rrt-in-time"}
    for record in document["records"]:
        assert record["struck"] is False
        assert record["success"] == (record["valid"] and record["status"] == "solved")
    arrival = rows[REFERENCE_IN_TIME]["median_arrival_s"]
    assert math.isfinite(arrival) and f"{arrival:.2f}" in result.stdout
    assert len(list((out / "pictures").glob("moving-gate-*.png"))) == 1
