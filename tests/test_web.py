"""The operator's page: frames out, inputs in, through the server's console (no browser here).

The wire is checked field by field (hostile input), the page's token and origin guard the
websocket, a W-space-only console sends no C-space, and held keys steer the arm in the server.
"""

import json

import numpy as np
import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from cspace_assist import load_scene, path_is_free
from cspace_assist.apps.web_server import MAX_INPUTS_PER_S, REFUSED, local_app
from cspace_assist.apps.web_wire import MAX_INPUT_BYTES, Frames, WireError, parse_input
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.session import OperatorSession

TOKEN = "t0ken-for-tests"


def client_of(console):
    return TestClient(local_app(console, TOKEN))


def test_the_page_needs_its_token():
    client = client_of(Console(OperatorSession(load_scene("open"), resolution=64)))
    assert client.get("/").status_code == 403
    assert client.get("/?token=wrong").status_code == 403
    page = client.get(f"/?token={TOKEN}")
    assert page.status_code == 200 and "<canvas" in page.text
    assert "default-src 'self'" in page.headers["content-security-policy"]
    assert "new WebSocket" in client.get("/page.js").text


@pytest.mark.parametrize("url, headers", [
    ("/ws", {}), ("/ws?token=wrong", {}),
    (f"/ws?token={TOKEN}", {"origin": "http://evil.example"})])
def test_a_websocket_without_the_token_or_from_another_origin_is_refused(url, headers):
    client = client_of(Console(OperatorSession(load_scene("open"), resolution=64)))
    with pytest.raises(WebSocketDisconnect) as refused:
        with client.websocket_connect(url, headers=headers) as ws:
            ws.receive_json()
    assert refused.value.code == REFUSED


def test_keys_sent_from_the_page_steer_the_arm_in_the_server_and_frames_follow():
    session = OperatorSession(load_scene("open"), resolution=64)
    console = Console(session)
    with client_of(console).websocket_connect(f"/ws?token={TOKEN}",
                                              headers={"origin": "http://testserver"}) as ws:
        first = ws.receive_json()
        assert first["panes"] == ["wspace", "cspace"] and "png" in first["cspace"]
        assert len(first["trace"]) == 1
        assert len(first["world"]["obstacles"]) == len(session.scene.obstacles)
        ws.send_text(json.dumps({"type": "start"}))
        ws.receive_json()
        for _ in range(3):
            ws.send_text(json.dumps({"type": "key", "key": "right"}))
            frame = ws.receive_json()
            ws.send_text(json.dumps({"type": "keyup", "key": "right"}))
            ws.receive_json()
        assert "cspace" not in frame  # the map did not change: not sent again
    t, theta = session.samples
    assert len(theta) == 4 and path_is_free(session.scene, theta)
    np.testing.assert_allclose(theta[-1] - theta[0], [3 * session.step, 0.0], atol=1e-12)
    assert frame["trace_from"] + len(frame["trace"]) <= 4


def test_a_wspace_trial_s_page_receives_no_cspace_data():
    console = Console(OperatorSession(load_scene("paper-fig3"), resolution=64),
                      trial=TrialLock(("joint", "tip"), "Trial 1 of 2: W-space", 60.0,
                                      ("wspace",)))
    with client_of(console).websocket_connect(f"/ws?token={TOKEN}") as ws:
        frames = [ws.receive_json()]
        ws.send_text(json.dumps({"type": "press", "pane": "cspace", "point": [1.0, 1.0]}))
        frames.append(ws.receive_json())
    wire = json.dumps(frames)
    assert all(f["panes"] == ["wspace"] for f in frames)
    assert "cspace" not in frames[0] and "overview" not in wire and "png" not in wire
    assert "C-space is not shown in this trial" in frames[1]["status"][-1]


def test_a_second_page_is_refused_while_the_first_is_open():
    client = client_of(Console(OperatorSession(load_scene("open"), resolution=64)))
    with client.websocket_connect(f"/ws?token={TOKEN}") as first:
        first.receive_json()
        with pytest.raises(WebSocketDisconnect) as refused:
            with client.websocket_connect(f"/ws?token={TOKEN}") as second:
                second.receive_json()
        assert refused.value.code == REFUSED and "another page" in refused.value.reason


@pytest.mark.parametrize("raw, field", [
    ("not json", "not JSON"),
    ("[1, 2]", "input type"),
    ('{"type": "delete-files"}', "input type"),
    ('{"type": "key", "key": "../../etc"}', "input key"),
    ('{"type": "key", "key": "right", "metrics": {"reached": true}}', "unknown field"),
    ('{"type": "press", "pane": "cspace", "point": [NaN, 0]}', "input point"),
    ('{"type": "press", "pane": "cspace", "point": [1e300, 0]}', "input point"),
    ('{"type": "press", "pane": "cspace", "point": [1, 2, 3]}', "input point"),
    ('{"type": "press", "pane": "cspace", "point": [1, 2], "button": 9}', "input button"),
    ('{"type": "scroll", "pane": "cspace", "notches": 100000}', "input notches"),
    ('{"type": "scroll", "pane": "cspace", "notches": true}', "input notches"),
    ('{"type": "target", "text": "' + "1" * 81 + '"}', "input text"),
    ('{"type": "target", "text": "0.2,\\u001b[2J 1.4"}', "input text"),
    ('{"type": "target", "text": 0.2}', "input text"),
    ("[" * 100000 + "]" * 100000, "bytes"),
])
def test_hostile_inputs_are_refused_naming_the_field(raw, field):
    with pytest.raises(WireError, match=field):
        parse_input(raw)


