"""Study protocols (``cspace-assist/study@1``): the paper's experiment, as a file.

A protocol names the tasks (built-in scene names, or scene files in the protocol's folder;
3-D scenes too, ``scene@3``: a URDF arm steered in C-space or by Cartesian jogging of its
tool, `CONDITION_MODES_3D`),
the conditions (`CONDITION_MODES`: ``wspace``, the paper's W-space control with joint and tip
modes, ``wspace-joint``, ``wspace-tip``, ``cspace``, and for arms of three or more links
``cspace-slice``, the slice alone, and ``cspace-overview``, the slice with the overview of
the whole C-obstacle), the practice trials per condition
(not scored), the order of the conditions (``fixed``, or ``latin-square``: counterbalanced by
the participant's position), each trial's time limit, the step rule every participant
moves under (``step``, radians an update in C-space and joint mode, ``tip_step``, scene units
an update in tip mode, and ``key_rate``, updates a second: a person's held key and a
simulated participant alike; the arm's top speed is ``step * key_rate`` radians a second in
the paper's metric), and optionally the panes a condition shows (``"show": {"cspace":
["wspace", "cspace"]}``; by default `CONDITION_PANES`: W-space conditions show W-space only)::

    {"format": "cspace-assist/study@1", "name": "fig3-replication",
     "tasks": ["paper-fig3", "narrow-passage", "scenes/mine.json"],
     "conditions": ["wspace", "cspace"],
     "practice": 1, "order": "latin-square", "time_limit_s": 300}

`read_protocol` checks it whole and reports every problem on its own line (file and field). A
task file must lie inside the protocol's folder: no name in a protocol reaches elsewhere.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import SceneError
from .fileio import InputFileError, parse_json, read_input_text
from .scene import Scene
from .scene3d import Scene3D, builtin_scene3d_names, is_scene3d, read_scene3d, scene3d_key
from .scene_io import builtin_scene_names, load_scene, read_scene, scene_key

__all__ = ["CONDITIONS", "CONDITION_MODES", "CONDITION_MODES_3D", "CONDITION_PANES",
           "HIGHER_DIMENSIONAL", "Task",
           "ID_PARAMETERS", "MAX_PAGE_TEXT", "MAX_PRACTICE", "MAX_STUDY_TASKS",
           "MAX_TIME_LIMIT_S", "ON_RELOAD", "ORDERS", "PANES", "PARTICIPANT_ID", "STEP_RULE",
           "STEP_RULE_BOUNDS", "STUDY_FORMAT", "Protocol",
           "StudyError", "Trial", "check_participant", "protocol_key", "read_protocol",
           "task_key", "task_modes", "trial_plan", "unsupported"]

STUDY_FORMAT = "cspace-assist/study@1"
#: The control modes of each condition: the paper's W-space control (joint and tip modes,
#: its Section 2.1), W-space with one of them, and C-space control.
CONDITION_MODES: dict[str, tuple[str, ...]] = {
    "wspace": ("joint", "tip"), "wspace-joint": ("joint",), "wspace-tip": ("tip",),
    "cspace": ("cspace",), "cspace-slice": ("cspace",), "cspace-overview": ("cspace",)}
#: The conditions of a study.
CONDITIONS: tuple[str, ...] = tuple(CONDITION_MODES)
#: The control modes of each condition for a 3-D task (a URDF arm, `Console3D`'s controls):
#: W-space control is Cartesian jogging of the tool, as real arms are teleoperated today;
#: ``wspace-joint`` and ``wspace-tip`` are the planar arm's and have no 3-D meaning.
CONDITION_MODES_3D: dict[str, tuple[str, ...]] = {
    "wspace": ("tool",), "cspace": ("cspace",), "cspace-slice": ("cspace",),
    "cspace-overview": ("cspace",)}
#: A study's task: a planar scene, or a 3-D one.
Task = Scene | Scene3D
#: The conditions that need an arm of three or more links: the slice of C-space alone, and
#: the slice with the overview of the whole C-obstacle (the paper's "immediate problem").
HIGHER_DIMENSIONAL: tuple[str, ...] = ("cspace-slice", "cspace-overview")
#: The panes an interface has (the overview: of a C-space of three or more joints, beside its
#: slice), and those each condition shows unless the protocol's ``show`` says otherwise: in
#: the paper the W-space subjects saw W-space only, the C-space subjects C-space and the arm
#: in W-space; ``cspace`` shows all of C-space there is.
PANES: tuple[str, ...] = ("wspace", "cspace", "overview")
CONDITION_PANES: dict[str, tuple[str, ...]] = {
    "wspace": ("wspace",), "wspace-joint": ("wspace",), "wspace-tip": ("wspace",),
    "cspace": ("wspace", "cspace", "overview"), "cspace-slice": ("wspace", "cspace"),
    "cspace-overview": ("wspace", "cspace", "overview")}
ORDERS: tuple[str, ...] = ("fixed", "latin-square")
#: Bounds of a protocol: tasks, practice trials per condition, seconds per trial.
MAX_STUDY_TASKS = 100
MAX_PRACTICE = 10
MAX_TIME_LIMIT_S = 3600.0
#: A participant's id: letters, digits, ``_`` and ``-``, 1 to 64 of them (it names a folder).
PARTICIPANT_ID = re.compile(r"[A-Za-z0-9_-]{1,64}")
#: The step rule of a protocol by default: the operator session's step and tip step, and
#: the console's key rate (the arm's top speed 0.02 * 20 = 0.4 rad/s, the planners' over time).
STEP_RULE = {"step": 0.02, "tip_step": 0.02, "key_rate": 20.0}
#: The step rule's bounds: (low, high], a field each.
STEP_RULE_BOUNDS = {"step": (0.0, 0.2), "tip_step": (0.0, 0.2), "key_rate": (0.0, 60.0)}
#: The longest consent or instructions text of a protocol (characters), shown as plain text.
MAX_PAGE_TEXT = 20_000
#: The URL parameters a served study reads a participant's id from, by default.
ID_PARAMETERS = ("participant",)
_PARAMETER = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,39}")
#: What a served study does with the trial in progress when its page comes back (a reload, a
#: dropped connection): go on with it, or record the attempt so far and give it afresh.
ON_RELOAD = ("continue", "restart")
_FIELDS = {"format", "name", "tasks", "conditions", "practice", "order", "time_limit_s",
           "show", "consent", "instructions", "completion_code", "id_parameters", "on_reload",
           *STEP_RULE}


class StudyError(SceneError):
    """A study protocol (or a participant id) is invalid: one line per problem, as scenes."""


@dataclass(frozen=True)
class Protocol:
    """A checked study protocol: its tasks loaded, in the file's order."""

    name: str
    source: str
    task_names: tuple[str, ...]
    tasks: tuple[Task, ...]
    conditions: tuple[str, ...]
    practice: int
    order: str
    time_limit_s: float
    #: The panes each condition shows (`CONDITION_PANES`, or the protocol's ``show``).
    panes: dict[str, tuple[str, ...]] = dataclasses.field(default_factory=dict)
    #: The step rule every participant moves under (`STEP_RULE`'s fields).
    step: float = STEP_RULE["step"]
    tip_step: float = STEP_RULE["tip_step"]
    key_rate: float = STEP_RULE["key_rate"]
    #: A served study's pages (plain text; "" for none): the consent asked for before the
    #: first trial, the instructions shown after it, and the code shown at the end.
    consent: str = ""
    instructions: str = ""
    completion_code: str = ""
    #: The URL parameters a served study reads the participant's id from.
    id_parameters: tuple[str, ...] = ID_PARAMETERS
    #: What a served study does with the trial in progress on a reload (`ON_RELOAD`).
    on_reload: str = "continue"

    def modes(self, condition: str, task: int) -> tuple[str, ...]:
        """Return the control modes of a condition on task number ``task`` (`task_modes`)."""
        return task_modes(self.tasks[task], condition)

    @property
    def top_speed(self) -> float:
        """Return the arm's top speed under the step rule, rad/s in the paper's metric."""
        return self.step * self.key_rate


