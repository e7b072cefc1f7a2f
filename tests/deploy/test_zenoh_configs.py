"""The secured-router configs in deploy/zenoh/ open real sessions on loopback.

Each test opens the shipped JSON5 file and overrides only what a deployment
changes (listen/connect endpoint, file paths, credentials), so a misspelled
key, a wrong section or an auth setting that does not bite fails here.
"""

from __future__ import annotations

import json
import secrets
import shutil
import socket
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from common.wire import client_config, router_config, session_config

ZENOH_DIR = Path(__file__).resolve().parents[2] / "deploy" / "zenoh"
CONFIGS = sorted(ZENOH_DIR.glob("*.json5"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def config(name: str, **overrides: object) -> zenoh.Config:
    """deploy/zenoh/NAME with `key/path=value` overrides (JSON values)."""
    cfg = zenoh.Config.from_json5((ZENOH_DIR / name).read_text())
    for key, value in overrides.items():
        cfg.insert_json5(key.replace("__", "/"), json.dumps(value))
    return cfg


def round_trip(router: zenoh.Session, client_cfg: zenoh.Config) -> list[str]:
    """Open a client with `client_cfg` and ask the router's queryable once: the replies."""
    queryable = router.declare_queryable("pf/ping", lambda q: q.reply("pf/ping", "pong"))
    try:
        with zenoh.open(client_cfg) as client:
            return [r.ok.payload.to_string() for r in client.get("pf/ping", timeout=5)
                    if r.ok is not None]
    finally:
        queryable.undeclare()


def refused(client_cfg: zenoh.Config) -> bool:
    try:
        zenoh.open(client_cfg).close()
    except zenoh.ZError:
        return True
    return False


def test_every_config_is_shipped() -> None:
    assert {p.name for p in CONFIGS} == {"router-usrpwd.json5", "client-usrpwd.json5",
                                         "router-tls.json5", "client-tls.json5",
                                         "router-usrpwd-tls.json5", "client-usrpwd-tls.json5",
                                         "up-usrpwd-tls.json5"}


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_config_is_accepted_and_has_its_mode(path: Path) -> None:
    cfg = zenoh.Config.from_json5(path.read_text())
    mode = {"up": "router"}.get(path.name.split("-")[0], path.name.split("-")[0])
    assert json.loads(cfg.get_json("mode")) == mode  # router-* / client-*; up-*: a router
    assert json.loads(cfg.get_json("scouting/multicast/enabled")) is False


def test_the_up_file_serves_both_sides_and_names_no_endpoint() -> None:
    """up-usrpwd-tls.json5 goes to the embedded router and to every local worker (a
    client): both sides' settings, and no endpoint, which the local workers would get."""
    cfg = config("up-usrpwd-tls.json5")
    for key in ("transport/link/tls/listen_certificate", "transport/link/tls/listen_private_key",
                "transport/link/tls/root_ca_certificate", "transport/auth/usrpwd/dictionary_file",
                "transport/auth/usrpwd/user", "transport/auth/usrpwd/password"):
        assert json.loads(cfg.get_json(key)), key
    code = [line.split("//")[0] for line in (ZENOH_DIR / "up-usrpwd-tls.json5").read_text()
            .splitlines()]
    assert not any("endpoints" in line for line in code)


def test_a_misspelled_key_is_rejected() -> None:
    """Zenoh refuses unknown keys, so the test above does check the key names."""
    text = (ZENOH_DIR / "router-usrpwd.json5").read_text()
    assert "dictionary_file" in text
    with pytest.raises(zenoh.ZError):
        zenoh.Config.from_json5(text.replace("dictionary_file", "dictionary_fil"))


@pytest.mark.parametrize("name", ["client-usrpwd.json5", "client-usrpwd-tls.json5",
                                  "up-usrpwd-tls.json5"])
def test_client_snippet_matches_the_example_credentials(name: str) -> None:
    cfg = config(name)
    user = json.loads(cfg.get_json("transport/auth/usrpwd/user"))
    password = json.loads(cfg.get_json("transport/auth/usrpwd/password"))
    lines = (ZENOH_DIR / "credentials.example.txt").read_text().split()
    assert f"{user}:{password}" in lines


@pytest.fixture()
def usrpwd_router(tmp_path: Path) -> Iterator[tuple[str, str, zenoh.Session]]:
    """A router from router-usrpwd.json5 on loopback: (endpoint, worker's password, router)."""
    password = secrets.token_urlsafe(12)
    credentials = tmp_path / "credentials.txt"
    credentials.write_text(f"coordinator:{secrets.token_urlsafe(12)}\nworker:{password}\n")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    cfg = config("router-usrpwd.json5", listen__endpoints=[endpoint],
                 transport__auth__usrpwd__dictionary_file=str(credentials))
    with zenoh.open(cfg) as router:
        yield endpoint, password, router


def usrpwd_client(endpoint: str, user: str | None, password: str | None) -> zenoh.Config:
    cfg = config("client-usrpwd.json5", connect__endpoints=[endpoint])
    if user is None:
        cfg.insert_json5("transport/auth/usrpwd", "{}")
    else:
        cfg.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
        cfg.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    return cfg


def test_usrpwd_router_admits_only_known_credentials(
        usrpwd_router: tuple[str, str, zenoh.Session]) -> None:
    endpoint, password, router = usrpwd_router
    assert round_trip(router, usrpwd_client(endpoint, "worker", password)) == ["pong"]
    assert refused(usrpwd_client(endpoint, "worker", password + "x"))
    assert refused(usrpwd_client(endpoint, "intruder", password))
    assert refused(usrpwd_client(endpoint, None, None))
    # and the right one is still admitted after the refusals
    assert round_trip(router, usrpwd_client(endpoint, "worker", password)) == ["pong"]


def test_credentials_sent_to_a_router_without_usrpwd_are_refused() -> None:
    """docs/deploy.md: the client and router files must agree both ways."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with zenoh.open(zenoh.Config.from_json5(router_config(endpoint))) as router:
        assert round_trip(router, zenoh.Config.from_json5(client_config(endpoint))) == ["pong"]
        assert refused(usrpwd_client(endpoint, "worker", "any"))


def make_certs(out: Path, *names: str) -> Path:
    subprocess.run(["sh", str(ZENOH_DIR / "make-certs.sh"), str(out), *names], check=True,
                   capture_output=True, timeout=120)
    return out


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(certificates for localhost + 127.0.0.1, an unrelated CA's certificates)."""
    if shutil.which("openssl") is None:
        pytest.skip("openssl not installed: make-certs.sh needs it")
    return (make_certs(tmp_path_factory.mktemp("certs"), "localhost", "127.0.0.1"),
            make_certs(tmp_path_factory.mktemp("other"), "localhost"))


def test_make_certs_signs_a_server_certificate_for_the_names(certs: tuple[Path, Path]) -> None:
    ours, _ = certs
    text = subprocess.run(["openssl", "x509", "-in", str(ours / "router.pem"), "-noout",
                           "-ext", "subjectAltName,basicConstraints"],
                          check=True, capture_output=True, text=True, timeout=30).stdout
    assert "DNS:localhost" in text and "IP Address:127.0.0.1" in text and "CA:FALSE" in text
    verify = subprocess.run(["openssl", "verify", "-CAfile", str(ours / "ca.pem"),
                             str(ours / "router.pem")], capture_output=True, timeout=30)
    assert verify.returncode == 0
    assert (ours / "router-key.pem").stat().st_mode & 0o077 == 0  # the key: owner only


def test_tls_router_admits_clients_that_trust_its_ca(certs: tuple[Path, Path]) -> None:
    ours, other = certs
    port = free_port()
    cfg = config("router-tls.json5", listen__endpoints=[f"tls/127.0.0.1:{port}"],
                 transport__link__tls__listen_certificate=str(ours / "router.pem"),
                 transport__link__tls__listen_private_key=str(ours / "router-key.pem"))

    def client(endpoint: str, ca: Path) -> zenoh.Config:
        return config("client-tls.json5", connect__endpoints=[endpoint],
                      transport__link__tls__root_ca_certificate=str(ca / "ca.pem"))

    with zenoh.open(cfg) as router:
        for host in ("localhost", "127.0.0.1"):
            assert round_trip(router, client(f"tls/{host}:{port}", ours)) == ["pong"]
        assert refused(client(f"tls/localhost:{port}", other))  # another CA
        plain = zenoh.Config.from_json5(client_config(f"tcp/127.0.0.1:{port}"))
        assert refused(plain)  # plain TCP on the TLS port


def test_tls_fits_in_the_cli_endpoint_options(certs: tuple[Path, Path]) -> None:
    """`up --zenoh`/`worker --connect` take only an endpoint: TLS files ride in its `#` part.

    docs/deploy.md relies on this: the same strings through the project's own
    router_config/client_config, as the CLI builds them.
    """
    ours, other = certs
    port = free_port()
    listen = (f"tls/127.0.0.1:{port}#listen_certificate_file={ours / 'router.pem'};"
              f"listen_private_key_file={ours / 'router-key.pem'}")
    with zenoh.open(zenoh.Config.from_json5(router_config(listen))) as router:
        trusted = client_config(f"tls/localhost:{port}#root_ca_certificate_file={ours / 'ca.pem'}")
        assert round_trip(router, zenoh.Config.from_json5(trusted)) == ["pong"]
        untrusted = client_config(f"tls/localhost:{port}#root_ca_certificate_file="
                                  f"{other / 'ca.pem'}")
        assert refused(zenoh.Config.from_json5(untrusted))


def test_tls_and_usrpwd_combine(certs: tuple[Path, Path], tmp_path: Path) -> None:
    """router-usrpwd.json5 says the two sections combine in one router: they do."""
    ours, _ = certs
    port = free_port()
    credentials = tmp_path / "credentials.txt"
    credentials.write_text("worker:right\n")
    cfg = config("router-tls.json5", listen__endpoints=[f"tls/127.0.0.1:{port}"],
                 transport__link__tls__listen_certificate=str(ours / "router.pem"),
                 transport__link__tls__listen_private_key=str(ours / "router-key.pem"),
                 transport__auth__usrpwd__dictionary_file=str(credentials))

    def client(password: str) -> zenoh.Config:
        return config("client-tls.json5", connect__endpoints=[f"tls/localhost:{port}"],
                      transport__link__tls__root_ca_certificate=str(ours / "ca.pem"),
                      transport__auth__usrpwd={"user": "worker", "password": password})

    with zenoh.open(cfg) as router:
        assert round_trip(router, client("right")) == ["pong"]
        assert refused(client("wrong"))


def client_certificate(ca: Path, out: Path) -> tuple[Path, Path]:
    """A client certificate (clientAuth) signed by the CA of make-certs.sh in `ca`."""
    out.mkdir()
    key, csr, cert, ext = (out / n for n in ("worker-key.pem", "worker.csr", "worker.pem",
                                             "worker.ext"))
    ext.write_text("basicConstraints=critical,CA:FALSE\nextendedKeyUsage=clientAuth\n")
    for cmd in (["req", "-newkey", "rsa:2048", "-nodes", "-subj", "/CN=worker",
                 "-keyout", str(key), "-out", str(csr)],
                ["x509", "-req", "-in", str(csr), "-CA", str(ca / "ca.pem"), "-CAkey",
                 str(ca / "ca-key.pem"), "-CAcreateserial", "-CAserial", str(out / "ca.srl"),
                 "-days", "2", "-extfile", str(ext), "-out", str(cert)]):
        subprocess.run(["openssl", *cmd], check=True, capture_output=True, timeout=60)
    return cert, key


def test_mtls_through_a_zenoh_config_file(certs: tuple[Path, Path], tmp_path: Path) -> None:
    """`--zenoh-config` carries mutual TLS too: a client file with a certificate of the
    router's CA, through the project's own session_config (as `worker` builds it)."""
    ours, other = certs
    port = free_port()
    router = config("router-tls.json5", listen__endpoints=[f"tls/127.0.0.1:{port}"],
                    transport__link__tls__listen_certificate=str(ours / "router.pem"),
                    transport__link__tls__listen_private_key=str(ours / "router-key.pem"),
                    transport__link__tls__root_ca_certificate=str(ours / "ca.pem"),
                    transport__link__tls__enable_mtls=True)

    def client(cert: Path | None, key: Path | None) -> zenoh.Config:
        tls: dict[str, object] = {"root_ca_certificate": str(ours / "ca.pem"),
                                  "enable_mtls": True}
        if cert and key:
            tls |= {"connect_certificate": str(cert), "connect_private_key": str(key)}
        path = tmp_path / f"client-{secrets.token_hex(3)}.json5"
        path.write_text(json.dumps({"transport": {"link": {"tls": tls}}}))
        return session_config(client_config(f"tls/localhost:{port}"), str(path))

    with zenoh.open(router) as session:
        assert round_trip(session, client(*client_certificate(ours, tmp_path / "ok"))) == \
            ["pong"]
        assert refused(client(*client_certificate(other, tmp_path / "other")))  # another CA
        assert refused(client(None, None))  # no client certificate
