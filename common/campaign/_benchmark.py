"""Campaigns of the GP benchmarks (thesis chapter 3): SGP and GSynGP on symbolic
regression and the artificial ant, without robots.

``kind: gp_benchmark`` campaigns have the same factors, trials, seeds and comparisons as
the evolution campaigns, but their base is a benchmark trial (`problem`, `algorithm`,
`generations`, `population`, `mutation`; thesis Table 3.1) and each trial is one
:func:`common.gp.benchmarks.run_trial`, run here in a process pool (no coordinator: a
trial is one process's work from start to end). Trial s uses seed first_seed + s in
every cell, which also draws the same regression data.
"""

from __future__ import annotations

import itertools
import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, model_validator

from common.campaign._config import CampaignFields, _Model, check_comparisons
from common.config import ConfigError, format_validation_error
from common.gp.benchmarks import PROBLEMS, run_trial

__all__ = ["BENCHMARK_METRICS", "BenchmarkCampaign", "BenchmarkCell", "BenchmarkSettings",
           "parse_benchmark_campaign", "run_benchmark_campaign"]

BENCHMARK_METRICS: dict[str, str] = {
    "best_train": "best training fitness (ant: food left; SR: error)",
    "best_test": "test error of the best (SR)",
    "mean_final_size": "mean size of the final population (nodes)",
    "best_size": "size of the best (nodes)",
}
Row = dict[str, Any]


class BenchmarkSettings(_Model):
    """One benchmark trial's settings (defaults: thesis Table 3.1)."""

    problem: Literal[PROBLEMS] = "santa_fe"  # type: ignore[valid-type]
    algorithm: Literal["sgp", "g1", "gr", "gh"] = "g1"
    generations: Annotated[int, Field(ge=0, le=100_000)] = 1000
    population: Annotated[int, Field(ge=10, le=100_000)] = 500
    mutation: Literal["chapter3", "chapter4"] = "chapter3"


_FIELDS = set(BenchmarkSettings.model_fields)


class BenchmarkCampaign(CampaignFields):
    """A chapter-3 campaign: cells = the cross product of `factors` over the settings."""

    kind: Literal["gp_benchmark"]
    base: BenchmarkSettings = BenchmarkSettings()
    factors: dict[str, list[str | int]]
    first_seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0

    @model_validator(mode="after")
    def _consistent(self) -> BenchmarkCampaign:
        if not self.factors:
            raise ValueError("factors: give at least one factor")
        for factor, levels in self.factors.items():
            if factor not in _FIELDS:
                raise ValueError(f"factors.{factor}: not a benchmark setting (one of "
                                 f"{', '.join(sorted(_FIELDS))})")
            if not levels or len({str(v) for v in levels}) != len(levels):
                raise ValueError(f"factors.{factor}: give distinct levels")
        check_comparisons(self.compare, self.factors, self.level_labels, BENCHMARK_METRICS)
        return self

    @property
    def metrics(self) -> dict[str, str]:
        return BENCHMARK_METRICS

    def level_labels(self, factor: str) -> list[str]:
        return [str(v) for v in self.factors[factor]]


    def frozen(self) -> BenchmarkCampaign:
        return self

    def cells(self) -> list[BenchmarkCell]:
        """Every cell, the first factor varying slowest, each validated."""
        cells = []
        for index, combo in enumerate(itertools.product(*self.factors.values())):
            values = dict(zip(self.factors, combo, strict=True))
            try:
                settings = BenchmarkSettings.model_validate(
                    {**self.base.model_dump(), **values})
            except ValidationError as err:
                raise ConfigError(format_validation_error(
                    err, f"campaign {self.name}, cell {index}")) from None
            cells.append(BenchmarkCell(index, {k: str(v) for k, v in values.items()},
                                       settings))
        return cells


@dataclass(frozen=True)
class BenchmarkCell:
    index: int
    labels: dict[str, str]
    settings: BenchmarkSettings

    @property
    def label(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.labels.items())


def parse_benchmark_campaign(data: Any, source: str = "<campaign>") -> BenchmarkCampaign:
    try:
        campaign = BenchmarkCampaign.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err, source)) from None
    campaign.cells()
    return campaign


def _trial(settings: BenchmarkSettings, seed: int) -> dict[str, Any]:
    r = run_trial(settings.problem, settings.algorithm, settings.generations,
                  settings.population, seed, settings.mutation)
    return {"best_train": r.best_train, "best_test": r.best_test,
            "mean_final_size": r.mean_final_size, "best_size": r.best_size,
            "wall_s": round(r.wall_s, 3)}


def run_benchmark_campaign(campaign: BenchmarkCampaign, processes: int = 1,
                           on_progress: Callable[[int, int], None] | None = None) -> list[Row]:
    """Every (cell, trial), on `processes` spawned processes (one: here); the rows in
    (trial, cell) order. `on_progress(done, total)` after each trial."""
    cells = campaign.cells()
    jobs = [(cell, trial) for trial in range(campaign.trials) for cell in cells]
    results: dict[tuple[int, int], dict[str, Any]] = {}
    if processes <= 1:
        for k, (cell, trial) in enumerate(jobs):
            results[(trial, cell.index)] = _trial(cell.settings, campaign.first_seed + trial)
            if on_progress is not None:
                on_progress(k + 1, len(jobs))
    else:
        with ProcessPoolExecutor(processes,
                                 mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(_trial, cell.settings, campaign.first_seed + trial):
                       (trial, cell.index) for cell, trial in jobs}
            for k, future in enumerate(as_completed(futures)):
                results[futures[future]] = future.result()
                if on_progress is not None:
                    on_progress(k + 1, len(jobs))
    return [{"campaign": campaign.name, "cell": cells[c].label, "trial": t,
             "seed": campaign.first_seed + t, **cells[c].labels, "status": "finished",
             **results[(t, c)]} for t, c in sorted(results)]
