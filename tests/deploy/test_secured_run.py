"""Whole evolutions through a router that requires TLS and a user/password (docs/deploy.md).

Certificates from make-certs.sh, a credentials file (chmod 600) and the
shipped deploy/zenoh/*-usrpwd-tls.json5 files with this test's paths and
passwords; the workers run in another network namespace (tests/deploy/netns.py)
and reach the host only over the veth. Two deployments:

- a standalone `plumeforge router --config router-usrpwd-tls.json5`, the
  coordinator a client of it (`up --router --zenoh-config`, user coordinator)
  and a worker given its client file by PLUMEFORGE_ZENOH_CONFIG. Workers with a
  wrong password, with no credentials and with no CA start at the same time:
  they are refused again and again while the good worker is admitted, never
  register, and the run ends with the numbers of the same experiment run in
  one process here;
- `up` embedding the router (`--zenoh tls/... --zenoh-config
  up-usrpwd-tls.json5 --workers 1`): its own local worker gets the same file
  and joins with a worker from the namespace (`--zenoh-config`).
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest

from tests.deploy.netns import Link, make_link
from tests.services.procs import (
    PLUMEFORGE,
    Up,
    free_port,
    local_reference,
    spawn,
    stop,
    write_experiment,
)
from tests.services.procs import wait_for as wait_until

pytestmark = pytest.mark.slow

ZENOH_DIR = Path(__file__).resolve().parents[2] / "deploy" / "zenoh"
POPULATION = 20
TINY = {"name": "secured", "algorithm": "g1", "environment": "stable", "start": "corner",
        "robots": 1, "fitness": "F2", "evaluations": 1, "population": POPULATION,
        "generations": 3, "seed": 5, "validation_instances": 3}
REFUSED = "zenoh open failed"  # a worker's log line each time its session is refused
CONNECTED = re.compile(r"worker (\S+) connected to ")


@dataclass(frozen=True)
class Secured:
    """One test's router endpoint on the host end of `link`: certificates and
    credentials in `certs`, the config files it writes in `dir`."""

    certs: Path
    dir: Path
    endpoint: str
    passwords: dict[str, str]
    link: Link

    def shipped(self, name: str) -> str:
        """deploy/zenoh/NAME with the test's directory for /etc/plumeforge/zenoh."""
        return (ZENOH_DIR / name).read_text().replace("/etc/plumeforge/zenoh", str(self.certs))

    def write(self, name: str, text: str) -> Path:
        path = self.dir / name
        path.write_text(text)
        path.chmod(0o600)  # it holds a password
        return path

    def client(self, name: str, user: str | None = "worker", password: str | None = None,
               ca: bool = True) -> Path:
        """client-usrpwd-tls.json5 as `user` (None: no credentials), with or without the CA."""
        text = self.shipped("client-usrpwd-tls.json5")
        text = sub(r'usrpwd: \{[^}]*\},?', "" if user is None else
                   f'usrpwd: {{ user: "{user}", password: '
                   f'"{password or self.passwords[user]}" }},', text)
        if not ca:
            text = sub(r'tls: \{ root_ca_certificate: "[^"]*" \},?', "", text)
        return self.write(name, text)


def sub(pattern: str, new: str, text: str) -> str:
    """re.sub that must match once: an edit of a shipped file that no longer applies fails."""
    out, n = re.subn(pattern, new, text)
    assert n == 1, (pattern, text)
    return out


@pytest.fixture(scope="module")
def zone(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Link, Path, dict[str, str]]]:
    """The namespace, certificates for the host end's address, and a credentials file."""
    if shutil.which("openssl") is None:
        pytest.skip("openssl not installed: make-certs.sh needs it")
    with make_link() as link:
        zdir = tmp_path_factory.mktemp("zenoh")
        subprocess.run(["sh", str(ZENOH_DIR / "make-certs.sh"), str(zdir), link.host_ip],
                       check=True, capture_output=True, timeout=120)
        passwords = {user: secrets.token_urlsafe(12) for user in ("coordinator", "worker")}
        credentials = zdir / "credentials.txt"
        credentials.write_text("".join(f"{u}:{p}\n" for u, p in passwords.items()))
        credentials.chmod(0o600)
        yield link, zdir, passwords


@pytest.fixture()
def secured(zone: tuple[Link, Path, dict[str, str]], tmp_path: Path) -> Secured:
    link, certs, passwords = zone
    return Secured(certs, tmp_path, f"tls/{link.host_ip}:{free_port(link.host_ip)}",
                   passwords, link)


class SecuredUp(Up):
    """`plumeforge up ARGS` (its Zenoh options all in ARGS) with its API on a free port."""

    def __init__(self, tmp: Path, *args: str) -> None:
        self.port, self.db, self.log = free_port(), tmp / "up.db", tmp / "up"
        self.proc = spawn("up", "--db", str(self.db), "--port", str(self.port), *args,
                          log=self.log)
        self.http = httpx.Client(base_url=f"http://127.0.0.1:{self.port}", timeout=30)
        try:
            wait_until(self._healthy, 120, "the API")
        except BaseException:
            self.close()
            raise


