"""The operator's figure in a real window: Xvfb, the TkAgg backend, xdotool for the mouse.

Skipped where Xvfb, xdotool or ImageMagick's ``import`` is missing; ``.ci/run`` installs them.
Set CSPACE_ASSIST_SCREENSHOT to a path to keep the screenshot.
"""

import json
import os
import select
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from matplotlib.image import imread

from cspace_assist import read_path
from cspace_assist.core.path_io import read_path_csv

TOOLS = ("Xvfb", "xdotool", "import")
pytestmark = pytest.mark.skipif(not all(shutil.which(t) for t in TOOLS),
                                reason="needs Xvfb, xdotool and ImageMagick (see .ci/run)")


def xdotool(*args, env):
    run = subprocess.run(["xdotool", *map(str, args)], env=env, capture_output=True, text=True,
                         timeout=30)
    assert run.returncode == 0, f"xdotool {' '.join(map(str, args))}: {run.stderr.strip()}"
    return run.stdout


def wait_for(condition, seconds=15.0):
    """Poll ``condition`` until it holds or ``seconds`` pass; return its last value."""
    deadline = time.monotonic() + seconds
    while not (held := condition()) and time.monotonic() < deadline:
        time.sleep(0.1)
    return held


def screenshot(path, env):
    subprocess.run(["import", "-window", "root", str(path)], env=env, check=True, timeout=30)
    return imread(str(path))


def find_cpoint(image, left):
    """The C-point: the arm's blue (#2b83ba) in the right half of the window."""
    rgb = image[..., :3]
    blue = np.all(np.abs(rgb - np.array([0x2B, 0x83, 0xBA]) / 255) < 0.06, axis=-1)
    blue[:, :left] = False
    ys, xs = np.nonzero(blue)
    assert len(xs), "no C-point on the screen"
    return int(np.median(xs)), int(np.median(ys))


@pytest.fixture
def display():
    """A fresh Xvfb on a display number it picks itself (so no stale lock gets in the way)."""
    read_end, write_end = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write_end), "-screen", "0",
                               "1600x1000x24", "-nolisten", "tcp"], pass_fds=(write_end,),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_end)
    with os.fdopen(read_end) as announced:
        ready, _, _ = select.select([announced], [], [], 30)
        number = announced.readline().strip() if ready else ""
    assert number, "Xvfb did not start"
    yield {**os.environ, "DISPLAY": f":{number}", "MPLBACKEND": "TkAgg"}
    server.terminate()
    server.wait(timeout=10)


class Draw:
    """``cspace-assist draw`` in a window of the display, with its log and geometry."""

    def __init__(self, display, tmp_path, *args):
        self.env, self.tmp = display, tmp_path
        self.log = tmp_path / "app.log"
        with open(self.log, "w") as output:
            self.app = subprocess.Popen([sys.executable, "-m", "cspace_assist", "draw", *args],
                                        env=display, cwd=tmp_path, stdout=output,
                                        stderr=subprocess.STDOUT)
        window = xdotool("search", "--sync", "--onlyvisible", "--name", "cspace-assist",
                         env=display).split()[0]
        time.sleep(2.0)  # let the first draw finish
        self.geometry = {k: int(v) for k, v in (line.split("=") for line in xdotool(
            "getwindowgeometry", "--shell", window, env=display).split()) if v.isdigit()}

    def said(self):
        state = "running" if self.app.poll() is None else self.app.returncode
        return f"the app ({state}) said: " + self.log.read_text()

    def drag_cpoint_up(self, name):
        """Drag the C-point up 60 pixels; return where it was and the screenshot after."""
        half = self.geometry["WIDTH"] // 2
        before = screenshot(self.tmp / f"{name}-before.png", self.env)
        x, y = find_cpoint(before, half)
        xdotool("mousemove", x, y, "mousedown", "1", env=self.env)
        for k in range(1, 16):
            xdotool("mousemove", x, y - 4 * k, env=self.env)  # up: theta2 grows
            time.sleep(0.05)
        xdotool("mouseup", "1", env=self.env)
        time.sleep(0.5)
        after = screenshot(self.tmp / f"{name}-after.png", self.env)
        if os.environ.get("CSPACE_ASSIST_SCREENSHOT"):
            shutil.copy(self.tmp / f"{name}-after.png", os.environ["CSPACE_ASSIST_SCREENSHOT"])
        assert find_cpoint(after, half)[1] < y - 20  # it moved up
        return (x, y), before, after

    def close(self):
        xdotool("key", "q", env=self.env)  # close: saves again
        assert wait_for(lambda: self.app.poll() is not None), "q did not close; " + self.said()

    def kill(self):
        if self.app.poll() is None:
            self.app.kill()
            self.app.wait(timeout=10)


