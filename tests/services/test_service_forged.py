"""Forged and malformed messages on the real Zenoh path never reach a population."""

from __future__ import annotations

import sqlite3
import time
from pathlib import Path

import pytest
import zenoh

from common.wire import (
    MAX_MESSAGE_BYTES,
    Hello,
    ItemResult,
    Keys,
    ResultMessage,
    client_config,
    encode,
)
from tests.services.procs import (
    committed_generations,
    free_port,
    last_json,
    local_reference,
    spawn,
    stop,
    wait_for,
    write_experiment,
)

GUESS = "f" * 32  # a forger's ticket: the real ones only reach the session handed the job


def _job_ids(db: Path) -> list[tuple[str, int]]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
        return [(r[0], int(r[1])) for r in con.execute("SELECT job_id, attempt FROM jobs")]


def _send(session: zenoh.Session, key: str, data: bytes) -> list[str]:
    """Send on the result key; returns the replies (ok payloads or error texts)."""
    out = []
    for reply in session.get(key, payload=data, timeout=10.0):
        if reply.ok is not None:
            out.append(reply.ok.payload.to_bytes().decode())
        else:
            out.append("error: " + reply.err.payload.to_bytes().decode())
    return out


@pytest.mark.slow
def test_forged_results_are_dropped_and_the_run_is_unchanged(tmp_path: Path) -> None:
    exp = write_experiment(tmp_path, name="forged", population=200, generations=5,
                           evaluations=6)
    reference = local_reference(exp)
    db, endpoint = tmp_path / "run.db", f"tcp/127.0.0.1:{free_port()}"
    up = spawn("up", "--workers", "1", "--db", str(db), "--zenoh", endpoint, "--submit",
               str(exp), "--exit-when-done", "--json", log=tmp_path / "up")
    keys = Keys()
    replies: dict[str, list[str]] = {}
    try:
        wait_for(lambda: committed_generations(db) >= 1 and _job_ids(db), 600, "a generation")
        with zenoh.open(zenoh.Config.from_json5(client_config(endpoint))) as session:
            job_id, attempt = _job_ids(db)[-1]
            bogus = [ItemResult(index=i, fitness=-1e9) for i in range(64)]
            replies["garbage"] = _send(session, keys.result, b"\x00\xffnot json")
            replies["oversized"] = _send(session, keys.result, b"{" * (MAX_MESSAGE_BYTES + 10))
            replies["schema"] = _send(session, keys.result, b'{"job_id": 5}')
            replies["unknown"] = _send(session, keys.result, encode(ResultMessage(
                job_id="no.such.job", attempt=1, worker_id="mallory",
                ticket=GUESS, results=bogus)))
            replies["stale"] = _send(session, keys.result, encode(ResultMessage(
                job_id=job_id, attempt=attempt + 50, worker_id="mallory",
                ticket=GUESS, results=bogus)))
            replies["impostor"] = _send(session, keys.result, encode(ResultMessage(
                job_id=job_id, attempt=attempt, worker_id="mallory",
                ticket=GUESS, results=bogus)))
            replies["bad_poll"] = _send(session, keys.next_job, b"\x01\x02")
            # results riding on a poll: another worker's, an unknown job's, an impostor's
            theirs = ResultMessage(job_id=job_id, attempt=attempt, worker_id="eve", ticket=GUESS,
                                   results=bogus)
            replies["poll_theirs"] = _send(session, keys.next_job, encode(Hello(
                worker_id="mallory")).replace(b'"results":[]',
                                              b'"results":[' + encode(theirs) + b"]"))
            replies["poll_unknown"] = _send(session, keys.next_job, encode(Hello(
                worker_id="mallory", results=[ResultMessage(
                    job_id="no.such.job", attempt=1, worker_id="mallory",
                ticket=GUESS, results=bogus)])))
            replies["poll_impostor"] = _send(session, keys.next_job, encode(Hello(
                worker_id="mallory", results=[ResultMessage(
                    job_id=job_id, attempt=attempt, worker_id="mallory",
                ticket=GUESS, results=bogus)])))
            time.sleep(0.5)
        assert up.wait(600) == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        stop(up)
    for name in ("garbage", "oversized", "schema", "bad_poll", "poll_theirs"):
        assert replies[name] and replies[name][0].startswith("error: rejected"), (name, replies)
    for name in ("unknown", "stale", "impostor"):
        assert replies[name] and replies[name][0].startswith("ignored"), (name, replies)
    # an ignored rider is refused with its reason, and no poll is held (no job handed out)
    assert replies["poll_unknown"] == [
        "error: result for no.such.job: ignored: unknown or finished job"]
    assert len(replies["poll_impostor"]) == 1, replies
    assert replies["poll_impostor"][0].startswith(f"error: result for {job_id}: ignored")
    (summary,) = last_json(tmp_path / "up.out")
    assert summary["status"] == "finished"
    assert min(summary["best_fitness"]) > -1e8  # no forged fitness got in
    assert summary["best_fitness"] == reference["best_fitness"]
    assert summary["population_sha256"] == reference["population_sha256"]
    assert summary["genome_sha256"] == reference["genome_sha256"]  # as `evolve --json` says
