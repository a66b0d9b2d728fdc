import json
import sqlite3

import pytest
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.apps.bench import Settings, run_bench, run_task, write_outputs
from cspace_assist.apps.bench_scoring import method_summary, table1
from cspace_assist.apps.bench_suite import file_stem, load_suite, match_recordings
from cspace_assist.apps.cli import app
from cspace_assist.core.errors import InputError
from cspace_assist.core.scene import Information
from cspace_assist.core.scene_io import scene_key, write_scene
from cspace_assist.operators.session import OperatorSession
from planners import plan
from planners.grid_optimum import lower_bound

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
    assert {"paper-fig3", "narrow-passage", "no-path", "cluttered", "three-link-demo",
            "three-link-maze", "three-link-no-path"} <= names
    assert len(tasks) == 10 and problems == []
    assert sum(t.scene.arm.dof == 3 for t in tasks) == 3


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
    mine = [r for r in records if r.kind == "operator"]
    assert len(mine) == 1 and mine[0].success and mine[0].valid
    optimum = next(r for r in records if r.method == "optimal")
    assert mine[0].ratio_to_lower_bound == pytest.approx(optimum.ratio_to_lower_bound,
                                                            rel=1e-6)  # it drove the optimum
    # The reference's bracket: within 2 percent of the bound to T, and the bound divided by
    # (of every run into the reach region, which may stop short of T) lies below both.
    bound_to_target = lower_bound(load_scene("paper-fig3"))  # the default map, as FAST's
    assert optimum.path_length <= 1.02 * bound_to_target
    assert 1.0 <= optimum.ratio_to_lower_bound and optimum.lower_bound <= bound_to_target


def test_an_invalid_recording_is_reported_invalid(suite, tmp_path):
    rec = recording(tmp_path)
    data = json.loads(rec.read_text())
    for sample in data["samples"][1:]:
        sample["theta"] = [sample["theta"][0] + 0.6, sample["theta"][1]]  # through obstacles
    rec.write_text(json.dumps(data))
    tasks, _ = match_recordings(load_suite(suite)[0], [rec])
    task = next(t for t in tasks if t.recordings)
    records, _ = run_task(task, FAST)
    mine = next(r for r in records if r.kind == "operator")
    assert mine.valid is False and mine.success is False


def test_runs_are_reproducible_with_seeds(suite):
    tasks, _ = load_suite(suite)
    a, _ = run_task(tasks[1], FAST)
    b, _ = run_task(tasks[1], FAST)
    fields = ("method", "seed", "status", "valid", "path_length", "validity_checks")
    assert [tuple(getattr(r, f) for f in fields) for r in a] == [
        tuple(getattr(r, f) for f in fields) for r in b]
    kinds = {r.kind for r in a}
    assert kinds == {"reference", "planner", "simulated"}


def test_outputs_and_the_ompl_database(suite, tmp_path):
    tasks, _ = load_suite(suite)
    records, paths = run_bench(tasks, FAST, workers=2)
    assert {r.task for r in records} == {"open", "paper-fig3"}
    out = tmp_path / "out"
    written = write_outputs(out, tasks, records, paths, FAST, 1.0)
    stems = {t.name: file_stem(t.label, t.key) for t in tasks}
    for name in ("results.csv", "results.json", "benchmark.db", f"ompl/{stems['open']}.log",
                 f"pictures/{stems['paper-fig3']}.png", "pictures/ratio-to-lower-bound.png"):
        assert (out / name).exists(), name
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left
    assert len(written) >= 8
    with sqlite3.connect(out / "benchmark.db") as db:
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == len(records)
        planners = {row[0] for row in db.execute("SELECT name FROM plannerConfigs")}
        assert {"optimal", "bug1", "rrtconnect", "simulated-cspace"} <= planners
    document = json.loads((out / "results.json").read_text())
    assert document["settings"]["runs"] == 2 and "ompl" in document["versions"]
    # Two links only: no slice operator (the slice is the whole map), no 3-D comparison.
    assert document["higher_dimensional"] == {}
    assert "simulated-cspace-slice" not in {r.method for r in records}
    assert not (out / "pictures" / "higher-dimensional.png").exists()
    summary = method_summary(records)
    assert 1.0 <= summary["optimal"]["median_ratio"] <= 1.02
    assert all(r.ratio_to_lower_bound >= 1.0 for r in records
               if r.ratio_to_lower_bound == r.ratio_to_lower_bound)  # never below 1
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


