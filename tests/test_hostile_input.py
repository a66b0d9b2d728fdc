"""Hostile input through the command line: one line, exit 2, bounded work, nothing outside --out.

Each test names the defect it guards (the items of the new-user and hostile-input report).
"""

import json
import os
import signal
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pytest
import shapely
from typer.testing import CliRunner

from cspace_assist import compute_cspace, load_scene, write_path
from cspace_assist.apps.cli import app
from cspace_assist.core.cspace_map import check_resolution
from cspace_assist.core.errors import InputError
from cspace_assist.core.fileio import atomic_write_text
from cspace_assist.core.path_io import read_path
from cspace_assist.core.scene_io import read_scene, scene_to_dict, scene_to_json
from planners import plan

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_error_line(result, *fragments):
    """Assert exit 2, one line on stderr holding every fragment, and no traceback."""
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert all(f in lines[0] for f in fragments), lines[0]
    assert "Traceback" not in result.output
    return lines[0]


def scene_data(name="open"):
    return scene_to_dict(load_scene(name))


def write_json(path, data):
    path.write_text(json.dumps(data))
    return path


# -- 15: tracebacks instead of one line ------------------------------------------------------

def test_a_file_that_is_not_utf8_is_one_line(tmp_path):
    utf16 = tmp_path / "u16.json"
    utf16.write_text(scene_to_json(load_scene("open")), encoding="utf-16")
    one_error_line(run("scene", "validate", utf16), f"{utf16}: file: not UTF-8 text")
    latin = tmp_path / "latin.json"
    latin.write_bytes(b'{"name": "caf\xe9"}')
    one_error_line(run("scene", "validate", latin), "file: not UTF-8 text")


