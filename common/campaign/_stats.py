"""The statistics of a campaign: the thesis's decision procedure on paired samples.

A campaign runs the same trials (trial s uses seed s) in every level of the compared
factor, so the samples of one group are paired by trial. Per group and metric
(Macedo, PhD thesis, chapters 3-5):

1. normality of each level's sample: Kolmogorov-Smirnov by default (the thesis's
   test), Lilliefors, Shapiro-Wilk or a KS of the raw values against N(0, 1) on request;
2. equal variances: Levene (median-centred), informative only;
3. with three levels or more, an omnibus test: the dependent (repeated-measures)
   ANOVA when every sample is normal and Levene does not reject, else Friedman's;
4. only when the omnibus test rejects (or with two levels): a paired test per pair
   of levels (paired t on the parametric path, else Wilcoxon signed-rank), read
   against the Bonferroni-corrected alpha / number of pairs;
5. Vargha and Delaney's A12 per pair, the medians and their bootstrap 95% intervals.

Every test is scipy's or statsmodels'; this module only chooses, aligns and records.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from scipy import stats
from statsmodels.stats.anova import AnovaRM
from statsmodels.stats.diagnostic import lilliefors
from statsmodels.stats.multitest import multipletests

from common.campaign._results import GroupAnalysis, PairwiseResult

__all__ = ["analyse", "analyse_rows"]

NORMALITY_TESTS = ("ks", "ks_raw", "lilliefors", "shapiro")
# the Wilcoxon p-value: "approx" is the normal approximation without continuity correction,
# the thesis's (its Table 3.10 gives 1.73e-06 for 30 pairs all of one sign, which is that
# z = 4.78; the exact p is 1.86e-09); "exact" and "auto" are scipy's methods
WILCOXON_METHODS = ("approx", "exact", "auto")
MIN_TRIALS = 3  # fewer paired trials than this: no test is run
BOOTSTRAP_RESAMPLES = 2000
ZERO_DIFFERENCES = "all differences are zero"

Matrix = NDArray[np.float64]  # trials × levels, aligned by trial


# ---------------------------------------------------------------- analyse


def analyse(samples: Mapping[str, Sequence[float | None]], *, comparison: str,
            group: Mapping[str, str], metric: str, alpha: float = 0.05,
            normality: str = "ks", seed: int = 0,
            parametric: bool | None = None, wilcoxon: str = "approx") -> GroupAnalysis:
    """The decision procedure on one group: `samples` maps each level (in order) to its
    per-trial values, aligned by trial index.

    None or NaN is "no value for this trial" (e.g. the median duration of a trial with
    no successful search): that trial is dropped from every level, so the tests stay
    paired. With fewer than 3 paired trials left no test is run (and nothing is
    significant, even with two levels); the medians are still given.

    `parametric` is None to let the procedure choose the path (normality and Levene);
    True or False forces the parametric or the non-parametric tests (the normality
    and Levene p-values are still recorded, and a note says so), e.g. to reproduce a
    published Friedman or Wilcoxon example whose data happen to pass the normality
    tests.
    """
    _check_normality(normality)
    _check_wilcoxon(wilcoxon)
    levels, data, notes = _paired(samples)
    medians, median_ci = _medians(levels, data, seed)
    described: dict[str, Any] = dict(
        comparison=comparison, group=dict(group), metric=metric, levels=levels,
        n=data.shape[0], alpha=alpha, normality_test=normality,
        alpha_adjusted=alpha / _pair_count(len(levels)), medians=medians,
        median_ci=median_ci, notes=notes, wilcoxon_method=wilcoxon)
    if data.shape[0] < MIN_TRIALS:
        notes.append(f"{data.shape[0]} paired trials left, fewer than {MIN_TRIALS}: "
                     "no test was run")
        return GroupAnalysis(normality_p={}, all_normal=False, levene_p=None,
                             omnibus_test=None, omnibus_p=None, omnibus_significant=False,
                             **described)
    return GroupAnalysis(**_tests(levels, data, alpha, normality, parametric, wilcoxon, notes),
                         **described)


def _tests(levels: list[str], data: Matrix, alpha: float, normality: str,
           parametric: bool | None, wilcoxon: str, notes: list[str]) -> dict[str, Any]:
    """Steps 1-5 of the procedure: GroupAnalysis's fields of the tests."""
    normality_p = {level: _normality_p(data[:, j], normality, level, notes)
                   for j, level in enumerate(levels)}
    all_normal = all(p >= alpha for p in normality_p.values())  # NaN: not normal
    levene_p = _levene_p(data, notes)
    use_parametric = _parametric_path(parametric, all_normal, levene_p, alpha, notes)
    omnibus_test, omnibus_statistic, omnibus_p = _omnibus(levels, data, use_parametric, notes)
    significant = omnibus_p is None or omnibus_p < alpha
    return dict(normality_p=normality_p, all_normal=all_normal, levene_p=levene_p,
                omnibus_test=omnibus_test, omnibus_statistic=omnibus_statistic,
                omnibus_p=omnibus_p, omnibus_significant=significant,
                pairwise=_pairwise(levels, data, use_parametric, alpha, wilcoxon)
                if significant else [])


