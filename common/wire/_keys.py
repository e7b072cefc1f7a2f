"""Zenoh key expressions and session configs shared by coordinator and workers."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

__all__ = ["DEFAULT_ENDPOINT", "Keys", "client_config", "router_config"]

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


@dataclass(frozen=True)
class Keys:
    """The key space of one deployment (`prefix` separates several on one router)."""

    prefix: str = "plumeforge"

    @property
    def next_job(self) -> str:  # queryable: a worker's long-poll for work
        return f"{self.prefix}/jobs/next"

    @property
    def result(self) -> str:  # queryable: a worker hands in a result
        return f"{self.prefix}/jobs/result"

    def worker(self, worker_id: str) -> str:  # liveliness token of one worker process
        return f"{self.prefix}/workers/{worker_id}"

    @property
    def workers(self) -> str:
        return f"{self.prefix}/workers/*"


def _common(extra: dict[str, Any] | None) -> dict[str, Any]:
    cfg: dict[str, Any] = {
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        # zenoh issue #2628: keep RPC queries/replies off the shared-memory path
        "transport": {"shared_memory": {"enabled": False}},
    }
    for key, value in (extra or {}).items():
        cfg[key] = value
    return cfg


def router_config(listen: str = DEFAULT_ENDPOINT, extra: dict[str, Any] | None = None) -> str:
    """JSON5 text of a router session listening on `listen` only (never all interfaces)."""
    cfg = _common(extra)
    cfg.update({"mode": "router", "listen": {"endpoints": [listen]}})
    return json.dumps(cfg)


def client_config(connect: str = DEFAULT_ENDPOINT, lease_ms: int = 2000,
                  extra: dict[str, Any] | None = None) -> str:
    """JSON5 text of a client session connecting to `connect`.

    A short link lease makes a frozen (SIGSTOPped) worker's liveliness token
    vanish within ~`lease_ms` instead of the 10 s default (ZENOH.md).
    """
    cfg = _common(extra)
    cfg.update({"mode": "client", "connect": {"endpoints": [connect]}})
    cfg["transport"]["link"] = {"tx": {"lease": lease_ms}}
    return json.dumps(cfg)
