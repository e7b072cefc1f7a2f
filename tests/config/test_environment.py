"""Environment configs: the bundled files validate; bad values name field, value, range."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from common.config import ConfigError, environment_names, load_environment, parse_environment


def test_bundled_environments_match_table_4_1() -> None:
    assert environment_names() == ["intermittent", "meandering", "stable", "wind_tunnel"]
    s, m, im = (load_environment(n) for n in ("stable", "meandering", "intermittent"))
    assert (s.sources[0].filament_rate_hz, m.sources[0].filament_rate_hz,
            im.sources[0].filament_rate_hz) == (1.0, 1.6, 0.05)
    assert (s.wind.speed_mps, m.wind.speed_mps, im.wind.speed_mps) == (0.5, 1.5, 1.0)
    assert (s.wind.turbulence_std_mps, m.wind.turbulence_std_mps) == (0.001, 0.1)
    assert (s.wind.grid_spacing_m, m.wind.grid_spacing_m) == (2.8, 10.0)
    assert (s.filaments.growth_rate_m2ps, im.filaments.growth_rate_m2ps) == (0.02, 0.05)
    assert (s.sources[0].emission_mgps, im.sources[0].emission_mgps) == (2.47, 1.23)
    for c in (s, m, im):
        assert c.time_limit_s == 600 and c.dt_s == 0.5 and c.success_radius_m == 0.5
        assert set(c.start_regions) == {"corner", "border", "scattered"}
    t = load_environment("wind_tunnel")
    assert (t.arena.width_m, t.arena.height_m) == (4, 3)
    assert (t.time_limit_s, t.success_radius_m) == (300, 0.3)


def _stable_dict() -> dict:
    return load_environment("stable").model_dump()


@pytest.mark.parametrize(
    ("path", "value", "expect"),
    [
        (("wind", "speed_mps"), -1.0, ["wind.speed_mps", "-1.0", "greater than or equal to 0"]),
        (("sensor", "filter_alpha"), 1.5,
         ["sensor.filter_alpha", "1.5", "less than or equal to 1"]),
        (("filaments", "growth_rate_m2ps"), "fast", ["filaments.growth_rate_m2ps", "'fast'"]),
        (("dt_s",), 0.0, ["dt_s", "0.0", "greater than 0"]),
        (("wind", "boundary"), "open",
         ["wind.boundary", "'open'", "'inflow', 'outflow' or 'neumann'"]),
    ],
)
def test_bad_values_name_field_value_and_range(path: tuple, value: object, expect: list) -> None:
    data = _stable_dict()
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ConfigError) as err:
        parse_environment(data, "test.yaml")
    message = str(err.value)
    for fragment in expect:
        assert fragment in message, message
    assert message.startswith("test.yaml: ")


def test_region_outside_arena_and_unknown_keys_are_rejected() -> None:
    data = _stable_dict()
    data["sources"][0]["region"]["x_max"] = 45.0
    with pytest.raises(ConfigError, match=r"sources\.0\.region.*inside the arena"):
        parse_environment(data)
    data = _stable_dict()
    data["wind"]["speeed_mps"] = 1.0
    with pytest.raises(ConfigError, match=r"wind\.speeed_mps.*Extra inputs are not permitted"):
        parse_environment(data)
    data = _stable_dict()
    data["sensor"]["saturation_threshold_ngm3"] = 5.0
    with pytest.raises(ConfigError, match="must be > detection_threshold_ngm3"):
        parse_environment(data)


def test_yaml_files_load_by_path_and_errors_name_the_file(tmp_path: Path) -> None:
    good = tmp_path / "my_env.yaml"
    good.write_text(yaml.safe_dump({"arena": {"width_m": 20.0, "height_m": 10.0},
                                    "sources": [{"region": {"x_min": 2, "x_max": 3,
                                                            "y_min": 4, "y_max": 5}}]}))
    config = load_environment(good)
    assert config.name == "my_env" and config.arena.width_m == 20.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("wind: {speed_mps: 100}\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: wind\.speed_mps = 100"):
        load_environment(bad)
    with pytest.raises(ConfigError, match=r"unknown environment 'nowhere'.*stable"):
        load_environment("nowhere")