def _check_wilcoxon(method: str) -> None:
    if method not in WILCOXON_METHODS:
        raise ValueError(f"wilcoxon={method!r}: allowed values are "
                         f"{', '.join(repr(m) for m in WILCOXON_METHODS)}")


def _check_normality(normality: str) -> None:
    if normality not in NORMALITY_TESTS:
        raise ValueError(f"normality={normality!r}: allowed values are "
                         f"{', '.join(repr(t) for t in NORMALITY_TESTS)}")


def _pair_count(k: int) -> int:
    return k * (k - 1) // 2


def _paired(samples: Mapping[str, Sequence[float | None]]) -> tuple[list[str], Matrix, list[str]]:
    """The levels, the trials × levels matrix of the trials with a value in every level,
    and the note saying how many trials were dropped."""
    levels = list(samples)
    if len(levels) < 2:
        raise ValueError(f"a comparison needs at least 2 levels, got {len(levels)}: {levels}")
    length = len(samples[levels[0]])
    for level in levels[1:]:
        if len(samples[level]) != length:
            raise ValueError(f"level {level!r} has {len(samples[level])} values but "
                             f"{levels[0]!r} has {length}: samples are aligned by trial")
    matrix = np.array([[_value(v) for v in samples[level]] for level in levels],
                      dtype=float).T.reshape(length, len(levels))
    complete = ~np.isnan(matrix).any(axis=1)
    notes = []
    if not complete.all():
        notes.append(f"{length - int(complete.sum())} of {length} trials dropped: "
                     "no value in every level")
    return levels, matrix[complete], notes


def _value(value: float | None) -> float:
    return math.nan if value is None else float(value)


# ---------------------------------------------------------------- assumptions


def _normality_p(x: Matrix, test: str, level: str, notes: list[str]) -> float:
    """The p-value of the normality test of one level's sample.

    "ks" is the thesis's Kolmogorov-Smirnov test of the z-scored sample (mean and
    standard deviation, ddof=1, estimated from it) against the standard normal; with
    estimated parameters it is conservative, which is what Lilliefors' tables
    correct. "ks_raw" is scipy's `kstest(x, "norm")` on the raw sample, i.e. against
    N(0, 1) whatever the sample's scale: it rejects nearly every sample of sizes or
    durations, as the thesis's tables do (docs/reproduction.md); an option to follow the
    thesis's decisions, not a normality test. A constant sample is not normal (p = 0).
    """
    if np.ptp(x) == 0:
        notes.append(f"{level}: constant sample, taken as not normal (p = 0)")
        return 0.0
    if test == "ks":
        z = (x - x.mean()) / x.std(ddof=1)
        return float(stats.kstest(z, "norm").pvalue)
    if test == "ks_raw":
        return float(stats.kstest(x, "norm").pvalue)
    if test == "shapiro":
        return float(stats.shapiro(x).pvalue)
    try:
        return float(lilliefors(x, dist="norm", pvalmethod="table")[1])
    except ValueError as err:  # fewer than 4 values
        notes.append(f"{level}: Lilliefors test not run ({err}), taken as not normal")
        return math.nan


def _levene_p(data: Matrix, notes: list[str]) -> float | None:
    """Levene's test (scipy's default, median-centred); None when it cannot run (every
    sample constant)."""
    with np.errstate(all="ignore"):
        p = float(stats.levene(*data.T).pvalue)
    if math.isnan(p):
        notes.append("Levene's test cannot run (no spread within any level)")
        return None
    return p


