"""Zenoh key expressions and session configs shared by coordinator and workers."""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass
from typing import Any

__all__ = ["DEFAULT_ENDPOINT", "Keys", "client_config", "open_session", "router_config",
           "session_config"]

log = logging.getLogger("plumeforge.wire")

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


def session_config(text: str, base_file: str | None = None) -> Any:
    """A zenoh.Config: `text`'s keys laid over a user's JSON5 file (credentials, TLS, ...).

    Without a file this is just `text`. With one, the file is read by zenoh
    and each top-level key of `text` (mode, endpoints, scouting, lease) is
    inserted over it, so a file holding `transport/auth/usrpwd` or TLS
    settings works with every plumeforge command.
    """
    import zenoh

    if base_file is None:
        return zenoh.Config.from_json5(text)
    config = zenoh.Config.from_file(base_file)
    for key, value in json.loads(text).items():
        _insert(config, key, value)
    return config


def open_session(text: str, base_file: str | None = None, attempts: int | None = None
                 ) -> Any:
    """A zenoh session of :func:`session_config`, retried with backoff (0.2 s doubling to
    4 s) while the router is not up yet: `attempts` times (None: for ever). Raises the
    last error once it stops trying."""
    import zenoh

    delay, tried = 0.2, 0
    while True:
        try:
            return zenoh.open(session_config(text, base_file))
        except zenoh.ZError as err:
            tried += 1
            if attempts is not None and tried >= attempts:
                raise
            log.warning("zenoh open failed (%s); retrying in %.1f s", err, delay)
            time.sleep(delay)
            delay = min(2 * delay, 4.0)


def _insert(config: Any, path: str, value: Any) -> None:
    if isinstance(value, dict) and value:
        for key, inner in value.items():
            _insert(config, f"{path}/{key}", inner)
    else:
        config.insert_json5(path, json.dumps(value))