# -- what a new user and hostile input found ----------------------------------------------------

NONE = Settings(planners=(), runs=1, time_limit=0.2, simulated=False)


def test_tasks_that_share_a_name_stay_apart(tmp_path, suite):
    """Item 8: a task is its scene's content; an edited scene that kept the name is another."""
    scene = load_scene("paper-fig3")
    edited = scene.replace(obstacles=scene.obstacles[:3])
    session = OperatorSession(edited, step=0.05)
    session.execute(plan(edited, "optimal").path)
    session.export(tmp_path / "edited.json")
    tasks, left_out = match_recordings(load_suite(suite)[0],
                                       [recording(tmp_path), tmp_path / "edited.json"])
    assert left_out == []
    labels = [t.label for t in tasks]
    assert len(labels) == len(set(labels)) == 3
    assert labels[2] == f"paper-fig3 (edited: 3 obstacles, not 4; #{tasks[2].key[:6]})"
    records, paths = run_bench(tasks, NONE)
    operators = [r for r in records if r.kind == "operator"]
    assert sorted(r.task for r in operators) == sorted(labels[1:])  # each counted once
    assert len({r.task_id for r in records}) == 3
    out = tmp_path / "out"
    write_outputs(out, tasks, records, paths, NONE, 1.0)
    assert len(list((out / "pictures").glob("paper-fig3-*.png"))) == 2
    assert len(list((out / "ompl").glob("*.log"))) == 3


def test_two_random_scenes_of_other_settings_have_other_names():
    from cspace_assist.core.random_scene import random_scene

    a, b = random_scene(7, 8), random_scene(7, 5, shape="box")
    assert a.name == "random-7" and b.name == "random-7-5box" and a.name != b.name


def test_a_recording_that_is_not_a_run_of_its_task_is_left_out(tmp_path, suite):
    """Item 9: at least two samples, starting at the task's start."""
    scene = load_scene("paper-fig3")
    near_target = OperatorSession(scene.starting_at(scene.target.config + [0.03, 0.0]))
    near_target.request_config(scene.target.config)
    near_target.scene = scene  # recorded as if on the task itself
    near_target.export(tmp_path / "short.json")
    one = OperatorSession(scene)
    one.export(tmp_path / "one.json")
    tasks, left_out = match_recordings(load_suite(suite)[0],
                                       [tmp_path / "short.json", tmp_path / "one.json"])
    assert not any(t.recordings for t in tasks)
    assert left_out[0].startswith(f"{tmp_path / 'short.json'}: samples: starts ")
    assert "not a run of this task" in left_out[0]
    assert left_out[1] == f"{tmp_path / 'one.json'}: samples: has 1 sample; a run has at least two"


def test_a_proof_of_no_path_is_a_success_and_a_timeout_there_undecided():
    """Item 10."""
    tasks, _ = load_suite("default")
    task = next(t for t in tasks if t.name == "no-path")
    records, _ = run_task(task, Settings(planners=("rrtconnect",), runs=1, time_limit=1.0,
                                         simulated=False))  # Bug1's limit too: not to time out
    by_method = {r.method: r for r in records}
    assert by_method["optimal"].success and by_method["optimal"].outcome == "success"
    assert by_method["bug1"].success
    assert by_method["rrtconnect"].outcome == "undecided"
    assert not by_method["rrtconnect"].success
    summary = method_summary(records)
    assert summary["optimal"]["success_rate"] == 1.0
    assert summary["rrtconnect"]["undecided"] == 1


def test_times_are_two_columns_and_the_optimum_counts_no_checks(suite):
    """Item 11: planning time apart from motion time; the optimum's "checks" left empty."""
    tasks, _ = load_suite(suite)
    records, _ = run_task(tasks[1], FAST)
    for r in records:
        if r.kind in ("reference", "planner"):
            assert r.planning_time_s >= 0 and r.duration_s is None
        else:
            assert r.planning_time_s is None and r.duration_s > 0
    assert next(r for r in records if r.method == "optimal").validity_checks is None


