"""Fuzz: malformed and extreme scene and path files through the command line.

Every command answers with exit 0, 1 or 2 only, never a traceback, within a stated time, and
writes nothing outside --out. Bounds asserted per example: `SECONDS` of wall time, and the
peak resident memory during the example (Linux's high-water mark, reset before each one)
under `PEAK_BYTES`.
"""

import copy
import json
import math
import resource
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.apps.cli import app
from cspace_assist.core.scene_io import scene_to_dict
from cspace_assist.operators.session import OperatorSession

SECONDS = 30.0
PEAK_BYTES = 3 * 2**30

runner = CliRunner()

NASTY = st.one_of(
    st.floats(-2.5, 2.5), st.floats(-2.5, 2.5), st.floats(-2.5, 2.5),  # often still valid
    st.none(), st.booleans(), st.integers(-(10**30), 10**30),
    st.sampled_from([0, -1, 1e308, -1e308, 5e-324, 1e17, 1e-9, 10**400, math.nan, math.inf,
                     -math.inf, "", "../../ESCAPED", "/tmp/x", "a\nb", "[bold]x[/bold]", "é"]),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.lists(st.floats(-1e6, 1e6), max_size=4),
    st.lists(st.lists(st.floats(-5, 5), max_size=3), max_size=5),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
)
SCENE_FIELDS = [("format",), ("name",), ("arm",), ("arm", "l1"), ("arm", "l2"),
                ("arm", "link_radius"), ("obstacles",), ("obstacles", 0),
                ("obstacles", 0, "type"), ("obstacles", 0, "coordinates"),
                ("obstacles", 0, "coordinates", 0), ("obstacles", 0, "coordinates", 0, 1),
                ("obstacles", 0, "coordinates", 0, 1, 0), ("start",), ("start", "theta"),
                ("start", "theta", 0), ("target",), ("target", "theta", 1)]
PATH_FIELDS = [("format",), ("source",), ("control_mode",), ("samples",), ("samples", 0),
               ("samples", 0, "t"), ("samples", 1, "theta"), ("samples", 1, "theta", 0),
               ("samples", 2, "t"), ("metrics",), ("metrics", "moves_refused"),
               *[("scene", *f) for f in SCENE_FIELDS[:12]]]


def mutate(data, edits):
    """Apply (field path, value or None for delete) edits; paths that do not exist are skipped."""
    data = copy.deepcopy(data)
    for path, value, delete in edits:
        node = data
        for part in path[:-1]:
            try:
                node = node[part]
            except (KeyError, IndexError, TypeError):
                break
        else:
            try:
                if delete and isinstance(node, dict):
                    node.pop(path[-1], None)
                else:
                    node[path[-1]] = value
            except (IndexError, TypeError):
                pass
    return data


def edits(fields):
    delete = st.sampled_from([False] * 4 + [True])
    return st.lists(st.tuples(st.sampled_from(fields), NASTY, delete), max_size=3)


