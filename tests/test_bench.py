import json
import sqlite3

import pytest
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.bench import (
    Settings,
    file_stem,
    load_suite,
    match_recordings,
    method_summary,
    run_bench,
    run_task,
    table1,
    write_outputs,
)
from cspace_assist.cli import app
from cspace_assist.errors import InputError
from cspace_assist.scene_io import write_scene
from cspace_assist.session import OperatorSession
from planners import plan

FAST = Settings(planners=("rrtconnect",), runs=2, time_limit=0.3, simulated=True,
                simulated_runs=1)


@pytest.fixture
def suite(tmp_path):
    folder = tmp_path / "suite"
    folder.mkdir()
    for name in ("open", "paper-fig3"):
        write_scene(load_scene(name), folder / f"{name}.json")
    return folder


def recording(tmp_path, scene_name="paper-fig3", name="rec.json"):
    scene = load_scene(scene_name)
    session = OperatorSession(scene, step=0.05)
    session.execute(plan(scene, "optimal").path)
    session.export(tmp_path / name)
    return tmp_path / name


def test_the_default_suite_is_built_in():
    tasks, problems = load_suite("default")
    names = {t.name for t in tasks}
    assert {"paper-fig3", "narrow-passage", "no-path", "cluttered"} <= names
    assert len(tasks) == 7 and problems == []


def test_a_broken_scene_file_is_one_line_and_the_rest_runs(suite):
    (suite / "broken.json").write_text('{"format": "cspace-assist/scene@1", "arm": {}}')
    tasks, problems = load_suite(suite)
    assert [t.name for t in tasks] == ["open", "paper-fig3"]
    assert any(line.startswith(f"{suite / 'broken.json'}: arm.l1: missing") for line in problems)
    (suite / "binary.json").write_bytes(b"\xff\xfe\x00")
    tasks, problems = load_suite(suite)
    assert any(line.startswith(f"{suite / 'binary.json'}: file: not UTF-8 text")
               for line in problems)
    assert len(tasks) == 2
    with pytest.raises(InputError, match="no such suite"):
        load_suite(suite / "nowhere")


def test_recordings_are_matched_to_their_task_or_add_one(suite, tmp_path):
    tasks, _ = load_suite(suite)
    rec = recording(tmp_path)
    other = recording(tmp_path, "cluttered", "other.json")
    matched, left_out = match_recordings(tasks, [rec, other])
    assert left_out == []
    by_name = {t.name: t for t in matched}
    assert [f for f, _ in by_name["paper-fig3"].recordings] == [str(rec)]
    assert by_name["cluttered"].recordings and len(matched) == 3  # an unknown scene: a new task
    records, _ = run_task(by_name["paper-fig3"], FAST)
    mine = [r for r in records if r["kind"] == "operator"]
    assert len(mine) == 1 and mine[0]["success"] and mine[0]["valid"]
    assert mine[0]["ratio_to_optimum"] == pytest.approx(1.0, rel=1e-6)


def test_an_invalid_recording_is_reported_invalid(suite, tmp_path):
    rec = recording(tmp_path)
    data = json.loads(rec.read_text())
    for sample in data["samples"][1:]:
        sample["theta"] = [sample["theta"][0] + 0.6, sample["theta"][1]]  # through obstacles
    rec.write_text(json.dumps(data))
    tasks, _ = match_recordings(load_suite(suite)[0], [rec])
    task = next(t for t in tasks if t.recordings)
    records, _ = run_task(task, FAST)
    mine = next(r for r in records if r["kind"] == "operator")
    assert mine["valid"] is False and mine["success"] is False


def test_runs_are_reproducible_with_seeds(suite):
    tasks, _ = load_suite(suite)
    a, _ = run_task(tasks[1], FAST)
    b, _ = run_task(tasks[1], FAST)
    fields = ("method", "seed", "status", "valid", "path_length", "validity_checks")
    assert [tuple(r[f] for f in fields) for r in a] == [tuple(r[f] for f in fields) for r in b]
    kinds = {r["kind"] for r in a}
    assert kinds == {"reference", "planner", "simulated"}


def test_outputs_and_the_ompl_database(suite, tmp_path):
    tasks, _ = load_suite(suite)
    records, paths = run_bench(tasks, FAST, workers=2)
    assert {r["task"] for r in records} == {"open", "paper-fig3"}
    out = tmp_path / "out"
    written = write_outputs(out, tasks, records, paths, FAST, 1.0)
    stems = {t.name: file_stem(t.label, t.key) for t in tasks}
    for name in ("results.csv", "results.json", "benchmark.db", f"ompl/{stems['open']}.log",
                 f"pictures/{stems['paper-fig3']}.png", "pictures/ratio-to-optimum.png"):
        assert (out / name).exists(), name
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left
    assert len(written) >= 8
    with sqlite3.connect(out / "benchmark.db") as db:
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == len(records)
        planners = {row[0] for row in db.execute("SELECT name FROM plannerConfigs")}
        assert {"optimal", "bug1", "rrtconnect", "simulated-cspace"} <= planners
    document = json.loads((out / "results.json").read_text())
    assert document["settings"]["runs"] == 2 and "ompl" in document["versions"]
    summary = method_summary(records)
    assert summary["optimal"]["median_ratio"] == 1.0
    assert table1(records, "simulated-cspace")["path_length"]["min"] > 0


def test_the_bench_command(suite, tmp_path):
    rec = recording(tmp_path)
    out = tmp_path / "results"
    result = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--planners",
                                      "rrtconnect", "--runs", "2", "--time-limit", "0.3",
                                      "--operator", str(rec), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "operator:rec.json" in result.stdout and "simulated" in result.stdout
    assert "Table 1" in result.stdout
    assert (out / "benchmark.db").exists()
    records = json.loads((out / "results.json").read_text())["records"]
    assert any(r["kind"] == "operator" and r["task"] == "paper-fig3" for r in records)


def test_the_bench_command_without_recordings_says_how_to_make_one(suite, tmp_path):
    result = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--planners", "rrt",
                                      "--runs", "1", "--no-simulated", "--out",
                                      str(tmp_path / "r")])
    assert result.exit_code == 0
    assert "cspace-assist draw SCENE --record FILE.json" in result.stdout
    assert "seeds 0-0, 0.5 s, certified motion checks" in result.stdout  # the table's caption


def test_the_bench_command_with_sampled_motion_checks(suite, tmp_path):
    out = tmp_path / "r"
    result = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--planners", "rrt",
                                      "--runs", "1", "--no-simulated", "--motion-check",
                                      "sampled", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "sampled motion checks" in result.stdout
    results = json.loads((out / "results.json").read_text())
    assert results["settings"]["motion_check"] == "sampled"


def test_bench_bad_input(tmp_path, suite):
    bad = CliRunner().invoke(app, ["bench", "--planners", "astar", "--out", str(tmp_path)])
    assert bad.exit_code == 2 and "unknown astar" in bad.stderr
    missing = CliRunner().invoke(app, ["bench", "--suite", str(tmp_path / "none")])
    assert missing.exit_code == 2 and "no such suite" in missing.stderr
    (tmp_path / "broken.json").write_text("[")
    rec = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--operator",
                                   str(tmp_path / "broken.json")])
    assert rec.exit_code == 2 and "broken.json: json" in rec.stderr
