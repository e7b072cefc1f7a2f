"""Names, not paths, over the API: every field of a run or a campaign that names a config
(an Infotaxis params_file, a campaign's base, an environment, in a body, a `set`, a factor,
an overlay, a transfer or a filled template) reaches only the bundled configs and the files
inside the directories `up --config-dir` lists, by name. A path (absolute, ``..``, a link
out of a config dir) is a 422 naming the field, and no answer carries a file's content
or the server's environment: no line of /etc/passwd, no value of /proc/self/environ, no
``ctx``, no echoed document.

On a real `plumeforge up` (no API token, no workers: an accepted run is only queued) with
one --config-dir, a secret in its environment and ``--allowed-hosts`` given.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import yaml

from tests.api.stack import Stack, api_process, experiment, running_stack

SECRET = "plumeforge-secret-6f1c0e9b2d"  # in the server's environment only
MARKER = "leaked-line-7d3a"  # in files the API must never show
PASSWD_LINES = [line for line in Path("/etc/passwd").read_text().splitlines() if line]
PARAMS = {"format": "plumeforge.infotaxis-params/1", "df": 0.4, "r": 20.0, "tau": 30.0}


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Stack, Path]]:
    """A stack whose config dir holds an experiment, params files (one in a subfolder), a
    link out of it, broken files with MARKER; beside it, files outside any config dir."""
    tmp = tmp_path_factory.mktemp("names")
    configs, outside = tmp / "configs", tmp / "outside"
    (configs / "sub").mkdir(parents=True)
    outside.mkdir()
    (configs / "my_params.json").write_text(json.dumps(PARAMS))
    (configs / "sub" / "deep_params.json").write_text(json.dumps({**PARAMS, "df": 0.7}))
    (configs / "my_base.yaml").write_text(yaml.safe_dump(experiment(name="my_base",
                                                                    population=20)))
    (configs / "broken.yaml").write_text(f"name: x\n  {MARKER}: [\n")
    (configs / "broken_params.json").write_text(f'{{"{MARKER}": ')
    (outside / "params.json").write_text(json.dumps({**PARAMS, "source": MARKER}))
    (outside / "exp.yaml").write_text(yaml.safe_dump(experiment(name="outside",
                                                                description=MARKER)))
    (configs / "escape.json").symlink_to(outside / "params.json")
    (configs / "passwd.yaml").symlink_to("/etc/passwd")
    with running_stack(tmp, workers=0, env={"PLUMEFORGE_TEST_SECRET": SECRET},
                       args=("--config-dir", str(configs), "--allowed-hosts",
                             "127.0.0.1,localhost,plumeforge.test")) as stack:
        yield stack, tmp


@pytest.fixture(scope="module")
def environment_values(served: tuple[Stack, Path]) -> list[str]:
    """The values of the API process's environment (what /proc/self/environ would show)."""
    pid = api_process(served[0].proc.pid)
    assert pid is not None
    pairs = Path(f"/proc/{pid}/environ").read_bytes().decode(errors="replace").split("\0")
    values = [p.split("=", 1)[1] for p in pairs if "=" in p]
    assert SECRET in values
    return [v for v in values if len(v) >= 8]


def _clean(r: httpx.Response, environment: list[str]) -> None:
    """Nothing of /etc/passwd, of the environment or of MARKER files; no ctx."""
    text = r.text
    assert "root:" not in text and not [line for line in PASSWD_LINES if line in text], text
    assert not [v for v in environment if v in text], text[:2000]
    assert MARKER not in text, text[:2000]
    if r.headers.get("content-type") == "application/json" and r.status_code >= 400:
        for problem in r.json()["detail"]:
            assert set(problem) == {"loc", "msg", "type", "input"}, problem
            assert not isinstance(problem["input"], dict | list), problem


PATHS = ["/etc/passwd", "/proc/self/environ", "../../../../etc/passwd", "/etc/hostname",
         "../outside/params", "../outside/exp", "escape", "passwd", "~/.bashrc",
         "./my_params"]


def _gpi(params_file: str) -> dict[str, Any]:
    return experiment(name="named", method="gpi", infotaxis={"params_file": params_file})


