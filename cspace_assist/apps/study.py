"""The study runner: a protocol's trials for one participant, recorded, resumable.

``run_study`` gives a participant their trials (`cspace_assist.core.study_io.trial_plan`) and
records each to ``DIR/ID/<NNN>-<trial|practice>-<condition>-task<K>.json``, a path file whose
metrics add the study's name, the participant, the condition, the task, the trial's number,
whether it was practice and whether the participant was simulated. A trial's file is written
atomically when it ends, so a crash loses at most the trial under way, and a second run for
the participant resumes at the first trial without a file (one who finished adds nothing).
The participant's position in DIR (the number of participants who started before them),
which sets the latin square's order, is kept in ``DIR/ID/participant.json`` at the first run.

With ``simulated`` the participants are the simulated operators
(`cspace_assist.operators.simulated`, labelled simulated): the C-space operator for ``cspace``,
the W-space operator for ``wspace-joint`` and ``wspace-tip``, seeded by the participant's
position and the trial's number, within the trial's time limit; headless, for dry runs and
tests.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

from ..core.errors import InputError
from ..core.fileio import InputFileError, atomic_write_text, parse_json, read_input_text
from ..core.study_io import Protocol, Trial, check_participant, trial_plan
from ..operators.session import OperatorSession

__all__ = ["CONDITION_MODES", "participant_position", "run_study", "simulated_trial",
           "window_trial"]

#: The control mode of each condition.
CONDITION_MODES = {"cspace": "cspace", "wspace-joint": "joint", "wspace-tip": "tip"}
_INSTRUCTIONS = {
    "cspace": "move the C-point to the target T in C-space: drag it, or hold the arrow keys",
    "wspace-joint": "move the arm to the red pose T in W-space: drag a link near its joint",
    "wspace-tip": "move the arm to the red pose T in W-space: drag its endpoint",
}

_PARTICIPANT_FILE = "participant.json"


def participant_position(out: Path, participant: str) -> int:
    """Return the participant's position in ``out``, recording it at their first run."""
    own = out / participant / _PARTICIPANT_FILE
    if own.is_file():
        try:
            data = parse_json(read_input_text(own))
            position = data["position"]
            if isinstance(position, int) and not isinstance(position, bool) and position >= 0:
                return position
        except (InputFileError, KeyError, TypeError):
            pass
        raise InputError(f"{own}: position: not a participant file of cspace-assist; "
                         "move it away to start this participant afresh")
    others = [p for p in out.iterdir() if p.name != participant
              and (p / _PARTICIPANT_FILE).is_file()] if out.is_dir() else []
    return len(others)


def simulated_trial(protocol: Protocol, trial: Trial, seed: int) -> OperatorSession:
    """Run one trial with a simulated participant; return the session (see the module)."""
    from ..operators.simulated import cspace_operator, wspace_operator

    scene = protocol.tasks[trial.task]
    operator = cspace_operator if trial.condition == "cspace" else wspace_operator
    return operator(scene, seed, max_time=protocol.time_limit_s)


def window_trial(protocol: Protocol, trial: Trial, seed: int) -> OperatorSession:
    """Run one trial with a person at the operator's figure; return the session when it ends.

    The figure is locked to the condition's mode, shows the trial's number, the instruction
    and the time left, and closes when the target is reached or the time is up (or when the
    participant closes it: the trial is recorded as it stands). ``seed`` is not used.
    """
    import matplotlib.pyplot as plt

    from .figure import OperatorFigure, TrialView

    count = len(trial_plan(protocol, 0))
    mode = CONDITION_MODES[trial.condition]
    session = OperatorSession(protocol.tasks[trial.task], mode=mode)
    practice = " (practice)" if trial.practice else ""
    view = TrialView(mode, f"Trial {trial.number} of {count}{practice}: "
                           f"{_INSTRUCTIONS[trial.condition]}; {protocol.time_limit_s:g} s",
                     protocol.time_limit_s)
    OperatorFigure(session, trial=view)
    plt.show()
    return session


def run_study(protocol: Protocol, out: str | os.PathLike[str], participant: str, *,
              run_trial: Callable[[Trial, int], OperatorSession] | None = None,
              simulated: bool = False,
              progress: Callable[[Trial], None] | None = None) -> list[Path]:
    """Run the participant's trials that have no recording yet; return the files written.

    Parameters
    ----------
    protocol : Protocol
    out : path-like
        The study's folder (made if missing); the participant's trials go into ``out/ID``.
    participant : str
        The participant's id (letters, digits, ``_``, ``-``).
    run_trial : callable, optional
        ``run_trial(trial, seed)`` runs one trial and returns its session; by default the
        simulated participant (`simulated_trial`) when ``simulated``.
    simulated : bool
        Whether the participants are simulated (recorded in every trial's metrics).
    progress : callable, optional
        Called with each trial before it runs.
    """
    check_participant(participant)
    root = Path(out)
    if run_trial is None:
        if not simulated:
            raise InputError("run_study needs run_trial, or simulated=True")

        def run_trial(trial: Trial, seed: int) -> OperatorSession:
            return simulated_trial(protocol, trial, seed)
    position = participant_position(root, participant)
    folder = root / participant
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / _PARTICIPANT_FILE, json.dumps(
        {"format": "cspace-assist/participant@1", "participant": participant,
         "position": position, "study": protocol.name}, indent=1) + "\n")
    written = []
    for trial in trial_plan(protocol, position):
        file = folder / trial.file
        if file.exists():
            continue  # done in an earlier run
        if progress:
            progress(trial)
        session = run_trial(trial, 1000 * position + trial.number)
        session.export(file, extra={
            "study": protocol.name, "participant": participant, "position": position,
            "condition": trial.condition, "task": protocol.task_names[trial.task],
            "trial": trial.number, "practice": trial.practice, "simulated": simulated,
            "time_limit_s": protocol.time_limit_s})
        written.append(file)
    return written
