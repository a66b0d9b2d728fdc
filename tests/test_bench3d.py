"""The bench of the 3-D scenes and its simulated operators: they act through the console's
inputs and read only its view; every run's path is certified; the results are written whole;
the command refuses what it does not take in one line."""

import csv
import json

import numpy as np
from typer.testing import CliRunner

from cspace_assist.apps.bench3d import FIELDS_3D, bench3d_table, run_bench3d, write_bench3d
from cspace_assist.apps.cli import app
from cspace_assist.core.collision3d import Collider
from cspace_assist.core.scene3d import read_scene3d
from cspace_assist.operators import simulated3d

from common import Restricted


class _Seen(Restricted):
    reachable = frozenset({"start", "press", "drag", "release", "key", "scroll", "tick", "view"})
    who = "a simulated 3-D operator"


def test_the_simulated_operators_act_by_inputs_and_see_only_the_view(monkeypatch):
    real = simulated3d.Console3D
    made = []

    def restricted(*args, **kwargs):
        made.append(real(*args, **kwargs))
        return _Seen(made[-1])

    monkeypatch.setattr(simulated3d, "Console3D", restricted)
    scene = read_scene3d("ur5-shelf")
    collider = Collider(scene)
    simulated3d.cspace_operator3d(scene, 0, max_time=30)
    simulated3d.jogging_operator3d(scene, 0, max_time=10)
    steered, jogged = (console.session for console in made)
    assert steered.reached and steered.path_length > 0
    assert jogged.path_length > 0 and jogged.moves_requested > 0
    for session in (steered, jogged):
        assert collider.path_is_free(session.samples[1])


def test_the_bench_of_a_3d_scene_certifies_every_run_and_writes_it_whole(tmp_path):
    records = run_bench3d(("rrtconnect",), 1, 2.0, True, max_time=20,
                          scenes=[read_scene3d("ur5-shelf")])
    methods = [r["method"] for r in records]
    assert methods == ["optimal", "rrtconnect", "cspace-operator", "jogging-operator"]
    assert all(r["valid"] for r in records) and records[0]["succeeded"]
    assert records[2]["succeeded"] and records[2]["path_length"] >= records[0]["path_length"] - 0.1
    assert bench3d_table(records).row_count == 4
    written = write_bench3d(tmp_path / "out", records)
    assert sorted(p.name for p in written) == ["results.csv", "results.json"]
    rows = list(csv.DictReader((tmp_path / "out" / "results.csv").open()))
    assert tuple(rows[0]) == FIELDS_3D and len(rows) == 4
    assert json.loads((tmp_path / "out" / "results.json").read_text())["runs"] == records
    assert np.isfinite([r["path_length"] for r in records if r["succeeded"]]).all()


def test_the_3d_bench_refuses_what_it_does_not_take_in_one_line(tmp_path):
    runner = CliRunner()
    for args, said in ((["--operator", str(tmp_path / "x.json")], "--suite 3d"),
                       (["--planners", "bug1"], "bug1 do not plan 3-D scenes")):
        done = runner.invoke(app, ["bench", "--suite", "3d", *args, "--out",
                                   str(tmp_path / "b")])
        assert done.exit_code == 2 and said in done.output, done.output
        assert not (tmp_path / "b").exists()


def test_the_overview_participant_believes_what_the_slice_and_the_small_multiples_show():
    """The belief, against the map: the slices seen exactly, those between as their union."""
    from cspace_assist.core.cspace_map3d import cell_of, compute_cspace3d
    from cspace_assist.operators.console3d import Console3D
    from cspace_assist.operators.session3d import Session3D

    scene = read_scene3d("elbow3-cage")
    console = Console3D(Session3D(scene, clock=lambda: 0.0), 24)
    view = console.view()
    belief = simulated3d.believed_map3d(view)
    occupied = compute_cspace3d(scene, 24)
    seen = sorted({cell_of(scene, np.array([0.0, 0.0, a]), 24)[2] for a in
                   [*view.overview.angles, view.third]})
    for k in seen:
        np.testing.assert_array_equal(belief[:, :, k], occupied[:, :, k])
    a, b = seen[0], seen[1]  # a cell between two seen slices: blocked where either is
    for k in range(a + 1, b):
        np.testing.assert_array_equal(belief[:, :, k], occupied[:, :, a] | occupied[:, :, b])
    assert (belief != occupied).any()  # a belief, not the map: the cage's bars lie between


def test_with_the_overview_hidden_the_3d_participant_steers_by_the_slice_alone(monkeypatch):
    """The same participant under a slice-only view never forms the overview's belief."""
    from cspace_assist.operators.trial import TrialLock

    used = []
    real = simulated3d.believed_map3d
    monkeypatch.setattr(simulated3d, "believed_map3d",
                        lambda view: used.append(view.overview) or real(view))
    scene = read_scene3d("elbow3-cage")
    slice_only = TrialLock(("cspace",), "Trial 1", 5.0, ("wspace", "cspace"))
    simulated3d.cspace_operator3d(scene, 0, max_time=5, trial=slice_only)
    assert used == []
    overview = TrialLock(("cspace",), "Trial 2", 5.0, ("wspace", "cspace", "overview"))
    simulated3d.cspace_operator3d(scene, 0, max_time=5, trial=overview)
    assert used and all(o is not None for o in used)
