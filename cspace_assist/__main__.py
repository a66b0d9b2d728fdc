"""Run the command line as ``python -m cspace_assist`` or as the ``cspace-assist`` script."""

from __future__ import annotations

import sys

__all__ = ["main"]


def main() -> None:
    """Start the command line; Ctrl-C at any point ends it with one line and exit code 130."""
    try:
        from .apps.cli import app

        app(prog_name="cspace-assist")
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)


if __name__ == "__main__":
    main()
