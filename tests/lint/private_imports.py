"""An import-linter contract type: no module imports another package's private modules.

A module whose name has a segment starting with one underscore (``common.sim._wind``,
``services.api._app``) is private to the package that holds it: only modules inside that
package (``common.sim`` and below) may import it. Everyone else goes through the
package's ``__init__``, which exports what others use. ``lint-imports`` (run by ``make
test``) loads this type from ``[tool.importlinter]`` in pyproject.toml.
"""

from __future__ import annotations

from typing import Any

import grimp
from importlinter import Contract, ContractCheck, fields, output


def owner(module: str) -> str | None:
    """The package a private module belongs to (None when the module is public)."""
    parts = module.split(".")
    for k, part in enumerate(parts):
        if part.startswith("_") and not part.startswith("__"):
            return ".".join(parts[:k])
    return None


def inside(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


class PrivateModulesContract(Contract):
    """Options: ``containers``, the top-level packages whose imports are checked."""

    type_name = "private modules"

    containers = fields.ListField(subfield=fields.StringField())

    def check(self, graph: grimp.ImportGraph, verbose: bool) -> ContractCheck:
        roots = list(self.containers)  # type: ignore[call-overload]
        broken: list[dict[str, Any]] = []
        for importer in sorted(graph.modules):
            if not any(inside(importer, r) for r in roots):
                continue
            for imported in sorted(graph.find_modules_directly_imported_by(importer)):
                package = owner(imported)
                if package is None or inside(importer, package):
                    continue
                lines = [d["line_number"] for d in graph.get_import_details(
                    importer=importer, imported=imported)]
                broken.append({"importer": importer, "imported": imported, "package": package,
                               "lines": lines})
        return ContractCheck(kept=not broken, metadata={"broken": broken})

    def render_broken_contract(self, check: ContractCheck) -> None:
        for b in check.metadata["broken"]:
            where = ", ".join(f"l.{n}" for n in b["lines"])
            output.print_error(f"{b['importer']} -> {b['imported']} ({where}): private to "
                               f"{b['package']}; import it from {b['package']}")
            output.new_line()
