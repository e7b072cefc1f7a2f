"""How every command's help reads, set once for the whole command tree.

typer 0.29 shows each parameter's Python type: `--json <bool>`, `--env <str>`,
`--submit <list[str]>`, `<int range>`, and `{controller}` in the usage line. `tidy`
gives each parameter of the tree (the `--help` options too) a class that shows what
click-based tools show instead: nothing after a flag, TEXT, INTEGER, FLOAT, PATH,
`[a|b|c]` for a fixed set of values (a `Literal`, which typer also checks), and an
argument's name in capitals. A help text may name the bundled configs with
`{environments}`, `{experiments}`, `{controllers}`, `{campaigns}`, `{infotaxis}` or
`{starts}` (the bundled environments' start regions): the names are read from
configs/ when the help is shown, so other invocations do not pay for listing them.
"""

from __future__ import annotations

import functools
from enum import Enum
from pathlib import Path
from typing import Any, get_args

import typer
from typer.core import TyperArgument, TyperGroup, TyperOption

__all__ = ["Group", "tidy", "value_name"]

# placeholder: (folder of configs/, file suffix)
_BUNDLED = {"environments": ("environments", ".yaml"), "experiments": ("experiments", ".yaml"),
            "controllers": ("controllers", ".txt"), "campaigns": ("campaigns", ".yaml"),
            "infotaxis": ("infotaxis", ".json")}
_CHOICES_WIDTH = 28  # the longest [a|b|c] shown in the type column


@functools.cache
def bundled_names(kind: str) -> str:
    """The bundled configs of `kind` (a key of `_BUNDLED`, or "starts"), comma-separated."""
    from common.config import bundled_files, environment_names, load_environment

    if kind == "starts":
        regions = (r for env in environment_names() for r in load_environment(env).start_regions)
        return ", ".join(dict.fromkeys(regions))
    return ", ".join(p.stem for p in bundled_files(*_BUNDLED[kind]))


def _expand(text: str | None) -> str | None:
    if text is None or "{" not in text:
        return text
    for kind in (*_BUNDLED, "starts"):
        token = "{" + kind + "}"
        if token in text:
            text = text.replace(token, bundled_names(kind))
    return text


def _choices(param: TyperArgument | TyperOption) -> list[str] | None:
    desc = param.type_descriptor
    if not desc.is_choice:
        return None
    return [str(c.value if isinstance(c, Enum) else c) for c in desc.choices or ()]


def value_name(param: TyperArgument | TyperOption) -> str:
    """What a value of `param` is, as click names it: TEXT, INTEGER, [a|b|c] (a set too
    long for the column is named after the parameter, its values go to the help), ..."""
    choices = _choices(param)
    if choices is not None:
        shown = "[" + "|".join(choices) + "]"
        return shown if len(shown) <= _CHOICES_WIDTH else (param.name or "value").upper()
    desc = param.type_descriptor
    annotation = get_args(desc.annotation)[0] if desc.is_list else desc.annotation
    if desc.is_path or (isinstance(annotation, type) and issubclass(annotation, Path)):
        return "PATH"
    return {int: "INTEGER", float: "FLOAT", bool: "BOOLEAN"}.get(annotation, "TEXT")


class _HelpText:
    """`help` as shown: the bundled names filled in, and a set of values too long for the
    type column listed (a data descriptor: it wins over the instance attribute typer set)."""

    def __get__(self, param: Any, owner: type | None = None) -> str | None:
        text = _expand(param.__dict__.get("help"))
        choices = _choices(param)
        if choices is not None and value_name(param) != "[" + "|".join(choices) + "]":
            text = f"{text or ''}{': ' if text else ''}{', '.join(choices)}"
        return text

    def __set__(self, param: Any, value: str | None) -> None:
        param.__dict__["help"] = value


class _Option(TyperOption):
    help = _HelpText()

    def display_type_rich(self, ctx: Any) -> str | None:
        if self.is_flag or self.count:
            return None
        return self.metavar if self.metavar is not None else value_name(self)


class _Argument(TyperArgument):
    help = _HelpText()

    def display_type_rich(self, ctx: Any) -> str | None:
        return value_name(self)

    def _usage_display_name(self) -> str:
        name = self.display_name_raw if self.required else f"[{self.display_name_raw}]"
        return name + ("..." if self.nargs != 1 else "")


def tidy(command: Any) -> None:
    """Give every parameter of `command` and of its subcommands the classes above."""
    help_option = command.get_help_option(typer.Context(command))
    for param in [*command.params, *([help_option] if help_option else [])]:
        if isinstance(param, TyperArgument):
            param.__class__ = _Argument
            if param.metavar is None and param.name:
                param.metavar = param.name.upper()
        elif isinstance(param, TyperOption):
            param.__class__ = _Option
    for sub in getattr(command, "commands", {}).values():
        tidy(sub)


class Group(TyperGroup):
    """The root group: its tree is tidied once built (`typer.Typer(cls=Group)`)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        tidy(self)
