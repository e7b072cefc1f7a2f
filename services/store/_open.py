"""One entry point from a command-line ``--db`` value to a store."""

from __future__ import annotations

import os
from pathlib import Path

from services.store._interface import Store
from services.store._memory import MemoryStore
from services.store._sqlalchemy import SQLAlchemyStore

__all__ = ["open_store", "store_url"]


def store_url(url_or_path: str | os.PathLike[str]) -> str:
    """The SQLAlchemy URL for a ``--db`` value: URLs as they are, paths as absolute SQLite files.

    The path is made absolute so a later change of working directory cannot
    point the store at another file.
    """
    text = os.fspath(url_or_path)
    if "://" in text:
        return text
    return f"sqlite:///{Path(text).expanduser().resolve()}"


def open_store(url_or_path: str | os.PathLike[str]) -> Store:
    """``memory`` → :class:`MemoryStore`; ``x://...`` → that URL; a path → SQLite file there.

    A plain path's missing parent folders are created (SQLite's own error
    for them, "unable to open database file", does not say what is wrong).
    """
    text = os.fspath(url_or_path)
    if text == "memory":
        return MemoryStore()
    if "://" not in text:
        Path(text).expanduser().resolve().parent.mkdir(parents=True, exist_ok=True)
    return SQLAlchemyStore(store_url(text))
