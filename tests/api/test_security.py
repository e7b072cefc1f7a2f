"""Token on mutating requests, loopback bind by default, CORS closed by default.

In-process (tests/api/inprocess.py): the token and CORS checks. On the real stack
(`plumeforge up`): the loopback bind, which is about the socket uvicorn listens on.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.api.inprocess import InProcessStack, inprocess_stack
from tests.api.stack import Stack, experiment

TOKEN = "s3cret-token"


@pytest.fixture(scope="module")
def guarded() -> Iterator[InProcessStack]:
    with inprocess_stack(env={"PLUMEFORGE_API_TOKEN": TOKEN}, workers=0) as s:
        yield s


def test_mutations_need_the_token(guarded: InProcessStack) -> None:
    with guarded.client() as anonymous, guarded.client(TOKEN) as owner, \
            guarded.client("wrong") as stranger:
        for c in (anonymous, stranger):
            r = c.post("/api/runs", json=experiment())
            assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
            assert r.json()["detail"][0]["loc"] == ["header", "Authorization"]
            assert c.delete("/api/runs/whatever").status_code == 401
        assert anonymous.get("/api/runs").json()["total"] == 0  # reads stay open
        r = owner.post("/api/runs", json=experiment(name="guarded"))
        assert r.status_code == 201, r.text
        rid = r.json()["run_id"]
        assert anonymous.post(f"/api/runs/{rid}/cancel").status_code == 401
        assert owner.post(f"/api/runs/{rid}/cancel").json()["status"] == "cancelled"
        assert anonymous.get("/api/runs").json()["total"] == 1


def test_the_bearer_scheme_is_case_insensitive(guarded: InProcessStack) -> None:
    """RFC 7235: the auth scheme is case-insensitive; the token itself is not."""
    with guarded.client() as c:
        def status(authorization: str) -> int:
            return c.delete("/api/runs/nope", headers={"Authorization": authorization}).status_code

        for scheme in ("Bearer", "bearer", "BEARER", "bEaReR"):
            assert status(f"{scheme} {TOKEN}") == 404, scheme  # let through: no such run
        for wrong in (f"Bearer {TOKEN.upper()}", f"Basic {TOKEN}", f"Bearer{TOKEN}",
                      f"Bearer {TOKEN}x", "Bearer", ""):
            assert status(wrong) == 401, wrong


def _listening(port: int) -> set[str]:
    """Local addresses of the LISTEN sockets on `port` (from /proc/net/tcp and tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:
                found.add(address)
    return found


def test_default_bind_is_loopback(real_stack: Stack) -> None:
    addresses = _listening(real_stack.port)
    assert addresses == {"0100007F"}, addresses  # 127.0.0.1 only, no 0.0.0.0, no ::


def test_cors_is_closed_by_default(client: httpx.Client) -> None:
    r = client.get("/api/runs", headers={"Origin": "http://evil.example"})
    assert "access-control-allow-origin" not in r.headers
    pre = client.options("/api/runs", headers={"Origin": "http://evil.example",
                                               "Access-Control-Request-Method": "POST"})
    assert "access-control-allow-origin" not in pre.headers


def test_a_foreign_host_is_400_the_served_ones_200(real_stack: Stack) -> None:
    """DNS rebinding: a page elsewhere makes the browser send its own name as the Host.
    `up` on 127.0.0.1 (no token) serves 127.0.0.1, localhost and ::1 only."""
    port = real_stack.port
    with real_stack.client() as c:
        for host in (f"127.0.0.1:{port}", f"localhost:{port}", "LOCALHOST", f"[::1]:{port}"):
            assert c.get("/api/health", headers={"Host": host}).status_code == 200, host
        for host in (f"evil.example:{port}", "evil.example", "127.0.0.1.evil.example",
                     f"localhost.evil.example:{port}", ""):
            for method, url in (("GET", "/api/runs"), ("POST", "/api/runs"), ("GET", "/")):
                r = c.request(method, url, headers={"Host": host}, json=experiment())
                assert r.status_code == 400, (host, method, url, r.status_code)
                (problem,) = r.json()["detail"]
                assert problem["loc"] == ["header", "Host"], problem
                assert problem["type"] == "invalid_host", problem
        assert "evil" not in str(c.get("/api/runs").json())  # nothing was created


@pytest.mark.parametrize(("env", "host", "status"), [
    ({"PLUMEFORGE_HOST": "0.0.0.0"}, "anything.example", 200),  # bound everywhere: any
    ({"PLUMEFORGE_HOST": "0.0.0.0", "PLUMEFORGE_ALLOWED_HOSTS": "api.example.org"},
     "anything.example", 400),
    ({"PLUMEFORGE_HOST": "0.0.0.0", "PLUMEFORGE_ALLOWED_HOSTS": "api.example.org"},
     "api.example.org:8000", 200),
    ({"PLUMEFORGE_ALLOWED_HOSTS": "*.example.org"}, "api.example.org", 200),
    ({"PLUMEFORGE_ALLOWED_HOSTS": "*.example.org"}, "example.org.evil", 400),
    ({"PLUMEFORGE_HOST": "192.0.2.7"}, "192.0.2.7:8000", 200),
    ({"PLUMEFORGE_HOST": "192.0.2.7"}, "localhost", 400),
])
def test_the_hosts_served_follow_the_bind_address_and_the_setting(
        env: dict[str, str], host: str, status: int) -> None:
    with inprocess_stack(env=env, workers=0) as s, s.client() as c:
        r = c.get("/api/health", headers={"Host": host})
        assert r.status_code == status, (env, host, r.text[:300])