def _parametric_path(forced: bool | None, all_normal: bool, levene_p: float | None,
                     alpha: float, notes: list[str]) -> bool:
    """The thesis's choice: parametric tests only with every sample normal and equal
    variances (Levene not rejecting), unless the caller forces a path."""
    if forced is not None:
        notes.append(f"{'parametric' if forced else 'non-parametric'} tests forced")
        return forced
    return all_normal and levene_p is not None and levene_p >= alpha


# ---------------------------------------------------------------- tests


def _all_equal(data: Matrix) -> bool:
    """Whether every trial has the same value in every level (every difference zero)."""
    return bool((data == data[:, :1]).all())


Omnibus = tuple[str | None, float | None, float | None]  # test, statistic, p


def _omnibus(levels: list[str], data: Matrix, parametric: bool, notes: list[str]) -> Omnibus:
    """The omnibus test's name, statistic and p-value; all None with two levels, where
    the pairwise test is the test. With every level equal in every trial neither test
    can run (Friedman divides by zero, the ANOVA has no variance): p = 1."""
    if len(levels) == 2:
        return None, None, None
    test = "rm_anova" if parametric else "friedman"
    if _all_equal(data):
        notes.append(f"{test}: every level has the same values in every trial; p = 1")
        return test, math.nan, 1.0
    statistic, p = _rm_anova(levels, data) if parametric else _friedman(data)
    if math.isnan(p):
        notes.append(f"{test} could not be computed; p = 1")
        return test, statistic, 1.0
    return test, statistic, p


def _friedman(data: Matrix) -> tuple[float, float]:
    """Friedman's chi-squared (tie-corrected) and its p-value."""
    result = stats.friedmanchisquare(*data.T)
    return float(result.statistic), float(result.pvalue)


def _rm_anova(levels: list[str], data: Matrix) -> tuple[float, float]:
    """The dependent ANOVA's F and p-value (statsmodels' AnovaRM, subject = trial)."""
    n, k = data.shape
    frame = pd.DataFrame({"subject": np.repeat(np.arange(n), k),
                          "level": np.tile(np.array(levels, dtype=object), n),
                          "value": data.ravel()})
    with np.errstate(all="ignore"):
        table = AnovaRM(frame, depvar="value", subject="subject", within=["level"]).fit()
    row = table.anova_table.iloc[0]
    return float(row["F Value"]), float(row["Pr > F"])


def _pairwise(levels: list[str], data: Matrix, parametric: bool, alpha: float,
              wilcoxon: str) -> list[PairwiseResult]:
    """Every pair (i < j, in level order): its paired test, Bonferroni's reading and A12."""
    pairs = [(i, j) for i in range(len(levels)) for j in range(i + 1, len(levels))]
    tests = [_paired_test(data[:, i], data[:, j], parametric, wilcoxon) for i, j in pairs]
    adjusted = multipletests([p for _, p, _ in tests], method="bonferroni")[1]
    alpha_adjusted = alpha / len(pairs)
    return [PairwiseResult(a=levels[i], b=levels[j],
                           test="paired_t" if parametric else "wilcoxon",
                           statistic=statistic, p=p, p_adjusted=float(p_adj),
                           significant=p < alpha_adjusted,
                           a12=_a12(data[:, i], data[:, j]), note=note)
            for (i, j), (statistic, p, note), p_adj in zip(pairs, tests, adjusted, strict=True)]


def _paired_test(a: Matrix, b: Matrix, parametric: bool,
                 wilcoxon: str) -> tuple[float, float, str]:
    """(statistic, two-sided p, note) of the paired t-test or of the Wilcoxon signed-rank
    test (scipy's zero_method "wilcox"; its two-sided statistic is the smaller of the two
    rank sums; `wilcoxon` picks how its p-value is computed, WILCOXON_METHODS). With every
    difference zero neither can run: p = 1."""
    if (a == b).all():
        return math.nan, 1.0, ZERO_DIFFERENCES
    if parametric:
        result = stats.ttest_rel(a, b)
    else:
        result = stats.wilcoxon(a, b, method=wilcoxon, correction=False)
    return float(result.statistic), float(result.pvalue), ""