def ns_worker(s: Secured, log: Path, config: Path, by_env: bool = False
              ) -> subprocess.Popen[bytes]:
    """`plumeforge worker` inside the namespace, its Zenoh file by option or by envvar."""
    env = {**os.environ, "PLUMEFORGE_ZENOH_CONFIG": str(config)} if by_env else None
    option = [] if by_env else ["--zenoh-config", str(config)]
    with open(log, "wb") as err:
        return subprocess.Popen(["ip", "netns", "exec", s.link.netns, *PLUMEFORGE, "worker",
                                 "--connect", s.endpoint, "--processes", "1", *option],
                                stdout=subprocess.DEVNULL, stderr=err, env=env,
                                start_new_session=True)


def worker_ids(log: Path) -> set[str]:
    return set(CONNECTED.findall(log.read_text()))


def refusals(log: Path) -> int:
    return log.read_text().count(REFUSED)


def registered(up: Up) -> set[str]:
    """The ids of every worker GET /api/workers knows (live or gone)."""
    return {str(w["worker_id"]) for w in up.workers()["workers"]}


def evaluations(up: Up) -> dict[str, int]:
    """Each worker's evaluations as GET /api/workers counts them."""
    return {str(w["worker_id"]): int(w["evaluations"]) for w in up.workers()["workers"]}


def test_run_through_a_usrpwd_tls_router_refuses_bad_credentials(secured: Secured,
                                                                  tmp_path: Path) -> None:
    s = secured
    router_cfg = s.write("router.json5", s.shipped("router-usrpwd-tls.json5")
                         .replace("tls/0.0.0.0:7447", s.endpoint))
    bad_configs = {"wrong-password": s.client("wrong.json5", password="not-the-password"),
                   "no-credentials": s.client("anonymous.json5", user=None),
                   "no-ca": s.client("no-ca.json5", ca=False)}
    procs = [spawn("router", "--config", str(router_cfg), log=tmp_path / "router")]
    bad_logs = {kind: tmp_path / f"{kind}.err" for kind in bad_configs}
    good_log = tmp_path / "worker.err"
    up: SecuredUp | None = None
    try:
        procs += [ns_worker(s, bad_logs[kind], cfg) for kind, cfg in bad_configs.items()]
        procs.append(ns_worker(s, good_log, s.client("worker.json5"), by_env=True))
        reference = local_reference(write_experiment(tmp_path, **TINY))  # while they start
        up = SecuredUp(tmp_path, "--workers", "0", "--router", s.endpoint, "--zenoh-config",
                       str(s.client("coordinator.json5", user="coordinator")))
        wait_until(lambda: len(worker_ids(good_log)) == 1
                   and worker_ids(good_log) <= registered(up), 180,
                   "the namespace worker to register")
        wait_until(lambda: all(refusals(log) for log in bad_logs.values()), 60,
                   "the other workers to be refused")

        run_id = up.submit(TINY)
        assert up.wait(run_id, 300)["status"] == "finished"
        assert up.best_fitness(run_id) == reference["best_fitness"]
        assert registered(up) == worker_ids(good_log)  # the only one ever known
        # it evaluated the run: at least all of generation 0 (counts are saved every 2 s)
        wait_until(lambda: all(n >= POPULATION for n in evaluations(up).values()), 30,
                   "the namespace worker's evaluations")

        # refused before the run and still after it (retrying every 4 s), never admitted
        after = {kind: refusals(log) for kind, log in bad_logs.items()}
        wait_until(lambda: all(refusals(log) > after[kind] for kind, log in bad_logs.items()),
                   60, "one more refusal each")
        for kind, log in bad_logs.items():
            assert not CONNECTED.search(log.read_text()), (kind, log.read_text()[-2000:])
        assert registered(up) == worker_ids(good_log)  # still none of them
        assert all(p.poll() is None for p in procs), "a worker or the router died"
    finally:
        if up is not None:
            up.close()
        for proc in reversed(procs):
            stop(proc)


def test_up_embeds_the_secured_router_and_its_local_worker_uses_the_file(
        secured: Secured, tmp_path: Path) -> None:
    s = secured
    up_cfg = s.shipped("up-usrpwd-tls.json5").replace("change-me-worker", s.passwords["worker"])
    up = SecuredUp(tmp_path, "--workers", "1", "--zenoh", s.endpoint, "--zenoh-config",
                   str(s.write("up.json5", up_cfg)))
    ns_log = tmp_path / "worker.err"
    worker = ns_worker(s, ns_log, s.client("worker.json5"))
    try:
        reference = local_reference(write_experiment(tmp_path, **TINY))
        wait_until(lambda: len(registered(up)) == 2 and worker_ids(ns_log) <= registered(up)
                   and len(worker_ids(ns_log)) == 1, 180,
                   "the local and the namespace worker to register")
        run_id = up.submit(TINY)
        assert up.wait(run_id, 300)["status"] == "finished"
        assert up.best_fitness(run_id) == reference["best_fitness"]
        assert len(registered(up)) == 2  # up's own worker (through the file) and the other
        # both were polling when the run came: each took some of its 4-5 jobs a generation
        wait_until(lambda: sum(evaluations(up).values()) >= POPULATION
                   and all(evaluations(up).values()), 30, "both workers' evaluations")
    finally:
        up.close()
        stop(worker)