def test_json_nested_100000_deep_is_one_line(tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_text('{"format": "cspace-assist/scene@1", "arm": ' + "[" * 100_000
                    + "]" * 100_000 + "}")
    one_error_line(run("scene", "validate", deep), "json: nested too deeply")
    path = tmp_path / "deep-path.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(Exception, match="json: nested too deeply"):
        read_path(path)


def test_an_integer_too_large_for_a_float_is_one_line(tmp_path):
    text = scene_to_json(load_scene("open")).replace('"l1": 1.0', '"l1": 1' + "0" * 400)
    huge = tmp_path / "huge.json"
    huge.write_text(text)
    one_error_line(run("scene", "validate", huge), "json: not valid JSON", "401 digits")
    record = json.loads(recording_text(tmp_path))
    record["samples"][0]["t"] = 1e300
    bad_t = write_json(tmp_path / "t.json", record)
    one_error_line(run("bench", "--operator", bad_t, "--out", tmp_path / "r"),
                   "samples[0].t: must be a number of seconds")


def recording_text(tmp_path):
    from cspace_assist.operators.session import OperatorSession

    session = OperatorSession(load_scene("paper-fig3"))
    for _ in range(3):
        session.request_config(session.config + [0.0, 0.1])
    session.export(tmp_path / "rec.json")
    return (tmp_path / "rec.json").read_text()


@pytest.mark.parametrize("args, fragment", [
    (("plan", "open", "--planner", "optimal", "--out", "{tmp}/d.json"), "is a folder"),
    (("plan", "open", "--planner", "optimal", "--out", "{tmp}/p.json", "--plot", "{tmp}/d.png"),
     "--plot"),
    (("scene", "random", "--out", "{tmp}/d.json"), "is a folder"),
    (("cspace", "open", "--out", "{tmp}/ro/f.png"), "is not writable"),
    (("scene", "random", "--seed", "-1", "--out", "{tmp}/r.json"), "--seed"),
    (("cspace", "open", "--resolution", "99999999999999999999", "--out", "{tmp}/f.png"),
     "--resolution"),
    (("plan", "open", "--planner", "rrt", "--seed", str(2**64), "--out", "{tmp}/p.json"),
     "--seed"),
    (("plan", "open", "--planner", "rrtstar", "--time-limit", "inf", "--out", "{tmp}/p.json"),
     "--time-limit"),
    (("plan", "open", "--planner", "foo"), "unknown planner 'foo'"),
])
def test_bad_outputs_and_options_are_one_line(tmp_path, args, fragment):
    (tmp_path / "d.png").mkdir()
    (tmp_path / "d.json").mkdir()
    (tmp_path / "ro").mkdir(mode=0o500)
    if os.geteuid() == 0 and "ro" in " ".join(args):
        pytest.skip("root writes into read-only folders")
    result = run(*(a.format(tmp=tmp_path) for a in args))
    assert result.exit_code == 2, result.output
    assert fragment in result.output and "Traceback" not in result.output
    assert not (tmp_path / "p.json").exists()


def test_a_recording_with_a_bad_metric_stops_the_bench_before_computing(tmp_path):
    record = json.loads(recording_text(tmp_path))
    record["metrics"]["moves_refused"] = "many"
    bad = write_json(tmp_path / "bad.json", record)
    began = time.perf_counter()
    one_error_line(run("bench", "--operator", bad, "--out", tmp_path / "r"),
                   f"{bad}: metrics.moves_refused: must be a count")
    assert time.perf_counter() - began < 5  # nothing was computed
    assert not (tmp_path / "r").exists()


def test_devices_and_fifos_are_refused_without_blocking(tmp_path):
    one_error_line(run("scene", "validate", "/dev/zero"), "/dev/zero: file: not a regular file")
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    one_error_line(run("scene", "validate", fifo), "file: not a regular file")
    one_error_line(run("cspace", fifo, "--out", tmp_path / "f.png"), "not a regular file")


# -- 16: what validates, runs ----------------------------------------------------------------

@pytest.mark.parametrize("field, value, fragment", [
    ("l1", 1e308, "arm.l1: must be in [0.01, 100], got 1e+308"),
    ("l1", 1e10, "arm.l1: must be in [0.01, 100]"),
    ("l2", 1e-9, "arm.l2: must be in [0.01, 100]"),
    ("link_radius", 5.0, "arm.link_radius: must be in [0, 0.8], got 5"),
])
def test_arm_numbers_are_bounded(tmp_path, field, value, fragment):
    data = scene_data()
    data["arm"][field] = value
    one_error_line(run("scene", "validate", write_json(tmp_path / "s.json", data)), fragment)


def test_angles_and_coordinates_are_bounded(tmp_path):
    data = scene_data()
    data["start"] = {"theta": [1e17, 0.0]}
    one_error_line(run("scene", "validate", write_json(tmp_path / "s.json", data)),
                   "start.theta[0]: must be in [-10000, 10000], got 1e+17")
    data = scene_data()
    data["obstacles"].append({"type": "Polygon",
                              "coordinates": [[[1e6, 0], [1e6 + 1, 0], [1e6, 1], [1e6, 0]]]})
    one_error_line(run("scene", "validate", write_json(tmp_path / "s.json", data)),
                   "obstacles[1].coordinates: coordinates must be within 10000")


def test_a_scene_at_the_bounds_runs(tmp_path):
    """The largest arm, angles and coordinates the validator takes: every command finishes."""
    data = scene_data()
    data["arm"] = {"l1": 100.0, "l2": 100.0, "link_radius": 0.0}
    data["obstacles"] = [{"type": "Polygon", "coordinates": [[[120, 10], [150, 10], [150, 40],
                                                              [120, 10]]]},
                         {"type": "Polygon", "coordinates": [[[9990, 9990], [10000, 9990],
                                                              [10000, 10000], [9990, 9990]]]}]
    data["start"] = {"theta": [9999.0, 1.0]}
    data["target"] = {"theta": [-9999.0, 2.0]}
    scene = write_json(tmp_path / "big.json", data)
    assert run("scene", "validate", scene).exit_code == 0
    began = time.perf_counter()
    result = run("plan", scene, "--planner", "rrtconnect", "--time-limit", "1.0", "--out",
                 tmp_path / "p.json")
    assert time.perf_counter() - began < 10
    # A way exists (the map below finds it): the planner finds it, and it is certified.
    assert result.exit_code == 0, result.output
    record = read_path(tmp_path / "p.json")
    assert record.metrics["valid"] and np.ptp(record.theta[:, 0]) > 0
    assert run("plan", scene, "--planner", "optimal", "--out", tmp_path / "o.json",
               "--resolution", 128).exit_code == 0


# -- 17: bounded work and memory -------------------------------------------------------------

def test_random_scenes_give_up_after_bounded_tries():
    began = time.perf_counter()
    one_error_line(run("scene", "random", "--link-radius", "5", "--out", "r.json"),
                   "arm.link_radius must be in [0, 0.8] (the shortest link), got 5")
    one_error_line(run("scene", "random", "--obstacles", "1000", "--size-min", "3.5",
                       "--size-max", "3.6", "--out", "r.json"), "try fewer or smaller obstacles")
    too_many = run("scene", "random", "--obstacles", "100000", "--out", "r.json")
    assert too_many.exit_code == 2 and "--obstacles" in too_many.output  # typer's usage error
    assert time.perf_counter() - began < 20


def test_the_map_of_far_obstacles_and_a_huge_polygon_stays_small():
    scene = load_scene("open")
    far = tuple(shapely.box(50 + i, 50, 50.5 + i, 50.5) for i in range(10_000))
    angles = np.linspace(0, 2 * np.pi, 100_000, endpoint=False)
    ring = np.stack([1.3 + 0.2 * np.cos(angles), 0.2 * np.sin(angles)], axis=1)
    for obstacles in (far, (shapely.Polygon(ring),)):
        tracemalloc.start()
        cmap = compute_cspace(scene.replace(obstacles=scene.obstacles + obstacles), 256)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak < 400 * 2**20, peak  # before: 1.4 GB and 3.2 GB
        expected = compute_cspace(scene.replace(obstacles=scene.obstacles + obstacles[:0]), 256)
        if obstacles is far:  # out of reach: the map is the one without them
            np.testing.assert_array_equal(cmap.occupied, expected.occupied)
        else:
            assert cmap.occupied.sum() > expected.occupied.sum()


def test_a_map_that_would_not_fit_is_refused_with_the_estimate(monkeypatch):
    import cspace_assist.core.cspace_map as cspace_map

    monkeypatch.setattr(cspace_map, "_available_memory", lambda: 8 * 2**30)
    with pytest.raises(InputError, match=r"resolution 16384: the map needs about 12.0 GiB "
                                         r"and 8.0 GiB of memory is available"):
        check_resolution(16384)
    assert check_resolution(1024) == 1024
    with pytest.raises(InputError, match="from 4 to 16384"):
        check_resolution(30_000)


def test_an_ompl_run_stops_at_its_check_budget_and_reports_a_callbacks_error(monkeypatch):
    """In this process, an anytime planner given a long time stops at the budget of checks
    (which bounds its memory), and an error in a callback is a failed run, not a crash."""
    import planners.ompl_adapter as adapter

    monkeypatch.setattr(adapter, "MAX_CHECKS", 300)
    scene = load_scene("no-path")
    began = time.perf_counter()
    result = plan(scene, "rrtstar", time_limit=60.0)
    assert time.perf_counter() - began < 10 and result.status == "failed"
    assert 300 <= result.details["state_checks"] + result.details["motion_checks"] < 400

    def broken(q):
        raise ValueError("a broken checker")

    run_ = adapter.run_ompl(broken, np.zeros(2), np.ones(2), "rrtconnect", time_limit=0.2)
    assert not run_.exact and "ValueError: a broken checker" in run_.error


# -- 18: the smaller ones --------------------------------------------------------------------

def test_plan_on_no_path_says_so_and_not_invalid(tmp_path):
    result = run("plan", "no-path", "--planner", "optimal", "--out", tmp_path / "p.json")
    assert result.exit_code == 1
    assert "no path exists; nothing written" in result.stdout and "NOT valid" not in result.stdout


def test_a_coarse_map_says_it_cannot_decide(tmp_path):
    result = run("plan", "paper-fig3", "--planner", "bug1", "--resolution", 16, "--out",
                 tmp_path / "p.json")
    assert result.exit_code == 1
    assert "no path at resolution 16, but the 512 x 512 map has one" in result.stdout


def test_cspace_help_has_no_hole():
    result = run("cspace", "--help")
    assert "first index is the theta1 cell" in " ".join(result.stdout.split())


def test_scene_list_uses_the_default_resolution():
    result = run("scene", "list")
    assert "512 x 512" in result.stdout
    row = next(line for line in result.stdout.splitlines() if "cluttered" in line)
    count = compute_cspace(load_scene("cluttered"), 512).virtual_obstacle_count
    assert f" {count} " in row


@pytest.mark.parametrize("obstacle, fragment", [
    ({"type": "Polygon"}, "obstacles[0].coordinates: missing"),
    ({"type": "Polygon", "coordinates": "x"}, "must be nested lists"),
])
def test_clear_messages_for_malformed_polygons(tmp_path, obstacle, fragment):
    data = scene_data()
    data["obstacles"] = [obstacle]
    line = one_error_line(run("scene", "validate", write_json(tmp_path / "s.json", data)),
                          fragment)
    assert "KeyError" not in line and "'coordinates'" not in line


def test_a_path_whose_scene_is_not_an_object_names_the_field_once(tmp_path):
    record = json.loads(recording_text(tmp_path))
    record["scene"] = [1]
    bad = write_json(tmp_path / "bad.json", record)
    line = one_error_line(run("bench", "--operator", bad, "--out", tmp_path / "r"), ": scene: ")
    assert "scene.scene" not in line


def test_plan_refuses_to_overwrite_its_input_scene(tmp_path):
    scene = tmp_path / "x.json"
    scene.write_text(scene_to_json(load_scene("open")))
    before = scene.read_bytes()
    one_error_line(run("plan", scene, "--planner", "optimal", "--out", scene),
                   "is the input scene")
    assert scene.read_bytes() == before


def test_a_stale_temporary_file_is_cleaned_on_the_next_write(tmp_path):
    stale = tmp_path / ".out.json.abc123.tmp"
    stale.write_text("half")
    old = time.time() - 3600
    os.utime(stale, (old, old))
    fresh = tmp_path / ".out.json.def456.tmp"  # perhaps another writer's, still at work
    fresh.write_text("half")
    atomic_write_text(tmp_path / "out.json", "{}")
    assert not stale.exists() and fresh.exists()


def _python_start_up_s() -> float:
    """Return how long this machine's Python takes to start (site and all), seconds."""
    times = []
    for _ in range(3):
        began = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        times.append(time.perf_counter() - began)
    return sorted(times)[1]


@pytest.mark.parametrize("delay", [0.0, 0.05, 0.15, 0.3, 0.6])
def test_ctrl_c_during_start_up_prints_no_traceback(tmp_path, delay):
    """At 0.3 s the interrupt once landed in an import's weakref callback, which Python
    printed as 'Exception ignored' with a traceback. The delays count from when Python has
    started (measured here, under the same load): before that no code of the package runs,
    and Python's own start-up answers Ctrl-C with its traceback."""
    start_up = 1.5 * _python_start_up_s()
    proc = subprocess.Popen([sys.executable, "-m", "cspace_assist", "scene", "list"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(start_up + delay)  # while it imports numpy, shapely and typer, or lists scenes
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert "Traceback" not in err
    assert proc.returncode != 0 or err == ""


def test_a_folder_of_results_is_swapped_in_whole_or_not_at_all(tmp_path):
    from cspace_assist.apps.study_report import report_folder_problem
    from cspace_assist.core.fileio import replace_folder

    out = tmp_path / "report"

    def first(root):
        return [atomic_write_text(root / "table1.csv", "a\n"),
                atomic_write_text(root / "report.png", "png")]

    assert replace_folder(out, first) == [out / "table1.csv", out / "report.png"]
    assert report_folder_problem(out) is None  # an earlier report's folder may be replaced

    def failing(root):
        atomic_write_text(root / "table1.csv", "half of a second report\n")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        replace_folder(out, failing)
    assert (out / "table1.csv").read_text() == "a\n"  # the first report, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no staging folder left
    (out / "notes.txt").write_text("mine")
    assert report_folder_problem(out).startswith("holds other files (notes.txt")
    assert report_folder_problem(out / "table1.csv") == "exists and is not a folder"


@pytest.mark.parametrize("name", [r"$\notacommand{x}$", "../../outside/x", "a/b\\c:$5$"])
def test_a_scene_name_is_shown_as_written_and_never_names_a_path(tmp_path, monkeypatch, name):
    """A name with matplotlib's mathematics markup draws as written (it raised at drawing
    time), and the operator's default record file is named from a slug of it, here."""
    from cspace_assist.operators.recording import RecordingPolicy
    from cspace_assist.operators.session import OperatorSession

    data = scene_to_dict(load_scene("paper-fig3"))
    data["name"] = name
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(data))
    out = tmp_path / "picture.png"
    result = CliRunner().invoke(app, ["cspace", str(scene_file), "--out", str(out), "-n", "64"])
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 0
    monkeypatch.chdir(tmp_path)
    session = OperatorSession(read_scene(scene_file), step=0.02)
    record = RecordingPolicy().record_for(session)
    assert record.parent == type(record)(".") and record.name.startswith("operator-")
    assert set(record.stem) <= set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                   "0123456789._-")



def test_a_bench_with_a_five_link_task_and_a_moving_task_without_a_path_keeps_its_results(
        tmp_path):
    """The bench used to end after all its runs in a traceback (a no-path proof has no arrival
    time; a five-link C-space has no map to draw) and write nothing."""
    suite = tmp_path / "suite"
    suite.mkdir()
    shut = scene_to_dict(load_scene("moving-gate"))
    shut["name"] = "gate-held-shut"
    shut["motions"][0]["keyframes"] = [{"t": 0.0, "offset": [0.0, 0.0], "angle": 0.0}]
    shut["motions"][0]["repeat"] = "hold"
    post = shapely.box(-1.4, -0.1, -1.2, 0.1)
    (suite / "shut.json").write_text(json.dumps(shut))
    five = {"format": "cspace-assist/scene@2", "name": "five", "arm": {
        "links": [0.5, 0.4, 0.3, 0.3, 0.2], "link_radius": 0.0},
        "obstacles": [shapely.geometry.mapping(post)],
        "start": {"theta": [0.0] * 5}, "target": {"theta": [1.0, 0.2, 0.0, 0.0, 0.0]}}
    (suite / "five.json").write_text(json.dumps(five))
    result = run("bench", "--suite", suite, "--planners", "rrtconnect,optimal-in-time",
                 "--runs", 1, "--time-limit", 0.2, "--no-simulated", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "five: no picture (a C-space of 5 joints has no map" in result.stderr
    document = json.loads((tmp_path / "out" / "results.json").read_text())
    assert {t["name"] for t in document["tasks"]} == {"five", "gate-held-shut"}
    assert document["left_out"] and (tmp_path / "out" / "results.csv").exists()


def _gate_held_shut(folder):
    shut = scene_to_dict(load_scene("moving-gate"))
    shut["motions"][0]["keyframes"] = [{"t": 0.0, "offset": [0.0, 0.0], "angle": 0.0}]
    shut["motions"][0]["repeat"] = "hold"
    file = folder / "shut.json"
    file.write_text(json.dumps(shut))
    return file


def _five_links(folder):
    five = {"format": "cspace-assist/scene@2", "name": "five", "arm": {
        "links": [0.5, 0.4, 0.3, 0.3, 0.2], "link_radius": 0.0},
        "obstacles": [shapely.geometry.mapping(shapely.box(-0.3, 0.5, 0.3, 2.0))],
        "start": {"theta": [0.0] * 5}, "target": {"theta": [3.0, 0.2, 0.0, 0.0, 0.0]}}
    file = folder / "five.json"
    file.write_text(json.dumps(five))
    return file


@pytest.mark.parametrize(("make", "planner", "why"), [
    (_gate_held_shut, ["optimal-in-time", "--resolution", "64"], "no path exists"),
    (_five_links, ["rrt", "--time-limit", "0.001"], "no path found in time"),
    (_five_links, ["bfmt", "--time-limit", "0.001"], "no path found in time"),
])
def test_plan_explains_a_failure_in_one_line_among_moving_obstacles_and_for_five_links(
        tmp_path, make, planner, why):
    result = run("plan", make(tmp_path), "--planner", *planner, "--out", tmp_path / "p.json")
    assert result.exit_code == 1 and "Traceback" not in result.output, result.output
    assert f"{why}; nothing written" in result.stdout


LONG = "x" * 300  # a name longer than any file system takes (255 bytes)


@pytest.mark.parametrize("args", [
    ["cspace", "paper-fig3", "--out", "{tmp}/" + LONG + ".png"],
    ["plan", "paper-fig3", "--planner", "rrtconnect", "--out", "{tmp}/" + LONG + ".json"],
    ["plan", "paper-fig3", "--planner", "rrtconnect", "--out", "{tmp}/p.json", "--plot",
     "{tmp}/" + LONG + ".png"],
    ["plan", "{tmp}/" + LONG + ".json", "--planner", "rrtconnect", "--out", "{tmp}/p.json"],
    ["scene", "random", "--out", "{tmp}/" + LONG + ".json"],
    ["suite", "random", "--out", "{tmp}/" + LONG],
    ["study", "run", "{protocol}", "--participant", "P1", "--simulated", "--out",
     "{tmp}/" + LONG],
    ["study", "report", "{tmp}/" + LONG, "--protocol", "{protocol}"],
    ["study", "report", "{tmp}", "--protocol", "{protocol}", "--out", "{tmp}/" + LONG],
    ["bench", "--planners", "rrtconnect", "--no-simulated", "--out", "{tmp}/" + LONG],
])
def test_a_name_longer_than_the_file_system_takes_is_one_line(tmp_path, args):
    protocol = tmp_path / "study.json"
    protocol.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "s",
                                    "tasks": ["open"], "conditions": ["cspace"]}))
    result = run(*[a.format(tmp=tmp_path, protocol=protocol) for a in args])
    lines = result.output.strip().splitlines()
    assert result.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error:"), lines
    assert "Traceback" not in result.output


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux's rlimits and /proc")
@pytest.mark.parametrize("args", [
    ["cspace", "paper-fig3", "--resolution", "8192", "--out", "m.npy"],
    ["plan", "paper-fig3", "--planner", "optimal", "--resolution", "8192", "--out", "p.json"],
])
def test_under_a_process_memory_limit_a_big_map_is_refused_in_one_line(tmp_path, args):
    """The guard read the machine's MemAvailable only: under an address-space limit these
    ended in MemoryError tracebacks (exit 1)."""
    import resource

    limit = 3 * 2**30

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    done = subprocess.run([sys.executable, "-m", "cspace_assist", *args], cwd=tmp_path,
                          capture_output=True, text=True, preexec_fn=cap, timeout=300)
    lines = (done.stdout + done.stderr).strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, lines
    assert "needs about" in lines[0] and "of memory is available" in lines[0]


