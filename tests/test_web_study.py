"""A study served to browsers: the participant's way through it, and what the server refuses.

Driven with Starlette's test client (no network): consent, instructions, a trial steered by
keys that ends when its time is up, the completion code, and the trial file that `study
report` reads; hostile ids, another participant's address, a second browser or tab.
"""

import asyncio
import json
import time

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from cspace_assist.apps.study_report import read_trials, study_report
from cspace_assist.apps.web_server import REFUSED
from cspace_assist.apps.web_study import SESSION_COOKIE, STORE_FILE, served_study_app
from cspace_assist.core.study_io import read_protocol

from common import Restricted


@pytest.fixture()
def protocol(tmp_path):
    file = tmp_path / "study.json"
    file.write_text(json.dumps({
        "format": "cspace-assist/study@1", "name": "served", "tasks": ["open"],
        "conditions": ["cspace"], "time_limit_s": 1.5, "consent": "Do you agree? <b>no markup</b>",
        "instructions": "Steer to T.", "completion_code": "C0DE-42",
        "id_parameters": ["participant", "PROLIFIC_PID"]}))
    return read_protocol(file)


def test_a_participant_agrees_reads_does_the_trial_and_gets_the_code(protocol, tmp_path):
    out = tmp_path / "out"
    client = TestClient(served_study_app(protocol, out))
    page = client.get("/?PROLIFIC_PID=P1")
    assert page.status_code == 200 and SESSION_COOKIE in page.cookies
    assert "httponly" in page.headers["set-cookie"].lower()
    state = client.get("/state").json()
    assert state["stage"] == "consent" and state["consent"].endswith("<b>no markup</b>")
    assert client.post("/begin").status_code == 403  # consent first
    assert client.post("/agree").json()["stage"] == "instructions"
    assert client.post("/begin").json()["stage"] == "trials"
    with client.websocket_connect("/ws") as ws:
        frame = ws.receive_json()
        assert frame["instruction"].startswith("Trial 1 of 1")
        for _ in range(3):
            ws.send_text(json.dumps({"type": "key", "key": "right"}))
            ws.receive_json()
            ws.send_text(json.dumps({"type": "keyup", "key": "right"}))
            ws.receive_json()
        for _ in range(400):  # at most 20 s of ticks: the time is up after 1.5 s
            frame = ws.receive_json()
            if frame.get("over"):
                break
        assert frame["over"] and "TIME IS UP" in frame["instruction"]
        ws.send_text(json.dumps({"type": "key", "key": "space"}))  # goes on: the end
        for _ in range(400):
            frame = ws.receive_json()
            if frame["type"] == "done":
                break
    assert frame == {"type": "done", "problem": "", "completion_code": "C0DE-42"}
    assert client.get("/state").json()["stage"] == "done"
    rows, problems = read_trials(out, protocol)
    assert problems == [] and len(rows) == 1 and rows[0]["participant"] == "P1"
    assert not rows[0]["reached"] and rows[0]["duration_s"] == pytest.approx(1.5, abs=0.2)
    assert study_report(rows)["table1"]["cspace"]["trials"] == 1
    assert (out / STORE_FILE).exists()


@pytest.mark.parametrize("query, status", [
    ("?participant=../../etc", 400), ("?participant=" + "x" * 65, 400),
    ("?participant=A&PROLIFIC_PID=B", 400)])
def test_an_id_that_could_name_a_path_or_two_ids_are_refused(protocol, tmp_path, query, status):
    client = TestClient(served_study_app(protocol, tmp_path / "out"))
    page = client.get("/" + query)
    assert page.status_code == status and SESSION_COOKIE not in page.cookies
    assert not (tmp_path / "out" / "etc").exists()


def test_a_browser_acts_for_its_own_participant_only(protocol, tmp_path):
    app = served_study_app(protocol, tmp_path / "out")
    first, second = TestClient(app), TestClient(app)
    assert first.get("/?participant=P1").status_code == 200
    assert first.get("/?participant=P2").status_code == 403  # this browser is P1
    assert second.get("/?participant=P1").status_code == 403  # P1 is in another browser
    assert second.get("/state").status_code == 403  # no session: nothing to read
    first.cookies.clear()
    first.cookies.set(SESSION_COOKIE, "forged-token")
    assert first.get("/state").status_code == 403