@dataclass(frozen=True)
class Trial:
    """One trial of a participant: its number (from 1), condition, task, and if it is practice.

    ``file`` is the name of its recording in the participant's folder.
    """

    number: int
    condition: str
    task: int
    practice: bool

    @property
    def file(self) -> str:
        """Return the trial's file name, ``NNN-trial-<condition>-task<K>.json``."""
        kind = "practice" if self.practice else "trial"
        return f"{self.number:03d}-{kind}-{self.condition}-task{self.task + 1}.json"


def task_modes(task: Task, condition: str) -> tuple[str, ...]:
    """Return a condition's control modes on a task (`CONDITION_MODES`, 3-D: `_3D`)."""
    return (CONDITION_MODES_3D if isinstance(task, Scene3D) else CONDITION_MODES)[condition]


def task_key(task: Task) -> str:
    """Return a task's identity by content (`scene_key`, or `scene3d_key` for 3-D)."""
    return scene3d_key(task) if isinstance(task, Scene3D) else scene_key(task)


def check_participant(participant: str) -> str:
    """Return the id if it can name a folder safely; else raise `StudyError`."""
    if not PARTICIPANT_ID.fullmatch(participant):
        raise StudyError("--participant", [("id", f"{participant[:70]!r}: use 1 to 64 letters, "
                                                  "digits, _ or -")])
    return participant


