"""Experiment configuration: what to evolve, where, and with which parameters.

Defaults are the thesis's (Table 4.2; F2 with 3 evaluations, thesis 4.2.1).
`method` picks what is evolved (thesis chapter 4):
- ``gp``: tree controllers (GSynGP G1/GR/GH or standard GP; the default);
- ``ei``: Evolutionary Infotaxis, a GA over Infotaxis's (Df, R, τ), fitness
  F2 × 3 of Infotaxis searches (4.3);
- ``idb``: the same GA, fitness = RMSE between the model's expected
  detection map and the instance's time-averaged binary plume (4.3);
- ``gpi``: GPInfotaxis, tree controllers with ``Infotaxis()`` in the
  terminal set and fixed Infotaxis parameters (4.4).
"""

from __future__ import annotations

import json
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, Strict, field_validator, model_validator

from common.config._environment import _Model
from common.config._paths import ConfigError
from common.config._sources import LOCAL_CONFIGS, ConfigSource

__all__ = [
    "INFOTAXIS_PARAMS_FORMAT",
    "INTEGRAL",
    "MAX_SEED",
    "ExperimentConfig",
    "InfotaxisSettings",
    "method_names",
    "read_infotaxis_params",
    "register_method_name",
    "resolve_params_file",
]

INFOTAXIS_PARAMS_FORMAT = "plumeforge.infotaxis-params/1"
# the largest seed: the largest integer a JSON client holds exactly (JavaScript's
# Number.MAX_SAFE_INTEGER), and so every bound of a JSON schema too
MAX_SEED = 2**53 - 1


def _integral(value: Any) -> Any:
    """An integral float as its integer: JSON Schema's integers include 3.0."""
    return int(value) if type(value) is float and value.is_integer() else value


# Numbers are strict: a boolean is no number (JSON's `true` would be 1), nor is a string.
# An integer is still a float (JSON's 3 for a rate of 3.0), and an integral float an
# integer (3.0 for a population of 3), as JSON Schema reads them: an integer field is
# ``Annotated[int, Strict(), Field(...), INTEGRAL]`` (INTEGRAL last, so the bounds stay in
# its JSON schema).
INTEGRAL = BeforeValidator(_integral)
Positive = Annotated[float, Strict(), Field(gt=0)]

# The names `method` takes: common.evolution registers each method it knows (and a new
# method registers its own), so the config never imports what it configures. The
# built-in names are known from the start, so a config validates before that import.
_METHOD_NAMES: list[str] = ["gp", "ei", "idb", "gpi"]


def register_method_name(name: str) -> None:
    """Allow ``method: name`` in experiments (common.evolution.register_method calls it)."""
    if name not in _METHOD_NAMES:
        _METHOD_NAMES.append(name)


def method_names() -> list[str]:
    return list(_METHOD_NAMES)