def test_the_trials_socket_needs_a_participant_in_the_trials_and_one_tab(protocol, tmp_path):
    app = served_study_app(protocol, tmp_path / "out")
    stranger, client = TestClient(app), TestClient(app)
    with pytest.raises(WebSocketDisconnect) as refused:
        with stranger.websocket_connect("/ws") as ws:
            ws.receive_json()
    assert refused.value.code == REFUSED
    client.get("/?participant=P7")
    with pytest.raises(WebSocketDisconnect):  # consent not given yet
        with client.websocket_connect("/ws") as ws:
            ws.receive_json()
    client.post("/agree")
    client.post("/begin")
    with client.websocket_connect("/ws") as ws:
        ws.receive_json()
        with pytest.raises(WebSocketDisconnect) as refused:
            with client.websocket_connect("/ws") as second:
                second.receive_json()
        assert "another tab" in refused.value.reason
    with client.websocket_connect("/ws") as ws:  # a reload comes back to the trial
        assert ws.receive_json()["instruction"].startswith("Trial 1 of 1")


def _to_the_end(ws, frame):
    """Receive frames until the trial's time is up, go on (space), and return the last."""
    for _ in range(400):  # at most 20 s of ticks
        if frame.get("over"):
            break
        frame = ws.receive_json()
    ws.send_text(json.dumps({"type": "key", "key": "space"}))
    for _ in range(400):
        frame = ws.receive_json()
        if frame["type"] == "done":
            return frame
    raise AssertionError("the study did not end")


@pytest.mark.parametrize("policy", ["continue", "restart"])
def test_a_reload_continues_or_restarts_the_trial_as_the_protocol_says_recorded_either_way(
        tmp_path, policy):
    from cspace_assist import read_path

    file = tmp_path / "study.json"
    file.write_text(json.dumps({
        "format": "cspace-assist/study@1", "name": "reloads", "tasks": ["open"],
        "conditions": ["cspace"], "time_limit_s": 1.5, "on_reload": policy}))
    protocol = read_protocol(file)
    out = tmp_path / "out"
    client = TestClient(served_study_app(protocol, out))
    client.get("/?participant=P3")
    client.post("/agree")
    client.post("/begin")
    with client.websocket_connect("/ws") as ws:  # steer a little, then the page goes
        ws.receive_json()
        ws.send_text(json.dumps({"type": "key", "key": "right"}))
        ws.receive_json()
        ws.send_text(json.dumps({"type": "keyup", "key": "right"}))
        assert "length   0.020 rad" in ws.receive_json()["status"]  # one step made
    with client.websocket_connect("/ws") as ws:  # the reload
        frame = ws.receive_json()
        assert frame["instruction"].startswith("Trial 1 of 1")
        assert _to_the_end(ws, frame)["type"] == "done"
    person = out / "P3"
    (trial,) = person.glob("*-task1.json")
    record = read_path(trial)
    assert record.metrics["served"] and record.metrics["reconnects"] == 1
    attempts = sorted(person.glob("*-attempt-*.json"))
    if policy == "continue":  # one recording, the moves before the reload in it
        assert record.metrics["restarts"] == 0 and attempts == []
        assert len(record.t) > 1
    else:  # the attempt kept as it stood, the trial given afresh from its start
        assert record.metrics["restarts"] == 1 and [a.name for a in attempts] == [
            trial.name.replace(".json", "-attempt-1.json")]
        kept = read_path(attempts[0])
        assert kept.metrics["attempt"] == 1  # with the step made before the reload
        assert kept.metrics["path_length"] == pytest.approx(0.02)
        assert record.metrics["path_length"] == 0.0  # afresh: nothing steered after it
    rows, problems = read_trials(out, protocol)  # the report reads the trial, not the attempt
    assert problems == [] and len(rows) == 1


