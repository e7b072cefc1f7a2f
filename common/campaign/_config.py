"""Campaign configuration: a base experiment, factors crossed into cells, trials, comparisons.

A campaign is the thesis's unit of evidence: every cell (one combination of the
factors' levels) is evolved in `trials` independent trials, and trial s of every
cell uses seed ``first_seed + s`` — the same training instance and the same
evaluation seeds — so comparisons between cells are paired (docs/campaigns.md).

A factor's levels are either values of the experiment field it is named after::

    factors:
      algorithm: [g1, sgp]
      environment: [stable, meandering]

or named overlays of experiment fields, for approaches that differ in more than one
field; ``{field}`` in a string is filled from the cell's experiment::

    factors:
      approach:
        G: {method: gp}
        GPI: {method: gpi, infotaxis: {params_file: "ei_{environment}_{start}"}}

A transfer adds a level that is not evolved: trial s of a transfer cell validates the
best of trial s of its source cell (the cell with the `from` level and the same other
levels) with `set` changed, e.g. the thesis's G1to3, G1's controllers on three robots::

    transfers:
      approach:
        G1to3: {from: G1, set: {robots: 3}}
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    TypeAdapter,
    ValidationError,
    model_validator,
)

from common.config import (
    INTEGRAL,
    LOCAL_CONFIGS,
    MAX_SEED,
    ConfigError,
    ConfigSource,
    ExperimentConfig,
    InfotaxisSettings,
    format_validation_error,
    load_experiment,
    method_names,
    parse_experiment,
    read_yaml_config,
)

__all__ = [
    "METRICS",
    "CampaignCell",
    "CampaignConfig",
    "CampaignFields",
    "CampaignSize",
    "Comparison",
    "Transfer",
    "check_comparisons",
    "load_campaign",
    "parse_campaign",
]

# what is measured on every trial (docs/campaigns.md), in display order, with its label
METRICS: dict[str, str] = {
    "success_rate": "validation success rate",
    "median_duration_s": "median duration of successful searches (s)",
    "best_fitness": "best fitness (training)",
    "tree_size": "size of the best (nodes)",
    "tree_size_intron_free": "size of the best without introns (nodes)",
    "evaluations_to_best": "evaluations until the best was found",
}

Scalar = str | int | float | bool
_EXPERIMENT_FIELDS = set(ExperimentConfig.model_fields)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Comparison(_Model):
    """Compare the levels of `factor` (`levels`, default: all of them) within each
    combination of the `within` factors (default: every other factor), on `metrics`
    (default: every metric of the campaign's kind)."""

    factor: str
    levels: list[str] | None = None
    within: list[str] | None = None
    metrics: list[str] | None = None


def check_comparisons(compare: list[Comparison], factors: Mapping[str, Any],
                      levels: Callable[[str], list[str]], metrics: Mapping[str, str]) -> None:
    """ValueError naming the first comparison that does not fit the campaign."""
    for comparison in compare:
        if comparison.factor not in factors:
            raise ValueError(f"compare.factor {comparison.factor!r} is not a factor; "
                             f"factors: {', '.join(factors)}")
        labels = levels(comparison.factor)
        if len(labels) < 2:
            raise ValueError(f"compare.factor {comparison.factor!r} has one level: "
                             "a comparison needs two or more")
        if comparison.levels is not None:
            unknown = [level for level in comparison.levels if level not in labels]
            if unknown:
                raise ValueError(f"compare.levels {unknown[0]!r}: not a level of "
                                 f"{comparison.factor!r} ({', '.join(labels)})")
            if len(set(comparison.levels)) < 2 or len(set(comparison.levels)) != len(
                    comparison.levels):
                raise ValueError("compare.levels: give two or more distinct levels")
        others = [f for f in factors if f != comparison.factor]
        for other in comparison.within or []:
            if other not in others:
                raise ValueError(f"compare.within {other!r}: not one of the other factors "
                                 f"({', '.join(others)})")
        for metric in comparison.metrics or []:
            if metric not in metrics:
                raise ValueError(f"unknown metric {metric!r}; allowed: {', '.join(metrics)}")


Levels = list[Scalar] | dict[str, dict[str, Any]]


class Transfer(_Model):
    """A level whose trials validate the `from` level's best controllers with `set`."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    source: str = Field(alias="from")
    set: dict[str, Any] = Field(default_factory=dict)


class CampaignFields(_Model):
    """What every kind of campaign has: its name, trials, statistics and comparisons."""

    name: Annotated[str, Field(min_length=1, max_length=40, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    trials: Annotated[int, Strict(), Field(ge=1, le=1000), INTEGRAL] = 30
    alpha: Annotated[float, Strict(), Field(gt=0, lt=1)] = 0.05
    normality: Literal["ks", "ks_raw", "lilliefors", "shapiro"] = "ks"
    # Wilcoxon p-values: the normal approximation, as the thesis's tables (docs/campaigns.md)
    wilcoxon: Literal["approx", "exact", "auto"] = "approx"
    compare: list[Comparison] = Field(default_factory=list)

    def compared_levels(self, comparison: Comparison) -> list[str]:
        """The levels `comparison` compares, in its order (default: the factor's)."""
        if comparison.levels is not None:
            return list(comparison.levels)
        return self.level_labels(comparison.factor)

    def level_labels(self, factor: str) -> list[str]:
        raise NotImplementedError  # each kind of campaign has its own

    def within(self, comparison: Comparison) -> list[str]:
        """The factors that stay fixed in each group of `comparison` (default: all
        others)."""
        if comparison.within is not None:
            return list(comparison.within)
        factors: Mapping[str, Any] = getattr(self, "factors")  # noqa: B009 (each kind types it)
        return [f for f in factors if f != comparison.factor]


class CampaignConfig(CampaignFields):
    """A campaign: cells = the cross product of `factors`, each run in `trials` trials."""

    kind: Literal["evolution"] = "evolution"  # gp_benchmark: common.campaign._benchmark
    base: str | dict[str, Any] = "quick"  # an experiment: a bundled name, a path, a mapping
    set: dict[str, Any] = Field(default_factory=dict)  # fields every cell changes in `base`
    factors: dict[str, Levels]
    # trial s's seed, first_seed + s, is an experiment's seed (at most MAX_SEED)
    first_seed: Annotated[int, Strict(), Field(ge=0, le=MAX_SEED - 999), INTEGRAL] = 0
    transfers: dict[str, dict[str, Transfer]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> CampaignConfig:
        if not self.factors:
            raise ValueError("factors: give at least one factor")
        for factor, levels in self.factors.items():
            _check_levels(factor, levels)
        _check_fields("set", self.set)
        self._check_transfers()
        check_comparisons(self.compare, self.factors, self.level_labels, METRICS)
        return self

    @property
    def metrics(self) -> dict[str, str]:
        """What a trial measures: key -> label (with its unit)."""
        return METRICS


    def frozen(self, configs: ConfigSource = LOCAL_CONFIGS) -> CampaignConfig:
        """The campaign with its base experiment written out (what a report or the store
        keeps, so it does not depend on a bundled file later)."""
        return self.model_copy(update={
            "base": self.base_experiment(configs).model_dump(mode="json")})

    def size(self) -> CampaignSize:
        """How many cells and trials the campaign has, from its factors' level counts alone
        (nothing is built: a small body may ask for millions of cells)."""
        counts = {factor: len(self._evolved_labels(factor)) for factor in self.factors}
        evolved = math.prod(counts.values())
        transfer = sum(len(transfers) * evolved // counts[factor]
                       for factor, transfers in self.transfers.items() if factor in counts)
        return CampaignSize(evolved, transfer, self.trials)

    def _check_transfers(self) -> None:
        for factor, transfers in self.transfers.items():
            if factor not in self.factors:
                raise ValueError(f"transfers.{factor}: not a factor; factors: "
                                 f"{', '.join(self.factors)}")
            evolved = self._evolved_labels(factor)
            for label, transfer in transfers.items():
                if label in evolved:
                    raise ValueError(f"transfers.{factor}.{label}: already a level")
                if transfer.source not in evolved:
                    raise ValueError(f"transfers.{factor}.{label}.from {transfer.source!r}: "
                                     f"not an evolved level ({', '.join(evolved)})")
                _check_fields(f"transfers.{factor}.{label}.set", transfer.set)

    def _evolved_labels(self, factor: str) -> list[str]:
        levels = self.factors[factor]
        return list(levels) if isinstance(levels, dict) else [str(v) for v in levels]

    def level_labels(self, factor: str) -> list[str]:
        """The factor's levels: the evolved ones, then its transfers."""
        return self._evolved_labels(factor) + list(self.transfers.get(factor, {}))

    def cells(self, base: ExperimentConfig | None = None,
              configs: ConfigSource = LOCAL_CONFIGS) -> list[CampaignCell]:
        """Every evolved cell, factors varying slowest-first in their order, then every
        transfer cell; each validated (the base, and each cell's params_file, found by
        `configs`)."""
        base_exp = base if base is not None else self.base_experiment(configs)
        start = {**base_exp.model_dump(), **self.set}
        cells = []
        for index, combo in enumerate(itertools.product(*(self._overlays(f)
                                                          for f in self.factors))):
            labels = {factor: label for factor, (label, _) in zip(self.factors, combo,
                                                                   strict=True)}
            data = start
            for _, overlay in combo:
                data = _merged(data, overlay)
            cells.append(CampaignCell(index, labels,
                                      _validated(self, index, labels, data, configs)))
        return cells + self._transfer_cells(cells, configs)

    def _transfer_cells(self, evolved: list[CampaignCell],
                        configs: ConfigSource) -> list[CampaignCell]:
        out: list[CampaignCell] = []
        for factor, transfers in self.transfers.items():
            for label, transfer in transfers.items():
                for source in (c for c in evolved if c.labels[factor] == transfer.source):
                    index = len(evolved) + len(out)
                    labels = {**source.labels, factor: label}
                    data = _merged(source.experiment.model_dump(), transfer.set)
                    out.append(CampaignCell(index, labels,
                                            _validated(self, index, labels, data, configs),
                                            source=source.index))
        return out

    def base_experiment(self, configs: ConfigSource = LOCAL_CONFIGS) -> ExperimentConfig:
        """The base experiment: a config `configs` finds by name (or path, locally), or the
        mapping given."""
        if isinstance(self.base, str):
            try:
                return load_experiment(self.base, configs)
            except ConfigError as err:
                raise ConfigError(f"campaign {self.name}: base: {err}") from None
        return parse_experiment(self.base, f"campaign {self.name}: base", configs)

    def _overlays(self, factor: str) -> Iterator[tuple[str, dict[str, Any]]]:
        levels = self.factors[factor]
        if isinstance(levels, dict):
            yield from levels.items()
        else:
            for value in levels:
                yield str(value), {factor: value}


@dataclass(frozen=True)
class CampaignSize:
    """A campaign's cells (evolved, and transfer cells, which validate instead of
    evolving) and the trials of each."""

    evolved: int
    transfer: int
    trials: int

    @property
    def cells(self) -> int:
        return self.evolved + self.transfer

    @property
    def runs(self) -> int:
        """The runs it evolves: evolved cells × trials."""
        return self.evolved * self.trials

    @property
    def trial_count(self) -> int:
        """Every trial, evolved or transfer (a transfer's trial is a validation)."""
        return self.cells * self.trials

    def __str__(self) -> str:
        cells = (f"{self.evolved} evolved + {self.transfer} transfer cells"
                 if self.transfer else f"{self.evolved} cells")
        return f"{cells} × {self.trials} trials = {self.trial_count} trials"


@dataclass(frozen=True)
class CampaignCell:
    """One combination of levels; `experiment` is trial 0's (seed = first_seed)."""

    index: int
    labels: dict[str, str]  # factor -> level label
    experiment: ExperimentConfig
    source: int | None = None  # a transfer cell: the evolved cell whose best it validates

    @property
    def label(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.labels.items())

    def trial(self, campaign: CampaignConfig, trial: int) -> ExperimentConfig:
        """The experiment of trial `trial`: the cell's, with seed first_seed + trial."""
        seed = campaign.first_seed + trial
        return self.experiment.model_copy(update={
            "seed": seed, "name": f"{campaign.name}-c{self.index}-s{seed}"})


def _check_levels(factor: str, levels: Levels) -> None:
    if not levels:
        raise ValueError(f"factors.{factor}: give at least one level")
    if isinstance(levels, dict):
        for label, overlay in levels.items():
            _check_fields(f"factors.{factor}.{label}", overlay)
    elif factor in ("name", "seed"):
        raise ValueError(f"factors.{factor}: name and seed are the campaign's (trial s "
                         "uses seed first_seed + s)")
    elif factor not in _EXPERIMENT_FIELDS:
        raise ValueError(f"factors.{factor}: a list of values must name an experiment field "
                         f"(one of {', '.join(sorted(_EXPERIMENT_FIELDS))}); give named "
                         "overlays ({label: {field: value}}) for anything else")
    elif len({str(v) for v in levels}) != len(levels):
        raise ValueError(f"factors.{factor}: levels repeat")
    else:
        for value in levels:
            _check_value(f"factors.{factor}", ExperimentConfig, factor, value)


def _check_fields(where: str, overlay: Mapping[str, Any]) -> None:
    for key, value in overlay.items():
        if key not in _EXPERIMENT_FIELDS or key in ("name", "seed"):
            raise ValueError(f"{where}.{key}: not an experiment field a campaign sets "
                             "(name and seed are the campaign's)")
        _check_value(f"{where}.{key}", ExperimentConfig, key, value)


def _check_value(where: str, model: type[BaseModel], field: str, value: Any) -> None:
    """ValueError unless `value` is one the field takes on its own: every value a campaign
    gives is one, even where a later factor's level replaces it. A string to fill
    (``{field}``) is checked once filled, in its cell; a description is the cell's own."""
    if field == "description" or (isinstance(value, str) and "{" in value):
        return
    if field == "infotaxis" and model is ExperimentConfig:
        if not isinstance(value, Mapping):
            raise ValueError(f"{where}: give a mapping of Infotaxis fields")
        for key, sub in value.items():
            if key not in InfotaxisSettings.model_fields:
                raise ValueError(f"{where}.{key}: not an Infotaxis field")
            _check_value(f"{where}.{key}", InfotaxisSettings, key, sub)
        return
    try:
        _adapter(model, field).validate_python(value)
    except ValidationError as err:
        raise ValueError(f"{where} = {value!r}: {err.errors()[0]['msg']}") from None
    if model is ExperimentConfig and field == "method" and value not in method_names():
        raise ValueError(f"{where} = {value!r}: unknown method; allowed: "
                         f"{', '.join(method_names())}")


@cache
def _adapter(model: type[BaseModel], field: str) -> TypeAdapter[Any]:
    """A validator of one field of `model`: its type and constraints, without the model's
    rules between fields."""
    info = model.model_fields[field]
    annotation: Any = info.annotation
    if info.metadata:
        annotation = Annotated[(annotation, *info.metadata)]
    return TypeAdapter(annotation)


def _merged(data: Mapping[str, Any], overlay: Mapping[str, Any]) -> dict[str, Any]:
    """`data` with `overlay`'s fields; a nested mapping (infotaxis) is merged, not replaced."""
    out = dict(data)
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def _filled(value: Any, fields: Mapping[str, Any]) -> Any:
    """Strings with ``{field}`` filled from the cell's experiment fields."""
    if isinstance(value, str) and "{" in value:
        try:
            return value.format_map(fields)
        except (KeyError, ValueError) as err:
            raise ConfigError(f"{value!r}: cannot fill {err} (fields of the experiment "
                              "only)") from None
    if isinstance(value, Mapping):
        return {k: _filled(v, fields) for k, v in value.items()}
    return value


def _validated(campaign: CampaignConfig, index: int, labels: Mapping[str, str],
               data: dict[str, Any], configs: ConfigSource) -> ExperimentConfig:
    where = f"campaign {campaign.name}, cell {index} ({', '.join(labels.values())})"
    data = {**_filled({k: v for k, v in data.items() if k != "description"}, data),
            "name": f"{campaign.name}-c{index}", "seed": campaign.first_seed,
            "description": f"campaign {campaign.name}: " + ", ".join(
                f"{k}={v}" for k, v in labels.items())}
    infotaxis = data.get("infotaxis")
    if isinstance(infotaxis, dict) and infotaxis.get("params_file"):
        data["infotaxis"] = {**infotaxis, "df": None, "r": None, "tau": None}
    return parse_experiment(data, where, configs)


def parse_campaign(data: Any, source: str = "<campaign>",
                   configs: ConfigSource = LOCAL_CONFIGS) -> CampaignConfig:
    """A campaign from a mapping; ConfigError naming `source` and every bad field (its
    cells are expanded and validated too, so a bad level fails here, not mid-campaign; the
    base and each params_file found by `configs`)."""
    try:
        campaign = CampaignConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err, source)) from None
    campaign.cells(configs=configs)
    return campaign


def load_campaign(name_or_path: str | Path,
                  configs: ConfigSource = LOCAL_CONFIGS) -> CampaignConfig:
    """A bundled campaign by name (configs/campaigns/NAME.yaml) or any YAML file by path
    (LOCAL_CONFIGS; `configs` says what else)."""
    shown, data = read_yaml_config(name_or_path, "campaigns", configs)
    return parse_campaign(data, shown, configs)