def test_draw_in_a_real_window(display, tmp_path):
    """Drag the C-point up, type a target, steer left with the arrow key, export with e, close
    with q: both files hold it.

    Keys go through XTEST like the mouse, to the window under the pointer (Xvfb's focus
    follows the pointer when no window manager runs), as a real keyboard's would.
    """
    record = tmp_path / "rec.json"
    draw = Draw(display, tmp_path, "paper-fig3", "--record", str(record))
    try:
        (x, y), _, _ = draw.drag_cpoint_up("drag")
        # The target box: the figure (12 x 6.4 in) fills the window's width at its top, the
        # box's centre at (0.82, 0.115) of it from the bottom left.
        width = draw.geometry["WIDTH"]
        box_x = draw.geometry["X"] + int(0.82 * width)
        box_y = draw.geometry["Y"] + int((1 - 0.115) * width * 6.4 / 12)
        xdotool("mousemove", box_x, box_y, "click", "1", env=display)
        xdotool("type", "--delay", "30", "0.2, 1.4", env=display)
        xdotool("key", "Return", "l", "p", env=display)  # l, p: matplotlib's, now inert
        xdotool("mousemove", x, y - 60, env=display)  # back over the C-space pane
        xdotool("key", "--delay", "120", "Left", "Left", "Left", env=display)  # theta1 down
        xdotool("key", "e", env=display)  # export
        assert wait_for((tmp_path / "rec.csv").exists), "e wrote no CSV; " + draw.said()
        draw.close()
    finally:
        draw.kill()
    assert draw.app.returncode == 0, draw.said()
    rec = read_path(record)
    assert rec.scene.target.xy == (0.2, 1.4)  # typed, and enter gave the keys back
    assert rec.source == "operator" and rec.control_mode == "cspace"
    assert rec.metrics["valid"] is True
    assert len(rec.theta) > 5 and rec.theta[-1, 1] > rec.theta[0, 1] + 0.1
    assert rec.theta[-1, 0] < rec.theta[0, 0] - 0.04  # three presses of the left arrow
    _, theta, _ = read_path_csv(tmp_path / "rec.csv")
    np.testing.assert_allclose(theta, rec.theta)  # the CSV written on close holds it all


def test_draw_three_links_in_a_real_window(display, tmp_path):
    """``draw three-link-maze``: ``]`` and the wheel turn theta3 (the title follows), a drag in
    the slice, tip mode with phi held, export with e, p through every pair of joints; no
    traceback on any of it."""
    record = tmp_path / "rec.json"
    draw = Draw(display, tmp_path, "three-link-maze", "--record", str(record))
    try:
        g = draw.geometry
        half, top = g["WIDTH"] // 2, g["Y"] + int(0.5 * g["HEIGHT"])  # the panes, not the overview
        title = (slice(g["Y"], g["Y"] + int(0.08 * g["HEIGHT"])), slice(g["X"] + half, None))
        before = screenshot(tmp_path / "before.png", display)
        x, y = find_cpoint(before[:top], half)
        xdotool("mousemove", x + 40, y + 40, env=display)  # over the slice
        xdotool("key", "--delay", "150", "bracketright", "bracketright", "bracketright",
                env=display)
        for _ in range(3):
            xdotool("click", "4", env=display)  # the wheel up: theta3 up
            time.sleep(0.15)
        time.sleep(0.5)
        turned = screenshot(tmp_path / "turned.png", display)
        assert not np.array_equal(turned[title], before[title]), "the title did not follow"
        x, y = find_cpoint(turned[:top], half)  # at theta2 6.14, the square's top: drag down
        xdotool("mousemove", x, y, "mousedown", "1", env=display)
        for k in range(1, 11):
            xdotool("mousemove", x, y + 4 * k, env=display)
            time.sleep(0.05)
        xdotool("mouseup", "1", env=display)
        xdotool("key", "--delay", "150", "t", "Up", "Up", "Up", "e", env=display)
        assert wait_for((tmp_path / "rec.csv").exists), "e wrote no CSV; " + draw.said()
        xdotool("key", "--delay", "150", "p", "p", "p", env=display)  # every pair, and back
        time.sleep(0.5)
        draw.close()
    finally:
        draw.kill()
    assert draw.app.returncode == 0 and "Traceback" not in draw.log.read_text(), draw.said()
    rec = read_path(record)
    assert rec.metrics["valid"] is True and set(rec.metrics["modes_used"]) >= {"cspace", "tip"}
    theta = rec.theta
    assert theta[:, 2].max() > theta[0, 2] + 0.08  # three presses and three notches of 0.02
    assert theta[:, 1].min() < theta[0, 1] - 0.05  # the drag down in the slice
    from cspace_assist.core.arm import tip_from_config

    tips = tip_from_config(rec.scene.arm, theta[-3:])  # the up arrow in tip mode
    assert tips[-1, 1] > tips[0, 1] + 0.02
    np.testing.assert_allclose(theta[-3:].sum(axis=1), theta[-3].sum(), atol=1e-9)  # phi held


