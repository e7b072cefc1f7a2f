"""Campaigns: configs crossed into cells × trials, their statistics and their reports.

docs/campaigns.md describes the config, the metrics, the statistical procedure
(the thesis's) and the report.
"""

from common.campaign._benchmark import (
    BENCHMARK_METRICS,
    BenchmarkCampaign,
    BenchmarkSettings,
    run_benchmark_campaign,
)
from common.campaign._config import (
    METRICS,
    CampaignCell,
    CampaignConfig,
    CampaignSize,
    Comparison,
    load_campaign,
    parse_campaign,
)
from common.campaign._outputs import (
    AnyCampaign,
    analyse_campaign,
    load_any_campaign,
    parse_any_campaign,
    read_campaign_results,
    with_statistics_of,
    write_campaign_report,
)
from common.campaign._report import rows_csv, write_report
from common.campaign._results import GroupAnalysis, PairwiseResult
from common.campaign._stats import analyse, analyse_rows

__all__ = ["BENCHMARK_METRICS", "METRICS", "AnyCampaign", "BenchmarkCampaign",
           "BenchmarkSettings", "CampaignCell", "CampaignConfig", "CampaignSize", "Comparison",
           "GroupAnalysis", "PairwiseResult", "analyse", "analyse_campaign", "analyse_rows",
           "load_any_campaign", "load_campaign", "parse_any_campaign", "parse_campaign",
           "read_campaign_results", "rows_csv", "run_benchmark_campaign", "with_statistics_of",
           "write_campaign_report", "write_report"]