def read_protocol(file: str | os.PathLike[str]) -> Protocol:
    """Read and check a protocol file; its scene files are read from its own folder.

    Raises
    ------
    StudyError
        With one ``(field, message)`` per problem.
    """
    source = os.fspath(file)
    try:
        data = parse_json(read_input_text(file))
    except InputFileError as exc:
        raise StudyError(source, [(exc.field, str(exc))]) from None
    problems: list[tuple[str, str]] = []
    if not isinstance(data, dict):
        raise StudyError(source, [("(top level)", "must be a JSON object")])
    if data.get("format") != STUDY_FORMAT:
        problems.append(("format", f"must be {STUDY_FORMAT!r}"))
    for extra in sorted(set(data) - _FIELDS, key=str)[:5]:
        problems.append((str(extra)[:40], "is not a field of a study protocol"))
    name = data.get("name")
    if not isinstance(name, str) or not 0 < len(name) <= 200 or not name.isprintable():
        problems.append(("name", "must be a printable string of 1 to 200 characters"))
    conditions = _conditions(data.get("conditions"), problems)
    practice = _integer(data.get("practice", 0), "practice", 0, MAX_PRACTICE, problems)
    order = data.get("order", "fixed")
    if order not in ORDERS:
        problems.append(("order", f"must be one of {', '.join(ORDERS)}"))
    limit = data.get("time_limit_s", 300)
    if (isinstance(limit, bool) or not isinstance(limit, (int, float))
            or not math.isfinite(limit) or not 0 < limit <= MAX_TIME_LIMIT_S):
        problems.append(("time_limit_s", f"must be a number of seconds in (0, "
                                         f"{MAX_TIME_LIMIT_S:g}]"))
    names, tasks = _tasks(data.get("tasks"), Path(source).parent, problems)
    panes = _panes(data.get("show", {}), conditions, problems)
    rule = {field: _number(data.get(field, default), field, *STEP_RULE_BOUNDS[field], problems)
            for field, default in STEP_RULE.items()}
    pages = {field: _page_text(data.get(field, ""), field, problems)
             for field in ("consent", "instructions")}
    code = data.get("completion_code", "")
    if not isinstance(code, str) or (code and not PARTICIPANT_ID.fullmatch(code)):
        problems.append(("completion_code", "must be 1 to 64 letters, digits, _ or -"))
    parameters = data.get("id_parameters", list(ID_PARAMETERS))
    if (not isinstance(parameters, list) or not 0 < len(parameters) <= 8
            or not all(isinstance(p, str) and _PARAMETER.fullmatch(p) for p in parameters)):
        problems.append(("id_parameters", "must be a list of 1 to 8 URL parameter names "
                                          "(letters, digits, _)"))
        parameters = list(ID_PARAMETERS)
    on_reload = data.get("on_reload", "continue")
    if on_reload not in ON_RELOAD:
        problems.append(("on_reload", f"must be one of {', '.join(ON_RELOAD)}"))
    if problems:
        raise StudyError(source, problems)
    return Protocol(name, source, names, tasks, conditions, practice, order, float(limit), panes,
                    **rule, **pages, completion_code=code, id_parameters=tuple(parameters),
                    on_reload=on_reload)