def encoded(data, garbage):
    text = json.dumps(data, allow_nan=True)
    if garbage == "utf16":
        return text.encode("utf-16")
    if garbage == "truncated":
        return text[: len(text) // 2].encode()
    return text.encode()


GARBAGE = st.sampled_from(["none"] * 10 + ["utf16", "truncated"])


def start_example() -> float:
    """Reset this process's resident high-water mark (Linux); return the time now."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass
    return time.perf_counter()


def example_peak_bytes() -> int:
    """Return the resident high-water mark since `start_example` (the process's, elsewhere)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def check(result, started):
    assert result.exit_code in (0, 1, 2), (result.exit_code, result.output)
    if result.exception is not None:
        assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.output
    assert time.perf_counter() - started < SECONDS
    assert example_peak_bytes() < PEAK_BYTES


def files_outside(root: Path, out: Path) -> set:
    return {p for p in root.rglob("*") if out not in p.parents and p != out}


@pytest.fixture(scope="module")
def base_scene():
    return scene_to_dict(load_scene("paper-fig3"))


@pytest.fixture(scope="module")
def base_path(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rec")
    session = OperatorSession(load_scene("paper-fig3"))
    for _ in range(4):
        session.request_config(session.config + [0.0, 0.05])
    session.export(folder / "rec.json")
    return json.loads((folder / "rec.json").read_text())


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits(SCENE_FIELDS), GARBAGE)
def test_scene_files_through_validate_cspace_and_plan(tmp_path_factory, base_scene, changes,
                                                       garbage):
    root = tmp_path_factory.mktemp("fuzz")
    scene = root / "scene.json"
    scene.write_bytes(encoded(mutate(base_scene, changes), garbage))
    out = root / "out"
    out.mkdir()
    before = files_outside(root, out)
    for args in (["scene", "validate", scene],
                 ["cspace", scene, "--out", out / "map.npy", "--resolution", "32"],
                 ["plan", scene, "--planner", "optimal", "--resolution", "32", "--out",
                  out / "p.json"],
                 ["plan", scene, "--planner", "rrtconnect", "--time-limit", "0.05", "--out",
                  out / "q.json"]):
        started = start_example()
        check(runner.invoke(app, [str(a) for a in args]), started)
    assert files_outside(root, out) == before


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits(PATH_FIELDS), GARBAGE)
def test_path_files_through_bench_operator(tmp_path_factory, base_path, changes, garbage):
    root = tmp_path_factory.mktemp("fuzz")
    suite = root / "suite"
    suite.mkdir()
    (suite / "open.json").write_text(json.dumps(scene_to_dict(load_scene("open"))))
    recording = root / "rec.json"
    recording.write_bytes(encoded(mutate(base_path, changes), garbage))
    out = root / "out"
    before = files_outside(root, out)
    started = start_example()
    result = runner.invoke(app, ["bench", "--suite", str(suite), "--planners", "rrt",
                                    "--runs", "1", "--time-limit", "0.05", "--no-simulated",
                                    "--operator", str(recording), "--out", str(out)])
    check(result, started)
    assert files_outside(root, out) == before




STUDY = {"format": "cspace-assist/study@1", "name": "fuzz", "tasks": ["open"],
         "conditions": ["cspace"], "practice": 0, "order": "fixed", "time_limit_s": 30}
TRIAL_FIELDS = [("format",), ("samples",), ("samples", 0, "t"), ("samples", 1, "theta"),
                ("samples", -1, "theta", 0), ("metrics",), ("metrics", "trial"),
                ("metrics", "condition"), ("metrics", "task"), ("metrics", "practice"),
                ("metrics", "participant"), ("metrics", "path_length"),
                ("metrics", "duration_s"), ("metrics", "valid"), ("metrics", "reached"),
                ("metrics", "simulated"), ("metrics", "moves_refused"),
                *[("scene", *f) for f in SCENE_FIELDS[:12]]]
PARTICIPANT_FIELDS = [("format",), ("position",), ("protocol",), ("study",)]


def simulated_study_files(root: Path, protocol: dict) -> dict:
    """Run ``protocol`` for one simulated participant in ``root``; return their files' JSON."""
    from cspace_assist.apps.study import run_study
    from cspace_assist.core.study_io import read_protocol

    (root / "study.json").write_text(json.dumps(protocol))
    run_study(read_protocol(root / "study.json"), root / "out", "P1", simulated=True)
    folder = root / "out" / "P1"
    return {f.name: json.loads(f.read_text()) for f in folder.glob("*.json")}


@pytest.fixture(scope="module")
def base_study(tmp_path_factory):
    """A protocol and one simulated participant's folder, as files to mutate."""
    return simulated_study_files(tmp_path_factory.mktemp("study"), STUDY)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits(TRIAL_FIELDS), st.lists(st.tuples(st.sampled_from(PARTICIPANT_FIELDS), NASTY,
                                               st.booleans()), max_size=1), GARBAGE)
def test_study_files_through_the_report_and_a_resumed_run(tmp_path_factory, base_study,
                                                          trial_changes, participant_changes,
                                                          garbage):
    root = tmp_path_factory.mktemp("fuzz")
    (root / "study.json").write_text(json.dumps(STUDY))
    folder = root / "out" / "P1"
    folder.mkdir(parents=True)
    trial = next(n for n in base_study if n != "participant.json")
    (folder / trial).write_bytes(encoded(mutate(base_study[trial], trial_changes), garbage))
    (folder / "participant.json").write_text(json.dumps(mutate(
        base_study["participant.json"], participant_changes)))
    before = files_outside(root, root / "out")
    results = []
    for args in (["study", "report", root / "out", "--protocol", root / "study.json"],
                 ["study", "run", root / "study.json", "--participant", "P1", "--out",
                  root / "out", "--simulated"]):
        started = start_example()
        results.append(runner.invoke(app, [str(a) for a in args]))
        check(results[-1], started)
    assert files_outside(root, root / "out") == before
    if not trial_changes and garbage == "none" and not participant_changes:
        assert results[0].exit_code == 0 and "left out" not in results[0].stderr


