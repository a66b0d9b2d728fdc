"""The operator's page in a real browser: Debian's headless chromium, driven by Selenium.

Skipped where chromium and chromedriver are not installed (.ci/run installs them). The server
runs in a thread on 127.0.0.1 and stops at the end of each test.
"""

import contextlib
import io
import shutil
import threading
import time

import numpy as np
import pytest
import shapely
from PIL import Image

from cspace_assist import load_scene, path_is_free
from cspace_assist.apps.web_server import free_port, local_app, new_token
from cspace_assist.core.arm import joints_from_config
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.session import OperatorSession

CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(CHROMIUM is None or DRIVER is None,
                                reason="needs chromium and chromedriver (see .ci/run)")


@contextlib.contextmanager
def served(console=None, app=None):
    """Serve ``console`` (or ``app``) on 127.0.0.1 in a thread; yield the page's address."""
    import uvicorn

    token, port = new_token(), free_port()
    app = app or local_app(console, token)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port,
                                           log_level="warning", lifespan="off"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    for _ in range(100):  # at most 5 s
        if server.started:
            break
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}/?token={token}"
    finally:
        server.should_exit = True
        thread.join(timeout=10)


@pytest.fixture(scope="module")
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1200,800",
                 "--disable-dev-shm-usage"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    driver.set_page_load_timeout(30)
    yield driver
    driver.quit()


def wait_for(condition, seconds=10.0):
    """Return whether ``condition()`` came true within ``seconds`` (a page still loading, its
    elements replaced under the finder, counts as not yet)."""
    from selenium.common.exceptions import WebDriverException

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            if condition():
                return True
        except WebDriverException:
            pass
        time.sleep(0.05)
    return False


def one_task_protocol(tmp_path, **fields):
    """Return a study protocol of the built-in task "open" with ``fields``, from a file."""
    import json

    from cspace_assist.core.study_io import read_protocol

    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "tasks": ["open"],
                                **fields}))
    return read_protocol(file)


def begin_trials(browser, url, participant):
    """Open a served study's page as ``participant``, agree, begin: the first trial shows."""
    browser.get(url.split("?")[0] + "?participant=" + participant)
    assert wait_for(lambda: browser.find_element("id", "agree").is_displayed())
    browser.find_element("id", "agree").click()
    assert wait_for(lambda: browser.find_element("id", "begin").is_displayed())
    browser.find_element("id", "begin").click()
    assert wait_for(lambda: "Trial 1 of" in browser.find_element("id", "instruction").text)