def _page_text(value: Any, field: str, problems: list[tuple[str, str]]) -> str:
    """Return a page's plain text (lines of printable characters), or note the problem."""
    if (not isinstance(value, str) or len(value) > MAX_PAGE_TEXT
            or not all(ch.isprintable() or ch in "\n\t" for ch in value)):
        problems.append((field, f"must be plain text of at most {MAX_PAGE_TEXT} characters"))
        return ""
    return value


def _number(value: Any, field: str, low: float, high: float,
            problems: list[tuple[str, str]]) -> float:
    """Return a number in ``(low, high]``; else note the problem (and return ``high``)."""
    if (isinstance(value, bool) or not isinstance(value, (int, float))
            or not math.isfinite(value) or not low < value <= high):
        problems.append((field, f"must be a number in ({low:g}, {high:g}]"))
        return high
    return float(value)


def _panes(value: Any, conditions: tuple[str, ...], problems: list[tuple[str, str]]
           ) -> dict[str, tuple[str, ...]]:
    """Return the panes of each condition: `CONDITION_PANES`, changed by ``show``."""
    panes = {c: CONDITION_PANES[c] for c in conditions}
    if not isinstance(value, dict):
        problems.append(("show", "must be an object: condition -> list of panes"))
        return panes
    for condition, shown in value.items():
        field = f"show.{str(condition)[:40]}"
        if condition not in conditions:
            problems.append((field, "is not a condition of this protocol"))
        elif (not isinstance(shown, list) or not shown or len(set(map(str, shown))) != len(shown)
              or any(p not in PANES for p in shown)):
            problems.append((field, f"must be a list of distinct panes of {', '.join(PANES)}"))
        elif "wspace" not in shown or ("cspace" in CONDITION_MODES[condition]
                                       and "cspace" not in shown):
            problems.append((field, "must show the pane its control steers in (and W-space, "
                                    "where the arm is)"))
        elif "overview" in shown and "cspace" not in shown:
            problems.append((field, "shows the overview beside the C-space slice: show "
                                    "cspace too"))
        elif condition in HIGHER_DIMENSIONAL and (
                ("overview" in shown) != (condition == "cspace-overview")):
            problems.append((field, f"{condition} is defined by whether it shows the "
                                    "overview: leave the overview to the condition"))
        else:
            panes[condition] = tuple(shown)
    return panes


def _integer(value: Any, field: str, low: int, high: int,
             problems: list[tuple[str, str]]) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        problems.append((field, f"must be an integer from {low} to {high}"))
        return low
    return value


def _conditions(value: Any, problems: list[tuple[str, str]]) -> tuple[str, ...]:
    if (not isinstance(value, list) or not value or len(set(map(str, value))) != len(value)
            or any(c not in CONDITIONS for c in value)):
        problems.append(("conditions", f"must be a list of distinct conditions of "
                                       f"{', '.join(CONDITIONS)}"))
        return ()
    return tuple(value)


def _tasks(value: Any, folder: Path, problems: list[tuple[str, str]]
           ) -> tuple[tuple[str, ...], tuple[Task, ...]]:
    if not isinstance(value, list) or not 0 < len(value) <= MAX_STUDY_TASKS:
        problems.append(("tasks", f"must be a list of 1 to {MAX_STUDY_TASKS} scenes"))
        return (), ()
    names, scenes = [], []
    for k, task in enumerate(value):
        field = f"tasks[{k}]"
        if not isinstance(task, str) or not task.isprintable() or not 0 < len(task) <= 255:
            problems.append((field, "must be a built-in scene name or a scene file's path"))
            continue
        try:
            scene = _task_scene(task, folder)
        except StudyError as exc:
            problems.append((field, exc.problems[0][1]))
            continue
        except SceneError as exc:
            problems.extend((field, line) for line in exc.lines()[:3])
            continue
        names.append(task)
        scenes.append(scene)
    return tuple(names), tuple(scenes)


