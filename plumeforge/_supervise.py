"""When `up` starts its API's process again after it died, and when it gives up.

`up` keeps its REST API in a process of its own (plumeforge/api_process.py). Should that
process die (a crash, a kill -9, the OOM killer), `up` starts another on the same address
after a back-off, so an outage lasts about a second, not until someone restarts `up`. A
process that keeps dying right after its start (its port taken by another program, a
store it cannot open) is not started for ever: after `limit` failures in a row `up`
gives up and exits non-zero, its runs left resumable (docs/service.md, "The API's
process").
"""

from __future__ import annotations

import signal
from dataclasses import dataclass

__all__ = ["RestartPolicy", "exit_status"]


@dataclass
class RestartPolicy:
    """Back-off `first_s`, doubling up to `cap_s`, between a failure and the next start.

    A failure is a process that could not start serving, or that died within `stable_s`
    of its start; one that served longer died of something else than its start, and the
    count begins again. The `limit`-th failure in a row is the last: no start after it.
    """

    first_s: float = 0.5
    cap_s: float = 5.0
    limit: int = 5
    stable_s: float = 30.0
    failures: int = 0  # in a row, so far

    def failed(self, served_s: float) -> float | None:
        """A process ended after serving `served_s` seconds (0: it never served): the
        seconds to wait before the next start, or None to give up."""
        self.failures = 1 if served_s >= self.stable_s else self.failures + 1
        if self.failures >= self.limit:
            return None
        return float(min(self.cap_s, self.first_s * 2 ** (self.failures - 1)))


def exit_status(code: int | None) -> str:
    """A process's end for a log line: `multiprocessing`'s exit code (negative: the signal
    that killed it; None: not known)."""
    if code is None:
        return "exit status unknown"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"killed by {name}"
    return f"exit code {code}"
