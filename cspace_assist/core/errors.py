"""The errors cspace-assist raises on bad input.

Every error a user can cause derives from :class:`CspaceAssistError`; the command line catches
that one class, prints its message on one line and exits with code 2.
"""

from __future__ import annotations

__all__ = [
    "CspaceAssistError",
    "InputError",
    "InputFileError",
    "LockHeld",
    "OutOfReachError",
    "PathFormatError",
    "SceneError",
    "UnknownFieldWarning",
    "UnsafePathError",
]


class CspaceAssistError(Exception):
    """Base class of every error caused by input: the CLI prints it as one line.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> try:
    ...     load_scene("no-such-scene")
    ... except CspaceAssistError as exc:
    ...     print(str(exc).split(":")[0])
    no-such-scene
    """


class InputError(CspaceAssistError, ValueError):
    """An argument has the wrong shape, type or value."""


class InputFileError(CspaceAssistError):
    """An input file cannot be read or parsed; ``field`` is ``"file"`` or ``"json"``.

    The readers of each format turn it into their own error, naming the file and the field.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(message)


class LockHeld(CspaceAssistError):
    """Another process holds a lock asked for without waiting (`core.fileio.file_lock`)."""


class OutOfReachError(InputError):
    """A work-space point lies outside the arm's annulus ``|l1 - l2| <= r <= l1 + l2``."""


class SceneError(CspaceAssistError):
    """A scene file or scene dictionary is invalid.

    Parameters
    ----------
    source : str
        Where the scene came from: a file path, a built-in name or ``"<scene>"``.
    problems : list of (str, str)
        Each problem as ``(field, message)``; ``field`` is a JSON path such as
        ``"obstacles[2]"`` or ``"arm.l1"``.
    """

    def __init__(self, source: str, problems: list[tuple[str, str]]):
        self.source = source
        self.problems = list(problems)
        super().__init__(self.lines()[0] if len(self.problems) == 1 else "\n".join(self.lines()))

    def lines(self) -> list[str]:
        """Return one line per problem, each naming the source and the field."""
        return [f"{self.source}: {field}: {message}" for field, message in self.problems]


class PathFormatError(CspaceAssistError):
    """A path file is invalid; the message names the file and the field."""


class UnsafePathError(CspaceAssistError):
    """A path was to be exported or returned but is not certified collision-free."""


class UnknownFieldWarning(UserWarning):
    """A file holds a field that its format does not have (a typo?); it is ignored.

    The message names the file and the field; the command line prints it as one
    ``warning:`` line.
    """