def _a12(a: Matrix, b: Matrix) -> float:
    """Vargha and Delaney's A of `a` over `b`: P(a > b) + P(a = b) / 2, which is the
    Mann-Whitney U1 of `a` over the number of (a, b) couples."""
    return float(stats.mannwhitneyu(a, b).statistic) / (len(a) * len(b))


# ---------------------------------------------------------------- medians


def _medians(levels: list[str], data: Matrix,
             seed: int) -> tuple[dict[str, float], dict[str, tuple[float, float]]]:
    """Each level's median and its bootstrap 95% interval (none without a trial)."""
    if data.shape[0] == 0:
        return {}, {}
    medians = {level: float(np.median(data[:, j])) for j, level in enumerate(levels)}
    intervals = {level: _median_ci(data[:, j], seed) for j, level in enumerate(levels)}
    return medians, intervals


def _median_ci(x: Matrix, seed: int) -> tuple[float, float]:
    """The percentile bootstrap 95% interval of the median (2000 resamples, a fresh
    generator from `seed` per level, so a level's interval does not depend on the
    others). Percentile, not BCa: BCa's acceleration is undefined on samples with
    many ties (success rates in steps of 1/trials, durations at the time limit), where
    it returns NaN. A constant sample's interval is (v, v)."""
    if np.ptp(x) == 0:
        return float(x[0]), float(x[0])
    result = stats.bootstrap((x,), np.median, confidence_level=0.95, method="percentile",
                             n_resamples=BOOTSTRAP_RESAMPLES,
                             random_state=np.random.default_rng(seed))
    interval = result.confidence_interval
    return float(interval.low), float(interval.high)


# ---------------------------------------------------------------- rows


def analyse_rows(rows: Sequence[Mapping[str, Any]], *, factor: str, within: Sequence[str],
                 metrics: Sequence[str], levels: Sequence[str] | None = None,
                 alpha: float = 0.05, normality: str = "ks",
                 seed: int = 0, wilcoxon: str = "approx") -> list[GroupAnalysis]:
    """`analyse` on per-trial rows: one analysis per (group, metric), groups outer (in
    first-appearance order), metrics inner.

    A group is one combination of the `within` fields' values; inside it the samples
    are the `factor`'s levels (`levels` if given, rows of other levels being ignored;
    else in first-appearance order over all rows), aligned by the rows' "trial". A
    (level, trial) without a row counts as no value.
    """
    _check_normality(normality)
    needed = ["trial", factor, *within, *metrics]
    for index, row in enumerate(rows):
        _check_row(index, row, needed)
    order = list(levels) if levels is not None else list(
        dict.fromkeys(str(row[factor]) for row in rows))
    analyses = []
    for key, table in _tables(rows, factor, within, order).items():
        trials = sorted({trial for by_trial in table.values() for trial in by_trial})
        group = dict(zip(within, key, strict=True))
        for metric in metrics:
            samples = {level: [_cell(table[level].get(trial), metric) for trial in trials]
                       for level in order}
            analyses.append(analyse(samples, comparison=factor, group=group, metric=metric,
                                    alpha=alpha, normality=normality, seed=seed,
                                    wilcoxon=wilcoxon))
    return analyses


def _check_row(index: int, row: Mapping[str, Any], needed: Sequence[str]) -> None:
    for key in needed:
        if key not in row:
            raise ValueError(f"row {index} has no {key!r} (every row needs "
                             f"{', '.join(repr(k) for k in needed)})")


Table = dict[str, dict[Any, Mapping[str, Any]]]  # level -> trial -> row


def _tables(rows: Sequence[Mapping[str, Any]], factor: str, within: Sequence[str],
            order: list[str]) -> dict[tuple[str, ...], Table]:
    """The rows by group (first-appearance order), then by level and trial."""
    tables: dict[tuple[str, ...], Table] = {}
    for row in rows:
        level = str(row[factor])
        if level not in order:
            continue
        key = tuple(str(row[field]) for field in within)
        by_trial = tables.setdefault(key, {lv: {} for lv in order})[level]
        if row["trial"] in by_trial:
            raise ValueError(f"two rows for trial {row['trial']!r} of {factor}={level!r} "
                             f"in group {dict(zip(within, key, strict=True))}")
        by_trial[row["trial"]] = row
    return tables


def _cell(row: Mapping[str, Any] | None, metric: str) -> float | None:
    return None if row is None else row[metric]
