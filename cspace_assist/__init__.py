"""cspace-assist: assisted teleoperation of a planar two-link arm through its C-space.

The public API (DESIGN.md)::

    from cspace_assist import load_scene, compute_cspace, is_free, segment_is_free
    from cspace_assist import read_path, write_path

The names are imported from their modules on first use, so that starting the command line
(and answering Ctrl-C while it starts) does not wait for numpy and shapely.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .arm import Arm
    from .collision import clearance, is_free, path_is_free, segment_is_free
    from .cspace_map import CSpaceMap, compute_cspace
    from .errors import CspaceAssistError
    from .path_io import PathRecord, read_path, write_path
    from .scene import Pose, Scene
    from .scene_io import load_scene

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_HOMES = {
    "Arm": "arm",
    "CSpaceMap": "cspace_map",
    "CspaceAssistError": "errors",
    "PathRecord": "path_io",
    "Pose": "scene",
    "Scene": "scene",
    "clearance": "collision",
    "compute_cspace": "cspace_map",
    "is_free": "collision",
    "load_scene": "scene_io",
    "path_is_free": "collision",
    "read_path": "path_io",
    "segment_is_free": "collision",
    "write_path": "path_io",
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
