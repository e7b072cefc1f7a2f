"""What is bundled: `plumeforge experiments|controllers|environments|campaigns`, each
bundled config by the name the other commands take, with what it is."""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer

__all__ = ["bundled", "register"]

# kind: (folder of configs/, file suffix, what `--help` says)
_KINDS = {
    "experiments": ("experiments", ".yaml", "experiments (`evolve NAME --local`, `submit NAME`)"),
    "controllers": ("controllers", ".txt", "controllers (`simulate NAME`, `validate NAME`)"),
    "environments": ("environments", ".yaml", "environments (`--env NAME`)"),
    "campaigns": ("campaigns", ".yaml", "campaigns (`campaign run NAME --local`)"),
}


def bundled(kind: str) -> list[dict[str, Any]]:
    """Each bundled config of `kind`: its name and description (the YAML's `description`,
    else the file's first comment line)."""
    import yaml

    from common.config import bundled_files

    folder, suffix, _ = _KINDS[kind]
    out = []
    for path in bundled_files(folder, suffix):
        text = path.read_text()
        data = yaml.safe_load(text) if suffix == ".yaml" else None
        description = data.get("description") if isinstance(data, dict) else None
        out.append({"name": path.stem, "description": description or _first_comment(text),
                    "path": str(path)})
    return out


def _first_comment(text: str) -> str:
    """The first sentence of the file's leading comment block."""
    words: list[str] = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words.append(line.lstrip("#").strip())
        joined = " ".join(words)
        if joined.endswith(".") or ". " in joined:
            break
    joined = " ".join(words)
    return joined.split(". ")[0].rstrip(".")


def _lister(kind: str) -> Any:
    def command(as_json: Annotated[bool, typer.Option("--json", help="print them as JSON")]
                = False) -> None:
        items = bundled(kind)
        if as_json:
            typer.echo(json.dumps(items))
            return
        width = max((len(i["name"]) for i in items), default=0)
        for item in items:
            typer.echo(f"{item['name']:{width}s}  {item['description']}")

    command.__doc__ = f"The bundled {_KINDS[kind][2]}."
    return command


def register(app: typer.Typer, bench: typer.Typer) -> None:
    del bench
    for kind in _KINDS:
        app.command(kind)(_lister(kind))
