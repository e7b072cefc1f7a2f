"""Controller files: the bundled library in configs/controllers, loading and writing.

A controller file is render output with ``#`` comment lines; a header line
``# primitives: osl_team`` names the primitive set the controller needs
(``osl``, ``osl_team``, ``osl_infotaxis``, ``osl_team_infotaxis``; ``osl``
when absent), so a file is self-contained: :func:`load_named_controller`
needs nothing but its name.
"""

from __future__ import annotations

import re
from pathlib import Path

from common.config import bundled_files, configs_dir
from common.controllers._statements import ControllerSyntaxError
from common.controllers._text import parse_controller
from common.gp import Genome, PrimitiveSet, osl_primitives, render

__all__ = [
    "PRIMITIVE_SETS",
    "controller_names",
    "controllers_dir",
    "load_controller",
    "load_named_controller",
    "primitives_of",
    "write_controller",
]

# header name → osl_primitives(team, infotaxis)
PRIMITIVE_SETS: dict[str, tuple[bool, bool]] = {
    "osl": (False, False),
    "osl_team": (True, False),
    "osl_infotaxis": (False, True),
    "osl_team_infotaxis": (True, True),
}
_HEADER = re.compile(r"^\s*#\s*primitives\s*:\s*(?P<name>.*?)\s*$", re.IGNORECASE)


def controllers_dir() -> Path:
    """The folder of the bundled controller files (configs/controllers)."""
    return configs_dir("controllers")


def controller_names() -> list[str]:
    """Names of the bundled controllers (file stems, e.g. ``alg_6_1``)."""
    return [p.stem for p in bundled_files("controllers", ".txt")]


def primitives_of(text: str, source: str = "<text>") -> PrimitiveSet:
    """The primitive set a ``# primitives: NAME`` header asks for (osl without one)."""
    for n, line in enumerate(text.splitlines(), 1):
        m = _HEADER.match(line)
        if m is None:
            continue
        name = m.group("name")
        if name not in PRIMITIVE_SETS:
            raise ControllerSyntaxError(source, n, f"unknown primitive set {name!r}; "
                                        f"allowed: {', '.join(PRIMITIVE_SETS)}")
        team, infotaxis = PRIMITIVE_SETS[name]
        # only the true flags, so the cached set is the one osl_primitives(team=True) gives
        flags = {k: True for k, on in (("team", team), ("infotaxis", infotaxis)) if on}
        return osl_primitives(**flags)
    return osl_primitives()


def load_controller(path: str | Path, pset: PrimitiveSet) -> Genome:
    """Parse the controller file at ``path`` with ``pset`` (errors name path and line)."""
    return parse_controller(Path(path).read_text(encoding="utf-8"), pset, str(path))


def _resolve(name_or_path: str | Path) -> Path:
    path = Path(name_or_path)
    if path.is_file():
        return path
    bundled = controllers_dir() / (path.name if path.suffix == ".txt" else f"{path.name}.txt")
    if path.parent == Path(".") and bundled.is_file():
        return bundled
    raise FileNotFoundError(f"no controller file {str(name_or_path)!r} and no bundled "
                            f"controller of that name; bundled: {', '.join(controller_names())}")


def load_named_controller(name_or_path: str | Path) -> tuple[PrimitiveSet, Genome]:
    """A bundled controller by name (``alg_6_1``) or any file, with the set its header names."""
    path = _resolve(name_or_path)
    text = path.read_text(encoding="utf-8")
    pset = primitives_of(text, str(path))
    return pset, parse_controller(text, pset, str(path))


def write_controller(path: str | Path, pset: PrimitiveSet, genome: Genome,
                     header: str = "") -> None:
    """Write ``render(pset, genome)`` under a ``#`` comment header.

    Each header line gets a ``# `` prefix unless it has one. A
    ``# primitives: {pset.name}`` line is added when the header has none, so
    :func:`load_named_controller` reads the file back with the same set.
    """
    lines = [ln if ln.lstrip().startswith("#") else f"# {ln}".rstrip()
             for ln in header.splitlines()]
    if not any(_HEADER.match(ln) for ln in lines):
        lines.append(f"# primitives: {pset.name}")
    Path(path).write_text("\n".join([*lines, render(pset, genome)]) + "\n", encoding="utf-8")
