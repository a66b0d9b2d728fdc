import numpy as np
from matplotlib.figure import Figure

from cspace_assist import compute_cspace, load_scene
from cspace_assist.apps.plotting import COLOURS, cspace_figure, plot_cspace, plot_workspace
from cspace_assist.core.arm import tip_from_config
from cspace_assist.core.scene import Pose


def test_cspace_image_is_the_map_with_theta1_horizontal():
    cmap = compute_cspace(load_scene("paper-fig3"), 64)
    ax = Figure().subplots()
    artists = plot_cspace(cmap, ax)
    image = artists[0]
    np.testing.assert_array_equal(image.get_array(), cmap.occupied.T)
    assert image.get_extent() == [0, 2 * np.pi, 0, 2 * np.pi]
    assert ax.get_xlabel().startswith("θ1") and ax.get_ylabel().startswith("θ2")


def test_a_corner_target_is_marked_on_all_four_corners():
    cmap = compute_cspace(load_scene("paper-fig3"), 64)
    ax = Figure().subplots()
    plot_cspace(cmap, ax)
    target = next(line for line in ax.lines if line.get_label() == "T")
    points = set(zip(np.round(target.get_xdata(), 6), np.round(target.get_ydata(), 6),
                     strict=True))
    two_pi = round(2 * np.pi, 6)
    assert points == {(0.0, 0.0), (0.0, two_pi), (two_pi, 0.0), (two_pi, two_pi)}


def test_a_target_given_by_xy_marks_both_elbows():
    scene = load_scene("open")
    xy = tuple(float(v) for v in tip_from_config(scene.arm, scene.target.config))
    scene = scene.replace(target=Pose(scene.target.theta, xy, "up"))
    ax = Figure().subplots()
    plot_cspace(compute_cspace(scene, 64), ax)
    target = next(line for line in ax.lines if line.get_label().startswith("T"))
    assert target.get_label() == "T (both elbows)"
    assert len(target.get_xdata()) == 2
    # W-space draws both poses, each ending at the target's endpoint (FK, the oracle).
    ax_w = Figure().subplots()
    plot_workspace(scene, ax_w)
    links = [line for line in ax_w.lines if line.get_linestyle() == "-"
             and line.get_color() == COLOURS["target"]]
    assert len(links) == 2 and links[0].get_label() == "T (both elbows)"
    ends = {(round(line.get_xdata()[-1], 9), round(line.get_ydata()[-1], 9)) for line in links}
    assert ends == {(round(xy[0], 9), round(xy[1], 9))}
    elbows = {(round(line.get_xdata()[1], 6), round(line.get_ydata()[1], 6)) for line in links}
    assert len(elbows) == 2


def test_workspace_draws_every_obstacle_and_both_poses():
    scene = load_scene("paper-fig3")
    ax = Figure().subplots()
    plot_workspace(scene, ax)
    assert len(ax.patches) >= len(scene.obstacles)
    labels = [line.get_label() for line in ax.lines]
    assert "S" in labels and "T" in labels


def test_side_by_side_figure_has_two_panes():
    fig = cspace_figure(compute_cspace(load_scene("no-path"), 64))
    assert len(fig.axes) == 2
    assert "no path exists" in fig.get_suptitle()
