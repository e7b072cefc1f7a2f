"""What a worker needs of a transport: ask a key a question, get replies back.

A worker's whole conversation with its coordinator is two queries (a long
poll on ``jobs/next``, a hand-in on ``jobs/result``) and one presence (its
liveliness token, up while the link is open). :class:`Link` is that, whatever
carries it: a Zenoh session (workers' ZenohLink) or a direct call into a
coordinator in the same process (services' in-process transport).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

__all__ = ["Link", "Reply"]


@dataclass(frozen=True)
class Reply:
    """One reply to a query: ``ok`` bytes, or ``err`` text (the coordinator refused)."""

    ok: bytes | None = None
    err: str | None = None


class Link(Protocol):
    """One worker process's link: its presence is up from creation to :meth:`close`."""

    def query(self, key: str, payload: bytes, timeout: float) -> list[Reply]:
        """Send `payload` to `key`; the replies that came within `timeout` seconds (none
        when nobody answered). Raises when the link itself fails."""
        ...

    def close(self) -> None:
        """Take the presence down and release the link."""
        ...
