"""A campaign's per-trial rows, read from the store: an evolved trial's from its run, a
transfer trial's by validating its source run's best (docs/campaigns.md, "Metrics")."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from common.campaign import CampaignCell, CampaignConfig
from common.config import ExperimentConfig
from common.controllers import validate
from common.evolution import method_of
from services.store import GenerationRecord, Store

__all__ = ["CampaignProgress", "evolved_runs", "transfer_row", "transfers_of", "trial_row"]

Row = dict[str, Any]


@dataclass
class CampaignProgress:
    """Where a campaign stands: runs done of total, evaluations per second, ETA."""

    total: int
    done: int = 0
    failed: int = 0
    started_at: float = field(default_factory=time.time)
    evaluations: int = 0

    @property
    def evaluations_per_s(self) -> float:
        return self.evaluations / max(1e-9, time.time() - self.started_at)

    @property
    def eta_s(self) -> float | None:
        if not self.done:
            return None
        return (time.time() - self.started_at) / self.done * (self.total - self.done)


def evolved_runs(campaign: CampaignConfig) -> int:
    """The runs a campaign evolves: its evolved cells × trials (transfers evolve none)."""
    return campaign.size().runs


def transfers_of(cells: list[CampaignCell], cell: CampaignCell) -> list[CampaignCell]:
    """The transfer cells that validate `cell`'s best controllers."""
    return [c for c in cells if c.source == cell.index]


def trial_row(store: Store, run_id: str, cell: CampaignCell, trial: int,
              campaign: CampaignConfig) -> Row:
    """The per-trial result of a run (docs/campaigns.md, "Metrics")."""
    run = store.get_run(run_id)
    exp = ExperimentConfig.model_validate(run.experiment)
    generations = store.list_generations(run_id)
    row: Row = {"campaign": campaign.name, "cell": cell.label, "trial": trial,
                "seed": exp.seed, "run_id": run_id, **cell.labels, "status": run.status,
                "evaluations": sum(g.evaluations for g in generations)}
    metrics = dict.fromkeys(("success_rate", "median_duration_s", "best_fitness",
                             "tree_size", "tree_size_intron_free", "evaluations_to_best"))
    validations = store.list_validations(run_id)
    if run.status == "finished" and run.engine_state is not None and validations:
        method = method_of(exp)
        best, best_fitness = method.best(method.loads(run.engine_state))
        summary = validations[-1].summary
        metrics.update(success_rate=summary["success_rate"],
                       median_duration_s=summary["median_duration_s"],
                       best_fitness=best_fitness, tree_size=method.size(best),
                       tree_size_intron_free=method.size(method.simplified(best)),
                       evaluations_to_best=evaluations_to_best(generations, best_fitness))
    return {**row, **metrics}


def transfer_row(store: Store, source_run_id: str, cell: CampaignCell, trial: int,
                 campaign: CampaignConfig) -> Row:
    """Trial `trial` of a transfer cell: the best of its source's run, validated in the
    transfer cell's setting (e.g. on three robots), without evolving. Training fields
    (best fitness, evaluations) are empty; the sizes are the source's."""
    run = store.get_run(source_run_id)
    exp = cell.trial(campaign, trial)
    row: Row = {"campaign": campaign.name, "cell": cell.label, "trial": trial,
                "seed": exp.seed, "run_id": source_run_id, **cell.labels,
                "status": run.status, "evaluations": 0}
    metrics = dict.fromkeys(("success_rate", "median_duration_s", "best_fitness",
                             "tree_size", "tree_size_intron_free", "evaluations_to_best"))
    if run.status == "finished" and run.engine_state is not None:
        source = method_of(ExperimentConfig.model_validate(run.experiment))
        best, _ = source.best(source.loads(run.engine_state))
        target = method_of(exp)
        summary = validate(target.controller(best), target.scenario,
                           exp.validation_instances).summary()
        metrics.update(success_rate=summary["success_rate"],
                       median_duration_s=summary["median_duration_s"],
                       tree_size=source.size(best),
                       tree_size_intron_free=source.size(source.simplified(best)))
    return {**row, **metrics}


def evaluations_to_best(generations: list[GenerationRecord], best_fitness: float) -> int:
    """Evaluations made up to the end of the first generation whose best reached the
    run's final best fitness."""
    total = 0
    for g in generations:
        total += g.evaluations
        if g.best_fitness <= best_fitness:
            return total
    return total