def test_a_page_that_sends_garbage_or_floods_is_cut_off_with_the_reason():
    session = OperatorSession(load_scene("open"), resolution=64)
    client = client_of(Console(session))
    with client.websocket_connect(f"/ws?token={TOKEN}") as ws:
        ws.receive_json()
        ws.send_text('{"type": "key", "key": "right", "reached": true}')
        with pytest.raises(WebSocketDisconnect) as cut:
            ws.receive_json()
    assert cut.value.code == REFUSED and "unknown field 'reached'" in cut.value.reason
    assert session.sample_count == 1  # nothing it sent moved the arm
    with client.websocket_connect(f"/ws?token={TOKEN}") as ws:
        ws.receive_json()
        with pytest.raises(WebSocketDisconnect) as cut:
            for _ in range(MAX_INPUTS_PER_S + 1):
                ws.send_text('{"type": "keyup", "key": "left"}')
                ws.receive_json()
    assert "inputs a second" in cut.value.reason
    with client.websocket_connect(f"/ws?token={TOKEN}") as ws:
        ws.receive_json()
        ws.send_bytes(b"\x00" * 10)
        with pytest.raises(WebSocketDisconnect) as cut:
            ws.receive_json()
    assert "binary" in cut.value.reason


def test_a_frame_sends_the_large_parts_only_when_they_change():
    console = Console(OperatorSession(load_scene("paper-fig3"), resolution=64))
    frames = Frames()
    first, second = frames.frame(console.view()), frames.frame(console.view())
    assert "cspace" in first and "world" in first
    assert "cspace" not in second and "world" not in second
    assert second["trace_from"] == 1 and second["trace"] == []
    console.key("right")
    console.key_release("right")
    moved = frames.frame(console.view())
    assert moved["trace_from"] == 1 and len(moved["trace"]) == 1
    console.key("r")  # start over: the whole trace again
    assert frames.frame(console.view())["trace_from"] == 0
    assert len(json.dumps(second)) < MAX_INPUT_BYTES * 4


def test_draw_web_serves_the_page_on_loopback_until_q(tmp_path):
    """End to end: the command prints the page's address, a client steers and closes it with
    q, the command ends by itself and saves the recording."""
    import subprocess
    import sys

    from websockets.sync.client import connect

    from cspace_assist import read_path
    from cspace_assist.apps.web_server import free_port

    record = tmp_path / "run.json"
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "cspace_assist", "draw", "open", "--web",
                             "--no-browser", "--port", str(port), "--record", str(record)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()  # the page's address, once the server listens
        assert line.startswith("the operator's page: http://127.0.0.1:")
        url = line.split(": ", 1)[1].strip()
        with connect(url.replace("http://", "ws://").replace("/?token=", "/ws?token="),
                     open_timeout=10) as ws:
            assert json.loads(ws.recv(timeout=10))["type"] == "view"
            for message in ({"type": "start"}, {"type": "key", "key": "up"},
                            {"type": "keyup", "key": "up"}, {"type": "key", "key": "q"}):
                ws.send(json.dumps(message))
                ws.recv(timeout=10)
        assert proc.wait(timeout=20) == 0
    finally:
        proc.kill()
        proc.wait()
    saved = read_path(record)
    assert saved.metrics["valid"] and path_is_free(saved.scene, saved.theta)
    assert len(saved.theta) == 2 and saved.theta[1, 1] > saved.theta[0, 1]


def test_a_stick_steers_at_a_speed_proportional_to_its_deflection():
    """Half the deflection beyond the dead zone, half a step an update; centred, the arm
    stops; the same steering input as the held keys (the console's key rate)."""
    from cspace_assist.operators.hand import SimulatedClock
    from cspace_assist.operators.steering import STICK_DEAD_ZONE

    clock = SimulatedClock()
    session = OperatorSession(load_scene("open"), resolution=64, clock=clock)
    console = Console(session, clock=clock)
    half = STICK_DEAD_ZONE + (1 - STICK_DEAD_ZONE) / 2
    console.stick(np.array([half, 0.0]))
    assert console.view().ticking
    for _ in range(10):
        clock.now += 1 / console.key_rate
        console.tick()
    console.stick(np.array([0.05, 0.0]))  # inside the dead zone: centred
    assert not console.view().ticking
    clock.now += 1 / console.key_rate
    console.tick()
    t, theta = session.samples
    assert len(theta) == 11
    np.testing.assert_allclose(np.diff(theta[:, 0]), session.step / 2, rtol=1e-9)
    assert path_is_free(session.scene, theta)


