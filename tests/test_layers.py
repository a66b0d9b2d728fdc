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


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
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


def imports_of(path: Path, root: Path = ROOT) -> list[tuple[int, str]]:
    """Return (line, absolute module name) of every import in a module, relative ones resolved.

    ``root``: the folder the module's package lies in (the checkout's by default).
    """
    name = module_name(path, root)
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
    """A probe module laid out as the package is, in a temporary tree (never the source)."""
    bad = tmp_path / "cspace_assist" / "core" / "_upward_probe.py"
    bad.parent.mkdir(parents=True)
    bad.write_text("def f():\n    from ..operators.session import OperatorSession\n")
    assert (2, "cspace_assist.operators.session") in imports_of(bad, tmp_path)
    assert layer_of("cspace_assist.operators.session") > layer_of(module_name(bad, tmp_path))
    assert not (ROOT / "cspace_assist" / "core" / "_upward_probe.py").exists()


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


#: Calls that write a file (the names a call ends in).
WRITERS = {"open", "write_text", "write_bytes", "savefig", "write_path", "write_trajectory",
           "write_scene", "atomic_write_text", "atomic_write_bytes", "export", "export_trial"}
#: The operator's interfaces in apps/: they turn events into console inputs and draw.
INTERFACES = ("cspace_assist.apps.figure", "cspace_assist.apps.widgets")
APPS = [p for p in MODULES if module_name(p).startswith("cspace_assist.apps.")]


def calls_of(path: Path) -> list[tuple[int, str, str]]:
    """Return (line, called name, receiver's source) of every call in a module."""
    tree = ast.parse(path.read_text(), str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Attribute):
                found.append((node.lineno, func.attr, ast.unparse(func.value)))
            elif isinstance(func, ast.Name):
                found.append((node.lineno, func.id, ""))
    return found


@pytest.mark.parametrize("path", APPS, ids=[module_name(p) for p in APPS])
def test_an_operators_recording_is_written_only_through_a_console(path):
    """In apps/, a recording is exported by a console (its recording policy) and no other way;
    the interfaces write nothing themselves (their export button calls the console's)."""
    name = module_name(path)
    exports = [(line, f"{receiver}.{called}") for line, called, receiver in calls_of(path)
               if called in ("export", "export_trial") and not receiver.endswith("console")]
    assert exports == [], f"{name} exports a recording without its console: {exports}"
    if name in INTERFACES:
        writes = [(line, called) for line, called, _ in calls_of(path) if called in WRITERS]
        assert writes == [], f"{name} writes a file itself: {writes}"


def test_the_layer_test_sees_a_write_in_an_interface(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f(session, console, fig):\n    session.export('a.json')\n"
                     "    console.export()\n    fig.savefig('b.png')\n")
    assert [(c, r) for _, c, r in calls_of(probe) if c in WRITERS] == [
        ("export", "session"), ("export", "console"), ("savefig", "fig")]


def test_the_figure_holds_no_tool_state():
    """The tools are the console's (operators/tools.py); the figure keeps drawing state only."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist import load_scene
    from cspace_assist.apps.figure import OperatorFigure
    from cspace_assist.operators.console import Console
    from cspace_assist.operators.session import OperatorSession
    from cspace_assist.operators.tools import Tool

    assert not (ROOT / "cspace_assist" / "apps" / "tools.py").exists()
    for path in APPS:
        classes = [n.name for n in ast.walk(ast.parse(path.read_text()))
                   if isinstance(n, ast.ClassDef)]
        assert not [c for c in classes if c.endswith("Tool")], module_name(path)
    figure = Figure()
    FigureCanvasAgg(figure)
    console = Console(OperatorSession(load_scene("open"), resolution=16))
    ui = OperatorFigure(console, figure)
    held = {k: v for k, v in vars(ui).items() if isinstance(v, Tool) or (
        isinstance(v, dict) and any(isinstance(t, Tool) for t in v.values()))}
    assert held == {}
    assert not {"tool", "tools", "held", "wasd", "overlays", "record", "autosave",
                "trial"} & set(vars(ui))
