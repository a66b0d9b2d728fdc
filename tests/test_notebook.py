"""The tutorial notebook runs from top to bottom (docs/tutorial.ipynb, with ipympl's backend)."""

import importlib.util
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
# Looked for, not imported: importing ipympl here would make it this process's pyplot backend.
pytestmark = pytest.mark.skipif(importlib.util.find_spec("ipympl") is None,
                                reason="needs the notebook extra (ipympl)")

NOTEBOOK = Path(__file__).resolve().parent.parent / "docs" / "tutorial.ipynb"


def test_the_tutorial_notebook_runs(tmp_path):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = "".join(o.get("text", "") for cell in notebook.cells if cell.cell_type == "code"
                      for o in cell.get("outputs", []))
    assert "a path exists: True" in outputs
    assert "optimal: solved" in outputs and "rrtconnect: solved" in outputs
    assert "simulated-cspace" in outputs and "mode cspace" in outputs
    images = [o for cell in notebook.cells for o in cell.get("outputs", [])
              if "image/png" in o.get("data", {})]
    assert images  # the picture of W-space and C-space
