"""Pictures and tables a reader can trust: nothing hidden, nothing cut, every method named."""

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg

from cspace_assist import compute_cspace, load_scene
from cspace_assist.apps.bench import Settings, write_outputs
from cspace_assist.apps.bench_scoring import RunRecord
from cspace_assist.apps.bench_suite import scene_difference
from cspace_assist.apps.plotting import cspace_figure, plot_path_on_figure
from cspace_assist.apps.tables import results_table
from planners import plan


def extents(fig):
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def test_three_link_pictures_keep_titles_apart_and_labels_inside():
    fig = cspace_figure(compute_cspace(load_scene("three-link-demo")))
    renderer = extents(fig)
    heading = fig._suptitle.get_window_extent(renderer)
    assert {ax.get_label() for ax in fig.axes} == {"wspace", "cspace", "overview"}
    for ax in fig.axes:
        assert not heading.overlaps(ax.title.get_window_extent(renderer)), ax.get_title()
        if ax.xaxis.label.get_text():  # the overview's small multiples have none
            label = ax.xaxis.label.get_window_extent(renderer)
            assert label.y0 >= 0 and label.y1 <= fig.bbox.height


def test_equal_paths_of_two_methods_are_drawn_apart():
    scene = load_scene("paper-fig3")
    path = plan(scene, "optimal").path
    fig = cspace_figure(compute_cspace(scene))
    extents(fig)
    a = plot_path_on_figure(fig, scene, path, colour="#1f77b4", label="a", offset=-0.8)
    b = plot_path_on_figure(fig, scene, path, colour="#ff7f0e", label="b", offset=0.8)
    fig.canvas.draw()
    for first, second in zip(a, b, strict=True):
        pa = first.get_transform().transform(first.get_xydata())
        pb = second.get_transform().transform(second.get_xydata())
        shift = (pb - pa)[np.isfinite(pa).all(axis=1)]  # display pixels (NaN: the breaks)
        assert len(shift) and np.allclose(shift, 1.6 * fig.dpi / 72, atol=1e-6)


def test_a_method_without_a_path_keeps_its_legend_entry_with_its_count(tmp_path):
    from cspace_assist.apps.bench import run_bench
    from cspace_assist.apps.bench_suite import load_suite

    tasks = [t for t in load_suite("default")[0] if t.name == "paper-fig3"]
    settings = Settings(planners=("rrt",), runs=2, time_limit=1e-6, simulated=False)
    records, drawn = run_bench(tasks, settings)
    rrt = [r for r in records if r.method == "rrt"]
    assert not any(r.success for r in rrt)  # 1 us: no path
    write_outputs(tmp_path / "out", tasks, records, drawn, settings, 0.0)
    # Read the labels back from the picture's legend, as drawn.
    from cspace_assist.apps import bench_pictures

    shown = []
    real = bench_pictures.save_png

    def keep(fig, path):
        shown.extend(t.get_text() for t in fig.axes[-1].get_legend().get_texts())
        return real(fig, path)

    bench_pictures.save_png = keep
    try:
        write_outputs(tmp_path / "out", tasks, records, drawn, settings, 0.0)
    finally:
        bench_pictures.save_png = real
    assert "rrt (0/2)" in shown
    assert any(label.startswith("optimal (1/1)") for label in shown)


def test_the_bench_table_wraps_long_method_names_instead_of_cutting_them():
    from rich.console import Console

    name = "operator:run-of-participant-seventeen.json"
    record = RunRecord(task="paper-fig3", task_id="k", method=name, information="complete",
                       kind="operator", seed=None, status="solved", outcome="success",
                       success=True, valid=True, path_length=7.0, ratio_to_lower_bound=1.04,
                       euclidean_length=5.0, duration_s=30.0, refused_moves=3)
    console = Console(width=100, record=True)
    console.print(results_table([record], Settings()))
    text = console.export_text()
    cells = [line.split("│")[3].strip() for line in text.splitlines() if line.count("│") > 4]
    assert "".join(cells).startswith(name) and "…" not in "".join(cells)


def test_an_edited_scene_is_labelled_with_what_differs():
    fig3 = load_scene("paper-fig3")
    moved = fig3.replace(obstacles=(fig3.obstacles[0].buffer(0.01), *fig3.obstacles[1:]))
    assert scene_difference(fig3, moved) == "1 obstacle changed"
    assert scene_difference(fig3, fig3.replace(start=fig3.target)) == "another start"


def test_the_learning_curve_has_integer_ticks_and_names_conditions_without_success():
    from cspace_assist.apps.study_report import report_figure

    report = {"conditions": ["cspace", "wspace-tip"], "trials": [],
              "learning": {"cspace": {1: 7.0, 2: 6.5, 3: 6.0}, "wspace-tip": {}},
              "table1": {}, "paired": []}
    fig = report_figure(report)
    extents(fig)
    curve = fig.axes[1]
    ticks = [t for t in curve.get_xticks() if curve.get_xlim()[0] <= t <= curve.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks)
    labels = [t.get_text() for t in curve.get_legend().get_texts()]
    assert labels == ["cspace", "wspace-tip (no successful trial)"]
