"""Regenerate the bench's default suite in ``cspace_assist/suites/default/`` (deterministic).

The suite is the built-in scenes paper-fig3, narrow-passage, no-path and cluttered, three
seeded random scenes of eight obstacles (seeds 1, 2, 3; start and target connected), and the
three-link built-ins three-link-demo, three-link-maze and three-link-no-path. Each task is one
scene file: the scene with its start and target. The ``dynamic`` suite
(``cspace_assist/suites/dynamic/``) holds the scenes with moving obstacles, moving-gate and
sweeper.

Run: ``python benchmarks/make_default_suite.py``
"""

from __future__ import annotations

from pathlib import Path

from cspace_assist import load_scene
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.scene_io import write_scene

SUITES = Path(__file__).resolve().parent.parent / "cspace_assist" / "suites"
OUT = SUITES / "default"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    scenes = [load_scene(n) for n in ("paper-fig3", "narrow-passage", "no-path", "cluttered")]
    scenes += [random_scene(seed, 8) for seed in (1, 2, 3)]
    scenes += [load_scene(n) for n in ("three-link-demo", "three-link-maze", "three-link-no-path")]
    for scene in scenes:
        print(write_scene(scene, OUT / f"{scene.name}.json"))
    (SUITES / "dynamic").mkdir(exist_ok=True)
    for name in ("moving-gate", "sweeper"):
        print(write_scene(load_scene(name), SUITES / "dynamic" / f"{name}.json"))


if __name__ == "__main__":
    main()