def trial_at_its_end(browser, folder):
    """Wait for the trial's time to be up, go on (space), and return its recording."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    from cspace_assist import read_path

    assert wait_for(lambda: "TIME IS UP" in browser.find_element("id", "instruction").text,
                    seconds=15)
    ActionChains(browser).send_keys(Keys.SPACE).perform()
    assert wait_for(lambda: list(folder.glob("*-task1.json")))
    (trial,) = folder.glob("*-task1.json")
    return read_path(trial)


def test_held_arrow_keys_in_the_page_steer_the_arm_in_the_server(browser):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    session = OperatorSession(load_scene("open"), resolution=64)
    console = Console(session)
    with served(console) as url:
        browser.get(url)
        assert wait_for(lambda: "mode cspace" in browser.find_element("id", "status").text)
        ActionChains(browser).key_down(Keys.ARROW_RIGHT).pause(0.6).key_up(
            Keys.ARROW_RIGHT).perform()
        assert wait_for(lambda: session.sample_count > 3)
        time.sleep(0.2)
        t, theta = session.samples
        assert theta[-1, 0] - theta[0, 0] > 3 * session.step - 1e-9
        np.testing.assert_allclose(theta[:, 1], theta[0, 1])
        assert path_is_free(session.scene, theta)
        assert wait_for(lambda: f"length {session.path_length:7.3f}" in
                        browser.find_element("id", "status").text)


def test_a_drag_on_the_cspace_canvas_moves_the_c_point_toward_the_pointer(browser):
    from selenium.webdriver.common.action_chains import ActionChains

    session = OperatorSession(load_scene("open"), resolution=64)
    with served(Console(session)) as url:
        browser.get(url)
        assert wait_for(lambda: "mode cspace" in browser.find_element("id", "status").text)
        canvas = browser.find_element("id", "cspace")
        start = session.config % (2 * np.pi)
        size = canvas.size["width"]
        x = start[0] / (2 * np.pi) * size - size / 2  # offsets from the canvas's centre
        y = size / 2 - start[1] / (2 * np.pi) * size
        ActionChains(browser).move_to_element_with_offset(canvas, int(x), int(y)).click_and_hold(
            ).move_by_offset(40, 0).pause(0.5).release().perform()
        assert wait_for(lambda: session.sample_count > 2)
        moved = session.config - session.samples[1][0]
        assert moved[0] > 0 and abs(moved[1]) < abs(moved[0])


def test_a_wspace_trial_s_page_shows_no_cspace(browser):
    lock = TrialLock(("joint", "tip"), "Trial 1 of 2: reach T in W-space", 60.0, ("wspace",))
    console = Console(OperatorSession(load_scene("paper-fig3"), resolution=64), trial=lock)
    with served(console) as url:
        browser.get(url)
        assert wait_for(lambda: "Trial 1 of 2" in
                        browser.find_element("id", "instruction").text)
        assert not browser.find_element("id", "cspace").is_displayed()
        assert browser.find_element("id", "wspace").is_displayed()
        assert browser.execute_script("return state.image") is None
        assert wait_for(lambda: "s left" in browser.find_element("id", "status").text)
        # The arm is drawn where its kinematics put it: the middle of each link is arm blue.
        scene = console.session.scene
        joints = joints_from_config(scene.arm, console.session.config)
        shot = np.asarray(Image.open(io.BytesIO(
            browser.find_element("id", "wspace").screenshot_as_png)).convert("RGB"))
        width = shot.shape[1] - 2  # the canvas inside its 1-pixel border
        scale = width / (2.2 * sum(scene.arm.links))
        for a, b in zip(joints[:-1], joints[1:], strict=True):
            x, y = (a + b) / 2
            col, row = 1 + width / 2 + x * scale, 1 + width / 2 - y * scale
            patch = shot[int(row) - 1:int(row) + 2, int(col) - 1:int(col) + 2].reshape(-1, 3)
            assert (np.abs(patch.astype(int) - (0x2b, 0x83, 0xba)).max(axis=1) < 40).any()


def test_a_participant_takes_a_served_study_in_the_browser(browser, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    from cspace_assist.apps.study_report import read_trials
    from cspace_assist.apps.web_study import served_study_app

    protocol = one_task_protocol(
        tmp_path, name="in the browser", conditions=["cspace"], time_limit_s=2,
        completion_code="DONE-7",
        consent="You agree to <script>alert(1)</script> being shown as text.")
    with served(app=served_study_app(protocol, tmp_path / "out")) as url:
        browser.get(url.split("?")[0] + "?participant=B1")
        consent = browser.find_element("id", "consent-text")
        assert wait_for(lambda: "<script>alert(1)</script>" in consent.text)
        browser.find_element("id", "agree").click()
        assert wait_for(lambda: browser.find_element("id", "begin").is_displayed())
        browser.find_element("id", "begin").click()
        assert wait_for(lambda: "Trial 1 of 1" in
                        browser.find_element("id", "instruction").text)
        ActionChains(browser).key_down(Keys.ARROW_UP).pause(0.4).key_up(Keys.ARROW_UP).perform()
        assert wait_for(lambda: "TIME IS UP" in browser.find_element("id", "instruction").text)
        ActionChains(browser).send_keys(Keys.SPACE).perform()
        assert wait_for(lambda: "DONE-7" in browser.find_element("id", "code").text)
    rows, problems = read_trials(tmp_path / "out", protocol)
    assert problems == [] and len(rows) == 1 and rows[0]["participant"] == "B1"
    assert rows[0]["path_length"] > 0


def test_a_gamepad_stick_steers_the_c_point(browser):
    """A scripted `navigator.getGamepads` in the page: its left stick deflected to the right
    turns theta1 up, at the server's pace; centred, the arm stops."""
    browser.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": """
        window.fakePad = {axes: [0, 0, 0, 0], buttons: [], connected: true, id: "scripted"};
        navigator.getGamepads = () => [window.fakePad];
    """})
    session = OperatorSession(load_scene("open"), resolution=64)
    with served(Console(session)) as url:
        browser.get(url)
        assert wait_for(lambda: "mode cspace" in browser.find_element("id", "status").text)
        browser.execute_script("window.fakePad.axes = [0.9, 0, 0, 0];")
        assert wait_for(lambda: session.sample_count > 5)
        browser.execute_script("window.fakePad.axes = [0, 0, 0, 0];")
        time.sleep(0.5)
        count = session.sample_count
        time.sleep(0.5)
        assert session.sample_count == count  # centred: it stopped
        t, theta = session.samples
        assert theta[-1, 0] > theta[0, 0] and np.allclose(theta[:, 1], theta[0, 1])
        assert path_is_free(session.scene, theta)


@pytest.mark.parametrize("scene", ["paper-fig3", "three-link-demo"])
def test_the_page_shows_what_the_figure_shows_of_one_console(browser, scene):
    """The page and the figure, two readers of one console: the same C-space cells (the
    slice through the arm for three links), the same obstacles and arm in W-space."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure import OperatorFigure

    session = OperatorSession(load_scene(scene), resolution=32)
    console = Console(session)
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(console, figure)
    with served(console) as url:
        browser.get(url)
        assert wait_for(lambda: "mode cspace" in browser.find_element("id", "status").text)
        assert wait_for(lambda: browser.execute_script("return !!state.image"))
        time.sleep(0.3)  # the picture drawn
        drawn = np.asarray(ui.ax_c.images[0].get_array()).astype(bool)  # [theta2, theta1]
        shot = np.asarray(Image.open(io.BytesIO(
            browser.find_element("id", "cspace").screenshot_as_png)).convert("RGB")).astype(int)
        size = shot.shape[1] - 2  # inside the canvas's 1-pixel border
        here = (session.config % (2 * np.pi)) / (2 * np.pi) * 32
        marks = [here[:2], (session.scene.start.config[:2] % (2 * np.pi)) / (2 * np.pi) * 32,
                 (session.scene.target.config[:2] % (2 * np.pi)) / (2 * np.pi) * 32]
        agree = checked = 0
        for i in range(32):
            for j in range(32):
                if min(np.hypot(i + 0.5 - m[0], j + 0.5 - m[1]) for m in marks) < 3:
                    continue  # under the C-point, S or T
                col = 1 + (i + 0.5) / 32 * size
                row = 1 + size - (j + 0.5) / 32 * size
                dark = shot[int(row), int(col)].mean() < 128
                agree += dark == drawn[j, i]
                checked += 1
        assert checked > 800 and agree / checked > 0.99, agree / checked
        w = np.asarray(Image.open(io.BytesIO(
            browser.find_element("id", "wspace").screenshot_as_png)).convert("RGB")).astype(int)
        width = w.shape[1] - 2
        scale = width / (2.2 * sum(session.scene.arm.links))
        joints = np.column_stack(ui.arm.get_data())  # the figure's arm
        np.testing.assert_allclose(joints, joints_from_config(session.scene.arm, session.config))
        for a, b in zip(joints[:-1], joints[1:], strict=True):
            x, y = (a + b) / 2
            patch = w[int(1 + width / 2 - y * scale) - 1:int(1 + width / 2 - y * scale) + 2,
                      int(1 + width / 2 + x * scale) - 1:int(1 + width / 2 + x * scale) + 2]
            assert (np.abs(patch.reshape(-1, 3) - (0x2b, 0x83, 0xba)).max(axis=1) < 40).any()
        for patch in (p for p in ui.ax_w.patches if (p.get_gid() or "").startswith("obstacle")):
            inside = patch.get_path().vertices.mean(axis=0)  # the figure's obstacle
            index = int(patch.get_gid().split("-")[1])
            if not session.scene.obstacles[index].contains(shapely.Point(inside)):
                continue  # a part whose vertices' mean lies outside it
            px = w[int(1 + width / 2 - inside[1] * scale), int(1 + width / 2 + inside[0] * scale)]
            assert np.abs(px - (0x3b, 0x3b, 0x3b)).max() < 40, (index, px)