def test_what_write_path_writes_read_path_reads(tmp_path):
    """write_path wrote an empty path as valid and times up to 1e300 that read_path refused."""
    scene = load_scene("open")
    q = scene.start.config
    with pytest.raises(InputError, match="at least one sample"):
        write_path(tmp_path / "e.json", scene, np.empty((0, 2)))
    with pytest.raises(InputError, match="within 1e"):
        write_path(tmp_path / "t.json", scene, [q, q], [0.0, 1e300])
    with pytest.raises(InputError, match="unwrapped"):
        write_path(tmp_path / "j.json", scene, [q, q + [4.0, 0.0]], [0.0, 1.0])
    assert not list(tmp_path.iterdir())
    write_path(tmp_path / "ok.json", scene, [q, q], [0.0, 1e9])
    assert read_path(tmp_path / "ok.json").t[-1] == 1e9


@pytest.mark.parametrize(("change", "field"), [
    (lambda d: (d["points"][0]["time_from_start"].update(sec=1_000_000_000),  # equal as floats
                d["points"][1]["time_from_start"].update(nanosec=1)), "time_from_start"),
    (lambda d: d.update(joint_names=[1, 2]), "joint_names"),
    (lambda d: d.update(joint_names=["a", "a"]), "joint_names"),
    (lambda d: d.update(joint_names=[f"j{k}" for k in range(100_000)]), "joint_names"),
])
def test_a_trajectory_with_decreasing_stamps_or_odd_joints_is_one_line(tmp_path, change, field):
    from cspace_assist.core.errors import PathFormatError
    from cspace_assist.core.trajectory import read_trajectory, write_trajectory

    scene = load_scene("open")
    file = tmp_path / "t.json"
    path = np.array([scene.start.config, scene.start.config + [0.3, 0.0]])
    write_trajectory(file, scene, path, max_velocity=1.0, max_acceleration=2.0)
    data = json.loads(file.read_text())
    data["points"] = data["points"][:2]
    data["points"][0]["time_from_start"] = {"sec": 0, "nanosec": 2}
    data["points"][1]["time_from_start"] = {"sec": 1_000_000_000, "nanosec": 2}
    file.write_text(json.dumps(data))
    read_trajectory(file)  # a valid one first
    change(data)
    file.write_text(json.dumps(data))
    with pytest.raises(PathFormatError, match=field):
        read_trajectory(file)


