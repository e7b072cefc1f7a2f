"""Run a campaign's trials on a coordinator and collect one result row per trial.

The runs are submitted trial-major (trial 0 of every cell, then trial 1, ...), so a
campaign stopped half-way has paired data for its first trials; at most
`concurrency` runs are live at once, which keeps the worker pool busy across
generation boundaries (one run's jobs fill the gaps while another commits) without
holding hundreds of populations in memory.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from common.campaign import CampaignCell, CampaignConfig
from common.config import ExperimentConfig
from common.controllers import validate
from common.evolution import method_of
from services.coordinator import Coordinator
from services.store import GenerationRecord, Store

__all__ = ["CampaignProgress", "evolved_runs", "run_campaign", "transfer_row", "transfers_of",
           "trial_row"]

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


def run_campaign(coordinator: Coordinator, campaign: CampaignConfig, concurrency: int = 4,
                 on_progress: Callable[[CampaignProgress], None] | None = None) -> list[Row]:
    """Evolve every (cell, trial) on `coordinator`; the rows in (trial, cell) order.

    A run that does not finish gives a row with its status and no metrics.
    """
    cells = campaign.cells()
    todo = [(cell, trial) for trial in range(campaign.trials) for cell in cells
            if cell.source is None]
    progress = CampaignProgress(total=len(todo))
    live: dict[str, tuple[CampaignCell, int]] = {}
    rows: dict[tuple[int, int], Row] = {}
    while todo or live:
        while todo and len(live) < max(1, concurrency):
            cell, trial = todo.pop(0)
            live[coordinator.submit(cell.trial(campaign, trial))] = (cell, trial)
        run_id = _wait_any(coordinator, list(live))
        cell, trial = live.pop(run_id)
        rows[(trial, cell.index)] = trial_row(coordinator.store, run_id, cell, trial, campaign)
        for transfer in transfers_of(cells, cell):
            rows[(trial, transfer.index)] = transfer_row(coordinator.store, run_id, transfer,
                                                         trial, campaign)
        progress.done += 1
        progress.failed += rows[(trial, cell.index)]["status"] != "finished"
        progress.evaluations += rows[(trial, cell.index)]["evaluations"]
        if on_progress is not None:
            on_progress(progress)
    return [rows[key] for key in sorted(rows)]


def evolved_runs(campaign: CampaignConfig) -> int:
    """The runs a campaign evolves: its evolved cells × trials (transfers evolve none)."""
    return sum(c.source is None for c in campaign.cells()) * campaign.trials


def transfers_of(cells: list[CampaignCell], cell: CampaignCell) -> list[CampaignCell]:
    """The transfer cells that validate `cell`'s best controllers."""
    return [c for c in cells if c.source == cell.index]


def _wait_any(coordinator: Coordinator, run_ids: list[str]) -> str:
    """The first of `run_ids` that is no longer queued or running."""
    while True:
        for run_id in run_ids:
            if coordinator.run(run_id).status not in ("queued", "running"):
                coordinator.wait(run_id)  # its loop has stored everything
                return run_id
        coordinator.wait(run_ids[0], timeout=0.2)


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
