"""The ``plumeforge`` command line (typer).

Commands are grouped by the package they drive; this module only assembles
them, so importing it stays cheap (every command imports its heavy modules
lazily, inside the function).
"""

from common.cli._app import app, main

__all__ = ["app", "main"]
