import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from cspace_assist import compute_cspace, load_scene
from cspace_assist.apps.bench_suite import load_suite
from cspace_assist.apps.cli import app
from cspace_assist.core.path_io import read_path
from cspace_assist.core.scene_io import read_scene

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_scene_list_shows_every_builtin():
    from cspace_assist.core.scene_io import builtin_scene_names

    result = run("scene", "list")
    assert result.exit_code == 0
    names = builtin_scene_names()
    assert len(names) >= 5
    for name in names:
        assert name in result.stdout, name


def test_scene_show_and_json():
    result = run("scene", "show", "paper-fig3")
    assert result.exit_code == 0
    assert "obstacles 4" in result.stdout and "θ=(0.0000, 0.0000)" in result.stdout
    as_json = run("scene", "show", "paper-fig3", "--json")
    assert json.loads(as_json.stdout)["name"] == "paper-fig3"


def test_scene_random_writes_a_valid_reproducible_scene(tmp_path):
    for name in ("a.json", "b.json"):
        result = run("scene", "random", "--seed", 5, "--obstacles", 6, "--out", tmp_path / name)
        assert result.exit_code == 0, result.output
    a, b = read_scene(tmp_path / "a.json"), read_scene(tmp_path / "b.json")
    assert a == b and len(a.obstacles) == 6
    assert run("scene", "validate", tmp_path / "a.json").exit_code == 0


def test_cspace_npy_is_the_occupancy_map(tmp_path):
    result = run("cspace", "paper-fig3", "--out", tmp_path / "m.npy", "--resolution", 128)
    assert result.exit_code == 0, result.output
    expected = compute_cspace(load_scene("paper-fig3"), 128).occupied
    np.testing.assert_array_equal(np.load(tmp_path / "m.npy"), expected)


def test_cspace_png_reports_the_paper_counts(tmp_path):
    result = run("cspace", "paper-fig3", "--out", tmp_path / "f.png")
    assert result.exit_code == 0, result.output
    assert "4 W-space obstacles, 1 virtual obstacle," in result.stdout
    assert "path exists: yes" in result.stdout
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_path_scene_says_so(tmp_path):
    result = run("cspace", "no-path", "--out", tmp_path / "f.npy")
    assert result.exit_code == 0
    assert "path exists: no" in result.stdout


