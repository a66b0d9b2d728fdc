"""Benchmark: the operator's figure on the Agg backend, driven by synthetic mouse events.

It measures, with a 512 x 512 map, the time from a drag event in the C-space pane to the
redrawn canvas (the moving artists blitted, not the whole figure drawn again), with complete
information and with proximity sensing (R = 0.1: the configurations of the event sensed, and
what became known drawn at most every 0.15 s), and from an obstacle moved in W-space to the
redrawn C-space map. It prints median and 95th-percentile
milliseconds, with a full redraw of the figure measured in the same run as the baseline, and
the JSON line last.

It also times the operator console's inputs without drawing (`cspace_assist.operators.console`):
a drag event on the C-space pane (the session's updates toward the pointer) and the view made
after it, and in a trial a refused mode key and a tick of the trial's clock with its view.

Targets: a drag step at most 10 ms median; an obstacle move at most 50 ms; a console input
(the drag event, headless) at most 1 ms; the view made after it at most 0.3 ms.

Run: ``python benchmarks/bench_figure.py``
"""

from __future__ import annotations

import json
import platform
import time

import numpy as np
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cspace_assist import load_scene
from cspace_assist.apps.figure import OperatorFigure
from cspace_assist.core.scene import Information
from cspace_assist.core.torus import wrap
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.session import OperatorSession

RESOLUTION = 512


def event(ui, name, ax, xy, button=1):
    x, y = ax.transData.transform(xy)
    MouseEvent(name, ui.figure.canvas, x, y, button=button)._process()


def stats(ms: list[float]) -> dict[str, float]:
    return {"median_ms": round(float(np.median(ms)), 2),
            "p95_ms": round(float(np.percentile(ms, 95)), 2),
            "mean_ms": round(float(np.mean(ms)), 2)}


def drag(information: Information) -> tuple[OperatorFigure, list[float]]:
    """Drag the C-point 200 events up in the scene "open"; return the figure and the times."""
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    session = OperatorSession(load_scene("open").replace(information=information), step=0.01,
                              resolution=RESOLUTION)
    ui = OperatorFigure(Console(session), figure)
    figure.canvas.draw()
    start = wrap(session.config)
    event(ui, "button_press_event", ui.ax_c, start)
    drags = []
    for k in range(1, 201):
        point = wrap(start + np.array([0.0, 0.004 * k]))
        began = time.perf_counter()
        event(ui, "motion_notify_event", ui.ax_c, point)
        drags.append(1000 * (time.perf_counter() - began))
    event(ui, "button_release_event", ui.ax_c, start)
    return ui, drags


def console_inputs() -> tuple[list[float], list[float], list[float]]:
    """Time console inputs without drawing; return the drag events', the views' and the trial's.

    A drag event on the C-space pane and the view after it (the drag of `drag`, headless),
    the view alone; in a W-space trial, a refused mode key, a tick of its clock, and the view.
    """
    session = OperatorSession(load_scene("open"), step=0.01, resolution=RESOLUTION)
    console = Console(session)
    start = wrap(session.config)
    console.press("cspace", start)
    drags, views = [], []
    for k in range(1, 201):
        began = time.perf_counter()
        console.drag("cspace", wrap(start + np.array([0.0, 0.004 * k])))
        viewing = time.perf_counter()
        console.view()
        done = time.perf_counter()
        drags.append(1000 * (done - began))
        views.append(1000 * (done - viewing))
    console.release("cspace")
    trial = Console(OperatorSession(load_scene("paper-fig3")),
                    trial=TrialLock(("joint", "tip"), "Trial 1", 300.0, ("wspace",)))
    keys = []
    for k in range(200):
        began = time.perf_counter()
        trial.key("c" if k % 2 else "t")
        trial.tick()
        trial.view()
        keys.append(1000 * (time.perf_counter() - began))
    return drags, views, keys


def main() -> None:
    _, sensed = drag(Information("proximity", 0.1))
    ui, drags = drag(Information())
    figure, session = ui.figure, ui.console.session

    full = []
    for _ in range(20):
        began = time.perf_counter()
        figure.canvas.draw()
        full.append(1000 * (time.perf_counter() - began))

    KeyEvent("key_press_event", figure.canvas, "m")._process()  # the edit tool
    obstacle = np.array(session.scene.obstacles[0].representative_point().coords[0])
    event(ui, "button_press_event", ui.ax_w, obstacle)
    moves = []
    for k in range(1, 41):
        point = obstacle + np.array([0.0, 0.003 * k])
        began = time.perf_counter()
        event(ui, "motion_notify_event", ui.ax_w, point)  # map recomputed and blitted
        moves.append(1000 * (time.perf_counter() - began))
    event(ui, "button_release_event", ui.ax_w, point)
    moved = session.scene.obstacles[0].representative_point().y - obstacle[1]
    assert abs(moved - 0.12) < 1e-6, f"the obstacle moved {moved}, not 0.12"

    rows = {"drag_step": stats(drags), "drag_step_proximity": stats(sensed),
            "full_redraw": stats(full), "obstacle_move": stats(moves),
            **dict(zip(("console_drag_input", "console_view", "console_trial_key"),
                       (stats(times) for times in console_inputs()), strict=True))}
    ratio = rows["full_redraw"]["median_ms"] / rows["drag_step"]["median_ms"]
    print(f"{'measure':>20} {'median ms':>10} {'p95 ms':>8} {'mean ms':>8}")
    for name, row in rows.items():
        print(f"{name:>20} {row['median_ms']:>10.2f} {row['p95_ms']:>8.2f} "
              f"{row['mean_ms']:>8.2f}")
    sensing = rows["drag_step_proximity"]["median_ms"]
    print(f"\ndrag step {ratio:.1f}x faster than a full redraw; targets: drag <= 10 ms "
          f"({'met' if rows['drag_step']['median_ms'] <= 10 else 'MISSED'}; with proximity "
          f"sensing {sensing:.2f} ms, {'met' if sensing <= 10 else 'MISSED'}), obstacle move "
          f"<= 50 ms ({'met' if rows['obstacle_move']['median_ms'] <= 50 else 'MISSED'}), a "
          f"console input <= 1 ms "
          f"({'met' if rows['console_drag_input']['median_ms'] <= 1 else 'MISSED'}), its view "
          f"<= 0.3 ms ({'met' if rows['console_view']['median_ms'] <= 0.3 else 'MISSED'})")
    print(json.dumps({"benchmark": "figure", "machine": platform.machine(),
                      "resolution": RESOLUTION, "rows": rows,
                      "drag_speedup_over_full_redraw": round(ratio, 1)}))


if __name__ == "__main__":
    main()
