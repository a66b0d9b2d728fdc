"""Arms of four to six links: kinematics, formats, certified checks, maps, planners, console.

Oracles: forward kinematics for the inverse, shapely at dense samples for the certified
motion check, `is_free` at every cell centre for the map, the certified check for planned
paths.
"""

import numpy as np
import pytest
import shapely
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from shapely.geometry import box

from cspace_assist import (
    Arm,
    Pose,
    Scene,
    compute_cspace,
    is_free,
    load_scene,
    path_is_free,
    segment_is_free,
)
from cspace_assist.apps.figure import OperatorFigure
from cspace_assist.core.arm import configs_from_tip, joints_from_config, tip_from_config
from cspace_assist.core.cspace_map import MAX_MAP_JOINTS, cell_centres, slice_cells
from cspace_assist.core.errors import InputError, SceneError
from cspace_assist.core.scene_io import scene_from_dict, scene_to_dict
from cspace_assist.core.torus import short_difference
from cspace_assist.operators import commands
from cspace_assist.operators.console import Console
from cspace_assist.operators.session import OperatorSession
from planners import PLANNERS, plan

ARMS = {4: Arm(links=(1.0, 0.7, 0.5, 0.3)), 5: Arm(links=(0.8, 0.6, 0.5, 0.4, 0.3)),
        6: Arm(links=(0.8, 0.6, 0.5, 0.4, 0.3, 0.2))}
OBSTACLES = (box(1.5, 0.3, 1.8, 1.2), box(-1.8, -0.4, -1.4, 0.5), box(0.2, -1.9, 0.8, -1.6),
             box(0.05, 0.9, 0.12, 1.6))  # the last one thin


def scene_of(dof, start=None, target=None):
    start = start or (0.0,) * dof
    target = target or tuple([2.5, 0.4] + [0.2] * (dof - 2))
    return Scene(f"{dof}-links", ARMS[dof], OBSTACLES, Pose(start), Pose(target))


# -- kinematics ------------------------------------------------------------------------------

@pytest.mark.parametrize("dof", [4, 5, 6])
def test_the_inverse_holds_the_hand_and_returns_the_tip_and_its_orientation(dof):
    rng = np.random.default_rng(dof)
    arm = ARMS[dof]
    for q in rng.uniform(-7, 7, (30, dof)):
        tip, phi = tip_from_config(arm, q), float(q.sum())
        both = configs_from_tip(arm, tip, phi, hand=q[3:])
        assert both.shape == (2, dof)
        for solution in both:  # the oracle: forward kinematics
            np.testing.assert_allclose(tip_from_config(arm, solution), tip, atol=1e-9)
            assert abs(short_difference(solution.sum(), phi)) < 1e-9
            np.testing.assert_allclose(short_difference(solution[3:], q[3:]), 0, atol=1e-9)
    with pytest.raises(InputError, match="needs the hand's angles"):
        configs_from_tip(arm, [1.0, 0.5], 0.3)
    with pytest.raises(InputError, match="hand's angles are for arms of four"):
        configs_from_tip(Arm(links=(1.0, 0.7, 0.5)), [1.0, 0.5], 0.3, hand=[0.1])


# -- the scene format ------------------------------------------------------------------------

def test_a_four_link_scene_round_trips_and_its_poses_are_given_by_angles():
    scene = load_scene("four-link-demo")
    data = scene_to_dict(scene)
    assert data["format"] == "cspace-assist/scene@2" and len(data["arm"]["links"]) == 4
    assert scene_from_dict(data) == scene
    data["target"] = {"xy": [0.5, 0.5], "phi": 1.0, "elbow": "up"}
    with pytest.raises(SceneError) as caught:
        scene_from_dict(data, "f.json")
    assert caught.value.lines() == ['f.json: target: must be {"theta": [t1, t2, t3, t4]} (an '
                                    'arm of four or more links is given by its angles)']


# -- the certified checks --------------------------------------------------------------------

def _dense_free(scene, a, b):
    """The oracle: the arm at 1e-3 rad steps along the segment, by shapely."""
    obstacles = shapely.union_all(scene.obstacles)
    steps = int(np.ceil(np.abs(b - a).max() / 1e-3)) + 1
    for q in np.linspace(a, b, steps):
        if shapely.LineString(joints_from_config(scene.arm, q)).intersects(obstacles):
            return False
    return True


@pytest.mark.parametrize("dof", [4, 6])
def test_certified_motions_of_more_links_are_free_under_a_dense_check(dof):
    scene = scene_of(dof)
    rng = np.random.default_rng(dof)
    accepted = 0
    for _ in range(60):
        a = rng.uniform(0, 2 * np.pi, dof)
        b = a + rng.normal(0, 0.15, dof)
        if is_free(scene, a) and segment_is_free(scene, a, b):
            accepted += 1
            assert _dense_free(scene, a, b), (a, b)
    assert accepted >= 10  # the test checked something


# -- the map, the optimum, the planners ------------------------------------------------------

