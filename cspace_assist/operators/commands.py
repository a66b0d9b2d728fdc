"""The console's commands: what a key, a button or the target box asks of it.

Each command is a function of the console (`cspace_assist.operators.console.Console`) that
uses only its public methods and state, as the key registry's handlers do
(`cspace_assist.operators.keymap`), so that this module imports no console: the console
keeps its inputs, its view and its primitives (say, show, edit, set the target, use a tool),
and a command composes them. Every command that changes the task is refused during a study
trial, saying so (`Console.in_trial`), and does nothing once the trial is over.

Examples
--------
>>> from cspace_assist import load_scene
>>> from cspace_assist.operators import Console, OperatorSession
>>> console = Console(OperatorSession(load_scene("open"), resolution=32))
>>> toggle_assist(console); console.message
'assist on'
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.errors import CspaceAssistError
from ..core.text import printable
from .environment import obstacle_at

__all__ = ["MAX_SCROLL_NOTCHES", "RANDOM_OBSTACLES", "delete_obstacle_at", "random_scene",
           "reset", "run_planner", "toggle_assist", "toggle_evade", "toggle_pause",
           "toggle_tool", "toggle_wasd", "turn_wheel", "type_target", "undo"]

#: Obstacles of the random scene ``n`` makes.
RANDOM_OBSTACLES = 8
#: Most updates one scroll event makes (a fast wheel sends many notches at once).
MAX_SCROLL_NOTCHES = 8


def turn_wheel(console: Any, pane: str, notches: int) -> Any:
    """Turn the joint after the slice's pair a step a notch (the wheel over C-space).

    Three links or more (elsewhere it says so); at most `MAX_SCROLL_NOTCHES` updates an
    event, each under the same step rule and refusals as every move, stopping at the first
    refusal. Returns the last update made (a `Move`), or None.
    """
    session = console.session
    if pane != "cspace" or session.scene.arm.dof < 3:
        console.say("the scroll wheel turns a third joint over C-space, for three links or more")
        return None
    if not console.shows("cspace") or not console.allows("cspace"):
        return None
    session.set_mode("cspace")
    move = None
    for _ in range(min(abs(int(notches)), MAX_SCROLL_NOTCHES)):
        move = session.request_direction(np.array([0.0, 0.0, np.sign(notches)]),
                                         console.slice.steered)
        if not move.accepted:
            break
    console.say(move.message if move is not None else "")
    return move


def toggle_tool(console: Any, name: str) -> None:
    """Use the tool ``name``, or, when it is in use, go back to steering."""
    console.use("steer" if console.tool.name == name else name)


def delete_obstacle_at(console: Any, pane: str | None, point: np.ndarray | None) -> None:
    """Delete the obstacle under the pointer at ``point`` on W-space (``x``)."""
    index = (obstacle_at(console.session.scene, point)
             if pane == "wspace" and point is not None else None)
    if index is None:
        console.say("x deletes the obstacle under the pointer in W-space: none is there")
        return
    console.edit(lambda s: s.delete_obstacle(index))


def toggle_pause(console: Any) -> None:
    """Pause the moving world, or let it run on (for teaching; not during a trial)."""
    if not console.session.scene.moving:
        console.say("nothing moves in this scene: there is nothing to pause")
        return
    if console.in_trial("the world cannot be paused during a trial"):
        return
    world = console.session.world_clock
    world.pause(not world.paused)
    console.say("the world is paused (space: on)" if world.paused else "the world moves on")


def toggle_wasd(console: Any) -> None:
    """Switch WASD steering on or off (on, ``a`` and ``s`` steer instead)."""
    console.steering.wasd = not console.steering.wasd
    console.steering.stop()
    console.say("WASD steering on (k: off, a and s back to assist and sketch)"
                if console.steering.wasd else "WASD steering off")


def toggle_assist(console: Any) -> None:
    """Switch the assist (sliding along obstacles) on or off."""
    if console.in_trial():
        return
    session = console.session
    session.assist = not session.assist
    console.say(f"assist {'on' if session.assist else 'off'}")


def toggle_evade(console: Any) -> None:
    """Switch evade on or off: the computer moves the arm out of a moving obstacle's way.

    Off by default, and refused during a study trial (the participant's moves are
    measured); among moving obstacles only.
    """
    if console.in_trial():
        return
    session = console.session
    if not session.scene.moving:
        console.say("nothing moves in this scene: there is nothing to evade")
        return
    session.evade = not session.evade
    console.say(f"evade {'on' if session.evade else 'off'}: "
                + ("the computer moves the arm out of a moving obstacle's way" if
                   session.evade else "the arm stays where it is steered"))


def undo(console: Any) -> None:
    """Move back one move (the session says how far, or why not)."""
    if not console.takes_input():
        return
    struck = console.session.struck
    if struck is not None:
        console.say(f"undo: nothing moves after a strike ({struck.message}"
                    + ("" if console.trial is not None else "; r starts over") + ")")
        return
    console.say(console.session.undo().message)
    console.after(None)


def reset(console: Any) -> None:
    """Start over at the scene's start, keeping the attempt so far (with autosave).

    The planners' paths, planned from where the arm was, go.
    """
    if console.in_trial() or not console.takes_input():
        return
    kept = console.recording.keep_attempt(console.session)
    console.session.reset()
    console.clear_overlays("planner")
    console.say("back at the start" + kept)


def random_scene(console: Any) -> None:
    """Replace the scene by a new seeded random one (its seed said) and start over."""
    from ..core.random_scene import random_scene as make_scene

    if console.in_trial() or not console.takes_input():
        return
    session = console.session
    kept = console.recording.keep_attempt(session)
    console.random_seed += 1
    console.use("steer", announce=False)
    scene = make_scene(console.random_seed, RANDOM_OBSTACLES, arm=session.scene.arm)
    session.replace_scene(scene.replace(information=session.scene.information))
    console.overlays, console.target_text = [], ""
    console.changed("scene", "overlays")
    console.say(f"random scene, seed {console.random_seed}" + kept)


def run_planner(console: Any, name: str, colour: str = "#9467bd") -> None:
    """Plan from here with ``name``; show its path, its length in the legend.

    Running a planner again replaces its own path only.
    """
    from planners import PLANNERS

    if console.in_trial() or not console.takes_input():
        return
    session = console.session
    try:
        result = session.plan_from_here(name, **PLANNERS[name].pick(seed=0, time_limit=2.0))
    except CspaceAssistError as exc:  # an arm or a world the planner does not take
        console.say(str(exc))
        return
    console.overlays = [o for o in console.overlays
                        if not (o.kind == "planner" and o.label.startswith(f"{name}:"))]
    console.changed("overlays")
    if not result.succeeded:
        console.say(f"{name}: {result.status}")
        return
    console.add_overlay("planner", f"{name}: {result.path_length:.2f} rad", result.path,
                        colour)
    console.say(f"{name}: {result.path_length:.3f} rad (you so far: "
                f"{session.path_length:.3f} rad)")


def type_target(console: Any, text: str) -> None:
    """Set the target from typed text ``"x, y"``, for three links or more ``"x, y[, phi]"``.

    Scene units and radians; a space also separates. Without ``phi`` the target keeps the
    tip's present orientation (and, four links or more, the hand's angles).
    """
    three = console.session.scene.arm.dof >= 3
    try:
        values = np.array([float(v) for v in text.replace(",", " ").split()])
    except ValueError:
        values = np.empty(0)
    if len(values) not in ((2, 3) if three else (2,)) or not np.isfinite(values).all():
        wanted = "x, y and optionally phi" if three else "two numbers, x and y"
        console.say(f"target: type {wanted}, not {printable(text)[:40]!r}")
        return
    console.set_target(values[:2], float(values[2]) if len(values) == 3 else None)
