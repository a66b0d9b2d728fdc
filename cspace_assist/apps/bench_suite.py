"""The bench's suites: tasks read from a built-in suite or a folder, and the recordings on them.

A task is its scene's content, not its name: two different scenes that share a name (a
recording of an edited scene, two random scenes made with other settings) are two tasks with
distinct labels, and files are named from a slug of the label and a hash of the content, never
from the raw name (`file_stem`).

A scene file of a suite that cannot be read is reported in one line (file and field) and left
out; the rest of the suite still runs. An operator recording that cannot be read raises; one
that is not a run of its task (fewer than two samples, or a first sample away from the task's
start) is reported and left out.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..core.errors import InputError, SceneError
from ..core.fileio import (
    InputFileError,
    read_input_text,
)
from ..core.path_io import PathRecord, read_path, run_problem
from ..core.scene import Scene
from ..core.scene_io import scene_from_json, scene_key
from ..core.text import slug

__all__ = ["BUILTIN_SUITES", "MAX_SUITE_FILES", "Task", "file_stem", "load_suite",
           "match_recordings", "scene_difference"]

_SUITES = resources.files("cspace_assist") / "suites"
#: The built-in suites: ``default`` (static tasks of two and three links) and ``dynamic``
#: (tasks among moving obstacles).
BUILTIN_SUITES: tuple[str, ...] = ("default", "dynamic")


#: Most scene files read from a suite folder.
MAX_SUITE_FILES = 1000


def file_stem(label: str, key: str) -> str:
    """Return a safe file name stem for a task: a slug of its label and its key.

    Only ASCII letters, digits, ``.``, ``_`` and ``-`` remain, so no label can name a path
    outside the results folder; the key keeps two tasks with similar labels apart.
    """
    return f"{slug(label, 'task')}-{key[:8]}"


@dataclass(frozen=True)
class Task:
    """One task of a suite: a scene (with its start and target) and where it came from.

    ``name`` is the scene's name; ``label`` tells tasks of one name apart (see `load_suite`);
    ``key`` is `scene_key` of the scene.
    """

    name: str
    scene: Scene
    source: str
    recordings: tuple[tuple[str, PathRecord], ...] = ()
    label: str = ""
    key: str = ""

    @classmethod
    def of(cls, scene: Scene, source: str) -> Task:
        """Return the task of a scene read from ``source``."""
        return cls(scene.name, scene, source, label=scene.name, key=scene_key(scene))


def _distinct_labels(tasks: list[Task]) -> list[Task]:
    """Label tasks that share a name but not a scene apart, saying what differs.

    The first task of a name keeps it; a later one is ``name (edited: <what differs from the
    first>; #key)``, e.g. ``paper-fig3 (edited: 5 obstacles, not 4; #1a2b3c)``.
    """
    first: dict[str, Task] = {}
    out = []
    for task in tasks:
        original = first.setdefault(task.name, task)
        label = task.name if original.key == task.key else (
            f"{task.name} (edited: {scene_difference(original.scene, task.scene)}; "
            f"#{task.key[:6]})")
        out.append(dataclasses.replace(task, label=label))
    return out


def scene_difference(first: Scene, other: Scene) -> str:
    """Return in a few words how ``other`` differs from ``first`` (scenes of one name).

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> fig3 = load_scene("paper-fig3")
    >>> scene_difference(fig3, fig3.replace(obstacles=fig3.obstacles[:3]))
    '3 obstacles, not 4'
    """
    parts = []
    if first.arm != other.arm:
        parts.append("another arm")
    a, b = len(first.obstacles), len(other.obstacles)
    changed = 0 if a != b else sum(not x.equals_exact(y, 0.0) for x, y in zip(
        first.obstacles, other.obstacles, strict=True))
    if a != b:
        parts.append(f"{b} obstacle{'s' if b != 1 else ''}, not {a}")
    elif changed:
        parts.append(f"{changed} obstacle{'s' if changed != 1 else ''} changed")
    for name in ("start", "target"):
        if getattr(first, name) != getattr(other, name):
            parts.append(f"another {name}")
    if first.motions != other.motions:
        parts.append("other motions")
    return ", ".join(parts) or "the same content, written otherwise"


def load_suite(suite: str | os.PathLike[str]) -> tuple[list[Task], list[str]]:
    """Return the tasks of a built-in suite or a folder, and one line per unreadable file.

    Raises
    ------
    InputError
        If ``suite`` is neither a built-in suite nor a folder, or holds no readable scene.
    """
    text = os.fspath(suite)
    if text in BUILTIN_SUITES:
        files = sorted((f.name, f.read_text(encoding="utf-8")) for f in
                       (_SUITES / text).iterdir() if f.name.endswith(".json"))
        label, problems = f"{text} (built-in)", []
    elif Path(text).is_dir():
        files, problems = [], []
        found = sorted(Path(text).glob("*.json"))
        if len(found) > MAX_SUITE_FILES:
            raise InputError(f"{text}: {len(found)} scene files; a suite holds at most "
                             f"{MAX_SUITE_FILES}")
        for f in found:
            try:
                files.append((str(f), read_input_text(f)))
            except InputFileError as exc:
                problems.append(f"{f}: {exc.field}: {exc}")
        label = text
    else:
        raise InputError(f"{text}: no such suite folder or built-in suite "
                         f"(built-in: {', '.join(BUILTIN_SUITES)})")
    tasks: list[Task] = []
    for name, body in files:
        try:
            scene = scene_from_json(body, name)
        except SceneError as exc:
            problems.extend(exc.lines())
            continue
        task = Task.of(scene, name)
        twin = next((t for t in tasks if t.key == task.key), None)
        if twin is not None:
            problems.append(f"{name}: the same scene as {twin.source}")
            continue
        tasks.append(task)
    if not tasks:
        raise InputError(f"{label}: no readable scene file in the suite")
    return _distinct_labels(tasks), problems


def match_recordings(tasks: list[Task], files: list[str | os.PathLike[str]]
                     ) -> tuple[list[Task], list[str]]:
    """Attach each operator recording to the task whose scene it embeds.

    A recording of a scene that is in no task adds that scene as a new task (labelled apart
    from a task of the same name). Returns the tasks and one line per recording left out
    because it is not a run of its task. Raises the `PathFormatError` of a file that cannot be
    read.
    """
    tasks = list(tasks)
    problems = []
    for file in files:
        record = read_path(file)
        why = run_problem(record.scene, record.theta)
        if why:
            problems.append(f"{os.fspath(file)}: samples: {why}")
            continue
        key = scene_key(record.scene)
        i = next((k for k, t in enumerate(tasks) if t.key == key), None)
        if i is None:
            tasks.append(Task.of(record.scene, os.fspath(file)))
            i = len(tasks) - 1
        task = tasks[i]
        tasks[i] = dataclasses.replace(
            task, recordings=(*task.recordings, (os.fspath(file), record)))
    return _distinct_labels(tasks), problems
