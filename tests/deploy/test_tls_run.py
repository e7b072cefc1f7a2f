"""The TLS recipe of docs/deploy.md, end to end with the real CLI on loopback.

`plumeforge router --config` (router-tls.json5 with this test's paths), a
coordinator (`up --router`) and a worker that both reach it through a
`tls/...#root_ca_certificate_file=...` endpoint: the run finishes.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from tests.services.procs import PLUMEFORGE as CLI
from tests.services.procs import free_port, stop

pytestmark = pytest.mark.slow

ZENOH_DIR = Path(__file__).resolve().parents[2] / "deploy" / "zenoh"
TINY = {"name": "tls", "algorithm": "g1", "environment": "stable", "start": "corner",
        "fitness": "F2", "evaluations": 1, "population": 20, "generations": 2, "seed": 7,
        "validation_instances": 2}


def test_run_through_a_tls_router(tmp_path: Path) -> None:
    if shutil.which("openssl") is None:
        pytest.skip("openssl not installed: make-certs.sh needs it")
    certs = tmp_path / "certs"
    subprocess.run(["sh", str(ZENOH_DIR / "make-certs.sh"), str(certs), "localhost"],
                   check=True, capture_output=True, timeout=120)
    port = free_port()
    config = tmp_path / "router.json5"  # the shipped file, this test's paths and port
    config.write_text((ZENOH_DIR / "router-tls.json5").read_text()
                      .replace("/etc/plumeforge/zenoh", str(certs))
                      .replace("tls/0.0.0.0:7447", f"tls/127.0.0.1:{port}"))
    experiment = tmp_path / "tls.yaml"
    experiment.write_text(yaml.safe_dump(TINY))
    endpoint = f"tls/localhost:{port}#root_ca_certificate_file={certs / 'ca.pem'}"
    logs = {name: open(tmp_path / f"{name}.log", "wb")  # noqa: SIM115 - closed below
            for name in ("router", "worker", "up")}
    procs = [subprocess.Popen([*CLI, "router", "--config", str(config)],
                              stderr=logs["router"]),
             subprocess.Popen([*CLI, "worker", "--connect", endpoint, "--processes", "1"],
                              stderr=logs["worker"])]
    try:
        up = subprocess.run([*CLI, "up", "--workers", "0", "--router", endpoint,
                             "--db", str(tmp_path / "x.db"), "--submit", str(experiment),
                             "--exit-when-done", "--json"],
                            stdout=subprocess.PIPE, stderr=logs["up"], timeout=400)
    finally:
        for proc in reversed(procs):
            stop(proc)
        for log in logs.values():
            log.close()
    assert up.returncode == 0, (tmp_path / "up.log").read_text()[-3000:]
    (summary,) = [json.loads(line) for line in up.stdout.decode().splitlines()
                  if line.startswith("{")]
    assert summary["status"] == "finished" and summary["generations"] == 2
    assert "connected to tls/localhost" in (tmp_path / "worker.log").read_text()
