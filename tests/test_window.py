"""The operator's figure in a real window: Xvfb, the TkAgg backend, xdotool for the mouse.

Skipped where Xvfb, xdotool or ImageMagick's ``import`` is missing; ``.ci/run`` installs them.
Set CSPACE_ASSIST_SCREENSHOT to a path to keep the screenshot.
"""

import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from matplotlib.image import imread

from cspace_assist import read_path

TOOLS = ("Xvfb", "xdotool", "import")
pytestmark = pytest.mark.skipif(not all(shutil.which(t) for t in TOOLS),
                                reason="needs Xvfb, xdotool and ImageMagick (see .ci/run)")


def xdotool(*args, env):
    return subprocess.run(["xdotool", *map(str, args)], env=env, capture_output=True,
                          text=True, check=True, timeout=30).stdout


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
def display(tmp_path):
    number = 90 + os.getpid() % 9
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "1600x1000x24", "-nolisten",
                               "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    env = {**os.environ, "DISPLAY": f":{number}", "MPLBACKEND": "TkAgg"}
    time.sleep(1.0)
    yield env
    server.terminate()
    server.wait(timeout=10)


def test_draw_in_a_real_window(display, tmp_path):
    record = tmp_path / "rec.json"
    app = subprocess.Popen([sys.executable, "-m", "cspace_assist", "draw", "paper-fig3",
                            "--record", str(record)], env=display, cwd=tmp_path,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        window = xdotool("search", "--sync", "--onlyvisible", "--name", "Figure",
                         env=display).split()[0]
        time.sleep(2.0)  # let the first draw finish
        geometry = dict(line.split("=") for line in
                        xdotool("getwindowgeometry", "--shell", window, env=display).split())
        before = screenshot(tmp_path / "before.png", display)
        x, y = find_cpoint(before, int(geometry["WIDTH"]) // 2)
        xdotool("mousemove", x, y, "mousedown", "1", env=display)
        for k in range(1, 16):
            xdotool("mousemove", x, y - 4 * k, env=display)  # up: theta2 grows
            time.sleep(0.05)
        xdotool("mouseup", "1", env=display)
        time.sleep(0.5)
        shot = screenshot(tmp_path / "after.png", display)
        if os.environ.get("CSPACE_ASSIST_SCREENSHOT"):
            shutil.copy(tmp_path / "after.png", os.environ["CSPACE_ASSIST_SCREENSHOT"])
        assert find_cpoint(shot, int(geometry["WIDTH"]) // 2)[1] < y - 20  # it moved up
        xdotool("key", "--window", window, "e", env=display)  # export
        time.sleep(0.5)
        xdotool("key", "--window", window, "q", env=display)  # close: saves again
        app.wait(timeout=30)
    finally:
        if app.poll() is None:
            app.kill()
    assert app.returncode == 0, app.stderr.read()
    rec = read_path(record)
    assert rec.source == "operator" and rec.control_mode == "cspace"
    assert rec.metrics["valid"] is True
    assert len(rec.theta) > 5 and rec.theta[-1, 1] > rec.theta[0, 1] + 0.1
    assert (tmp_path / "rec.csv").exists()