def colour_count(image, colour, left):
    """Count the pixels of ``colour`` (hex) right of column ``left``."""
    rgb = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)]) / 255
    return int(np.all(np.abs(image[:, left:, :3] - rgb) < 0.02, axis=-1).sum())


def test_draw_with_proximity_sensing_lifts_the_fog_where_the_arm_goes(display, tmp_path):
    """``draw paper-fig3 --sensor proximity --range 0.15``: drag, the fog lifts, export."""
    from cspace_assist.apps.plotting import KNOWN_COLOURS
    from cspace_assist.core.scene import Information

    record = tmp_path / "rec.json"
    draw = Draw(display, tmp_path, "paper-fig3", "--sensor", "proximity", "--range", "0.15",
                "--record", str(record))
    try:
        _, before, after = draw.drag_cpoint_up("fog")
        half = draw.geometry["WIDTH"] // 2
        fog, free = KNOWN_COLOURS[0], KNOWN_COLOURS[1]
        assert colour_count(before, fog, half) > 50_000  # the unknown C-space is fog
        assert colour_count(after, fog, half) < colour_count(before, fog, half) - 200
        xdotool("key", "e", env=display)
        assert wait_for((tmp_path / "rec.csv").exists), "e wrote no CSV; " + draw.said()
        draw.close()
    finally:
        draw.kill()
    assert draw.app.returncode == 0, draw.said()
    assert colour_count(after, free, half) > colour_count(before, free, half)
    rec = read_path(record)
    assert rec.scene.information == Information("proximity", 0.15)
    assert rec.metrics["valid"] is True and rec.theta[-1, 1] > rec.theta[0, 1] + 0.1


class StudyWindow:
    """``study run`` (not simulated) of a one-task, one-condition protocol under Xvfb.

    Used as a context: on entry the trial's window is open and ``geometry`` holds its place;
    on exit the run is ended (killed if it still runs).
    """

    def __init__(self, env, tmp, task, condition, seconds):
        self.env, self.tmp = env, tmp
        protocol = tmp / "study.json"
        protocol.write_text(json.dumps({
            "format": "cspace-assist/study@1", "name": "window", "tasks": [task],
            "conditions": [condition], "practice": 0, "order": "fixed",
            "time_limit_s": seconds}))
        self.log = tmp / "study.log"
        with open(self.log, "w") as output:
            self.app = subprocess.Popen([sys.executable, "-m", "cspace_assist", "study", "run",
                                         str(protocol), "--participant", "P1", "--out",
                                         str(tmp / "out")], env=env, cwd=tmp, stdout=output,
                                        stderr=subprocess.STDOUT)

    def __enter__(self):
        window = xdotool("search", "--sync", "--onlyvisible", "--name", "cspace-assist",
                         env=self.env).split()[0]
        time.sleep(2.0)
        self.geometry = {k: int(v) for k, v in (line.split("=") for line in xdotool(
            "getwindowgeometry", "--shell", window, env=self.env).split()) if v.isdigit()}
        return self

    def ended(self):
        """Wait for the trial to end on its own; return whether it did."""
        return wait_for(lambda: self.app.poll() is not None, 20)

    def __exit__(self, *exc):
        if self.app.poll() is None:
            self.app.kill()
            self.app.wait(timeout=10)

    def record(self, condition):
        assert self.app.returncode == 0, self.log.read_text()
        return read_path(self.tmp / "out" / "P1" / f"001-trial-{condition}-task1.json")


