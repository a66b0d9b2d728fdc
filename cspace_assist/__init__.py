"""cspace-assist: assisted teleoperation of a planar two-link arm through its C-space.

The public API (DESIGN.md)::

    from cspace_assist import load_scene, compute_cspace, is_free, segment_is_free
    from cspace_assist import read_path, write_path
"""

from .arm import Arm
from .collision import clearance, is_free, path_is_free, segment_is_free
from .cspace_map import CSpaceMap, compute_cspace
from .errors import CspaceAssistError
from .path_io import PathRecord, read_path, write_path
from .scene import Pose, Scene
from .scene_io import load_scene

__version__ = "0.1.0"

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
