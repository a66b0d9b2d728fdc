"""The console's recording policy: where a session's recording goes, and when.

One policy per console. Without a record file nothing is written unless asked (`export`);
with ``autosave`` the recording is written to the record file as it grows (every
`AUTOSAVE_EVERY` new samples, and whenever the target is reached), so that a crash or a closed
window loses nothing, an attempt that is started over (reset, a new random scene) is kept
as a separate file ``<record>-1.json``, ``-2``, ..., and when the interface closes the
export set is written (`at_close`). Every file is written atomically by the
path formats (`cspace_assist.core.path_io.write_path`; a 3-D scene's session,
`cspace_assist.operators.session3d.Session3D`, by `cspace_assist.core.path_io3d`).

The export set: the recording as path JSON at the record file, the same as CSV beside it, and
the recorded path timed as a joint trajectory (``<record>.traj.json``) under
`TRAJECTORY_LIMITS` (the session's `export_trajectory`).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..core.errors import CspaceAssistError
from ..core.text import slug
from .session import OperatorSession

__all__ = ["AUTOSAVE_EVERY", "TRAJECTORY_LIMITS", "RecordingPolicy"]

#: With autosave, the recording is written after this many new samples.
AUTOSAVE_EVERY = 25
#: The joint limits of the exported trajectory: rad/s and rad/s^2, every joint.
TRAJECTORY_LIMITS = (1.0, 2.0)


class RecordingPolicy:
    """Where and when one console's recording is written.

    Parameters
    ----------
    record : path-like, optional
        The record file (``.json``); ``operator-<scene>.json`` in the working folder when
        omitted (written only by `export`).
    autosave : bool
        Write the recording as it grows and keep attempts started over (see the module).

    Examples
    --------
    >>> policy = RecordingPolicy("run.json", autosave=True)
    >>> [file.name for file in policy.export_set()]
    ['run.json', 'run.csv', 'run.traj.json']
    """

    def __init__(self, record: str | os.PathLike[str] | None = None, *, autosave: bool = False):
        self.record = None if record is None else Path(record)
        self.autosave = autosave
        self._saved_at = 0  # samples written by the last save
        self._kept = 0  # attempts kept as separate files

    def record_for(self, session: OperatorSession) -> Path:
        """Return the record file: the one given, or ``operator-<scene>.json`` here.

        ``<scene>`` is a `slug` of the scene's name: a name from a file never names a path.
        """
        return self.record or Path(f"operator-{slug(session.scene.name, 'scene')}.json")

    def export_set(self, session: OperatorSession | None = None) -> list[Path]:
        """Return the files `export` writes: JSON, CSV and the trajectory, in that order."""
        record = self.record if session is None else self.record_for(session)
        return [record, record.with_suffix(".csv"), record.with_suffix(".traj.json")]

    def after_change(self, session: OperatorSession) -> str:
        """Save the recording when it is due (with autosave); return a message if it failed."""
        count = session.sample_count
        if not self.autosave or count <= self._saved_at:
            return ""
        if count - self._saved_at >= AUTOSAVE_EVERY or session.reached:
            try:
                session.export(self.record_for(session))
            except (CspaceAssistError, OSError) as exc:
                return f"autosave failed: {exc}"
            self._saved_at = count
        return ""

    def keep_attempt(self, session: OperatorSession) -> str:
        """Keep the recording so far as ``<record>-K.json`` before it is started over.

        Only with autosave; returns the note for the status line (what became of it).
        """
        if session.sample_count < 2:
            return ""
        if not self.autosave:
            return " (the attempt was not recorded: use --record to keep attempts)"
        self._kept += 1
        record = self.record_for(session)
        kept = record.with_name(f"{record.stem}-{self._kept}.json")
        try:
            session.export(kept)
        except (CspaceAssistError, OSError) as exc:
            return f" (the attempt was NOT kept: {exc})"
        finally:
            self._saved_at = 0
        return f" (the attempt was kept as {kept.name})"

    def at_close(self, session: OperatorSession) -> tuple[list[Path], str]:
        """Write the export set as the interface closes: with autosave, once something moved.

        Returns the files written and the message, as `export` (none without autosave, or
        with nothing recorded).
        """
        if not self.autosave or session.sample_count < 2:
            return [], ""
        return self.export(session)

    def export(self, session: OperatorSession) -> tuple[list[Path], str]:
        """Write the export set; return the files written and the message for the status line.

        The JSON and CSV come first; a trajectory that cannot be timed leaves them written.
        """
        json_file, csv_file, trajectory = self.export_set(session)
        try:
            for file in (json_file, csv_file):
                session.export(file)
        except (CspaceAssistError, OSError) as exc:
            return [], f"not exported: {exc}"
        self._saved_at = session.sample_count
        try:
            session.export_trajectory(trajectory, *TRAJECTORY_LIMITS)
        except (CspaceAssistError, OSError) as exc:
            return ([json_file, csv_file],
                    f"exported {json_file} and {csv_file.name}; no trajectory: {exc}")
        return ([json_file, csv_file, trajectory],
                f"exported {json_file}, {csv_file.name} and {trajectory.name}")