def test_a_study_trial_in_a_real_window_with_the_arrow_keys(display, tmp_path):
    """``study run`` (not simulated): a C-space trial, steered by the arrow key, ends on time."""
    with StudyWindow(display, tmp_path, "paper-fig3", "cspace", 6) as trial:
        geometry = trial.geometry
        # The pointer over the window (focus follows it), then the up arrow, held a while.
        xdotool("mousemove", geometry["X"] + geometry["WIDTH"] // 2,
                geometry["Y"] + geometry["HEIGHT"] // 3, env=display)
        xdotool("keydown", "Up", env=display)
        time.sleep(1.5)
        xdotool("keyup", "Up", env=display)
        assert trial.ended(), "the trial did not end on time; " + trial.log.read_text()
    record = trial.record("cspace")
    assert record.metrics["condition"] == "cspace" and not record.metrics["simulated"]
    assert record.control_mode == "cspace" and record.metrics["valid"] is True
    # Held for 1.5 s at 20 updates a second of 0.02 rad: theta2 grows by up to 0.6 rad (a
    # loaded machine's timer fires less often: at least a quarter of it).
    assert record.theta[-1, 1] > record.theta[0, 1] + 0.15


def test_a_wspace_trial_in_a_real_window_shows_no_cspace_pane(display, tmp_path):
    """A ``wspace`` trial (the paper's W-space control): the window has no C-space pane, and
    W-space takes it."""
    with StudyWindow(display, tmp_path, "cluttered", "wspace", 5) as trial:
        image = screenshot(tmp_path / "wspace-trial.png", display)
        assert trial.ended(), trial.log.read_text()
    g = trial.geometry
    x, y, w, h = g["X"], g["Y"], g["WIDTH"], g["HEIGHT"]
    rgb = image[y:y + h, x:x + w, :3]
    # W-space takes the window: drawn across most of its width (it had used the left 40
    # percent, the rest blank where C-space would have been).
    rows = rgb[int(0.12 * h):int(0.75 * h)]
    drawn = np.flatnonzero(np.any(np.abs(rows - rows[0, 0]) > 0.1, axis=-1).any(axis=0))
    assert drawn.size and (drawn.max() - drawn.min()) > 0.6 * w, (drawn.min(), drawn.max(), w)
    assert trial.record("wspace").metrics["condition"] == "wspace"


def test_a_3d_jogging_trial_in_a_real_window_ends_on_time(display, tmp_path):
    """``study run`` of a 3-D task under ``wspace`` (Cartesian jogging of the UR5): page up
    jogs the tool, the trial ends on time, the window closes itself, the trial is written."""
    from cspace_assist.core.path_io3d import read_path3d

    with StudyWindow(display, tmp_path, "ur5-shelf", "wspace", 3) as trial:
        g = trial.geometry
        xdotool("mousemove", g["X"] + g["WIDTH"] // 2, g["Y"] + g["HEIGHT"] // 3, env=display)
        for _ in range(4):
            xdotool("key", "Page_Up", env=display)
            time.sleep(0.15)
        assert trial.ended(), "the trial did not end on time; " + trial.log.read_text()
    assert trial.app.returncode == 0, trial.log.read_text()
    record = read_path3d(tmp_path / "out" / "P1" / "001-trial-wspace-task1.json")
    assert record.metrics["modes_used"] == ["tool"] and not record.metrics["simulated"]
    assert len(record.theta) > 1 and record.t[-1] >= 3.0  # jogged, and at rest to the end


def test_draw_moving_gate_in_a_real_window_moves_the_maze(display, tmp_path):
    """``draw moving-gate``: the world waits for space (the pane stands still for a second),
    then the gate slides and the C-space maze with it, frame by frame (two screenshots 2.5 s
    apart differ in the C-space pane); no traceback."""
    draw = Draw(display, tmp_path, "moving-gate")
    try:
        g = draw.geometry
        still = screenshot(tmp_path / "still.png", display)
        time.sleep(1.0)
        pane_now = screenshot(tmp_path / "still-later.png", display)
        half = g["WIDTH"] // 2
        pane = (slice(g["Y"] + int(0.1 * g["HEIGHT"]), g["Y"] + int(0.75 * g["HEIGHT"])),
                slice(g["X"] + half, None))
        assert np.array_equal(still[pane], pane_now[pane]), "the world ran before space"
        xdotool("key", "space", env=display)  # the world waits for it
        time.sleep(0.3)
        first = screenshot(tmp_path / "first.png", display)
        time.sleep(2.5)
        second = screenshot(tmp_path / "second.png", display)
        assert not np.array_equal(first[pane], second[pane]), "the maze did not move"
        draw.close()
    finally:
        draw.kill()
    assert draw.app.returncode == 0 and "Traceback" not in draw.log.read_text(), draw.said()


def test_steer_through_the_moving_gate_in_a_real_window_and_be_struck(display, tmp_path):
    """``draw moving-gate --step 0.05``: a held Left arrow, pressed while the gate is shut,
    waits at it and steers through when it opens; then link 2, turned up across the gate's
    way (Up held), is struck when the gate next moves. The recording, exported with e as the
    arm goes (its last sample tells the world's time: the arm at rest is sampled every 0.05
    s), is certified in space and time and says struck.

    The step: under Xvfb a frame of the moving world takes 50 to 100 ms, so a held key makes
    10 to 20 updates a second; at 0.04 rad an update the arm crosses the gate's way in the 3 s
    it is open, and the polls (every half second) overshoot by 0.3 rad at most."""
    record = tmp_path / "rec.json"
    draw = Draw(display, tmp_path, "moving-gate", "--record", str(record), "--step", "0.04")

    def now():
        # Export (a whole certified recording: not too often, or it slows the ticks), then
        # read where the arm is, and when.
        time.sleep(0.3)
        xdotool("key", "e", env=display)
        time.sleep(0.2)
        rec = read_path(record)
        return rec.t[-1], rec.theta[-1], rec.metrics.get("struck")

    def hold(key, until, seconds):
        xdotool("keydown", key, env=display)
        try:
            return wait_for(lambda: until(*now()), seconds=seconds)
        finally:
            xdotool("keyup", key, env=display)

    try:
        g = draw.geometry
        xdotool("mousemove", g["X"] + int(0.75 * g["WIDTH"]), g["Y"] + int(0.4 * g["HEIGHT"]),
                env=display)  # over C-space
        xdotool("key", "space", env=display)  # the world waits for it
        # Toward the gate (theta1 = pi / 2) and short of it; then wait for it to shut.
        assert hold("Left", lambda t, q, struck: q[0] < 2.4, 20.0), draw.said()
        phase = now()[0] % 6.0  # the gate's loop: shut from 0 to 2 s, out from 3 to 5 s
        time.sleep(0.0 if phase < 0.8 else 6.0 - phase)
        through = hold("Left", lambda t, q, struck: q[0] < 1.2 or struck, 12.0)
        assert through and now()[2] is None, "not through the gate; " + draw.said()
        if now()[1][0] < 0.9:  # overshot (a slow machine): back toward the gate a little
            hold("Right", lambda t, q, struck: q[0] > 0.9 or struck, 6.0)
        # Link 2 up across the gate's way: until its tip is past x = -0.1 (with theta1 of
        # 0.9 or more it crosses x = 0 above the shut gate), where the gate's next move
        # strikes it.
        hold("Up", lambda t, q, struck: struck is not None or (
            np.cos(q[0]) + 0.8 * np.cos(q[0] + q[1]) < -0.1), 10.0)
        assert wait_for(lambda: now()[2] is not None, seconds=8.0), "not struck; " + draw.said()
        draw.close()
    finally:
        draw.kill()
    assert draw.app.returncode == 0 and "Traceback" not in draw.log.read_text(), draw.said()
    rec = read_path(record)
    assert rec.metrics["valid"] is True  # certified in space and time, up to the strike
    assert rec.metrics["struck"]["obstacle"] == 0 and rec.metrics["struck"]["t"] > rec.t[-1]
    assert rec.theta[:, 0].min() < 1.2
    assert rec.theta[-1, 1] > rec.theta[0, 1] + 0.3  # link 2 was turned up (struck on the way)


def test_jog_a_3d_arm_in_a_real_window(display, tmp_path):
    """``draw ur5-shelf``: page up jogs the tool up (the arrow keys along x and y), q closes
    the window, and the recording it writes on close is certified, jogged in tool mode."""
    record = tmp_path / "rec.json"
    draw = Draw(display, tmp_path, "ur5-shelf", "--record", str(record), "--resolution", "32")
    try:
        g = draw.geometry
        xdotool("mousemove", g["X"] + int(0.25 * g["WIDTH"]), g["Y"] + int(0.5 * g["HEIGHT"]),
                env=display)  # over W-space
        xdotool("key", "--delay", "80", *["Prior"] * 6, *["Right"] * 4, env=display)
        time.sleep(1.0)
        draw.close()
    finally:
        draw.kill()
    assert draw.app.returncode == 0, draw.said()
    saved = json.loads(record.read_text())
    assert saved["metrics"]["valid"] and saved["joints"] == ["shoulder_lift_joint",
                                                             "elbow_joint"]
    assert saved["metrics"]["modes_used"] == ["tool"] and saved["metrics"]["path_length"] > 0
    assert len(saved["samples"]) >= 5
