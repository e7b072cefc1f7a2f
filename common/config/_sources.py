"""Where the names a config gives may lead: a file by path, or only a config by name.

A config names other configs: a campaign its base experiment, an experiment its Infotaxis
parameters file. What such a name may reach depends on who wrote the config, so every
reader takes a :class:`ConfigSource`:

- ``LOCAL_CONFIGS`` (``allow_paths=True``), for what a person runs here (``plumeforge evolve
  FILE``, ``campaign run FILE``): a bundled config by name, or any file by path;
- ``ConfigSource(allow_paths=False, dirs=...)``, for a document that came over the API:
  names only, each found in the bundled configs (configs/<kind>/NAME.<suffix>) or in the
  directories the operator lists (``plumeforge up --config-dir DIR``), never a path. A name
  is one or more parts joined by ``/`` (a subfolder of a directory), each of letters,
  digits and ``_ . -`` and not starting with a dot: no absolute path, no ``..``, no hidden
  file. The file it leads to, links followed, must lie inside the directory searched, so a
  link inside a config dir cannot lead out of it.

The bundled configs are searched first, so a file in a config dir never shadows one.
Refusals are ConfigErrors that say what is allowed, never what a file holds.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from common.config._paths import ConfigError, bundled_files, configs_dir

__all__ = ["LOCAL_CONFIGS", "ConfigSource"]

_PART = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
MAX_NAME_CHARS = 255  # a name longer than a file name may be is no name


@dataclass(frozen=True)
class ConfigSource:
    """How the names in a config are found: `allow_paths` (a local user's file paths too)
    and `dirs` (the operator's config directories, searched after the bundled configs)."""

    allow_paths: bool = True
    dirs: tuple[Path, ...] = ()

    @classmethod
    def names_only(cls, dirs: Iterable[str | Path] = ()) -> ConfigSource:
        """Names only: the bundled configs, then files inside `dirs` (made absolute)."""
        return cls(allow_paths=False, dirs=tuple(Path(d).expanduser().resolve() for d in dirs))

    def find(self, kind: str, name: str | Path, suffix: str, label: str) -> Path:
        """The file that `name` names among the configs of `kind` (a folder of configs/:
        ``experiments``, ``infotaxis``) whose files end in `suffix`; with `allow_paths`, a
        path too. ConfigError naming `label` (what the file is) and what is allowed."""
        text = str(name)
        if self.allow_paths and (Path(text).suffix or "/" in text):
            if _is_file(Path(text)):  # a path, as a person writes one here
                return Path(text)
            raise ConfigError(f"{label} file {text!r} does not exist")
        relative = _as_name(text, suffix)
        if relative is not None:
            for root in (configs_dir(kind), *self.dirs):
                found = _inside(root, relative, label, text)
                if found is not None:
                    return found
        if self.allow_paths and _is_file(Path(text)):  # a file without a suffix
            return Path(text)
        if relative is None and not self.allow_paths:
            raise ConfigError(f"{label} {_shown(text)}: a name is wanted, not a path; "
                              f"{self.allowed(kind, suffix)}")
        raise ConfigError(f"unknown {label} {_shown(text)}; {self.allowed(kind, suffix)}")

    def names(self, kind: str, suffix: str) -> list[str]:
        """Every name `find` takes for `kind`: the bundled configs', then those of the files
        in the dirs (``sub/name`` for a file in a subfolder), without their suffix."""
        found = [p.stem for p in bundled_files(kind, suffix)]
        for root in self.dirs:
            for path in sorted(root.rglob(f"*{suffix}")):
                name = path.relative_to(root).as_posix().removesuffix(suffix)
                relative = _as_name(name, suffix)
                try:
                    if relative is not None and _inside(root, relative, "", name):
                        found.append(name)
                except ConfigError:  # a link out of the dir: no name
                    continue
        return list(dict.fromkeys(found))

    def allowed(self, kind: str, suffix: str) -> str:
        """What a name may be, in words (the bundled names, and the config dirs if any)."""
        bundled = ", ".join(p.stem for p in bundled_files(kind, suffix))
        if self.allow_paths:
            return f"bundled: {bundled} (or a file's path)"
        if not self.dirs:
            return (f"allowed: the name of a bundled one ({bundled}); this server lists no "
                    "config dir (`plumeforge up --config-dir DIR` adds one)")
        return (f"allowed: the name of a bundled one ({bundled}) or of a file in one of the "
                f"server's {len(self.dirs)} config dir(s) (`plumeforge up --config-dir`)")


LOCAL_CONFIGS = ConfigSource(allow_paths=True)


def _as_name(text: str, suffix: str) -> Path | None:
    """`text` as a relative file name ending in `suffix` (added if missing), or None when
    it is not a name (absolute, ``..``, a hidden part, a character outside the set)."""
    if not text or len(text) > MAX_NAME_CHARS:
        return None
    parts = text.split("/")
    if not all(_PART.fullmatch(part) for part in parts):
        return None
    if not parts[-1].endswith(suffix):
        parts[-1] += suffix
    return Path(*parts)


def _inside(root: Path, relative: Path, label: str, text: str) -> Path | None:
    """`root / relative` if it is a file whose real path lies inside `root`'s."""
    try:
        base = root.resolve()
        candidate = (base / relative).resolve()
    except (OSError, RuntimeError):  # a name the OS refuses, a loop of links
        return None
    if not candidate.is_relative_to(base):
        if _is_file(base / relative):
            raise ConfigError(f"{label} {_shown(text)} is a link leading out of its config "
                              "directory")
        return None
    return candidate if _is_file(candidate) else None


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except OSError:  # e.g. a name too long for the OS
        return False


def _shown(text: str) -> str:
    """A name as an error shows it: quoted, at most 100 characters."""
    return repr(text if len(text) <= 100 else text[:100] + "...")
