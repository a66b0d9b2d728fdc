"""The two-link maps and their components are exactly those of the two-link design.

``tests/data/two_link_maps.json`` holds digests of every built-in scene's map, free
components and virtual obstacles at 256 and 512, made by the version before the N-joint core
(its ``made_by`` field says which).
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from cspace_assist import compute_cspace, load_scene

SAVED = json.loads((Path(__file__).parent / "data" / "two_link_maps.json").read_text())
CASES = sorted(k for k in SAVED if "@" in k)


def digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]


@pytest.mark.parametrize("case", CASES)
def test_builtin_maps_are_unchanged(case):
    name, resolution = case.split("@")
    cmap = compute_cspace(load_scene(name), int(resolution))
    saved = SAVED[case]
    assert digest(cmap.occupied) == saved["occupied"]
    assert digest(cmap.free_labels.astype(np.int64)) == saved["free_labels"]
    assert digest(cmap.obstacle_labels.astype(np.int64)) == saved["obstacle_labels"]
    assert cmap.virtual_obstacle_count == saved["virtual_obstacles"]
    assert cmap.free_component_count == saved["free_components"]