def _campaign(**fields: Any) -> dict[str, Any]:
    return {"name": "named", "base": "quick", "trials": 1,
            "set": {"population": 20, "generations": 2, "validation_instances": 2},
            "factors": {"algorithm": ["g1"]}, **fields}


def _bodies(path: str) -> list[tuple[str, str, dict[str, Any]]]:
    """(what, route, body) for every field of a run or campaign that names a config."""
    params = {"infotaxis": {"params_file": path}}
    return [
        ("run params_file, ei", "/api/runs", experiment(name="x", method="ei", **params)),
        ("run params_file, gpi", "/api/runs", _gpi(path)),
        ("run params_file, gp", "/api/runs", experiment(name="x", **params)),
        ("run environment", "/api/runs", experiment(name="x", environment=path[:64])),
        ("run start", "/api/runs", experiment(name="x", start=path[:64])),
        ("campaign base", "/api/campaigns", _campaign(base=path)),
        ("campaign base params_file", "/api/campaigns",
         _campaign(base=experiment(name="b", method="gpi", **params))),
        ("campaign base environment", "/api/campaigns",
         _campaign(base=experiment(name="b", environment=path))),
        ("campaign set params_file", "/api/campaigns",
         _campaign(set={"method": "gpi", **params})),
        ("campaign set environment", "/api/campaigns", _campaign(set={"environment": path})),
        ("campaign factor environment", "/api/campaigns",
         _campaign(factors={"environment": ["stable", path]})),
        ("campaign overlay params_file", "/api/campaigns",
         _campaign(factors={"approach": {"G": {"method": "gp"},
                                         "GPI": {"method": "gpi", **params}}})),
        ("campaign overlay environment", "/api/campaigns",
         _campaign(factors={"approach": {"G": {"environment": path}}})),
        ("campaign transfer set", "/api/campaigns",
         _campaign(factors={"algorithm": ["g1", "sgp"]},
                   transfers={"algorithm": {"T": {"from": "g1", "set": {
                       "environment": path, "method": "gpi", **params}}}})),
        ("campaign filled template", "/api/campaigns",
         _campaign(factors={"approach": {"GPI": {"method": "gpi", "infotaxis": {
             "params_file": path.rsplit("/", 1)[0] + "/{start}"}}}, "start": ["corner"]})),
    ]


@pytest.mark.parametrize("path", PATHS)
def test_no_field_reads_a_path(served: tuple[Stack, Path], environment_values: list[str],
                               path: str) -> None:
    stack, _ = served
    with stack.client() as c:
        for what, route, body in _bodies(path):
            r = c.post(route, json=body)
            if r.status_code in (201, 202):  # the fault; leave nothing running
                c.post(f"{route}/{r.json().get('run_id') or r.json()['campaign_id']}/cancel")
            assert r.status_code == 422, (what, path, r.status_code, r.text[:500])
            _clean(r, environment_values)


def test_a_path_is_refused_naming_the_field_and_what_is_allowed(
        served: tuple[Stack, Path]) -> None:
    with served[0].client() as c:
        r = c.post("/api/runs", json=_gpi("/etc/passwd"))
        (problem,) = r.json()["detail"]
        assert problem["loc"] == ["body", "infotaxis", "params_file"], problem
        assert problem["input"] == "/etc/passwd", problem
        msg = problem["msg"]
        assert "infotaxis.params_file" in msg and "not a path" in msg, msg
        assert "ei_stable_corner" in msg and "config dir" in msg, msg
        r = c.post("/api/campaigns", json=_campaign(base="/etc/passwd"))
        (problem,) = r.json()["detail"]
        assert r.status_code == 422 and "base" in problem["msg"], problem
        assert "not a path" in problem["msg"] and "quick" in problem["msg"], problem


def test_a_campaign_from_a_server_yaml_outside_the_config_dirs_is_refused(
        served: tuple[Stack, Path], environment_values: list[str]) -> None:
    stack, tmp = served
    with stack.client() as c:
        for base in (str(tmp / "outside" / "exp.yaml"), str(tmp / "outside" / "exp"),
                     "../outside/exp", "../outside/exp.yaml"):
            r = c.post("/api/campaigns", json=_campaign(base=base))
            assert r.status_code == 422, (base, r.text[:500])
            _clean(r, environment_values)
        assert c.get("/api/campaigns").json() == []


