"""Store calls that wait out operational faults: a run pauses while its store cannot write.

A store fault (SQLite locked past its busy timeout, a full or failing disk, a PostgreSQL
server out of reach: :func:`services.store.transient`) says nothing about the run, so
it must not fail it. :class:`StoreRetry` makes a store call again after each such
fault, 0.5 s later, then 1 s, 2 s, ... up to every 30 s, until it succeeds or the
run stops. The run loop routes every store call of a run through it (its commits,
status, validation, trajectories and job rows), so a run whose commit is refused
holds the generation it has in hand, the evaluations done, and commits it when the
store is back: it ends with exactly the numbers of an undisturbed run. Every fault
is logged and published (``store_fault``: what, the error, the attempt, when the next
one is; ``store_recovered`` once the call succeeds); any other error is raised at
once, as before.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, TypeVar, cast

from sqlalchemy.exc import DBAPIError

from services.store import transient

__all__ = ["Backoff", "StoreAbandonedError", "StoreRetry", "fault_text"]

log = logging.getLogger("plumeforge.store")

T = TypeVar("T")
_MAX_TEXT = 300


class StoreAbandonedError(RuntimeError):
    """A store call given up after a fault because what it was for stops."""


@dataclass(frozen=True)
class Backoff:
    """The waits between attempts: `first_s`, doubling, at most `longest_s`."""

    first_s: float = 0.5
    longest_s: float = 30.0

    def delays(self) -> Iterator[float]:
        delay = self.first_s
        while True:
            yield delay
            delay = min(self.longest_s, delay * 2)


def fault_text(exc: BaseException) -> str:
    """A fault in one line: the driver's error (``OperationalError: database is locked``),
    without the SQL and parameters SQLAlchemy's message carries."""
    err = exc.orig if isinstance(exc, DBAPIError) and exc.orig is not None else exc
    text = f"{type(err).__name__}: {err}".splitlines()[0]
    return text if len(text) <= _MAX_TEXT else text[:_MAX_TEXT - 1] + "…"


class StoreRetry:
    """Store calls of one owner (a run: ``context={"run_id": ...}``), each made again
    through operational faults; ``on_event(kind, {**context, ...})`` publishes them."""

    def __init__(self, context: dict[str, Any], on_event: Callable[[str, dict[str, Any]], None],
                 backoff: Backoff | None = None) -> None:
        self.context = context
        self.on_event = on_event
        self.backoff = backoff or Backoff()
        self._label = " ".join(f"{k.split('_')[0]} {v}" for k, v in context.items())

    def __call__(self, what: str, call: Callable[[], T], *, until: threading.Event,
                 landed: Callable[[], bool] | None = None) -> T:
        """`call()`'s result, after as many attempts as operational faults require.

        `until` set (before or during a wait) gives up: :class:`StoreAbandonedError`.
        `landed`, for a write that is not idempotent (and returns None): asked after a
        fault, before the next attempt, whether the write took effect after all (a
        connection lost after the server received its COMMIT); if it did, it is done.
        """
        delays = self.backoff.delays()
        attempts, since = 0, time.monotonic()
        while True:
            try:
                result = call()
            except Exception as exc:
                if not transient(exc):
                    raise
                attempts += 1
                delay, error = next(delays), fault_text(exc)
                log.warning("%s: %s failed (%s); attempt %d, the next in %.1f s", self._label,
                            what, error, attempts, delay)
                self.on_event("store_fault", {**self.context, "what": what, "error": error,
                                              "attempt": attempts, "retry_in_s": delay})
                if until.wait(delay):
                    raise StoreAbandonedError(f"{what}: given up after {attempts} store fault(s), "
                                         f"as it stops; the last: {error}") from exc
                if landed is not None and _landed(landed):
                    result = cast(T, None)
                else:
                    continue
            if attempts:
                down_s = round(time.monotonic() - since, 3)
                log.warning("%s: %s done after %d store fault(s), %.1f s", self._label, what,
                            attempts, down_s)
                self.on_event("store_recovered", {**self.context, "what": what,
                                                  "faults": attempts, "down_s": down_s})
            return result


def _landed(landed: Callable[[], bool]) -> bool:
    """`landed()`, False if it cannot tell (the store failing still)."""
    try:
        return landed()
    except Exception:
        return False