def test_every_method_has_its_own_colour_apart_from_the_scene_colours():
    from cspace_assist.apps.bench_pictures import method_colours
    from cspace_assist.apps.plotting import COLOURS

    methods = ["optimal", "bug1", "rrt", "rrtconnect", "prm", "simulated-cspace",
               "simulated-wspace", "operator:a.json", "operator:b.json", "operator:c.json",
               "operator:d.json"]
    styles = method_colours(methods)
    assert len(set(styles.values())) == len(methods)
    reserved = {COLOURS[k].lower() for k in ("start", "target", "obstacle")}
    assert not reserved & {colour.lower() for colour, _ in styles.values()}


def test_results_replace_an_earlier_run_as_a_whole(tmp_path, suite):
    """Item 12: staged, then renamed; a folder of other files is refused before computing."""
    tasks, _ = load_suite(suite)
    records, paths = run_bench(tasks, NONE)
    out = tmp_path / "out"
    write_outputs(out, tasks, records, paths, NONE, 1.0)
    (out / "pictures" / "from-an-earlier-run.png").write_bytes(b"old")
    write_outputs(out, tasks[:1], [r for r in records if r.task_id == tasks[0].key],
                  paths, NONE, 1.0)
    assert not (out / "pictures" / "from-an-earlier-run.png").exists()
    assert len(list((out / "ompl").glob("*.log"))) == 1
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    result = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--out", str(mine)])
    assert result.exit_code == 2 and "holds files that are not bench results" in result.stderr
    assert (mine / "thesis.tex").read_text() == "precious"


