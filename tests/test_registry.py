"""The planner registry: a planner registered in a test is planned, listed and benched."""

import json
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from cspace_assist import load_scene, segment_is_free
from cspace_assist.apps.cli import app
from cspace_assist.core.errors import InputError
from cspace_assist.core.scene_io import write_scene
from cspace_assist.core.torus import short_difference
from planners import PLANNERS, Option, Planner, plan, register, unregister
from planners.result import finish


def straight(scene, patience):
    """Take the straight short way if the certified check accepts it."""
    began = time.perf_counter()
    a = scene.start.config
    b = a + short_difference(a, scene.target.config)
    ok = segment_is_free(scene, a, b)
    return finish(scene, "straight", "solved" if ok else "failed", np.array([a, b]) if ok
                  else None, time.perf_counter() - began, 1, patience=patience)


@pytest.fixture
def registered():
    register(Planner("straight", "sampling", "the straight short way, if it is free", (2, 3),
                     {"patience": Option("patience", int, 3, "how patient", low=0)}, straight))
    yield PLANNERS["straight"]
    unregister("straight")


def test_a_registered_planner_is_planned_with_its_options(registered):
    result = plan(load_scene("open"), "straight")
    assert result.status == "solved" and result.valid and result.details["patience"] == 3
    assert plan(load_scene("open"), "straight", patience=5).details["patience"] == 5
    with pytest.raises(InputError, match=r"straight takes no option seed \(it takes: patience\)"):
        plan(load_scene("open"), "straight", seed=1)
    with pytest.raises(InputError, match="straight: option patience must be an integer"):
        plan(load_scene("open"), "straight", patience="a lot")
    assert plan(load_scene("paper-fig3"), "straight").status == "failed"  # blocked


def test_a_registered_planner_is_listed_and_benched(registered, tmp_path):
    listing = CliRunner().invoke(app, ["plan", "open", "--planner", "list"])
    assert listing.exit_code == 0
    assert "straight" in listing.stdout and "the straight short way" in listing.stdout
    suite = tmp_path / "suite"
    suite.mkdir()
    write_scene(load_scene("open"), suite / "open.json")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--planners", "straight",
                                      "--no-simulated", "--out", str(out)])
    assert result.exit_code == 0, result.output
    records = json.loads((out / "results.json").read_text())["records"]
    mine = [r for r in records if r["method"] == "straight"]
    assert len(mine) == 1 and mine[0]["success"]  # no seed option: one run, not --runs
    unregister("straight")
    again = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--planners", "straight",
                                     "--out", str(out)])
    assert again.exit_code == 2 and "unknown straight" in again.stderr


def test_every_record_is_complete():
    for name, record in PLANNERS.items():
        assert record.name == name and record.description and record.dofs
        assert record.family in ("reference", "sensor-based", "sampling")
        assert all(option.name == key for key, option in record.options.items())
    from cspace_assist.operators import keymap

    keys = [r.key for r in PLANNERS.values() if r.key]
    assert len(keys) == len(set(keys)) >= 1  # one planner a key
    answered = {k for a in keymap.ACTIONS if "live" in a.where for k in a.keys}
    assert not set(keys) & answered, set(keys) & answered  # no key of the console's own


def test_bug1_refuses_three_links_in_one_line(tmp_path):
    from cspace_assist import Arm, Pose, Scene

    scene = Scene("three", Arm(links=(1.0, 0.7, 0.5)), (), Pose((0.1, 0.2, 0.3)),
                  Pose((1.0, 1.0, 1.0)))
    with pytest.raises(InputError, match="bug1 plans for two-link arms only"):
        plan(scene, "bug1")
    write_scene(scene, tmp_path / "three.json")
    result = CliRunner().invoke(app, ["plan", str(tmp_path / "three.json"), "--planner", "bug1",
                                      "--out", str(tmp_path / "p.json")])
    assert result.exit_code == 2
    assert result.stderr.strip() == "error: bug1 plans for two-link arms only"


def test_the_command_line_refuses_an_option_the_planner_does_not_take(tmp_path):
    result = CliRunner().invoke(app, ["plan", "open", "--planner", "optimal", "--simplify",
                                      "--out", str(tmp_path / "p.json")])
    assert result.exit_code == 2
    assert ("--simplify: optimal takes no such option (its options: --resolution, --time-limit, "
            "--seed)") in result.stderr


def test_the_plan_command_takes_every_option_of_the_registry_and_no_other():
    import typer

    command = typer.main.get_command(app).commands["plan"]
    taken = {p.name for p in command.params}
    planner_options = {name for record in PLANNERS.values() for name in record.options}
    own = {"scene", "planner", "out", "plot", "max_velocity", "max_acceleration"}
    assert taken - own == planner_options  # a new planner option must reach the command line
