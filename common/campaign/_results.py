"""What a campaign's statistics produce: one analysis per (comparison, group, metric).

These are plain frozen dataclasses, shared by the analysis (`_stats`), the reports
(`_report`) and the service; `to_dict()` gives their JSON form.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

__all__ = ["GroupAnalysis", "PairwiseResult"]


@dataclass(frozen=True)
class PairwiseResult:
    """One paired test between two levels of the compared factor.

    `a12` is Vargha and Delaney's A: the probability that a value of `a` is larger
    than one of `b` (ties count half); 0.5 means no effect.
    """

    a: str
    b: str
    test: str  # "wilcoxon" | "paired_t"
    statistic: float
    p: float  # the test's own p-value (two-sided)
    p_adjusted: float  # Bonferroni-adjusted: min(1, p × number of pairs)
    significant: bool  # p < alpha / number of pairs (the thesis's reading)
    a12: float
    note: str = ""  # e.g. "all differences are zero" when the test cannot run


@dataclass(frozen=True)
class GroupAnalysis:
    """The thesis's decision procedure on one group of paired samples.

    `levels` are the compared factor's levels, in the campaign's order; every
    sample is aligned by trial (trial s of each level used seed s), and `n` is the
    number of trials with a value in every level (the others are dropped, so the
    tests stay paired).
    """

    comparison: str  # the compared factor, e.g. "algorithm"
    group: dict[str, str]  # the fixed factors, e.g. {"environment": "stable", "start": "corner"}
    metric: str
    levels: list[str]
    n: int
    alpha: float
    normality_test: str  # "ks" | "ks_raw" | "lilliefors" | "shapiro"
    normality_p: dict[str, float]  # per level
    all_normal: bool
    levene_p: float | None
    omnibus_test: str | None  # "friedman" | "rm_anova"; None with two levels
    omnibus_p: float | None
    omnibus_significant: bool  # True with two levels (the pairwise test is the test)
    alpha_adjusted: float  # alpha / number of pairs
    pairwise: list[PairwiseResult] = field(default_factory=list)  # empty unless significant
    medians: dict[str, float] = field(default_factory=dict)
    median_ci: dict[str, tuple[float, float]] = field(default_factory=dict)  # bootstrap 95%
    notes: list[str] = field(default_factory=list)
    wilcoxon_method: str = "approx"  # how Wilcoxon p-values were computed (_stats)
    omnibus_statistic: float | None = None  # Friedman's chi-squared or the ANOVA's F

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