class _Peer:
    """A loopback peer that accepts connections and then says nothing, or sends garbage."""

    def __init__(self, reply: bytes | None):
        import socket
        import threading

        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.reply = reply
        self.held = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            self.held.append(conn)
            if self.reply is not None:
                try:
                    conn.sendall(self.reply)
                except OSError:
                    pass


@pytest.mark.parametrize("reply", [None, b"\xff" * 64, b"HTTP/1.1 200 OK\r\n\r\nhello",
                                   (2**60).to_bytes(8, "little") + b"x" * 32])
def test_a_scheduler_that_is_not_one_is_one_line_within_the_timeout(tmp_path, monkeypatch,
                                                                    reply):
    pytest.importorskip("distributed")
    from cspace_assist.apps import bench

    monkeypatch.setattr(bench, "CLUSTER_CONNECT_TIMEOUT_S", 3.0)
    peer = _Peer(reply)
    began = time.perf_counter()
    result = runner.invoke(app, ["bench", "--scheduler", f"tcp://127.0.0.1:{peer.port}",
                                 "--out", str(tmp_path / "o")])
    assert time.perf_counter() - began < 3.0 + 10.0
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --scheduler tcp://127.0.0.1:{peer.port}")
    peer.server.close()


@pytest.mark.parametrize("address", ["tls://127.0.0.1:8786", "ucx://127.0.0.1:8786",
                                     "127.0.0.1:8786", "tcp://host:port", "tcp://a b:1",
                                     "inproc://x", "tcp://\x1b[2J:1"])
def test_scheduler_addresses_other_than_tcp_are_one_line(tmp_path, address):
    result = runner.invoke(app, ["bench", "--scheduler", address, "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "tcp://HOST:PORT" in lines[0] and "\x1b" not in lines[0]


STUDY3D = {"format": "cspace-assist/study@1", "name": "fuzz 3-D", "tasks": ["ur5-shelf"],
           "conditions": ["cspace"], "practice": 0, "order": "fixed", "time_limit_s": 20}
TRIAL3D_FIELDS = [("format",), ("joints",), ("joints", 0), ("source",), ("scene",),
                  ("scene", "format"), ("scene", "arm"), ("scene", "arm", "urdf"),
                  ("scene", "arm", "joints"), ("scene", "obstacles", 0, "pose", "xyz"),
                  ("scene", "obstacles", 0, "mesh"), ("samples",), ("samples", 0),
                  ("samples", 0, "t"), ("samples", 1, "theta"), ("samples", -1, "theta", 0),
                  ("metrics",), ("metrics", "trial"), ("metrics", "path_length"),
                  ("metrics", "moves_refused"), ("metrics", "protocol")]


@pytest.fixture(scope="module")
def base_study3d(tmp_path_factory):
    """A 3-D protocol and one simulated participant's trial file, to mutate."""
    return simulated_study_files(tmp_path_factory.mktemp("study3d"), STUDY3D)


@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits(TRIAL3D_FIELDS), GARBAGE)
def test_3d_trial_files_through_the_report_and_the_replay(tmp_path_factory, base_study3d,
                                                          changes, garbage):
    root = tmp_path_factory.mktemp("fuzz3d")
    (root / "study.json").write_text(json.dumps(STUDY3D))
    folder = root / "out" / "P1"
    folder.mkdir(parents=True)
    for name, data in base_study3d.items():
        trial = name.startswith("001")
        (folder / name).write_bytes(encoded(mutate(data, changes), garbage) if trial
                                    else json.dumps(data).encode())
    before = files_outside(root, root / "report")
    trial = folder / "001-trial-cspace-task1.json"
    for args in (["study", "report", str(root / "out"), "--protocol", str(root / "study.json")],
                 ["replay", str(trial), "--scene", "ur5-shelf"], ["replay", str(trial)]):
        started = start_example()
        check(runner.invoke(app, args), started)
    assert files_outside(root, root / "report") == before
