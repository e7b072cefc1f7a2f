"""A campaign's statistics and report from its per-trial rows (what `campaign run` writes
and `campaign report` reads back)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from common.campaign._config import METRICS, CampaignConfig, parse_campaign
from common.campaign._report import write_report
from common.campaign._results import GroupAnalysis
from common.campaign._stats import analyse_rows
from common.config import ConfigError

__all__ = ["analyse_campaign", "read_campaign_results", "write_campaign_report"]


def analyse_campaign(campaign: CampaignConfig,
                     rows: Sequence[Mapping[str, Any]]) -> list[GroupAnalysis]:
    """Every comparison of the campaign on its rows, in the config's order."""
    analyses: list[GroupAnalysis] = []
    for comparison in campaign.compare:
        analyses += analyse_rows(rows, factor=comparison.factor,
                                 within=campaign.within(comparison), metrics=comparison.metrics,
                                 levels=campaign.level_labels(comparison.factor),
                                 alpha=campaign.alpha, normality=campaign.normality,
                                 seed=campaign.first_seed)
    return analyses


def write_campaign_report(campaign: CampaignConfig, rows: Sequence[Mapping[str, Any]],
                          out_dir: Path) -> dict[str, Path]:
    """campaign.json (the config, to report again later), the statistics and the report."""
    out_dir.mkdir(parents=True, exist_ok=True)
    config = out_dir / "campaign.json"
    # the base as it was, so a later `campaign report` does not depend on a bundled file
    frozen = campaign.model_copy(update={
        "base": campaign.base_experiment().model_dump(mode="json")})
    config.write_text(frozen.model_dump_json(indent=2))
    used = [m for m in METRICS if any(m in c.metrics for c in campaign.compare)] or list(METRICS)
    written = write_report(out_dir, title=f"Campaign {campaign.name}", rows=rows,
                           analyses=analyse_campaign(campaign, rows),
                           metrics={m: METRICS[m] for m in used},
                           description=campaign.description)
    return {"campaign.json": config, **written}


def read_campaign_results(out_dir: Path) -> tuple[CampaignConfig, list[dict[str, Any]]]:
    """The config and rows a report directory holds (campaign.json, results.json)."""
    try:
        campaign = parse_campaign(json.loads((out_dir / "campaign.json").read_text()),
                                  str(out_dir / "campaign.json"))
        rows = json.loads((out_dir / "results.json").read_text())
    except FileNotFoundError as err:
        raise ConfigError(f"{out_dir}: not a campaign report directory ({err.filename} "
                          "missing)") from None
    if not isinstance(rows, list):
        raise ConfigError(f"{out_dir / 'results.json'}: expected a list of rows")
    return campaign, rows
