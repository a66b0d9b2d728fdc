"""cspace-assist: assisted teleoperation of planar arms through their C-space.

The package is in three layers, each a sub-package, imports running one way (apps ->
operators -> planners -> core; a test enforces it):

- `cspace_assist.core`: the arm, torus math, scenes and their formats, collision, the C-space
  map, paths and files; imports neither matplotlib, nor ompl, nor `planners`;
- `cspace_assist.operators`: the operator's session (every rule of teleoperation, headless)
  and the simulated operators;
- `cspace_assist.apps`: the interactive figure, the pictures, the bench and the command line.

The public API (DESIGN.md)::

    from cspace_assist import load_scene, compute_cspace, is_free, segment_is_free
    from cspace_assist import read_path, write_path

The names are imported from their modules on first use, so that starting the command line
(and answering Ctrl-C while it starts) does not wait for numpy and shapely.
"""

from __future__ import annotations

import os
import signal
import sys


def _interrupted_at_start(signum: int, frame: object) -> None:
    """End at once on Ctrl-C while the command line loads (nothing to save yet), with one line.

    A KeyboardInterrupt raised there can land in an import's weakref callback, where Python
    prints it as "Exception ignored" with a traceback instead of raising it.
    """
    sys.stderr.write("interrupted\n")
    os._exit(130)


def _started_as_the_command_line() -> bool:
    """Return whether this process is the command line (``cspace-assist`` or ``python -m``)."""
    argv = getattr(sys, "orig_argv", [])
    launched = any(a == "-m" and b == __name__ for a, b in zip(argv, argv[1:], strict=False))
    return launched or os.path.basename(sys.argv[0] if sys.argv else "") == "cspace-assist"


#: The Ctrl-C handler before the command line's start-up one (restored once it has loaded).
_SIGINT_BEFORE_START = (signal.signal(signal.SIGINT, _interrupted_at_start)
                        if _started_as_the_command_line() else None)  # from the first line

import importlib  # noqa: E402
from typing import TYPE_CHECKING, Any  # noqa: E402

if TYPE_CHECKING:
    from .core.arm import Arm
    from .core.collision import clearance, is_free, path_is_free, segment_is_free
    from .core.cspace_map import CSpaceMap, compute_cspace
    from .core.errors import CspaceAssistError
    from .core.path_io import PathRecord, read_path, write_path
    from .core.scene import Pose, Scene
    from .core.scene_io import load_scene

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_HOMES = {
    "Arm": "core.arm",
    "CSpaceMap": "core.cspace_map",
    "CspaceAssistError": "core.errors",
    "PathRecord": "core.path_io",
    "Pose": "core.scene",
    "Scene": "core.scene",
    "clearance": "core.collision",
    "compute_cspace": "core.cspace_map",
    "is_free": "core.collision",
    "load_scene": "core.scene_io",
    "path_is_free": "core.collision",
    "read_path": "core.path_io",
    "segment_is_free": "core.collision",
    "write_path": "core.path_io",
}

__all__ = [
    "Arm",
    "CSpaceMap",
    "CspaceAssistError",
    "PathRecord",
    "Pose",
    "Scene",
    "__version__",
    "clearance",
    "compute_cspace",
    "is_free",
    "load_scene",
    "path_is_free",
    "read_path",
    "segment_is_free",
    "write_path",
]


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