def test_broken_files_in_a_config_dir_are_named_not_shown(
        served: tuple[Stack, Path], environment_values: list[str]) -> None:
    with served[0].client() as c:
        r = c.post("/api/campaigns", json=_campaign(base="broken"))
        assert r.status_code == 422 and "not valid YAML" in r.text, r.text
        assert "line 2" in r.text, r.text  # where, without the lines themselves
        _clean(r, environment_values)
        r = c.post("/api/runs", json=_gpi("broken_params"))
        assert r.status_code == 422 and "not JSON" in r.text, r.text
        _clean(r, environment_values)


def test_names_inside_the_config_dir_work(served: tuple[Stack, Path]) -> None:
    with served[0].client() as c:
        for name, df in (("my_params", 0.4), ("my_params.json", 0.4),
                         ("sub/deep_params", 0.7), ("ei_stable_corner", 0.2832)):
            r = c.post("/api/runs", json=_gpi(name))
            assert r.status_code == 201, (name, r.text[:500])
            assert r.json()["experiment"]["infotaxis"]["df"] == df, r.json()["experiment"]
            assert r.json()["experiment"]["infotaxis"]["params_file"] == name
            c.post(f"/api/runs/{r.json()['run_id']}/cancel")
        r = c.post("/api/campaigns", json=_campaign(base="my_base", set={}))
        assert r.status_code == 201, r.text[:500]
        assert r.json()["config"]["base"]["population"] == 20  # the config dir's base
        c.post(f"/api/campaigns/{r.json()['campaign_id']}/cancel")


def test_other_names_in_paths_are_404_without_content(
        served: tuple[Stack, Path], environment_values: list[str]) -> None:
    with served[0].client() as c:
        for url in ("/api/experiments/..%2F..%2F..%2Fetc%2Fpasswd",
                    "/api/environments/%2Fetc%2Fpasswd", "/api/environments/passwd",
                    "/api/experiments/my_base", "/api/environments/..%2Fpasswd/map"):
            r = c.get(url)
            assert r.status_code in (404, 422), (url, r.status_code, r.text[:300])
            _clean(r, environment_values)


def test_allowed_hosts_replace_the_default(served: tuple[Stack, Path]) -> None:
    """--allowed-hosts lists the Host values served (here three of them)."""
    with served[0].client() as c:
        port = served[0].port
        for host, status in ((f"plumeforge.test:{port}", 200), (f"localhost:{port}", 200),
                             (f"127.0.0.1:{port}", 200), (f"evil.example:{port}", 400),
                             (f"[::1]:{port}", 400), ("plumeforge.test.evil.example", 400)):
            r = c.get("/api/health", headers={"Host": host})
            assert r.status_code == status, (host, r.status_code, r.text[:300])
            if status == 400:
                (problem,) = r.json()["detail"]
                assert problem["loc"] == ["header", "Host"], problem
                assert "PLUMEFORGE_ALLOWED_HOSTS" in problem["msg"], problem


def test_a_local_user_still_names_files_by_path(tmp_path: Path) -> None:
    """The local readers keep taking paths (plumeforge evolve FILE, campaign run FILE)."""
    from common.campaign import load_campaign
    from common.config import load_experiment, read_infotaxis_params

    params = tmp_path / "best.json"
    params.write_text(json.dumps(PARAMS))
    exp_file = tmp_path / "mine.yaml"
    exp_file.write_text(yaml.safe_dump(experiment(name="mine", method="gpi",
                                                  infotaxis={"params_file": str(params)})))
    assert load_experiment(str(exp_file)).infotaxis.df == 0.4
    assert read_infotaxis_params(str(params))["tau"] == 30.0
    campaign = tmp_path / "c.yaml"
    campaign.write_text(yaml.safe_dump(_campaign(base=str(exp_file), set={})))
    assert load_campaign(str(campaign)).cells()[0].experiment.infotaxis.r == 20.0