def test_the_map_of_four_joints_is_exact_at_cell_centres():
    scene = load_scene("four-link-demo")
    cmap = compute_cspace(scene, 12)
    centres = cell_centres(12)
    grid = np.stack(np.meshgrid(*[centres] * 4, indexing="ij"), axis=-1).reshape(-1, 4)
    rng = np.random.default_rng(0)
    for k in rng.choice(len(grid), 1500, replace=False):  # the oracle: the exact check
        assert cmap.occupied.reshape(-1)[k] == (not is_free(scene, grid[k])), grid[k]
    # A slice of the map is the map at the other joints' cells.
    q = grid[777]
    cells = cmap.cells_of(q[None])[0]
    np.testing.assert_array_equal(slice_cells(cmap.occupied, q, (1, 3)),
                                  cmap.occupied[cells[0], :, cells[2], :])


def test_a_four_link_scene_plans_with_rrtconnect_and_the_optimum_certified():
    scene = load_scene("four-link-demo")
    connect = plan(scene, "rrtconnect", seed=0, time_limit=2.0)
    optimum = plan(scene, "optimal")
    for result in (connect, optimum):
        assert result.status == "solved" and result.valid and result.path.shape[1] == 4
        assert path_is_free(scene, result.path)
    bound = optimum.details["lower_bound"]
    assert 0 < bound <= min(connect.path_length, optimum.path_length) + 1e-9


def test_arms_beyond_the_map_plan_with_the_sampling_planners_and_are_told_why_not_others():
    scene = scene_of(6)
    assert is_free(scene, scene.start.config) and is_free(scene, scene.target.config)
    result = plan(scene, "rrtconnect", seed=0, time_limit=2.0)
    assert result.status == "solved" and result.valid and path_is_free(scene, result.path)
    with pytest.raises(InputError, match=rf"up to {MAX_MAP_JOINTS} joints \(this arm has 6\): "
                                         r"plan with a sampling planner \(rrtconnect\)"):
        compute_cspace(scene)
    with pytest.raises(InputError, match="optimal plans for two- to four-link arms only"):
        plan(scene, "optimal")
    assert PLANNERS["rrt"].takes(6) and not PLANNERS["optimal"].takes(5)


def test_the_optimum_of_four_joints_is_refused_beyond_the_memory_available(monkeypatch):
    import cspace_assist.core.cspace_map as cspace_map

    # The map of 48^4 cells fits in half of 600 MiB; the optimum (80 bytes a cell) does not.
    monkeypatch.setattr(cspace_map, "_available_memory", lambda: 600 * 2**20)
    with pytest.raises(InputError, match=r"resolution 48: optimal needs about 405 MiB"):
        plan(load_scene("four-link-demo"), "optimal", resolution=48)


# -- the console and the figure --------------------------------------------------------------

def test_the_console_steers_the_slice_pair_and_the_joint_after_it():
    scene = load_scene("four-link-demo")
    console = Console(OperatorSession(scene, step=0.02, resolution=16))
    session = console.session
    start = session.config
    console.key("]")
    np.testing.assert_allclose(session.config - start, [0, 0, 0.02, 0], atol=1e-12)
    console.key("p")  # the slice now shows theta2 and theta3; the wheel turns theta4
    assert (console.shown, console.turned) == ((1, 2), 3)
    assert console.view().shown == (1, 2) and "θ1 " in console.status_fields()[4]
    here = session.config
    console.press("cspace", here[[1, 2]])
    console.drag("cspace", here[[1, 2]] + [0.05, 0.0])
    moved = session.config - here
    assert moved[1] == pytest.approx(0.05) and not moved[[0, 2, 3]].any()
    before = session.config
    console.scroll("cspace", 2)
    np.testing.assert_allclose(session.config - before, [0, 0, 0, 0.04], atol=1e-12)
    for _ in range(3):
        console.key("p")
    assert console.shown == (0, 1)


def test_tip_mode_of_four_links_holds_the_orientation_and_the_hand():
    scene = load_scene("four-link-demo")
    console = Console(OperatorSession(scene, step=0.02, tip_step=0.02, resolution=16))
    session = console.session
    q0 = session.config
    tip0 = tip_from_config(scene.arm, q0)
    console.set_mode("tip")
    goal = tip0 + [0.06, -0.03]
    for _ in range(10):
        session.request_tip(goal)
    q = session.config
    assert np.linalg.norm(tip_from_config(scene.arm, q) - goal) < 1e-6  # the oracle: FK
    assert abs(short_difference(q.sum(), q0.sum())) < 1e-9
    assert abs(short_difference(q[3], q0[3])) < 1e-9


def headless_figure(scene):
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(OperatorSession(scene, step=0.02)), figure)
    figure.canvas.draw()
    return ui


