"""ConfigSource: what a name in a config may reach. Locally (LOCAL_CONFIGS) a bundled name or
any path; names only (what the API uses) a bundled config or a file inside a config dir,
never a path, never out of the dir through a link."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from common.config import (
    LOCAL_CONFIGS,
    ConfigError,
    ConfigSource,
    configs_dir,
    load_experiment,
    read_infotaxis_params,
)

PARAMS = {"format": "plumeforge.infotaxis-params/1", "df": 0.5, "r": 12.0, "tau": 40.0}


@pytest.fixture
def config_dir(tmp_path: Path) -> Path:
    root = tmp_path / "configs"
    (root / "sub").mkdir(parents=True)
    (root / "mine.json").write_text(json.dumps(PARAMS))
    (root / "sub" / "deep.json").write_text(json.dumps({**PARAMS, "df": 0.9}))
    (tmp_path / "outside.json").write_text(json.dumps({**PARAMS, "df": 0.1}))
    (root / "out.json").symlink_to(tmp_path / "outside.json")
    (root / "sub" / "up.json").symlink_to(root / "mine.json")  # a link inside: fine
    return root


def test_names_are_found_in_the_bundled_configs_then_the_dirs(config_dir: Path) -> None:
    names = ConfigSource.names_only([config_dir])
    bundled = configs_dir("infotaxis") / "ei_stable_corner.json"
    assert names.find("infotaxis", "ei_stable_corner", ".json", "f") == bundled.resolve()
    assert read_infotaxis_params("mine", names)["df"] == 0.5
    assert read_infotaxis_params("mine.json", names)["df"] == 0.5
    assert read_infotaxis_params("sub/deep", names)["df"] == 0.9
    assert read_infotaxis_params("sub/up", names)["df"] == 0.5
    listed = names.names("infotaxis", ".json")
    assert {"ei_stable_corner", "mine", "sub/deep", "sub/up"} <= set(listed)
    assert "out" not in listed


@pytest.mark.parametrize("name", [
    "/etc/passwd", str(Path("/tmp")), "../outside", "sub/../../outside", "./mine", ".hidden",
    "~/x", "sub//deep", "", "a\\b", "mine\0", "x" * 300])
def test_paths_and_escapes_are_refused(config_dir: Path, name: str) -> None:
    with pytest.raises(ConfigError) as err:
        read_infotaxis_params(name, ConfigSource.names_only([config_dir]))
    assert str(config_dir) not in str(err.value)  # where the server keeps it stays its own


def test_a_link_out_of_a_config_dir_is_refused(config_dir: Path) -> None:
    with pytest.raises(ConfigError, match="link leading out of its config directory"):
        read_infotaxis_params("out", ConfigSource.names_only([config_dir]))


def test_without_dirs_only_bundled_names(config_dir: Path) -> None:
    with pytest.raises(ConfigError, match="lists no config dir"):
        read_infotaxis_params("mine", ConfigSource.names_only())
    with pytest.raises(ConfigError, match="a name is wanted, not a path"):
        load_experiment(str(config_dir / "x.yaml"), ConfigSource.names_only())


def test_locally_paths_work_as_before(config_dir: Path, tmp_path: Path,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    assert read_infotaxis_params(str(config_dir / "mine.json"))["df"] == 0.5
    assert read_infotaxis_params(str(tmp_path / "outside.json"), LOCAL_CONFIGS)["df"] == 0.1
    monkeypatch.chdir(tmp_path)
    (tmp_path / "quick.yaml").write_text("name: mine\npopulation: 20\n")
    assert load_experiment("quick.yaml").population == 20  # a path: the file here
    assert load_experiment("quick").name == "quick"  # a name: the bundled one
    with pytest.raises(ConfigError, match="does not exist"):
        load_experiment("nowhere.yaml")