def _task_scene(task: str, folder: Path) -> Task:
    """Return the scene of a task: a built-in name, or a file inside the protocol's folder.

    A built-in 3-D scene's name, or a file of format ``scene@3``, is a 3-D task.
    """
    if task in builtin_scene_names():
        return load_scene(task)
    if task in builtin_scene3d_names():
        return read_scene3d(task)
    path = Path(task)
    try:
        inside = folder.resolve()
        resolved = (inside / path).resolve()
    except (OSError, RuntimeError):  # a symlink loop (RuntimeError before Python 3.13)
        raise StudyError(task, [("", f"{task!r}: cannot be resolved (a symlink loop?)")]) from None
    if path.is_absolute() or ".." in path.parts or inside not in (resolved, *resolved.parents):
        raise StudyError(task, [("", f"{task!r}: a task file must lie in the protocol's "
                                     "folder (a relative path, without ..)")])
    return read_scene3d(resolved) if is_scene3d(resolved) else read_scene(resolved)


def unsupported(protocol: Protocol) -> list[tuple[str, str]]:
    """Return one problem per task and condition that does not fit the task's arm.

    ``cspace-slice`` and ``cspace-overview`` compare ways of showing a C-space of three or
    more joints: a two-link task has no slice to show, so it is refused before any trial
    (with every other problem of the protocol's trials: `cspace_assist.apps.study.
    completion_problems`). A 3-D task steers 2 or 3 joints (its C-space pane is the map or a
    slice of it), has the target's angles (reaching is by configuration), and takes the
    conditions of `CONDITION_MODES_3D`.
    """
    lines = []
    for k, scene in enumerate(protocol.tasks):
        field, name = f"tasks[{k}]", repr(protocol.task_names[k])
        spatial = isinstance(scene, Scene3D)
        dof = scene.dof if spatial else scene.arm.dof
        if spatial and dof not in (2, 3):
            lines.append((field, f"{name} steers {dof} joints; a study's 3-D task steers 2 or "
                                 "3 (its C-space shown as a map, or a slice of it)"))
            continue
        if spatial and scene.target is None:
            lines.append((field, f"{name} gives its target as a tool point; a study's task "
                                 "gives the target's angles (target.theta): it is reached "
                                 "by configuration"))
        for c in protocol.conditions:
            if spatial and c not in CONDITION_MODES_3D:
                lines.append((field, f"{name} is a 3-D task; condition {c} is a planar arm's "
                                     "(W-space control of a URDF arm is Cartesian jogging: "
                                     "wspace)"))
            elif dof < 3 and c in HIGHER_DIMENSIONAL:
                lines.append((field, f"{name} has a two-link arm; condition {c} needs three or "
                                     "more links (its C-space is shown as a slice)"
                              if not spatial else
                              f"{name} steers two joints; condition {c} needs three (its "
                              "C-space is shown as a slice)"))
    return lines


def protocol_key(protocol: Protocol) -> str:
    """Return a short hash (16 hex digits) of what a protocol makes a participant do.

    Its name, its tasks' content (`task_key`, so a task is the same under any file name),
    conditions, practice, order, time limit, panes and step rule (each of the last two only
    where it is not the default, so that the keys of protocols without them stay as they
    were): two protocols with the same key give the same trials. A participant's folder
    records it, so that a run with another protocol is refused.
    """
    rule = {f: getattr(protocol, f) for f, v in STEP_RULE.items() if getattr(protocol, f) != v}
    text = json.dumps([protocol.name, [task_key(t) for t in protocol.tasks],
                       list(protocol.task_names), list(protocol.conditions), protocol.practice,
                       protocol.order, protocol.time_limit_s,
                       sorted((c, list(p)) for c, p in protocol.panes.items()
                              if p != CONDITION_PANES[c]), *([rule] if rule else [])])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def trial_plan(protocol: Protocol, position: int) -> list[Trial]:
    """Return the trials of the participant at ``position`` (0, 1, ...) in their order.

    Conditions come in the protocol's order, or rotated by ``position`` for a latin square
    (each condition comes first, second, ... equally often over as many participants as there
    are conditions; with two conditions, alternately). Within a condition, ``practice`` trials
    on the tasks in turn, then one scored trial per task.
    """
    conditions = list(protocol.conditions)
    if protocol.order == "latin-square" and conditions:
        shift = position % len(conditions)
        conditions = conditions[shift:] + conditions[:shift]
    trials: list[Trial] = []
    for condition in conditions:
        for k in range(protocol.practice):
            trials.append(Trial(len(trials) + 1, condition, k % len(protocol.tasks), True))
        for task in range(len(protocol.tasks)):
            trials.append(Trial(len(trials) + 1, condition, task, False))
    return trials
