"""Run the command line as ``python -m cspace_assist``."""

from .cli import app

app(prog_name="cspace-assist")
