"""Odour-search controllers: text files, compilation and the episode kernel.

See docs/controllers.md for the controller file format and the bundled
thesis controllers.
"""

from common.controllers._library import (
    PRIMITIVE_SETS,
    controller_names,
    controllers_dir,
    load_controller,
    load_named_controller,
    primitives_of,
    write_controller,
)
from common.controllers._text import ControllerSyntaxError, parse_controller

__all__ = [
    "PRIMITIVE_SETS",
    "ControllerSyntaxError",
    "controller_names",
    "controllers_dir",
    "load_controller",
    "load_named_controller",
    "parse_controller",
    "primitives_of",
    "write_controller",
]
