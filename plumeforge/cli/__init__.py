"""The ``plumeforge`` command line (typer, rich).

Each command module has a ``register(app, bench)``; :func:`build_app` calls
them all. Importing the modules stays cheap: every command imports its heavy
modules lazily, inside the function.
"""

from plumeforge.cli._app import build_app, main

__all__ = ["build_app", "main"]
