"""The layers of DESIGN.md: imports run one way, apps -> operators -> planners -> core.

Every import of every module is read from its source (those inside functions too), so a lazy
import cannot hide a dependency that runs upward.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: Layer of each package, lowest first; a module may import its own layer and those below.
LAYERS = {"cspace_assist.core": 0, "planners": 1, "cspace_assist.operators": 2,
          "cspace_assist.apps": 3}
MODULES = sorted([*ROOT.glob("cspace_assist/**/*.py"), *ROOT.glob("planners/*.py")])


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(name: str) -> int | None:
    """Return the layer of a module of the project, None for anything else."""
    if name == "cspace_assist.__main__":
        return LAYERS["cspace_assist.apps"]
    if name == "cspace_assist":  # the public API: re-exports of the core
        return LAYERS["cspace_assist.core"]
    for package, layer in LAYERS.items():
        if name == package or name.startswith(package + "."):
            return layer
    return None


def imports_of(path: Path) -> list[tuple[int, str]]:
    """Return (line, absolute module name) of every import in a module, relative ones resolved."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            found.append((node.lineno, target))
            # "from cspace_assist import core" names a sub-package
            found += [(node.lineno, f"{target}.{alias.name}") for alias in node.names
                      if layer_of(f"{target}.{alias.name}") not in (None, layer_of(target))]
    return found


@pytest.mark.parametrize("path", MODULES, ids=[module_name(p) for p in MODULES])
def test_no_import_runs_upward(path):
    here = layer_of(module_name(path))
    assert here is not None, f"{module_name(path)} belongs to no layer"
    upward = [(line, target) for line, target in imports_of(path)
              if (layer_of(target) or 0) > here]
    assert upward == [], f"{module_name(path)} imports a higher layer: {upward}"


@pytest.mark.parametrize("path", MODULES, ids=[module_name(p) for p in MODULES])
def test_matplotlib_and_ompl_stay_in_their_modules(path):
    name = module_name(path)
    targets = {t.split(".")[0] for _, t in imports_of(path)}
    if layer_of(name) < LAYERS["cspace_assist.apps"]:
        assert "matplotlib" not in targets, name
    if name != "planners.ompl_adapter":
        assert "ompl" not in targets, name


def test_the_layer_test_sees_an_upward_import(tmp_path):
    bad = ROOT / "cspace_assist" / "core" / "_upward_probe.py"
    bad.write_text("def f():\n    from ..operators.session import OperatorSession\n")
    try:
        assert (2, "cspace_assist.operators.session") in imports_of(bad)
        assert layer_of("cspace_assist.operators.session") > layer_of(module_name(bad))
    finally:
        bad.unlink()


def test_the_core_planners_and_operators_run_without_matplotlib():
    script = """
import sys
sys.modules["matplotlib"] = None  # any import of matplotlib now fails
import cspace_assist
from cspace_assist import compute_cspace, load_scene
from cspace_assist.core import random_scene, scene_io, path_io, collision
from cspace_assist.operators import OperatorSession, cspace_operator
from planners import plan
scene = load_scene("paper-fig3")
assert compute_cspace(scene, 64).virtual_obstacle_count >= 1
assert plan(scene, "optimal", resolution=64).succeeded
session = OperatorSession(scene)
assert session.request_config(session.config + [0.0, 0.02]).accepted
assert "matplotlib" not in {m.split(".")[0] for m in sys.modules if sys.modules[m] is not None}
print("ok")
"""
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=ROOT, check=False)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr
