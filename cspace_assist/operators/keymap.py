"""The key registry: every key of every interface, once.

One `Action` a job: the keys that do it, the words the help gives, where it acts (a live
console, a study trial, a replay) and its handler. The consoles dispatch their keys through
`lookup`; ``draw --help``, ``replay --help``, the README's table of keys and the figure's
docstring are made from `help_lines` and `markdown_table`, so that no list of keys is written
twice.

A handler takes the console and the `KeyPress`; it names only the console's public methods
and its commands (`cspace_assist.operators.commands`), so that this module imports no
console. Some actions depend on the console's state, its
*flags*: ``"wasd"`` (``k`` switched WASD steering on) and ``"three"`` (an arm of three links
or more).

Examples
--------
>>> lookup("u", "live").words
'undo the last move, moving back (held: keeps undoing)'
>>> lookup("space", "replay").words
'play or pause'
>>> lookup("a", "live", {"wasd"}).label
'w a s d'
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.study_io import STEP_RULE
from . import commands

__all__ = ["ACTIONS", "CONTEXTS", "Action", "KeyPress", "help_lines", "lookup",
           "markdown_table", "planner_actions", "planner_keys", "press"]

#: Where an action may act: a console that steers, a study trial (a live console under a
#: trial's lock), a replay.
CONTEXTS = ("live", "trial", "replay")


@dataclass(frozen=True)
class KeyPress:
    """A key as an interface hands it over.

    Parameters
    ----------
    key : str
        The key's name (matplotlib's: ``"left"``, ``"["``, ``"enter"``, ``"space"``).
    pane : str or None
        The pane under the pointer (``"wspace"``, ``"cspace"``), for the keys acting there.
    point : ndarray, shape (2,), or None
        The pointer's position on that pane (scene units, or radians).
    """

    key: str
    pane: str | None = None
    point: np.ndarray | None = None


@dataclass(frozen=True)
class Action:
    """One job a key does.

    Parameters
    ----------
    keys : tuple of str
        The keys that do it (matplotlib's names).
    words : str
        What the help says it does.
    handler : callable
        ``handler(console, press)`` does it.
    where : frozenset of str
        The contexts it acts in, of `CONTEXTS`.
    only, unless : frozenset of str
        The console's flags it needs, and those that turn it off (see the module docstring).
    label : str
        The keys as the help writes them (their names joined by spaces by default).
    in_trial : str
        What a study trial says of it when it does not take it ("" : the console's words).
    """

    keys: tuple[str, ...]
    words: str
    handler: Callable[[Any, KeyPress], object]
    where: frozenset[str] = frozenset({"live"})
    only: frozenset[str] = frozenset()
    unless: frozenset[str] = frozenset()
    label: str = ""
    in_trial: str = ""

    def __post_init__(self) -> None:
        if not self.label:
            object.__setattr__(self, "label", " ".join(self.keys))

    def applies(self, where: str, flags: Collection[str]) -> bool:
        """Return whether the action acts in context ``where`` with the console's ``flags``."""
        return (where in self.where and self.only <= set(flags)
                and not self.unless & set(flags))


def _action(keys: str | tuple[str, ...], words: str, handler: Callable[[Any, KeyPress], object],
            *where: str, only: str = "", unless: str = "", label: str = "",
            in_trial: str = "") -> Action:
    return Action((keys,) if isinstance(keys, str) else keys, words, handler,
                  frozenset(where or ("live",)), frozenset(only.split()),
                  frozenset(unless.split()), label, in_trial)


_STEER = ("live", "trial")
#: The keys of a live console and of a replay, in the order the help lists them. The
#: planners' keys come from the planner registry (`planner_actions`).
ACTIONS: tuple[Action, ...] = (
    _action(("left", "right", "up", "down"),
            f"steer while held, {STEP_RULE['key_rate']:g} updates a second (a tap: one step): "
            "the C-point (theta1 right and left, theta2 up and down), the tip in tip mode; the "
            "same step rule and refusals (the keyboard form of the paper's joystick)",
            lambda c, k: c.steer_key(k.key), *_STEER, label="arrows"),
    _action(("w", "a", "s", "d"), "steer as the arrows do, while k has WASD steering on",
            lambda c, k: c.steer_key(k.key), *_STEER, only="wasd"),
    _action(("[", "]"), "three links or more: turn the joint after the slice's pair (the tip's "
            "orientation in tip mode), held to repeat; the scroll wheel over C-space too",
            lambda c, k: c.steer_key(k.key), *_STEER, only="three"),
    _action("k", "WASD steering on and off (while on, a and s steer)",
            lambda c, k: commands.toggle_wasd(c), *_STEER),
    _action("c", "C-space mode (or its button; a mode key leaves any tool)",
            lambda c, k: c.set_mode("cspace"), *_STEER),
    _action("j", "joint mode (or its button)", lambda c, k: c.set_mode("joint"), *_STEER),
    _action("t", "tip mode (or its button)", lambda c, k: c.set_mode("tip"), *_STEER),
    _action("p", "three links or more: the slice shows the next pair of joints",
            lambda c, k: c.cycle_slice(), *_STEER),
    _action("u", "undo the last move, moving back (held: keeps undoing)",
            lambda c, k: commands.undo(c), *_STEER),
    _action("escape", "leave the sketch, polygon or edit tool, clearing its marks",
            lambda c, k: c.use("steer"), *_STEER),
    _action("space", "moving obstacles: pause the world, or let it run on",
            lambda c, k: commands.toggle_pause(c),
            in_trial="the world cannot be paused during a trial"),
    _action("a", "assist: slide along an obstacle instead of stopping at it (beyond the paper)",
            lambda c, k: commands.toggle_assist(c), unless="wasd"),
    _action("v", "moving obstacles: evade on and off (the computer moves the arm out of an "
            "obstacle's way)", lambda c, k: commands.toggle_evade(c)),
    _action("r", "start over (the attempt so far is kept with --record)",
            lambda c, k: commands.reset(c)),
    _action("e", "write the recording as path JSON and CSV (the Export button too)",
            lambda c, k: c.export()),
    _action("n", "a new seeded random scene (its seed in the status line)",
            lambda c, k: commands.random_scene(c)),
    _action("s", "sketch tool: drag a stroke over C-space, or click waypoints and press "
            "enter; collisions are marked, a collision-free path keeping the stroke's way round "
            "the obstacles is offered, and enter follows it (s again: back to steering)",
            lambda c, k: commands.toggle_tool(c, "sketch"), unless="wasd"),
    _action("o", "polygon tool: click its vertices, enter adds the obstacle",
            lambda c, k: commands.toggle_tool(c, "polygon")),
    _action("m", "edit tool: drag an obstacle (off the pane: delete it); the others keep "
            "their names",
            lambda c, k: commands.toggle_tool(c, "edit")),
    _action("x", "delete the obstacle under the pointer",
            lambda c, k: commands.delete_obstacle_at(c, k.pane, k.point)),
    _action("enter", "the tool's: follow the sketch's offer, or add the polygon",
            lambda c, k: c.tool.key("enter")),
    _action("space", "play or pause", lambda c, k: c.toggle_play(), "replay"),
    _action(("left", "right"), "one sample back or on (pauses)",
            lambda c, k: c.step(-1 if k.key == "left" else 1), "replay", label="left right"),
    _action(("[", "]"), "seek a tenth of the recording back or on",
            lambda c, k: c.seek_by(-0.1 if k.key == "[" else 0.1), "replay"),
    _action("home", "back to the start (pauses)", lambda c, k: c.home(), "replay"),
    _action("end", "the last sample", lambda c, k: c.end(), "replay"),
    _action("q", "close the window (draw --record saves the recording first)",
            lambda c, k: c.close(), "live", "trial", "replay"),
)


def planner_keys() -> dict[str, tuple[str, str]]:
    """Return the planner keys: key -> (planner, colour), from the planner registry.

    Examples
    --------
    >>> planner_keys()["4"][0]
    'optimal'
    """
    from planners import PLANNERS

    return {p.key: (p.name, p.colour or "#9467bd")
            for p in sorted(PLANNERS.values(), key=lambda p: p.key or "") if p.key}


def planner_actions() -> tuple[Action, ...]:
    """Return an action a planner key: plan from here, drawn in the planner's colour."""
    return tuple(_action(key, f"plan from here with {name}, drawn with its length",
                         lambda c, k, name=name, colour=colour:
                         commands.run_planner(c, name, colour))
                 for key, (name, colour) in planner_keys().items())


def _planner_words() -> str:
    names = ", ".join(f"{name} ({key})" for key, (name, _) in planner_keys().items())
    return ("plan from here and draw the path in the planner's colour, with its length in the "
            f"legend and beside yours: {names}")


def _all() -> tuple[Action, ...]:
    return ACTIONS + planner_actions()


def lookup(key: str, where: str, flags: Collection[str] = ()) -> Action | None:
    """Return the action of ``key`` in context ``where`` with the console's ``flags``, or None.

    A study trial's console looks in ``"live"``: an action without ``"trial"`` in its
    `Action.where` is then refused by the console with the reason.
    """
    for action in _all():
        if key in action.keys and action.applies(where, flags):
            return action
    return None


def press(console: Any, pressed: KeyPress, *, repeat: bool = False) -> None:
    """Act on a key pressed on a live console: the registry's action for it, where allowed.

    ``repeat``: the key's autorepeat while held (an interface that can tell); a steering key
    then stays held and steers at the console's key rate, without the move of a fresh press,
    so that the speed of a held key is the console's, not the keyboard's. ``q``, and space
    or enter once a trial's end is shown, close the console. In a trial an action the trial
    does not take says why not.
    """
    steering = console.steering
    three = console.session.scene.arm.dof >= 3
    flags = {"wasd"} if steering.wasd else set()
    if three:
        flags.add("three")
    if repeat and pressed.key in steering.keys(three) and console.takes_input():
        steering.held.add(pressed.key)
        return
    if pressed.key == "q" or (console.run.over and pressed.key in ("space", "enter")):
        console.close()
        return
    if not console.takes_input() or console.tool.interrupt():
        return
    action = lookup(pressed.key, "live", flags)
    if action is None:
        return
    trial = console.trial
    if trial is not None and "trial" not in action.where:
        console.say(action.in_trial or f"not during a trial ({' and '.join(trial.modes)}; "
                    "arrows steer, u undoes)")
        return
    action.handler(console, pressed)
    console.after(None)


def help_lines(where: str) -> list[str]:
    """Return the help's lines for context ``where``, one action a line ("keys: words").

    The planners' keys share one line.
    """
    lines = [f"{a.label}: {a.words}" for a in ACTIONS if where in a.where]
    if where in ("live", "trial") and planner_keys():
        lines.append(f"{' '.join(planner_keys())}: {_planner_words()}")
    return lines


def markdown_table() -> str:
    """Return the README's table of a live console's keys: key, what it does, in a trial."""
    rows = ["| key | what it does | in a study trial |", "|---|---|---|"]
    for action in ACTIONS:
        if "live" in action.where:
            keys = " ".join(f"`{k}`" for k in action.keys)
            rows.append(f"| {keys} | {action.words} | "
                        f"{'yes' if 'trial' in action.where else 'no'} |")
    if planner_keys():
        keys = " ".join(f"`{k}`" for k in planner_keys())
        rows.append(f"| {keys} | {_planner_words()} | no |")
    return "\n".join(rows)