@pytest.mark.parametrize("axes", ["[2, 0]", "[0]", "[0, 0, 0, 0]", '["a", 0]', "[NaN, 0]"])
def test_a_stick_out_of_its_range_is_refused(axes):
    with pytest.raises(WireError, match="input axes"):
        parse_input('{"type": "stick", "axes": ' + axes + '}')


def test_a_port_in_use_is_one_line_and_exit_2(tmp_path):
    import socket
    import subprocess
    import sys

    protocol = tmp_path / "study.json"
    protocol.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "x",
                                    "tasks": ["open"], "conditions": ["cspace"]}))
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = str(taken.getsockname()[1])
        for command in (["study", "serve", str(protocol), "--out", str(tmp_path / "out"),
                         "--port", port], ["draw", "open", "--web", "--no-browser", "--port",
                                           port]):
            result = subprocess.run([sys.executable, "-m", "cspace_assist", *command],
                                    capture_output=True, text=True, timeout=60)
            assert result.returncode == 2 and result.stdout == ""
            assert result.stderr.count("\n") == 1 and "Address already in use" in result.stderr


def test_a_page_cut_off_is_logged_with_its_reason(caplog):
    import logging

    client = client_of(Console(OperatorSession(load_scene("open"), resolution=64)))
    with caplog.at_level(logging.WARNING, logger="cspace_assist.web"):
        with client.websocket_connect(f"/ws?token={TOKEN}") as ws:
            ws.receive_json()
            ws.send_text('{"type": "key", "key": "\\u0007bell"}')
            with pytest.raises(WebSocketDisconnect):
                ws.receive_json()
    (line,) = [r.getMessage() for r in caplog.records if r.name == "cspace_assist.web"]
    assert line.startswith("cut off ") and "input key" in line and "\x07" not in line


def test_a_three_link_frame_carries_the_slice_and_the_overview():
    console = Console(OperatorSession(load_scene("three-link-demo"), resolution=32))
    frame = Frames().frame(console.view())
    assert frame["panes"] == ["wspace", "cspace", "overview"]
    assert len(frame["overview"]["png"]) == 8 and frame["overview"]["turned"] == 2
    assert frame["cspace"]["resolution"] == 32 and len(frame["trace"][0]) == 3


def test_a_page_that_reads_no_frames_is_cut_off_and_logged(monkeypatch, caplog):
    """A silent socket: its first frame never goes out. After SEND_TIMEOUT_S the
    conversation ends, the socket is closed with the reason, and the log says so."""
    import asyncio
    import logging

    from cspace_assist.apps import web_server

    monkeypatch.setattr(web_server, "SEND_TIMEOUT_S", 0.2)

    class Silent:  # reads nothing and sends nothing, for ever
        client = None
        closed_with = None

        async def receive(self):
            await asyncio.sleep(3600)

        async def send_json(self, data):
            await asyncio.sleep(3600)

        async def close(self, code=1000, reason=""):
            self.closed_with = (code, reason)

    async def run():
        ws = Silent()
        inbox = web_server.Inbox(ws)
        began = asyncio.get_running_loop().time()
        ended = await web_server.converse(ws, Console(OperatorSession(load_scene("open"),
                                                                      resolution=32)), inbox)
        inbox.close()
        return ended, ws.closed_with, asyncio.get_running_loop().time() - began

    with caplog.at_level(logging.WARNING, logger="cspace_assist.web"):
        ended, closed_with, seconds = asyncio.run(run())
    assert ended is False and closed_with == (REFUSED, "the page reads no frames")
    assert 0.2 <= seconds < 2.0
    assert any("read no frame" in r.getMessage() for r in caplog.records)


def test_shift_held_on_a_three_link_tip_drag_turns_the_tip_s_orientation_from_the_page():
    from cspace_assist.apps.web_wire import apply_input, parse_input
    from cspace_assist.core.arm import tip_from_config

    session = OperatorSession(load_scene("three-link-demo"), resolution=16, mode="tip")
    console = Console(session)
    tip = tip_from_config(session.scene.arm, session.config)
    phi = float(session.config.sum())
    for kind, point in (("press", tip), ("drag", tip + [0.0, 0.3])):
        message = {"type": kind, "pane": "wspace", "point": point.tolist(), "shift": True}
        apply_input(console, parse_input(json.dumps(
            message | ({"button": 2} if kind == "press" else {}))))
    assert session.sample_count > 1 and abs(float(session.config.sum()) - phi) > 1e-6
    np.testing.assert_allclose(tip_from_config(session.scene.arm, session.config), tip,
                               atol=1e-6)  # the tip held, the hand turned about it
    assert parse_input('{"type": "drag", "pane": "wspace", "point": [0, 0], "shift": 1}')[
        "shift"] is False  # only true is shift
