"""One worker: pull jobs over a link, evaluate them, hand back results.

A worker process opens its own Zenoh client session (never shared across a
fork) with its liveliness token (:class:`ZenohLink`); an in-process worker
gets a link from the coordinator's in-process transport instead (the same
:class:`Worker`, through the `common.wire.Link` interface). It warms the
numba kernels, then runs three
threads: a fetcher that long-polls `jobs/next` to keep up to `prefetch` jobs
waiting locally, the main thread evaluating them one after the other, and a
sender delivering results to `jobs/result` (retrying while the router is
away, not when the coordinator refuses a message). A result goes with the
fetcher's next poll instead when that poll is about to go (prefetched jobs
fill every slot, and taking one frees the fetcher): one query per job
instead of two. Environment instances are generated
locally from (config, seed) and kept in an LRU cache: plumes never cross the
network.

SIGTERM / SIGINT: stop fetching, finish the job being evaluated, give the
prefetched ones back (`released`), send everything, exit 0.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import queue
import signal
import socket
import threading
import time
import uuid
from collections.abc import Callable
from typing import Any

from common.evolution import evaluate_payload
from common.wire import (
    Hello,
    ItemResult,
    JobItem,
    JobMessage,
    Keys,
    Link,
    Reply,
    ResultMessage,
    WireError,
    client_config,
    decode,
    encode,
    open_session,
)

__all__ = ["Worker", "ZenohLink", "worker_main"]

log = logging.getLogger("plumeforge.worker")

_MAX_ERROR = 4096  # characters of an evaluation error sent back (the message's limit)
_SEND_RETRY_S = 300.0  # how long a result is retried while the router is away
_SEND_RETRY_STOPPING_S = 3.0  # ... once the worker is stopping: an exit never hangs on it
# the least a hand-in waits for its answer, past the stop deadline too: a busy coordinator
# answers within it, and where no coordinator is, a query ends at once with no reply
_SEND_WAIT_MIN_S = 1.0
# the error reply Zenoh itself gives a query that no one answered in time: not a refusal
_ZENOH_TIMEOUT = "Timeout"


class ZenohLink:
    """A worker's Zenoh client session and its liveliness token (`common.wire.Link`)."""

    def __init__(self, connect: str, keys: Keys, worker_id: str,
                 zenoh_config: str | None = None) -> None:
        self.connect = connect
        # no router yet: back off and retry until it comes (SIGTERM ends the process)
        self.session = open_session(client_config(connect), zenoh_config)
        self.token = self.session.liveliness().declare_token(keys.worker(worker_id))

    def query(self, key: str, payload: bytes, timeout: float) -> list[Reply]:
        """The coordinator's replies; none when no one answered within `timeout` (Zenoh's
        own "Timeout" error replies are left out: the query may or may not have reached a
        coordinator, which has refused nothing)."""
        out = []
        for reply in self.session.get(key, payload=payload, timeout=timeout):
            if reply.ok is not None:
                out.append(Reply(ok=reply.ok.payload.to_bytes()))
            elif reply.err is not None:
                text = reply.err.payload.to_bytes().decode(errors="replace")
                if text != _ZENOH_TIMEOUT:
                    out.append(Reply(err=text))
        return out

    def close(self) -> None:
        if not self.session.is_closed():
            self.token.undeclare()
            self.session.close()