def test_a_four_link_scene_opens_in_the_figure_with_dials_and_the_pair_key():
    ui = headless_figure(load_scene("four-link-demo"))
    assert [k for k, _, _ in ui.dials.dials] == [0, 1, 2, 3]
    q = ui.console.session.config
    for k, needle, _ in ui.dials.dials:  # each needle at its joint's angle
        np.testing.assert_allclose(needle.get_xydata()[1], [np.cos(q[k]), np.sin(q[k])])
    KeyEvent("key_press_event", ui.figure.canvas, "p")._process()
    assert ui.ax_c.get_xlabel().startswith("θ2") and ui.ax_c.get_ylabel().startswith("θ3")
    assert "slice at θ1 = " in ui.cspace_title and "θ4 = " in ui.cspace_title
    shown = ui.ax_c.images[0].get_array()
    np.testing.assert_array_equal(shown, slice_cells(ui.console.session.cmap.occupied, q, (1, 2)).T)
    x, y = ui.ax_c.transData.transform((1.0, 1.0))
    MouseEvent("scroll_event", ui.figure.canvas, x, y, step=1)._process()
    assert ui.console.session.config[3] == pytest.approx(q[3] + 0.02)  # the wheel turns theta4
    assert ui.dials.dials[3][1].get_xydata()[1] == pytest.approx(
        [np.cos(q[3] + 0.02), np.sin(q[3] + 0.02)])


def test_a_simulated_study_refuses_four_link_tasks_before_any_trial(tmp_path):
    import json

    from cspace_assist.apps.study import run_study
    from cspace_assist.core.study_io import StudyError, read_protocol

    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "four",
                                "tasks": ["three-link-demo", "four-link-demo"],
                                "conditions": ["cspace"], "time_limit_s": 30}))
    protocol = read_protocol(file)  # people can run it: the figure steers four links
    with pytest.raises(StudyError) as caught:
        run_study(protocol, tmp_path / "out", "P1", simulated=True)
    assert caught.value.problems == [("tasks[1]", "'four-link-demo' has a 4-link arm; the "
                                                  "simulated participants steer up to 3 links")]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["three-link-demo", "four-link-demo"])
def test_every_planner_key_answers_an_arm_it_cannot_plan_for_in_the_status_line(name):
    console = Console(OperatorSession(load_scene(name), resolution=16))
    for key in "15":  # Bug1 and Bug2: two-link arms only
        console.key(key)
        assert "plans for two-link arms only" in console.message
    console.key("2")  # RRTConnect plans for them
    assert console.message.startswith("rrtconnect: ")


@pytest.mark.parametrize("name", ["three-link-demo", "four-link-demo"])
def test_no_key_of_the_control_table_raises_for_more_links(name, tmp_path, monkeypatch):
    """Every key the README's control table lists, on the console of three and four links.

    ``e`` exports into the working folder: the test's own."""
    monkeypatch.chdir(tmp_path)
    console = Console(OperatorSession(load_scene(name), resolution=16))
    q = console.session.config
    keys = ["right", "up", "[", "]", "p", "k", "w", "k", "c", "j", "t", "a", "a", "u", "r",
            "s", "escape", "o", "escape", "m", "escape", *"123456", "n", "e", "c", "v",
            "space"]
    for key in keys:
        console.key(key, "cspace", q[:2])
        console.key_release(key)
        console.tick()
    console.press("cspace", console.session.config[list(console.shown)])
    console.drag("cspace", console.session.config[list(console.shown)] + 0.05)
    console.release("cspace")
    console.scroll("cspace", 3)
    commands.type_target(console, "0.5, 0.5")
    assert console.session.config.shape == (console.session.scene.arm.dof,)
    assert sorted(p.suffix for p in tmp_path.iterdir())  # the export went here


@pytest.mark.parametrize("links", [3, 4])
def test_scene_random_makes_arms_of_more_links_with_a_connected_task(links, tmp_path):
    from typer.testing import CliRunner

    from cspace_assist.apps.cli import app
    from cspace_assist.core.scene_io import read_scene

    out = tmp_path / "r.json"
    result = CliRunner().invoke(app, ["scene", "random", "--links", str(links), "--seed", "3",
                                      "--out", str(out)])
    assert result.exit_code == 0, result.output
    scene = read_scene(out)
    assert scene.arm.dof == links and len(scene.start.theta) == links
    assert compute_cspace(scene).path_exists  # connected on the default map too


def test_the_resolution_caps_give_the_estimate_and_the_cli_takes_what_the_library_does(tmp_path):
    """The three- and four-link caps said 'from 4' with no estimate, where the CLI's minimum
    was 16."""
    from typer.testing import CliRunner

    from cspace_assist.apps.cli import app
    from cspace_assist.core.cspace_map import check_resolution

    with pytest.raises(InputError, match=r"from 4 to 256 for 3 joints, got 1000 \(a map of "
                                         r"1000\^3 cells would need about 44.7 GiB\)"):
        check_resolution(1000, 3)
    result = CliRunner().invoke(app, ["cspace", "paper-fig3", "--resolution", "8", "--out",
                                      str(tmp_path / "m.npy")])
    assert result.exit_code == 0 and np.load(tmp_path / "m.npy").shape == (8, 8)
