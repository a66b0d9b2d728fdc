"""Run the command line as ``python -m cspace_assist`` or as the ``cspace-assist`` script."""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["main"]


def _interrupted_at_start(signum: int, frame: object) -> None:
    """End at once on Ctrl-C while the modules load (nothing to save yet), with one line.

    A KeyboardInterrupt raised there can land in an import's weakref callback, where Python
    prints it as "Exception ignored" with a traceback instead of raising it.
    """
    sys.stderr.write("interrupted\n")
    os._exit(130)


def main() -> None:
    """Start the command line; Ctrl-C at any point ends it with one line and exit code 130."""
    previous = signal.signal(signal.SIGINT, _interrupted_at_start)
    try:
        from .apps.cli import app
    finally:
        signal.signal(signal.SIGINT, previous)
    try:
        app(prog_name="cspace-assist")
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)


if __name__ == "__main__":
    main()