def test_a_reload_in_the_browser_comes_back_to_the_trial_in_progress(browser, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    from cspace_assist.apps.web_study import served_study_app

    protocol = one_task_protocol(tmp_path, name="reloaded", conditions=["cspace"],
                                 time_limit_s=6)
    with served(app=served_study_app(protocol, tmp_path / "out")) as url:
        begin_trials(browser, url, "R1")
        status = lambda: browser.find_element("id", "status").text  # noqa: E731
        ActionChains(browser).key_down(Keys.ARROW_UP).pause(0.4).key_up(Keys.ARROW_UP).perform()
        assert wait_for(lambda: "length   0.000" not in status() and "length" in status())
        time.sleep(0.3)
        before = status().split(" | ")[2]  # "length ... rad": the steps made
        browser.refresh()
        assert wait_for(lambda: "Trial 1 of 1" in browser.find_element("id", "instruction").text)
        assert wait_for(lambda: before in status())  # the trial went on where it was
        record = trial_at_its_end(browser, tmp_path / "out" / "R1")
    assert record.metrics["reconnects"] == 1 and record.metrics["restarts"] == 0
    assert record.metrics["path_length"] > 0


def test_the_local_page_s_buttons_and_target_box_act_as_the_figure_s(browser):
    from selenium.webdriver.common.keys import Keys

    session = OperatorSession(load_scene("paper-fig3"), resolution=64)
    console = Console(session)
    with served(console) as url:
        browser.get(url)
        assert wait_for(lambda: browser.find_element("id", "controls").is_displayed())
        browser.find_element("css selector", "#controls button[data-key='t']").click()
        assert wait_for(lambda: session.mode == "tip")
        box = browser.find_element("id", "target")
        box.send_keys("0.2, 1.4", Keys.ENTER)  # typed in the box: no key reaches the arm
        assert wait_for(lambda: console.target_text == "0.2, 1.4")
        assert session.scene.target.xy == pytest.approx((0.2, 1.4)) and session.mode == "tip"
        assert session.sample_count == 1
    lock = TrialLock(("cspace",), "Trial 1 of 1", 60.0)
    with served(Console(OperatorSession(load_scene("open"), resolution=64), trial=lock)) as url:
        browser.get(url)
        assert wait_for(lambda: "Trial 1" in browser.find_element("id", "instruction").text)
        assert not browser.find_element("id", "controls").is_displayed()  # not in a trial


def test_a_participant_completes_a_wspace_trial_with_drags_in_the_browser(browser, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains

    from cspace_assist.apps.web_study import served_study_app

    protocol = one_task_protocol(tmp_path, name="by hand", conditions=["wspace"],
                                 time_limit_s=4)
    with served(app=served_study_app(protocol, tmp_path / "out")) as url:
        begin_trials(browser, url, "W1")
        assert not browser.find_element("id", "cspace").is_displayed()
        canvas = browser.find_element("id", "wspace")
        scene = protocol.tasks[0]
        joints = joints_from_config(scene.arm, scene.start.config)
        size = canvas.size["width"]
        scale = size / (2.2 * sum(scene.arm.links))
        on_link = joints[0] + (joints[1] - joints[0]) * 0.6  # the first link: joint mode
        x, y = on_link[0] * scale, -on_link[1] * scale  # offsets from the canvas's centre
        ActionChains(browser).move_to_element_with_offset(canvas, int(x), int(y)).click_and_hold(
            ).move_by_offset(0, -30).pause(0.3).move_by_offset(0, -30).pause(0.5).release(
            ).perform()
        record = trial_at_its_end(browser, tmp_path / "out" / "W1")
    assert record.metrics["condition"] == "wspace" and record.metrics["path_length"] > 0
    assert record.metrics["modes_used"] == ["joint"] and path_is_free(scene, record.theta)