def test_a_server_killed_mid_trial_restarts_that_trial_and_keeps_the_files_whole(tmp_path):
    """SIGKILL in the second trial: the first trial's file is whole, the second has none;
    the server started again knows the browser (its token in serve.sqlite) and gives the
    second trial afresh (the trial in progress is lost with the process: restarted)."""
    import http.client
    import signal
    import subprocess
    import sys

    from websockets.sync.client import connect

    from cspace_assist import read_path
    from cspace_assist.apps.web_server import free_port

    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "killed",
                                "tasks": ["open"], "conditions": ["cspace", "wspace-joint"],
                                "time_limit_s": 1.0}))
    out, port = tmp_path / "out", free_port()

    def start():
        server = subprocess.Popen([sys.executable, "-m", "cspace_assist", "study", "serve",
                                   str(file), "--out", str(out), "--port", str(port)],
                                  stdout=subprocess.PIPE, text=True)
        assert server.stdout.readline().startswith("serving 'killed'")
        return server

    def frames_until(ws, done):
        for _ in range(1000):  # at most 50 s of ticks
            frame = json.loads(ws.recv(timeout=20))
            if done(frame):
                return frame
        raise AssertionError("no such frame")

    server = start()
    try:
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=20)
        connection.request("GET", "/?participant=K1")
        response = connection.getresponse()
        response.read()
        cookie = response.getheader("set-cookie").split(";")[0]
        for path in ("/agree", "/begin"):
            connection.request("POST", path, headers={"Cookie": cookie})
            connection.getresponse().read()
        with connect(f"ws://127.0.0.1:{port}/ws", additional_headers={"Cookie": cookie}) as ws:
            frames_until(ws, lambda f: f.get("over"))
            ws.send(json.dumps({"type": "key", "key": "space"}))
            frames_until(ws, lambda f: f.get("instruction", "").startswith("Trial 2 of 2"))
            server.send_signal(signal.SIGKILL)
            server.wait(timeout=20)
        written = sorted(p.name for p in (out / "K1").glob("0*.json"))
        assert len(written) == 1 and read_path(out / "K1" / written[0]).metrics["trial"] == 1
        server = start()
        with connect(f"ws://127.0.0.1:{port}/ws", additional_headers={"Cookie": cookie}) as ws:
            again = frames_until(ws, lambda f: True)
            assert again["instruction"].startswith("Trial 2 of 2") and len(again["trace"]) == 1
            frames_until(ws, lambda f: f.get("over"))
            ws.send(json.dumps({"type": "key", "key": "space"}))
            assert frames_until(ws, lambda f: f["type"] == "done")["problem"] == ""
    finally:
        server.kill()
        server.wait()
    rows, problems = read_trials(out, read_protocol(file))
    assert problems == [] and sorted(r["trial"] for r in rows) == [1, 2]


def test_a_fault_of_the_server_ends_without_the_completion_code(protocol, tmp_path,
                                                                monkeypatch):
    from cspace_assist.apps import web_study

    def broken(*args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(web_study, "trial_lock", broken)
    client = TestClient(served_study_app(protocol, tmp_path / "out"))
    client.get("/?participant=F1")
    client.post("/agree")
    client.post("/begin")
    with client.websocket_connect("/ws") as ws:
        done = ws.receive_json()
    assert done["type"] == "done" and done["completion_code"] == ""
    assert "the server failed" in done["problem"]
    assert client.get("/state").json()["stage"] == "trials"  # not done: not all recorded


@pytest.mark.parametrize("value", ["sometimes", ["restart"], 1])
def test_a_reload_policy_other_than_continue_or_restart_is_refused_naming_the_field(tmp_path,
                                                                                   value):
    from cspace_assist.core.study_io import StudyError

    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "x",
                                "tasks": ["open"], "conditions": ["cspace"],
                                "time_limit_s": 10, "on_reload": value}))
    with pytest.raises(StudyError) as caught:
        read_protocol(file)
    assert [field for field, _ in caught.value.problems] == ["on_reload"]


class _Page(Restricted):
    """A console reached as the page reaches it: every input sent as the page sends it (JSON,
    then `parse_input` and `apply_input`, as the server does), its result never returned;
    the clock, the ticks, the views and the trial's file are the server's."""

    reachable = frozenset({"clock", "tick", "view", "shade", "export_trial"})
    who = "a page"

    def _send(self, message):
        from cspace_assist.apps.web_wire import apply_input, parse_input

        apply_input(self.console, parse_input(json.dumps(message)))

    def press(self, pane, point, *, button=1, shift=False):
        self._send({"type": "press", "pane": pane, "point": [float(v) for v in point],
                    "button": button, "shift": shift})

    def drag(self, pane, point, *, shift=False):
        self._send({"type": "drag", "pane": pane, "point": [float(v) for v in point],
                    "shift": shift})

    def release(self, pane=None):
        self._send({"type": "release", "pane": pane})

    def scroll(self, pane, notches):
        self._send({"type": "scroll", "pane": pane, "notches": int(notches)})

    def key(self, key):
        self._send({"type": "key", "key": key})


class _Scripted(_Page):
    """A page that writes down what it sends, and when its console ticks, as it goes: the
    script a scripted page replays (entries: the clock, and the input or None for a tick)."""

    def __init__(self, console, script):
        super().__init__(console)
        object.__setattr__(self, "script", script)

    def _send(self, message):
        self.script.append((self.console.clock(), message))
        super()._send(message)

    def tick(self):
        self.script.append((self.console.clock(), None))
        return self.console.tick()


