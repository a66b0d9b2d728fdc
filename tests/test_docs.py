"""Every public name of the API a user's script imports shows how it is used (its examples run
as doctests in the default test run: ``--doctest-modules`` in pyproject.toml)."""

import inspect

import pytest

import cspace_assist
import planners
from cspace_assist.operators import console, recording, tools

NAMES = [*((cspace_assist, n) for n in cspace_assist.__all__),
         *((planners, n) for n in ("plan", "register", "unregister", "replan", "warm_up")),
         *((m, n) for m in (console, tools, recording) for n in m.__all__)]
#: The classes and functions among them (a constant's comment says what it is).
PUBLIC = [(m, n) for m, n in NAMES
          if inspect.isclass(getattr(m, n)) or inspect.isfunction(getattr(m, n))]


@pytest.mark.parametrize("module, name", PUBLIC, ids=[f"{m.__name__}.{n}" for m, n in PUBLIC])
def test_every_public_name_has_an_example(module, name):
    doc = inspect.getdoc(getattr(module, name)) or ""
    assert "Examples\n--------\n>>> " in doc, f"{module.__name__}.{name} has no Examples section"


def test_the_doctests_run_in_the_default_run():
    from pathlib import Path

    import tomllib

    config = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    pytest_options = config["tool"]["pytest"]["ini_options"]
    assert "--doctest-modules" in pytest_options["addopts"]
    assert {"cspace_assist", "planners"} <= set(pytest_options["testpaths"])