class Worker:
    """The loop of one worker: `link` is made for the worker's id (its presence)."""

    def __init__(self, link: Callable[[str], Link], prefix: str = "plumeforge",
                 worker_id: str | None = None, prefetch: int = 1, poll_timeout_s: float = 12.0,
                 processes: int = 1, where: str = "") -> None:
        self.keys = Keys(prefix)
        self.worker_id = worker_id or f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:4]}"
        self._hello = Hello(worker_id=self.worker_id, host=socket.gethostname(),
                            pid=os.getpid(), processes=processes)
        self.hello = encode(self._hello)
        self.where = where  # for the log: the endpoint, "in-process"
        self.prefetch = prefetch
        self.poll_timeout_s = poll_timeout_s
        self.jobs: queue.Queue[JobMessage] = queue.Queue()
        self.slots = threading.Semaphore(prefetch)  # jobs the fetcher may hold unstarted
        self.outbox: queue.Queue[ResultMessage | None] = queue.Queue()
        self._riders: list[ResultMessage] = []  # results to hand back with the next poll
        self._riders_lock = threading.Lock()
        self.stopping = threading.Event()
        self._stop_by: float | None = None  # monotonic time the last sends give up at
        self._sending: ResultMessage | None = None  # the one the sender is delivering
        self.unanswered: list[ResultMessage] = []  # given up stopping, no one answered
        self.evaluations = 0
        self.link = link(self.worker_id)

    # -- fetching -------------------------------------------------------------------
    def _fetch_loop(self) -> None:
        while not self.stopping.is_set():
            if not self.slots.acquire(timeout=0.2):  # the evaluator frees a slot per job
                continue
            job = self._poll()
            if job is None:
                self.slots.release()
            elif self.stopping.is_set():
                self._release(job)
            else:
                self.jobs.put(job)

    def _poll(self) -> JobMessage | None:
        with self._riders_lock:
            riders, self._riders = self._riders, []
        payload = (encode(self._hello.model_copy(update={"results": riders})) if riders
                   else self.hello)
        delivered = False  # whether the coordinator took the poll, and so the riders
        try:
            replies = self.link.query(self.keys.next_job, payload, self.poll_timeout_s)
            for reply in replies:
                if reply.ok is None:  # refused: a rider was ignored, or the router is odd
                    continue
                delivered = True
                if reply.ok:
                    return decode(JobMessage, reply.ok)
        except WireError as err:
            log.error("dropped a malformed job: %s", err)
        except Exception as err:  # router away: the session reconnects by itself
            log.warning("poll failed: %s", err)
            time.sleep(0.5)
        finally:
            if not delivered:  # the result key retries them (a repeat is ignored there)
                for result in riders:
                    self.outbox.put(result)
        return None

    # -- sending ----------------------------------------------------------------------
    def _send_loop(self) -> None:
        while True:
            message = self.outbox.get()
            if message is None:
                return
            self._sending = message
            self._deliver(message)
            self._sending = None

    def _deliver(self, message: ResultMessage) -> bool:
        """Send one result until a coordinator answers; True if one did (it took the
        result, ignored it or refused it: a resend would get the same answer).

        Retried every 0.5 s while no answer comes (the router or the coordinator is
        away), for 5 minutes; once the worker is stopping, only until 3 s after the
        stop began: a coordinator that is gone cannot take it, and the job is run again
        elsewhere anyway. No one said such a result arrived, though a coordinator may
        have taken it (an answer lost on the way, a poll it rode on whose reply never
        came): given up while running, it is logged as unanswered; given up stopping, it
        is kept in :attr:`unanswered`, which :meth:`run` reports once at its end, as not
        acknowledged rather than lost.
        """
        data = encode(message)
        give_up = time.monotonic() + _SEND_RETRY_S
        while True:
            if self._stop_by is not None:
                give_up = min(give_up, self._stop_by)
            try:
                wait = max(_SEND_WAIT_MIN_S, min(10.0, give_up - time.monotonic()))
                replies = self.link.query(self.keys.result, data, wait)
                if any(r.ok is not None for r in replies):
                    return True
                refusals = [r.err for r in replies if r.err is not None]
                if refusals:  # the coordinator read it and refused it: so would a resend
                    log.error("result for job %s refused: %s", message.job_id, refusals[0])
                    return True
            except Exception as err:
                log.warning("result send failed (%s)", err)
            if time.monotonic() >= give_up:
                if self.stopping.is_set():  # said once, at the worker's end (run)
                    self.unanswered.append(message)
                else:
                    log.warning("no coordinator answered the %s for job %s within %.0f s: "
                                "not sent again (the job's lease runs out and it is "
                                "evaluated again)", _kind(message), message.job_id,
                                _SEND_RETRY_S)
                return False
            time.sleep(0.5)

    def _not_acknowledged(self, sender: threading.Thread) -> list[ResultMessage]:
        """What a stopping worker sent no coordinator acknowledged: given up, or still in
        the sender's hands when it was no longer waited for."""
        left = list(self.unanswered)
        if sender.is_alive():
            if self._sending is not None:
                left.append(self._sending)
            while True:
                try:
                    message = self.outbox.get_nowait()
                except queue.Empty:
                    break
                if message is not None:
                    left.append(message)
        return left

    def _release(self, job: JobMessage) -> None:
        self.outbox.put(ResultMessage(job_id=job.job_id, attempt=job.attempt,
                                      worker_id=self.worker_id, ticket=job.ticket,
                                      released=True))

    # -- evaluating -------------------------------------------------------------------
    def evaluate_item(self, job: JobMessage, item: JobItem) -> ItemResult:
        """One individual's fitness and metrics (a benchmark's worker may answer otherwise)."""
        outcome = evaluate_payload(job.experiment, job.generation, item.index, item.payload)
        return ItemResult(index=item.index, fitness=outcome.fitness, metrics=outcome.metrics)

    def evaluate_items(self, job: JobMessage) -> list[ItemResult]:
        """Every individual of the job, in its order (one at a time, here, by default)."""
        return [self.evaluate_item(job, item) for item in job.items]

    def evaluate(self, job: JobMessage) -> ResultMessage:
        t0 = time.perf_counter()
        try:
            results = self.evaluate_items(job)
        except Exception as exc:  # a bad job: give it back with the reason
            log.exception("job %s failed", job.job_id)
            return ResultMessage(job_id=job.job_id, attempt=job.attempt,
                                 worker_id=self.worker_id, ticket=job.ticket,
                                 error=f"{type(exc).__name__}: {exc}"[:_MAX_ERROR])
        self.evaluations += len(results)
        return ResultMessage(job_id=job.job_id, attempt=job.attempt, worker_id=self.worker_id,
                             ticket=job.ticket, results=results,
                             seconds=time.perf_counter() - t0)

    def _hand_back(self, result: ResultMessage) -> None:
        """With the next poll if one is about to go, else now on the result key."""
        if self.jobs.qsize() >= self.prefetch and not self.stopping.is_set():
            # every slot is held by a waiting job, so the fetcher is not in a poll; the next
            # loop takes a job and frees a slot, and the fetcher polls right then
            with self._riders_lock:
                self._riders.append(result)
        else:  # the fetcher is in a held poll or stopping: don't wait for it
            self.outbox.put(result)

    def run(self) -> None:
        fetcher = threading.Thread(target=self._fetch_loop, name="fetch", daemon=True)
        sender = threading.Thread(target=self._send_loop, name="send", daemon=True)
        fetcher.start()
        sender.start()
        log.info("worker %s connected to %s", self.worker_id, self.where)
        while not self.stopping.is_set():
            try:
                job = self.jobs.get(timeout=0.2)
            except queue.Empty:
                continue
            self.slots.release()  # fetch the next one while this one is evaluated
            self._hand_back(self.evaluate(job))
        fetcher.join(timeout=self.poll_timeout_s + 1)
        self._stop_by = time.monotonic() + _SEND_RETRY_STOPPING_S
        with self._riders_lock:  # results left without a poll to ride on
            for result in self._riders:
                self.outbox.put(result)
            self._riders = []
        while True:  # give back what was fetched but not started
            try:
                self._release(self.jobs.get_nowait())
            except queue.Empty:
                break
        self.outbox.put(None)
        sender.join(timeout=_SEND_RETRY_STOPPING_S + 10)
        left = self._not_acknowledged(sender)
        if left:  # nothing to say when every result and release had its answer
            log.warning("stopping: no coordinator acknowledged %s (a coordinator may have "
                        "taken some before it went; a job it did not take is evaluated "
                        "again)", _listed(left))
        self.link.close()
        log.info("worker %s stopped after %d evaluations", self.worker_id, self.evaluations)