def read_infotaxis_params(name_or_path: str,
                          configs: ConfigSource = LOCAL_CONFIGS) -> dict[str, Any]:
    """A best-parameters file (JSON, docs/infotaxis.md): a bundled name (a file of
    configs/infotaxis: ``ei_stable_corner``), a file of `configs`' dirs by name or, when
    `configs` allows paths, a path. ConfigError saying what is wrong, never what the file
    holds."""
    label = "Infotaxis parameters file"
    path = configs.find("infotaxis", name_or_path, ".json", label)
    shown = str(path) if configs.allow_paths else repr(name_or_path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:  # its .doc is the whole text: never passed on
        raise ConfigError(f"{label} {shown}: not JSON (line {err.lineno}, column "
                          f"{err.colno}: {err.msg})") from None
    except (OSError, UnicodeDecodeError):
        raise ConfigError(f"{label} {shown}: cannot be read as UTF-8 text") from None
    if not isinstance(data, dict) or data.get("format") != INFOTAXIS_PARAMS_FORMAT:
        raise ConfigError(f"{shown}: not an Infotaxis parameters file (need \"format\": "
                          f"\"{INFOTAXIS_PARAMS_FORMAT}\")")
    missing = [k for k in ("df", "r", "tau") if type(data.get(k)) not in (int, float)]
    if missing:
        raise ConfigError(f"{shown}: an Infotaxis parameters file without a number for "
                          f"{', '.join(missing)}")
    return data


def resolve_params_file(infotaxis: Any, configs: ConfigSource = LOCAL_CONFIGS) -> Any:
    """An experiment's `infotaxis` mapping with df, r, tau read from its `params_file`
    (when it names one and gives no df), found by `configs`; anything else is returned as
    it is.

    Called where an experiment comes in (load_experiment / parse_experiment, and the
    API's run service), never by the model itself: validating an experiment does no I/O,
    and the validated config (and the JSON sent to workers) carries the numbers.
    """
    if isinstance(infotaxis, dict) and infotaxis.get("params_file") and (
            infotaxis.get("df") is None):
        found = read_infotaxis_params(str(infotaxis["params_file"]), configs)
        return {**infotaxis, "df": found["df"], "r": found["r"], "tau": found["tau"]}
    return infotaxis


class InfotaxisSettings(_Model):
    """Infotaxis's model for GPI (and the fixed parts of it for EI/IDB).

    Give `df`, `r`, `tau` explicitly, or `params_file`: a best-parameters
    file written by a finished EI run (``plumeforge evolve EI --local --save``)
    or a bundled one (configs/infotaxis, thesis Table 4.15), which
    :func:`resolve_params_file` reads where the experiment comes in (the file's
    name stays, as provenance). EI and IDB evolve df, r, tau.
    `update_every_steps` defaults to 1 for EI/IDB (classic Infotaxis) and 4
    (0.5 Hz, thesis 4.4) for GPI.
    """

    df: Positive | None = None  # m²/s
    r: Positive | None = None  # particles/s
    tau: Positive | None = None  # s
    params_file: str | None = None
    sensor_radius_m: Positive = 0.1
    cell_m: Annotated[float, Strict(), Field(gt=0, le=10)] = 1.0
    update_every_steps: Annotated[int, Strict(), Field(ge=1, le=100), INTEGRAL] | None = None

    @model_validator(mode="after")
    def _all_or_none(self) -> InfotaxisSettings:
        given = [v is not None for v in (self.df, self.r, self.tau)]
        if any(given) and not all(given):
            raise ValueError("give all of df, r, tau (or a params_file), not some")
        return self


class ExperimentConfig(_Model):
    """A GP, EI, IDB or GPI experiment on one scenario."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    method: Annotated[str, Field(min_length=1, max_length=32, description="a registered "
                                 "method (common.evolution.METHODS): gp, ei, idb, gpi, ...",
                                 examples=["gp", "ei", "idb", "gpi"])] = "gp"
    algorithm: Literal["sgp", "g1", "gr", "gh"] = "g1"
    environment: Annotated[str, Field(min_length=1)] = "stable"
    start: Annotated[str, Field(min_length=1)] = "corner"
    robots: Annotated[int, Strict(), Field(ge=1, le=64), INTEGRAL] = 1
    primitives: Literal["osl", "osl_team"] = "osl"
    fitness: Literal["F1", "F2", "F3"] = "F2"
    evaluations: Annotated[int, Strict(), Field(ge=1, le=100), INTEGRAL] = 3
    population: Annotated[int, Strict(), Field(ge=10, le=100_000), INTEGRAL] = 500
    generations: Annotated[int, Strict(), Field(ge=1, le=100_000), INTEGRAL] = 100
    seed: Annotated[int, Strict(), Field(ge=0, le=MAX_SEED), INTEGRAL] = 0
    instance_pool: Annotated[int, Strict(), Field(ge=1, le=10_000), INTEGRAL] = 30
    # a trial's evaluation e starts from the same poses (and motion noise) in every
    # generation ("per_trial": one instance per trial, differing in the robots' initial
    # pose, thesis 4.2.1.2), or from new ones for each individual and generation
    # ("per_evaluation", the earlier default); docs/fidelity.md, "Start poses"
    start_poses: Literal["per_trial", "per_evaluation"] = "per_trial"
    # with per-trial poses, what makes two individuals share one evaluation in a run:
    # an equal genome ("genome"), or an equal genome once introns are removed
    # ("intron_free": more hits, but intron removal runs on the coordinator, about 0.3 ms
    # a tree); "off" evaluates everything; docs/fidelity.md, "The evaluation cache"
    evaluation_cache: Literal["genome", "intron_free", "off"] = "genome"
    validation_instances: Annotated[int, Strict(), Field(ge=1, le=10_000), INTEGRAL] = 30
    mutation: Literal["chapter3", "chapter4"] = "chapter4"
    crossover_rate: Annotated[float, Strict(), Field(ge=0, le=1)] = 0.7
    mutation_rate: Annotated[float, Strict(), Field(ge=0, le=1)] = 0.3
    elite_size: Annotated[int, Strict(), Field(ge=0, le=1000), INTEGRAL] = 3
    init_max_depth: Annotated[int, Strict(), Field(ge=2, le=17), INTEGRAL] = 6
    ga_mutation_rate: Annotated[float, Strict(), Field(ge=0, le=1)] = 0.01  # per gene, EI/IDB
    infotaxis: InfotaxisSettings = InfotaxisSettings()

    @field_validator("method")
    @classmethod
    def _known_method(cls, value: str) -> str:
        if value not in _METHOD_NAMES:
            raise ValueError(f"unknown method {value!r}; allowed: {', '.join(_METHOD_NAMES)}")
        return value

    @model_validator(mode="after")
    def _gpi_has_parameters(self) -> ExperimentConfig:
        if self.method == "gpi" and self.infotaxis.df is None:
            raise ValueError("method gpi needs infotaxis.df, r, tau or infotaxis.params_file "
                             "(e.g. params_file: ei_stable_corner; a params_file is read by "
                             "load_experiment, parse_experiment and the API)")
        return self

    @property
    def update_every_steps(self) -> int:
        """Steps per Infotaxis map update: as configured, else 4 for GPI and 1 otherwise."""
        if self.infotaxis.update_every_steps is not None:
            return self.infotaxis.update_every_steps
        return 4 if self.method == "gpi" else 1
