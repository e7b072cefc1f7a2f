"""A campaign's statistics and report from its per-trial rows (what `campaign run` writes
and `campaign report` reads back), for either kind of campaign."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from common.campaign._benchmark import BenchmarkCampaign, parse_benchmark_campaign
from common.campaign._config import CampaignConfig, parse_campaign
from common.campaign._report import write_report
from common.campaign._results import GroupAnalysis
from common.campaign._stats import analyse_rows
from common.config import ConfigError, read_yaml_config

__all__ = ["AnyCampaign", "analyse_campaign", "load_any_campaign", "parse_any_campaign",
           "read_campaign_results", "with_statistics_of", "write_campaign_report"]

AnyCampaign = CampaignConfig | BenchmarkCampaign


def parse_any_campaign(data: Any, source: str = "<campaign>") -> AnyCampaign:
    """An evolution campaign, or a GP-benchmark one (``kind: gp_benchmark``)."""
    if isinstance(data, dict) and data.get("kind") == "gp_benchmark":
        return parse_benchmark_campaign(data, source)
    return parse_campaign(data, source)


def load_any_campaign(name_or_path: str | Path) -> AnyCampaign:
    """A bundled campaign by name (configs/campaigns/NAME.yaml) or a YAML file, any kind."""
    shown, data = read_yaml_config(name_or_path, "campaigns")
    return parse_any_campaign(data, shown)


STATISTICS_FIELDS = ("compare", "alpha", "normality", "wilcoxon")


def with_statistics_of(campaign: AnyCampaign, other: AnyCampaign) -> AnyCampaign:
    """`campaign` with `other`'s statistics (its comparisons, alpha, normality and
    Wilcoxon settings), to analyse finished trials again without running them; `other`
    must have the same kind, factors (levels) and transfers."""
    same = (type(other) is type(campaign) and other.factors == campaign.factors
            and getattr(other, "transfers", None) == getattr(campaign, "transfers", None))
    if not same:
        raise ValueError(f"campaign {other.name!r} has other cells than {campaign.name!r} "
                         "(kind, factors or transfers differ): only its statistics can "
                         "change")
    return campaign.model_copy(update={field: getattr(other, field)
                                       for field in STATISTICS_FIELDS})


def analyse_campaign(campaign: AnyCampaign,
                     rows: Sequence[Mapping[str, Any]]) -> list[GroupAnalysis]:
    """Every comparison of the campaign on its rows, in the config's order."""
    analyses: list[GroupAnalysis] = []
    for comparison in campaign.compare:
        analyses += analyse_rows(rows, factor=comparison.factor,
                                 within=campaign.within(comparison),
                                 metrics=comparison.metrics or list(campaign.metrics),
                                 levels=campaign.compared_levels(comparison),
                                 alpha=campaign.alpha, normality=campaign.normality,
                                 seed=campaign.first_seed, wilcoxon=campaign.wilcoxon)
    return analyses


def write_campaign_report(campaign: AnyCampaign, rows: Sequence[Mapping[str, Any]],
                          out_dir: Path) -> dict[str, Path]:
    """campaign.json (the config, to report again later), the statistics and the report."""
    out_dir.mkdir(parents=True, exist_ok=True)
    config = out_dir / "campaign.json"
    config.write_text(campaign.frozen().model_dump_json(indent=2))
    compared = {m for c in campaign.compare for m in (c.metrics or campaign.metrics)}
    labels = {m: label for m, label in campaign.metrics.items() if m in compared}
    written = write_report(out_dir, title=f"Campaign {campaign.name}", rows=rows,
                           analyses=analyse_campaign(campaign, rows),
                           metrics=labels or dict(campaign.metrics),
                           description=campaign.description)
    return {"campaign.json": config, **written}


def read_campaign_results(out_dir: Path) -> tuple[AnyCampaign, list[dict[str, Any]]]:
    """The config and rows a report directory holds (campaign.json, results.json)."""
    try:
        campaign = parse_any_campaign(json.loads((out_dir / "campaign.json").read_text()),
                                      str(out_dir / "campaign.json"))
        rows = json.loads((out_dir / "results.json").read_text())
    except FileNotFoundError as err:
        raise ConfigError(f"{out_dir}: not a campaign report directory ({err.filename} "
                          "missing)") from None
    if not isinstance(rows, list):
        raise ConfigError(f"{out_dir / 'results.json'}: expected a list of rows")
    return campaign, rows