class _SimulatedTime:
    """The served trials' clocks and ticks as a scripted page replays a simulated run: a
    fresh clock per trial (`trial_clock`), moved by the page (`move_to`), a tick after each
    move, as the simulated participants' `next_update` ticks."""

    def __init__(self):
        self.clocks = []
        self._ticks = None  # (the server's event loop, the page's inbox)

    def trial_clock(self):
        from cspace_assist.operators.hand import SimulatedClock

        self.clocks.append(SimulatedClock())
        self._ticks = None  # until its console started (its ticker starts then)
        return self.clocks[-1]

    async def ticker(self, console, inbox):
        self._ticks = (asyncio.get_running_loop(), inbox)
        await asyncio.Event().wait()  # no tick but the page's moves of the clock

    def move_to(self, t):
        for _ in range(5000):  # the trial's ticker starts once its console started
            if self._ticks is not None:
                break
            time.sleep(0.001)
        self.clocks[-1].now = t
        loop, inbox = self._ticks
        loop.call_soon_threadsafe(inbox.tick)


def _replay(ws, simulated, script, frame):
    """Replay one trial's ``script`` on the page's websocket from its first ``frame``, close
    the trial (space), and return the next trial's first frame or the end."""
    for stamp, (t, message) in enumerate(script, start=1):
        if message is None:
            simulated.move_to(t)
            if frame["ticking"]:  # the server sends a frame for each tick it needs
                frame = ws.receive_json()
                assert "stamp" not in frame
        else:
            assert t == simulated.clocks[-1].now
            ws.send_text(json.dumps({**message, "stamp": stamp}))
            frame = ws.receive_json()
            assert frame["stamp"] == stamp
    assert frame["over"] and not frame["closed"]  # the trial ended as it did on its console
    ws.send_text(json.dumps({"type": "key", "key": "space"}))  # goes on: the next trial
    assert ws.receive_json()["closed"] and ws.receive_json()["closed"]
    return ws.receive_json()


def test_study_report_is_the_same_when_scripted_pages_replay_the_simulated_participants(
        tmp_path, monkeypatch):
    """`study run`'s simulated participants, and pages that send their inputs over the served
    study's websockets at their times: the same trials, and `study report` the same tables."""
    from cspace_assist.apps.study import run_study
    from cspace_assist.operators import hand

    file = tmp_path / "study.json"
    file.write_text(json.dumps({
        "format": "cspace-assist/study@1", "name": "served and run", "practice": 0,
        "tasks": ["paper-fig3", "three-link-demo"], "conditions": ["cspace", "wspace"],
        "time_limit_s": 10, "completion_code": "SAME-1"}))
    protocol = read_protocol(file)
    scripts = {"P1": []}  # one: two simulated W-space participants may steer alike (a copy)
    real = hand.Console
    for who, trials in scripts.items():
        def scripted(*args, trials=trials, **kwargs):
            trials.append([])
            return _Scripted(real(*args, **kwargs), trials[-1])

        monkeypatch.setattr(hand, "Console", scripted)
        run_study(protocol, tmp_path / "run", who, simulated=True)
    monkeypatch.setattr(hand, "Console", real)

    simulated = _SimulatedTime()
    app = served_study_app(protocol, tmp_path / "served", trial_clock=simulated.trial_clock,
                           ticker=simulated.ticker)
    for who, trials in scripts.items():
        client = TestClient(app)
        client.get(f"/?participant={who}")
        client.post("/agree")
        client.post("/begin")
        with client.websocket_connect("/ws") as ws:
            frame = ws.receive_json()
            for script in trials:
                assert frame["type"] == "view" and frame["trace_from"] == 0
                frame = _replay(ws, simulated, script, frame)
        assert frame == {"type": "done", "problem": "", "completion_code": "SAME-1"}
    tables = []
    for folder in ("run", "served"):
        rows, problems = read_trials(tmp_path / folder, protocol)
        assert problems == [] and len(rows) == 4
        tables.append((rows, study_report(rows)))
    (run, run_report), (served, served_report) = tables
    for report in (run_report, served_report):  # a server cannot know its pages' people
        report["trials"] = [{**row, "simulated": None} for row in report["trials"]]
    assert json.dumps(run_report, sort_keys=True, default=str) == json.dumps(
        served_report, sort_keys=True, default=str)
    assert [(r["path_length"], r["duration_s"], r["reached"]) for r in run] == [
        (r["path_length"], r["duration_s"], r["reached"]) for r in served]
    assert all(r["simulated"] for r in run) and not any(r["simulated"] for r in served)
    assert sum(len(script) for trials in scripts.values() for script in trials) > 100
