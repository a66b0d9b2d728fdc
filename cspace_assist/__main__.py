"""Run the command line as ``python -m cspace_assist`` or as the ``cspace-assist`` script."""

from __future__ import annotations

import signal
import sys

from . import _SIGINT_BEFORE_START, _interrupted_at_start

__all__ = ["main"]


def main() -> None:
    """Start the command line; Ctrl-C at any point ends it with one line and exit code 130."""
    previous = signal.signal(signal.SIGINT, _interrupted_at_start)
    if previous is _interrupted_at_start:  # the package set it as it loaded
        previous = _SIGINT_BEFORE_START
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