@pytest.mark.parametrize(("call", "match"), [
    (lambda s: __import__("cspace_assist").segment_is_free(s, ["a", 0], [1, 0]),
     "a configuration must be numbers"),
    (lambda s: __import__("cspace_assist").is_free(s, [object(), 0]),
     "a configuration must be numbers"),
    (lambda s: __import__("cspace_assist").Arm(links=("1", "1")), "must be numbers"),
    (lambda s: __import__("cspace_assist").Arm(links=(1.0, 0.8), link_radius=5),
     "the shortest link"),
    (lambda s: __import__("cspace_assist").Arm(links=(1.0, 1e3)), "must be in"),
    (lambda s: __import__("planners").time_optimum.optimal_in_time(
        load_scene("moving-gate"), horizon=float("nan")), "horizon must be in"),
    (lambda s: __import__("cspace_assist").core.spacetime.least_clearance(
        load_scene("moving-gate"), [0.0, float("nan")], [[0, 0], [0.1, 0]]), "finite"),
])
def test_the_library_refuses_what_the_validator_would_in_one_input_error(call, match):
    import cspace_assist.core.spacetime  # noqa: F401
    import planners.time_optimum  # noqa: F401 (the attribute the call reaches)

    with pytest.raises(InputError, match=match):
        call(load_scene("open"))


def test_duplicate_keys_in_a_scene_or_a_protocol_are_one_line(tmp_path):
    scene = tmp_path / "s.json"
    scene.write_text('{"format": "cspace-assist/scene@1", "name": "a", "name": "b"}')
    one_error_line(run("scene", "validate", scene), "the key 'name' appears twice")
    study = tmp_path / "study.json"
    study.write_text('{"format": "cspace-assist/study@1", "name": "s", "tasks": ["open"], '
                     '"tasks": ["paper-fig3"], "conditions": ["cspace"]}')
    result = run("study", "run", study, "--participant", "P1", "--simulated", "--out",
                 tmp_path / "o")
    assert result.exit_code == 2 and "the key 'tasks' appears twice" in result.output


def test_plot_of_a_five_link_plan_is_one_line_before_any_work(tmp_path):
    """plan --plot of a five-link arm ended in the map's InputError traceback (exit 1)."""
    result = run("plan", _five_links(tmp_path), "--planner", "rrtconnect", "--out",
                 tmp_path / "p.json", "--plot", tmp_path / "p.png")
    one_error_line(result, "--plot draws the path over the C-space map, of up to 4 joints")
    assert not (tmp_path / "p.json").exists()