BOWTIE = [[[1, 1], [1.5, 1.5], [1.5, 1], [1, 1.5], [1, 1]]]
BAD_SCENES = {
    "format": ({"format": "nope"}, 'format: unknown format "nope"'),
    "missing": ({"start": None}, "start: missing"),
    "not-object": ({"arm": [1, 2]}, "arm: must be an object"),
    "polygon": ({"obstacles": [{"type": "Polygon", "coordinates": BOWTIE}]},
                "obstacles[0]: not a valid polygon"),
    "reach": ({"target": {"xy": [5, 0], "elbow": "up"}}, "target.xy: point (5, 0)"),
    "collision": ({"start": {"theta": [0.66, 0.0]}}, "start: the arm at theta=(0.66, 0)"),
    "base": ({"obstacles": [{"type": "Polygon",
                             "coordinates": [[[-1, -1], [1, -1], [1, 1], [-1, -1]]]}]},
             "obstacles[0]: covers the arm's base"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
@pytest.mark.parametrize("command", ["validate", "show", "cspace"])
def test_bad_scene_files_give_one_line_and_exit_2(tmp_path, case, command):
    data = json.loads(read_scene_text())
    change, message = BAD_SCENES[case]
    data.update(change)
    data = {key: value for key, value in data.items() if value is not None}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    args = {"validate": ("scene", "validate", path), "show": ("scene", "show", path),
            "cspace": ("cspace", path, "--out", tmp_path / "x.png")}[command]
    result = run(*args)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"error: {path}: ") and message in lines[0], lines
    assert "Traceback" not in result.output
    assert not (tmp_path / "x.png").exists()


def read_scene_text():
    from cspace_assist.core.scene_io import scene_to_json

    return scene_to_json(load_scene("open"))


@pytest.mark.parametrize("args, message", [
    (("cspace", "paper-fig3", "--out", "f.txt"), "--out must end in .png or .npy"),
    (("cspace", "nowhere", "--out", "f.png"), "nowhere: scene: no such file or built-in scene"),
    (("cspace", "paper-fig3", "--out", "/no/such/dir/f.png"), "does not exist"),
    (("scene", "random", "--shape", "blob", "--out", "r.json"), "shape must be one of"),
])
def test_bad_usage_gives_one_line_and_exit_2(args, message):
    result = run(*args)
    assert result.exit_code == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_installed_command_works_from_another_folder(tmp_path):
    out = tmp_path / "fig.png"
    proc = subprocess.run([sys.executable, "-m", "cspace_assist", "cspace", "paper-fig3",
                           "--out", str(out), "--resolution", "256"],
                          cwd=tmp_path, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "4 W-space obstacles, 1 virtual obstacle," in proc.stdout
    assert out.stat().st_size > 10_000
    assert proc.stderr == ""


@pytest.mark.parametrize("planner", ["bug1", "rrtconnect", "optimal"])
def test_plan_writes_a_certified_path(tmp_path, planner):
    out = tmp_path / "p.json"
    result = run("plan", "paper-fig3", "--planner", planner, "--out", out)
    assert result.exit_code == 0, result.output
    assert f"{planner}: solved" in result.stdout and "valid" in result.stdout
    record = read_path(out)
    assert record.source == planner and record.metrics["valid"] is True
    assert record.metrics["status"] == "solved"
    from cspace_assist import path_is_free

    assert path_is_free(record.scene, record.theta)


def test_plan_draws_the_path_when_asked(tmp_path):
    result = run("plan", "paper-fig3", "--planner", "optimal", "--out", tmp_path / "p.json",
                 "--plot", tmp_path / "p.png", "--resolution", 256)
    assert result.exit_code == 0, result.output
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = run("plan", "open", "--planner", "optimal", "--out", tmp_path / "q.json",
              "--plot", tmp_path / "q.jpg")
    assert bad.exit_code == 2 and "--plot must end in .png" in bad.stderr


def test_plan_csv_and_planner_list(tmp_path):
    assert run("plan", "open", "--planner", "optimal", "--out", tmp_path / "p.csv").exit_code == 0
    assert (tmp_path / "p.csv").read_text().startswith("t,theta1,theta2,x,y")
    listing = run("plan", "open", "--planner", "list")
    assert listing.exit_code == 0 and "rrtconnect" in listing.stdout and "bitstar" in listing.stdout


@pytest.mark.parametrize("planner", ["bug1", "optimal"])
def test_plan_on_the_no_path_scene_exits_1_and_writes_nothing(tmp_path, planner):
    result = run("plan", "no-path", "--planner", planner, "--out", tmp_path / "p.json")
    assert result.exit_code == 1
    assert "no path exists; nothing written" in result.stdout
    assert not (tmp_path / "p.json").exists()


def test_plan_bad_usage(tmp_path):
    result = run("plan", "open", "--planner", "astar", "--out", tmp_path / "p.json")
    assert result.exit_code == 2 and "unknown planner 'astar'" in result.stderr
    assert run("plan", "open", "--planner", "rrt").exit_code == 2  # no --out
    assert run("plan", "open", "--planner", "rrt", "--out", tmp_path / "p.txt").exit_code == 2


def test_plan_from_the_command_line_prints_no_ompl_noise(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cspace_assist", "plan", "paper-fig3",
                           "--planner", "rrtconnect", "--out", str(tmp_path / "p.json")],
                          cwd=tmp_path, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert "Info:" not in proc.stdout and "leaked" not in proc.stdout


def test_suite_random_writes_seeded_tasks_the_bench_reads(tmp_path):
    out = tmp_path / "suite"
    made = CliRunner().invoke(app, ["suite", "random", "--tasks", "3", "--seed", "5",
                                    "--obstacles", "4", "--out", str(out)])
    assert made.exit_code == 0, made.stderr
    assert sorted(p.name for p in out.iterdir()) == [f"random-{k}.json" for k in (5, 6, 7)]
    again = tmp_path / "again"
    CliRunner().invoke(app, ["suite", "random", "--tasks", "3", "--seed", "5", "--obstacles",
                             "4", "--out", str(again)])
    for a, b in zip(sorted(out.iterdir()), sorted(again.iterdir()), strict=True):
        assert a.read_text() == b.read_text()  # the same options, the same suite
    tasks, problems = load_suite(out)
    assert len(tasks) == 3 and not problems
    assert all(compute_cspace(t.scene, 64).path_exists for t in tasks)
    refused = CliRunner().invoke(app, ["suite", "random", "--out", str(out)])
    assert refused.exit_code == 2 and "not an empty folder" in refused.stderr


def test_scene_validate_reads_a_built_in_name_as_every_command_does(tmp_path, monkeypatch):
    """validate read a local file ./open while show, plan and cspace took the built-in."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "open").write_text("{}")
    assert run("scene", "validate", "open").exit_code == 0  # the built-in
    local = run("scene", "validate", "./open")
    assert local.exit_code == 2 and "./open: format: missing" in local.stderr
