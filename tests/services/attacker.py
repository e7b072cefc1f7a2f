"""A hostile client on the real Zenoh path: it polls, releases and hands in results itself.

It speaks the wire protocol with its own Zenoh session, as anything that
reaches the router can: with or without a liveliness token, under any
worker id it likes. The tests use it to show what the coordinator refuses.
"""

from __future__ import annotations

import json
import time
import uuid
from typing import Any

import zenoh

from common.wire import Hello, JobMessage, Keys, client_config, decode, encode


class Attacker:
    """One Zenoh client session; `token=True` declares a liveliness token for `worker_id`."""

    def __init__(self, endpoint: str, worker_id: str | None = None, token: bool = True,
                 keys: Keys | None = None) -> None:
        self.keys = keys or Keys()
        self.worker_id = worker_id or f"mallory-{uuid.uuid4().hex[:6]}"
        self.session = zenoh.open(zenoh.Config.from_json5(client_config(endpoint)))
        self.token = (self.session.liveliness().declare_token(self.keys.worker(self.worker_id))
                      if token else None)

    def poll_replies(self, worker_id: str | None = None, timeout: float = 12.0
                     ) -> list[bytes | str]:
        """One long-poll as `worker_id` (default: our own id): each reply's payload (b""
        for a held poll answered empty), or "error: ..." for an error reply. No reply at
        all: no route to the coordinator (yet)."""
        hello = encode(Hello(worker_id=worker_id or self.worker_id))
        out: list[bytes | str] = []
        for reply in self.session.get(self.keys.next_job, payload=hello, timeout=timeout):
            if reply.ok is not None:
                out.append(reply.ok.payload.to_bytes())
            else:
                out.append("error: " + reply.err.payload.to_bytes().decode())
        return out

    def poll(self, worker_id: str | None = None, timeout: float = 12.0) -> JobMessage | None:
        """One long-poll: the job handed out, or None."""
        for data in self.poll_replies(worker_id, timeout):
            if isinstance(data, bytes) and data:
                return decode(JobMessage, data)
        return None

    def poll_until_job(self, timeout: float = 120.0) -> JobMessage:
        """Poll until a job comes. Right after the session opens, a get may find no route
        to the coordinator yet and return at once with no reply: those polls are retried
        too, after a pause."""
        end = time.time() + timeout
        while time.time() < end:
            start = time.time()
            job = self.poll()
            if job is not None:
                return job
            if time.time() - start < 1.0:
                time.sleep(0.2)
        raise AssertionError(f"no job handed to {self.worker_id} in {timeout} s")

    def send(self, message: dict[str, Any]) -> list[str]:
        """A result message (as a dict, so it may break the schema) on the result key.

        Returns the replies: the ack text, or "error: ..." for an error reply.
        """
        data = json.dumps(message).encode()  # json writes NaN / Infinity / -Infinity
        out = []
        for reply in self.session.get(self.keys.result, payload=data, timeout=10.0):
            if reply.ok is not None:
                out.append(reply.ok.payload.to_bytes().decode())
            else:
                out.append("error: " + reply.err.payload.to_bytes().decode())
        return out

    def result_of(self, job: JobMessage, fitness: float, worker_id: str | None = None,
                  **extra: Any) -> dict[str, Any]:
        """A result for every item of `job`, each with `fitness`, under `worker_id`."""
        message: dict[str, Any] = {
            "job_id": job.job_id, "attempt": job.attempt,
            "worker_id": worker_id or self.worker_id,
            "results": [{"index": it.index, "fitness": fitness} for it in job.items], **extra}
        ticket = getattr(job, "ticket", None)
        if ticket is not None and "ticket" not in extra:
            message["ticket"] = ticket  # the job's own ticket: the holder's credential
        return message

    def live_workers(self) -> list[str]:
        replies = self.session.liveliness().get(self.keys.workers, timeout=2.0)
        return [str(r.ok.key_expr).rsplit("/", 1)[-1] for r in replies if r.ok is not None]

    def close(self) -> None:
        if self.token is not None:
            self.token.undeclare()
        self.session.close()

    def __enter__(self) -> Attacker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