def _kind(message: ResultMessage) -> str:
    return "release" if message.released else "result"


def _listed(messages: list[ResultMessage]) -> str:
    """``2 result(s) (jobs a, b) and 1 release(s) (job c)``, for a log line."""
    parts = []
    for kind in ("result", "release"):
        jobs = [m.job_id for m in messages if _kind(m) == kind]
        if jobs:
            parts.append(f"{len(jobs)} {kind}(s) (job{'s' if len(jobs) > 1 else ''} "
                         f"{', '.join(jobs)})")
    return " and ".join(parts)


def batch_scheduling() -> bool:
    """Run this process's threads from now on as batch work (Linux SCHED_BATCH): the same
    share of the CPU, but a thread of another program that wakes up (the API's process of
    `up`, a desktop on a spare machine) is not kept waiting behind an evaluation. Call it
    before starting threads: they take the policy of the thread that starts them. False
    where the system has no such policy."""
    policy = getattr(os, "SCHED_BATCH", None)
    if policy is None:
        return False
    try:
        os.sched_setscheduler(0, policy, os.sched_param(0))
    except OSError:
        return False
    return True


def die_with_parent(poll_s: float = 0.5) -> None:
    """SIGTERM this process once the process that spawned it is gone (kill -9 of `up`).

    A watch thread compares the parent pid with the one we started under: an
    orphan is re-parented, so its parent pid changes. It then stops as on
    SIGTERM (finish the job, give the others back, exit), and never joins
    the next coordinator beside that one's own workers. Portable, unlike
    Linux's PR_SET_PDEATHSIG, which fires when the spawning *thread* ends.
    """
    parent = multiprocessing.parent_process()
    if parent is None:  # not spawned by multiprocessing: nobody to outlive
        return
    ppid = parent.pid

    def watch() -> None:
        while os.getppid() == ppid:
            time.sleep(poll_s)
        log.warning("parent process %s is gone: stopping", ppid)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def warm_up() -> None:
    """Compile or load every kernel a job needs, before taking work."""
    from common.config import load_experiment
    from common.evolution import method_of

    exp = load_experiment("quick").model_copy(update={"population": 10})
    engine = method_of(exp)
    evaluate_payload(exp.model_dump_json(), 0, 0, engine.ask(engine.init())[0])


def lower_priority(nice: int) -> None:
    """`nice` steps nicer, as batch work (:func:`batch_scheduling`); 0 changes neither. Call
    it before starting threads or processes: they inherit both."""
    if nice:
        os.nice(nice)
        batch_scheduling()


def worker_main(connect: str, prefix: str = "plumeforge", processes: int = 1,
                warm: bool = True, log_level: str = "INFO",
                zenoh_config: str | None = None, worker: type[Worker] = Worker,
                batch: bool = True) -> None:
    """Entry point of one worker process (spawned by `plumeforge worker` or `up`); `batch`:
    its threads run as batch work (:func:`batch_scheduling`)."""
    logging.basicConfig(level=log_level, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    if batch:
        batch_scheduling()
    die_with_parent()
    if warm:
        warm_up()
    keys = Keys(prefix)
    loop = worker(lambda wid: ZenohLink(connect, keys, wid, zenoh_config), prefix,
                  processes=processes, where=connect)

    def stop(signum: int, frame: Any) -> None:
        loop.stopping.set()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    loop.run()
