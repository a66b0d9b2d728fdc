"""The study runner: a protocol's trials for one participant, recorded, resumable.

``run_study`` gives a participant their trials (`cspace_assist.core.study_io.trial_plan`) and
records each to ``DIR/ID/<NNN>-<trial|practice>-<condition>-task<K>.json``, a path file whose
metrics add the study's name, the participant, the condition, the task, the trial's number,
whether it was practice and whether the participant was simulated. A trial's file is written
atomically when it ends, so a crash loses at most the trial under way, and a second run for
the participant resumes at the first trial without a file (one who finished adds nothing).
The participant's position in DIR (the number of participants who started before them),
which sets the latin square's order, is assigned under a lock on DIR and kept in
``DIR/ID/participant.json`` at the first run (`enrol`), with the protocol's key: a later run
with another protocol is refused. A participant's trials run under a lock of their own (a
second run at the same time is refused), and a trial file that is damaged stops the run
unless it is to be run again (``redo_damaged``).

With ``simulated`` the participants are the simulated operators
(`cspace_assist.operators.simulated`, labelled simulated): the C-space operator for ``cspace``
and ``cspace-overview``, the slice operator for ``cspace-slice``, the W-space operator for
the W-space conditions (3-D tasks: `cspace_assist.operators.simulated3d`'s C-space operator
and Cartesian jogger), each driving a console under the trial's
lock (`trial_lock`: the condition's modes and panes, the time limit) as a person's figure
does, seeded by the participant's position and the trial's number; headless, for dry runs
and tests. Every trial file is written by its console (`Console.export_trial`). A protocol
with a task that cannot be completed under a condition's control is refused before any trial
(`completion_problems`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

from ..core.errors import CspaceAssistError, InputError, PathFormatError
from ..core.fileio import (
    InputFileError,
    LockHeld,
    atomic_write_text,
    file_lock,
    parse_json,
    read_input_text,
)
from ..core.path_io import PathRecord, read_path
from ..core.path_io3d import Path3DRecord, read_path3d
from ..core.scene import Scene
from ..core.scene3d import Scene3D
from ..core.study_io import (
    HIGHER_DIMENSIONAL,
    Protocol,
    StudyError,
    Trial,
    check_participant,
    protocol_key,
    trial_plan,
    unsupported,
)
from ..core.text import printable
from ..operators.console import Console, TrialLock
from ..operators.console3d import Console3D
from ..operators.session import OperatorSession

__all__ = ["PARTICIPANT_FILE", "PARTICIPANT_FORMAT", "completion_problems", "enrol", "read_trial",
           "recorded_position", "run_study", "simulated_trial", "window_trial"]

_INSTRUCTIONS = {
    "cspace": "move the C-point to the target T in C-space: drag it, or hold the arrow keys",
    "wspace": "move the arm to the red pose T in W-space: drag a link near its joint (j), or "
              "its endpoint (t)",
    "wspace-joint": "move the arm to the red pose T in W-space: drag a link near its joint",
    "wspace-tip": "move the arm to the red pose T in W-space: drag its endpoint",
    "cspace-slice": "move the C-point to the target T: drag it in the slice, turn θ3 with the "
                    "wheel or [ and ]",
    "cspace-overview": "move the C-point to the target T: drag it in the slice, turn θ3 with "
                       "the wheel or [ and ] (the overview shows every θ3)",
}
#: Added to the C-space instruction for an arm of three or more links.
_THETA3 = "; turn θ3 with the wheel or [ and ]"
#: The instructions of a 3-D task's conditions (`Console3D`'s controls).
_INSTRUCTIONS_3D = {
    "wspace": "jog the tool to the red star: arrow keys along x and y, page up and page "
              "down along z",
    "cspace": "move the C-point to the target T in C-space: drag it",
    "cspace-slice": "move the C-point to the target T: drag it in the slice, turn the third "
                    "joint with the wheel",
    "cspace-overview": "move the C-point to the target T: drag it in the slice, turn the "
                       "third joint with the wheel (the overview shows all of its angles)",
}


def completion_problems(protocol: Protocol) -> list[tuple[str, str]]:
    """Return one ``(field, message)`` per task and condition whose trial cannot be completed.

    Under each condition's control modes (`cspace_assist.operators.reachability`): a trial
    that cannot reach its target measures nothing, so `run_study` refuses such a protocol
    before any trial. Tip control keeps the elbow and stays off the straight arm, so a
    target that needs a straight arm or the other elbow is refused for ``wspace-tip``. A
    two-link task under a condition of a slice (`cspace_assist.core.study_io.unsupported`)
    is one of them too: every problem is said at once.
    """
    from ..core.cspace_map import MAX_MAP_JOINTS, compute_cspace
    from ..operators.reachability import completion_problem

    lines = unsupported(protocol)
    said = {field for field, _ in lines}
    for k, (name, scene) in enumerate(zip(protocol.task_names, protocol.tasks, strict=True)):
        if isinstance(scene, Scene3D):
            why = None if f"tasks[{k}]" in said else _no_way3d(scene)
            if why:
                lines.append((f"tasks[{k}]", f"{printable(name)!r} cannot be completed: {why}"))
            continue
        if scene.arm.dof > MAX_MAP_JOINTS:  # the check is on the map
            lines.append((f"tasks[{k}]", f"{printable(name)!r} has a {scene.arm.dof}-link arm: "
                                         "whether its trials can be completed is checked on "
                                         f"the C-space map, of up to {MAX_MAP_JOINTS} joints"))
            continue
        if scene.moving:  # a certified arrival within the trial's time; the modes' bands
            why = _no_arrival(scene, protocol.time_limit_s, protocol.top_speed)
            if why:
                lines.append((f"tasks[{k}]", f"{printable(name)!r} cannot be completed: {why}"))
                continue
            scene = scene.fixed_part()
        cmap = compute_cspace(scene)
        for condition in protocol.conditions:
            if scene.arm.dof < 3 and condition in HIGHER_DIMENSIONAL:
                continue  # said above
            why = completion_problem(scene, protocol.modes(condition, k), cmap)
            if why:
                lines.append((f"tasks[{k}]", f"{printable(name)!r} cannot be completed under "
                                             f"condition {condition}: {why}"))
    return lines

def _no_way3d(scene: Scene3D) -> str | None:
    """Return why a 3-D task has no certified way from its start to its target, or None.

    On the map of its steered joints (`planners.plan3d`'s optimum at the console's
    resolution, `MAP_RESOLUTION_3D`): a way there can be steered in C-space. Whether the
    Cartesian jogging of ``wspace`` can follow it is what a study measures, not checked.
    """
    from planners.plan3d import plan3d

    from ..operators.console3d import MAP_RESOLUTION_3D

    result = plan3d(scene, "optimal", resolution=MAP_RESOLUTION_3D[scene.dof])
    if result.succeeded and result.valid:
        return None
    return (f"no certified way from the start to the target on the map of its steered "
            f"joints ({result.details.get('why', result.status)})")


#: The finest map on which a dynamic task's earliest arrival is checked (cells per joint
#: axis); a coarser one when the check's layers over the trial's time would not fit.
ARRIVAL_CHECK_RESOLUTION = 128


def _no_arrival(scene: Scene, time_limit: float, speed: float) -> str | None:
    """Return why no certified arrival among moving obstacles fits in a trial, or None.

    At the protocol's top speed (``speed``, rad/s: its step rule's), at which its trials move,
    on the finest map up to `ARRIVAL_CHECK_RESOLUTION` whose layers over the trial's time fit
    (`planners.time_optimum.finest_resolution`).
    """
    from planners import plan
    from planners.time_optimum import MAX_LAYER_BYTES, finest_resolution

    dof = scene.arm.dof
    n = finest_resolution(dof, time_limit, speed, ARRIVAL_CHECK_RESOLUTION)
    if n is None:
        return (f"time_limit_s of {time_limit:g} s is too long to check a {dof}-link arrival "
                f"among moving obstacles (over cells x time steps at {speed:g} rad/s, the "
                f"coarsest map's layers exceed {MAX_LAYER_BYTES / 2**20:.0f} MiB): take a "
                "shorter time limit or a faster step rule")
    result = plan(scene, "optimal-in-time", resolution=n, horizon=time_limit, speed=speed)
    if result.succeeded:
        return None
    return (f"no certified arrival within the trial's {time_limit:g} s at the arm's top "
            f"speed of {speed:g} rad/s (the earliest arrival over cells x time, "
            f"{n}^{dof} cells: {result.status})")


#: The format of a participant's file.
PARTICIPANT_FORMAT = "cspace-assist/participant@1"
#: The participant's file in their folder: their position and the protocol's key.
PARTICIPANT_FILE = "participant.json"
#: Held in the study's folder while a participant's position is assigned (one at a time).
_STUDY_LOCK = ".study.lock"
#: Held in a participant's folder while their trials run (one run at a time).
_RUN_LOCK = ".run.lock"


def enrol(protocol: Protocol, out: str | os.PathLike[str], participant: str) -> int:
    """Return the participant's position in the study folder ``out``; enrol them if new.

    A new participant's position is the number of participants enrolled before them, assigned
    under a lock on the folder (two participants started at the same moment get two
    positions) and kept in ``out/ID/participant.json`` with the protocol's `protocol_key`.
    Before a participant is enrolled, the protocol's every task is checked to be completable
    under every condition (`completion_problems`); a participant enrolled already ran a
    protocol of the same key, checked then.

    Raises
    ------
    StudyError
        One line per task and condition that cannot be completed (nothing is written).
    InputError
        If the participant was enrolled with another protocol, or their file is damaged.
    OSError
        If the folder cannot be made or written.
    """
    root = Path(out)
    own = root / participant / PARTICIPANT_FILE
    if not (own.exists() or own.is_symlink()):
        problems = completion_problems(protocol)  # once, before anything is written
        if problems:
            raise StudyError(protocol.source, problems)
    root.mkdir(parents=True, exist_ok=True)
    with file_lock(root / _STUDY_LOCK, wait=True):
        if own.exists() or own.is_symlink():
            return recorded_position(protocol, own, participant)
        position = sum(1 for p in root.iterdir() if p.name != participant
                       and (p / PARTICIPANT_FILE).is_file())
        own.parent.mkdir(exist_ok=True)
        atomic_write_text(own, json.dumps(
            {"format": PARTICIPANT_FORMAT, "participant": participant, "position": position,
             "study": protocol.name, "protocol": protocol_key(protocol)}, indent=1) + "\n")
    return position


def recorded_position(protocol: Protocol, own: Path, participant: str) -> int:
    """Return the position kept in a participant file, if it is one of this protocol.

    Raises
    ------
    InputError
        If the file is damaged, or the participant was enrolled with another protocol.
    """
    try:
        data = parse_json(read_input_text(own))
    except InputFileError as exc:
        raise InputError(f"{own}: {exc.field}: {exc}; move it away to start this participant "
                         "afresh") from None
    position = data.get("position") if isinstance(data, dict) else None
    if (isinstance(position, bool) or not isinstance(position, int) or position < 0
            or data.get("format") != PARTICIPANT_FORMAT):
        raise InputError(f"{own}: position: not a participant file of cspace-assist; move it "
                         "away to start this participant afresh")
    recorded = data.get("protocol")
    same = (recorded == protocol_key(protocol) if recorded is not None
            else data.get("study") == protocol.name)  # a file of an earlier version
    if not same:
        raise InputError(f"{own}: protocol: participant {participant} was enrolled in another "
                         f"protocol (study {printable(str(data.get('study')))[:80]!r}); run this "
                         "one with another --out or another participant id")
    return position


def read_trial(protocol: Protocol, trial: Trial, file: Path) -> PathRecord | Path3DRecord:
    """Return the recording of a finished trial, checking that it says it is that trial.

    ``file`` lies in the participant's folder, which names the participant; a 3-D task's
    trial is a 3-D path file (`read_path3d`).

    Raises
    ------
    CspaceAssistError
        If the file cannot be read as a path, or its metrics name another trial (the file is
        damaged).
    """
    record = (read_path3d(file) if isinstance(protocol.tasks[trial.task], Scene3D)
              else read_path(file))
    m = record.metrics
    expected = {"participant": file.parent.name, "trial": trial.number,
                "condition": trial.condition, "task": protocol.task_names[trial.task],
                "practice": trial.practice}
    wrong = [k for k, v in expected.items() if m.get(k) != v or type(m.get(k)) is not type(v)]
    if wrong:
        raise PathFormatError(f"{file}: metrics.{wrong[0]}: not this trial's")
    return record


def trial_fields(protocol: Protocol, participant: str, position: int, trial: Trial,
                 simulated: bool) -> dict[str, object]:
    """Return the fields a trial's file records in its metrics, which say which trial it is.

    The study, the participant and their position in the order, the trial's condition, task,
    number and practice, whether the participant was simulated, the time limit and the
    protocol's `protocol_key`.
    """
    return {"study": protocol.name, "participant": participant, "position": position,
            "condition": trial.condition, "task": protocol.task_names[trial.task],
            "trial": trial.number, "practice": trial.practice, "simulated": simulated,
            "time_limit_s": protocol.time_limit_s, "protocol": protocol_key(protocol)}


def trial_lock(protocol: Protocol, trial: Trial) -> TrialLock:
    """Return the console's lock of one trial: its condition's modes and panes, its time."""
    count = len(trial_plan(protocol, 0))
    practice = " (practice)" if trial.practice else ""
    task = protocol.tasks[trial.task]
    if isinstance(task, Scene3D):
        what = _INSTRUCTIONS_3D[trial.condition]
        if trial.condition == "cspace" and task.dof >= 3:
            what += "; turn the third joint with the wheel"
    else:
        what = _INSTRUCTIONS[trial.condition]
        if trial.condition == "cspace" and task.arm.dof >= 3:
            what += _THETA3
    return TrialLock(protocol.modes(trial.condition, trial.task),
                     f"Trial {trial.number} of {count}{practice}: "
                     f"{what}; {protocol.time_limit_s:g} s",
                     protocol.time_limit_s, protocol.panes[trial.condition],
                     step=protocol.step, tip_step=protocol.tip_step, key_rate=protocol.key_rate)


def simulated_trial(protocol: Protocol, trial: Trial, seed: int) -> Console | Console3D:
    """Run one trial with a simulated participant on a console under the trial's lock.

    The C-space conditions: the C-space operator, who sees what the trial's panes show (for
    three links, the slice and the overview, or the slice alone: the console's view decides),
    and among moving obstacles the operator who watches the maze move, the warning shade
    shown; the W-space conditions: the W-space operator. A 3-D task: the 3-D C-space operator,
    or the Cartesian jogger (`cspace_assist.operators.simulated3d`).
    """
    from ..operators.simulated import cspace_operator
    from ..operators.simulated3d import cspace_operator3d, jogging_operator3d
    from ..operators.simulated_moving import moving_operator
    from ..operators.simulated_wspace import wspace_operator

    scene, lock = protocol.tasks[trial.task], trial_lock(protocol, trial)
    if isinstance(scene, Scene3D):
        operator = cspace_operator3d if "cspace" in lock.modes else jogging_operator3d
        return operator(scene, seed, trial=lock, max_time=protocol.time_limit_s)
    if "cspace" not in lock.modes:
        return wspace_operator(scene, seed, trial=lock, max_time=protocol.time_limit_s)
    if scene.moving:
        return moving_operator(scene, seed, trial=lock, max_time=protocol.time_limit_s)
    return cspace_operator(scene, seed, trial=lock, max_time=protocol.time_limit_s)


def window_trial(protocol: Protocol, trial: Trial, seed: int) -> Console | Console3D:
    """Run one trial with a person at the operator's figure; return its console when it ends.

    The console is locked to the condition's modes and panes; the figure shows the trial's
    number, the instruction and the time left, and closes when the target is reached or the
    time is up (or when the participant closes it: the trial is recorded as it stands).
    ``seed`` is not used.
    """
    import matplotlib.pyplot as plt

    from .figure import OperatorFigure
    from .figure3d import OperatorFigure3D

    lock, task = trial_lock(protocol, trial), protocol.tasks[trial.task]
    if isinstance(task, Scene3D):
        from ..operators.session3d import Session3D

        console3d = Console3D(Session3D(task), trial=lock)
        OperatorFigure3D(console3d)
        plt.show()
        return console3d
    console = Console(OperatorSession(task, mode=lock.modes[0]), trial=lock)
    OperatorFigure(console)
    plt.show()
    return console


def _check_simulated_arms(protocol: Protocol) -> None:
    """Refuse tasks whose arms the simulated participants cannot steer, one line each."""
    from ..operators.simulated import SIMULATED_JOINTS

    problems = [(f"tasks[{k}]", f"{printable(name)!r} has a {scene.arm.dof}-link arm; the "
                                f"simulated participants steer up to {SIMULATED_JOINTS} links"
                                + (" (two among moving obstacles)" if scene.moving else ""))
                for k, (name, scene) in enumerate(zip(protocol.task_names, protocol.tasks,
                                                      strict=True))
                if not isinstance(scene, Scene3D)  # 3-D: steered 2 or 3 (`unsupported`)
                and scene.arm.dof > (2 if scene.moving else SIMULATED_JOINTS)]
    if problems:
        raise StudyError(protocol.source, problems)


def run_study(protocol: Protocol, out: str | os.PathLike[str], participant: str, *,
              run_trial: Callable[[Trial, int], Console | Console3D] | None = None,
              simulated: bool = False, redo_damaged: bool = False,
              progress: Callable[[Trial], None] | None = None,
              notes: Callable[[Trial], dict[str, object]] | None = None) -> list[Path]:
    """Run the participant's trials that have no recording yet; return the files written.

    Parameters
    ----------
    protocol : Protocol
    out : path-like
        The study's folder (made if missing); the participant's trials go into ``out/ID``.
    participant : str
        The participant's id (letters, digits, ``_``, ``-``).
    run_trial : callable, optional
        ``run_trial(trial, seed)`` runs one trial and returns its console; by default the
        simulated participant (`simulated_trial`) when ``simulated``.
    simulated : bool
        Whether the participants are simulated (recorded in every trial's metrics).
    redo_damaged : bool
        Run again the trials whose file is damaged (`trial_file_problem`); without it such a
        file stops the run before any trial, saying which.
    progress : callable, optional
        Called with each trial before it runs.
    notes : callable, optional
        ``notes(trial)``, after it ran: more fields for its file's metrics (a served trial's
        reconnections); the trial's own fields win.

    Raises
    ------
    InputError
        If the participant was enrolled with another protocol, is being run by another
        process, or has a damaged trial file (without ``redo_damaged``).
    StudyError
        If a task cannot be completed under a condition (`completion_problems`), or, with
        ``simulated``, has an arm of more links than the simulated participants steer.
    OSError
        If the study's folder cannot be made or written.
    """
    check_participant(participant)
    if run_trial is None:
        if not simulated:
            raise InputError("run_study needs run_trial, or simulated=True")

        def run_trial(trial: Trial, seed: int) -> Console | Console3D:
            return simulated_trial(protocol, trial, seed)
    if simulated:
        _check_simulated_arms(protocol)
    position = enrol(protocol, out, participant)
    folder = Path(out) / participant
    try:
        with file_lock(folder / _RUN_LOCK, wait=False):
            return _run_trials(protocol, folder, participant, position, run_trial, simulated,
                               redo_damaged, progress, notes)
    except LockHeld:
        raise InputError(f"{folder}: participant {participant} is being run by another "
                         "process; wait for it to end") from None


def _run_trials(protocol: Protocol, folder: Path, participant: str, position: int,
                run_trial: Callable[[Trial, int], Console | Console3D], simulated: bool,
                redo_damaged: bool, progress: Callable[[Trial], None] | None,
                notes: Callable[[Trial], dict[str, object]] | None) -> list[Path]:
    plan = trial_plan(protocol, position)
    damaged = {}
    for t in plan:
        if (folder / t.file).exists():
            try:
                read_trial(protocol, t, folder / t.file)
            except CspaceAssistError as exc:
                damaged[t.file] = str(exc).splitlines()[0]
    if damaged and not redo_damaged:
        first = next(iter(damaged.values()))
        raise InputError(f"{first} ({len(damaged)} damaged trial file"
                         f"{'' if len(damaged) == 1 else 's'}); run them again with "
                         "--redo-damaged, or move them away")
    written = []
    for trial in plan:
        file = folder / trial.file
        if file.exists() and trial.file not in damaged:
            continue  # done in an earlier run
        if progress:
            progress(trial)
        console = run_trial(trial, 1000 * position + trial.number)
        console.export_trial(file, extra={
            **(notes(trial) if notes else {}),
            **trial_fields(protocol, participant, position, trial, simulated)})
        written.append(file)
    return written