def test_a_killed_bench_leaves_no_workers(tmp_path, suite):
    """Item 13: SIGKILL of a --workers 2 bench; its workers end with it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "cspace_assist", "bench", "--suite",
                             "default", "--workers", "2", "--out", str(tmp_path / "r")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def children(pid):
        try:
            with open(f"/proc/{pid}/task/{pid}/children") as f:
                return [int(c) for c in f.read().split()]
        except OSError:
            return []

    workers = []
    for _ in range(200):
        workers = children(proc.pid)
        if len(workers) >= 2:
            break
        time.sleep(0.05)
    assert len(workers) >= 2
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    alive = workers
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [w for w in alive if os.path.exists(f"/proc/{w}") and
                 open(f"/proc/{w}/stat").read().split()[2] != "Z"]
    assert alive == []


def test_names_never_become_paths_or_markup(tmp_path):
    """Item 14: a name like ../../ESCAPED writes nothing outside --out; markup prints as typed."""
    folder = tmp_path / "deep" / "suite"
    folder.mkdir(parents=True)
    scene = load_scene("open")
    for i, name in enumerate(["../../ESCAPED", "/tmp/x", "[bold red]x[/bold red]"]):
        write_scene(scene.replace(name=name, obstacles=scene.obstacles * (i + 1)),
                    folder / f"s{i}.json")
    out = tmp_path / "deep" / "out"
    before = set(tmp_path.rglob("*"))
    result = CliRunner().invoke(app, ["bench", "--suite", str(folder), "--planners", "rrt",
                                      "--runs", "1", "--time-limit", "0.1", "--no-simulated",
                                      "--out", str(out)])
    assert result.exit_code == 0, result.output
    new = set(tmp_path.rglob("*")) - before
    assert new and all(out in p.parents or p == out for p in new)
    assert "[bold red]x[/bold red]" in result.stdout
    assert not (tmp_path / "ESCAPED.log").exists()


def test_names_with_control_characters_are_refused(tmp_path):
    from cspace_assist.core.errors import SceneError
    from cspace_assist.core.scene_io import scene_from_dict, scene_to_dict

    data = scene_to_dict(load_scene("open"))
    data["name"] = "two\nlines"
    with pytest.raises(SceneError, match=r"name: must not hold control characters"):
        scene_from_dict(data, "x.json")


def test_every_task_runs_under_each_information_model(tmp_path):
    tasks, _ = load_suite("default")
    chosen = [t for t in tasks if t.name in ("paper-fig3", "no-path")]
    settings = Settings(planners=("rrtconnect",), runs=1, time_limit=0.3, simulated_runs=1,
                        information=("complete", "tactile", "proximity:0.15"))
    records, drawn = run_bench(chosen, settings)
    fig3 = [r for r in records if r.task == "paper-fig3"]
    by = {(r.method, r.information) for r in fig3}
    for model in settings.information:  # the sensor-based methods under every model
        for method in ("bug1", "bug2", "replan", "simulated-cspace"):
            assert (method, model) in by, (method, model)
    # What does not depend on sensing runs once, as complete.
    assert {i for m, i in by if m in ("optimal", "rrtconnect", "simulated-wspace")} == {
        "complete"}
    for r in fig3:
        if r.information != "complete" and r.method != "rrtconnect":
            assert 0 < r.known_fraction < 1 and r.success, r
    # On the task with no path, sensing methods prove it from what they sensed.
    blocked = [r for r in records if r.task == "no-path" and r.method in (
        "bug1", "bug2", "replan", "simulated-cspace")]
    assert blocked and all(r.status == "no_path" and r.success for r in blocked)
    summary = method_summary(records)
    assert {"bug2 [tactile]", "replan [proximity:0.15]", "simulated-cspace [tactile]"} <= set(
        summary)
    # The task is the same under every model: one id for the recording of a sensed session.
    assert len({r.task_id for r in fig3}) == 1
    sensed = load_scene("paper-fig3").replace(information=Information("tactile"))
    assert scene_key(sensed) == fig3[0].task_id
    out = tmp_path / "out"
    write_outputs(out, chosen, records, drawn, settings, 1.0)
    stem = file_stem(chosen[0].label, chosen[0].key)
    pictures = {p.name for p in (out / "pictures").iterdir()}
    assert {f"{stem}-known-tactile.png", f"{stem}-known-proximity-0.15.png"} <= pictures
    rows = (out / "results.csv").read_text().splitlines()
    assert rows[0].split(",")[:4] == ["task", "task_id", "method", "information"]


@pytest.mark.parametrize("models", ["sonar", "proximity:-1", "tactile,proximity", ","])
def test_bad_information_models_are_one_line(models, tmp_path):
    result = CliRunner().invoke(app, ["bench", "--information", models,
                                      "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "information" in result.stderr


def test_a_dask_cluster_gives_the_results_of_the_local_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    tasks, _ = load_suite("default")
    chosen = [t for t in tasks if t.name in ("paper-fig3", "no-path")]
    # A time limit well above RRTConnect's need on paper-fig3 (milliseconds): the cluster's
    # two workers share the machine's two cores with the tests, and a wall-clock limit of
    # 0.5 s was once hit there (a failed seed the local pool had solved).
    settings = Settings(planners=("rrtconnect",), runs=2, time_limit=2.0, simulated_runs=1)
    local, _ = run_bench(chosen, settings, workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote, drawn = run_bench(chosen, settings, scheduler=cluster.scheduler_address)
    def same(r):  # NaN (no path) compares as equal; lengths to 1e-9 rad
        length = None if r.path_length != r.path_length else round(r.path_length, 9)
        return (r.task_id, r.method, r.information, r.seed, r.status,
                r.valid, length)

    assert [same(r) for r in remote] == [same(r) for r in local]
    assert len(remote) >= 12 and set(drawn) == {t.key for t in chosen}


def test_an_unreachable_scheduler_is_one_line(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    from cspace_assist.apps import bench

    monkeypatch.setattr(bench, "CLUSTER_CONNECT_TIMEOUT_S", 2.0)
    result = CliRunner().invoke(app, ["bench", "--scheduler", "tcp://127.0.0.1:9",
                                      "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "--scheduler tcp://127.0.0.1:9: cannot reach a Dask" in lines[0]


def test_a_scheduler_without_workers_is_one_line_within_the_timeout(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from cspace_assist.apps import bench

    monkeypatch.setattr(bench, "CLUSTER_CONNECT_TIMEOUT_S", 2.0)
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        result = CliRunner().invoke(app, ["bench", "--scheduler", cluster.scheduler_address,
                                          "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "no worker came to the scheduler within 2 s" in lines[0]
