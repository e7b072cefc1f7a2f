"""The campaign's statistics: the thesis's decision procedure on paired samples.

Three kinds of check: the procedure agrees with scipy and statsmodels called directly
on the same data (on both paths); it reproduces published examples (R's help pages,
whose data are Hollander & Wolfe's and Student's, with the figures of R's own saved
example output, tests/Examples/*-Ex.Rout.save in the R sources); and it survives the
degenerate inputs a campaign produces (identical levels, trials without a value).
"""

from __future__ import annotations

import math
from itertools import product
from typing import Any

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from statsmodels.stats.anova import AnovaRM
from statsmodels.stats.diagnostic import lilliefors
from statsmodels.stats.multitest import multipletests

from common.campaign import GroupAnalysis, analyse, analyse_rows

GROUP = {"environment": "stable", "start": "corner"}

# R, ?friedman.test: Hollander & Wolfe (1973), p. 140ff., times to round first base
# (rows: 22 players; columns: "round out", "narrow angle", "wide angle").
ROUNDING_TIMES = [
    (5.40, 5.50, 5.55), (5.85, 5.70, 5.75), (5.20, 5.60, 5.50), (5.55, 5.50, 5.40),
    (5.90, 5.85, 5.70), (5.45, 5.55, 5.60), (5.40, 5.40, 5.35), (5.45, 5.50, 5.35),
    (5.25, 5.15, 5.00), (5.85, 5.80, 5.70), (5.25, 5.20, 5.10), (5.65, 5.55, 5.45),
    (5.60, 5.35, 5.45), (5.05, 5.00, 4.95), (5.50, 5.50, 5.40), (5.45, 5.55, 5.50),
    (5.55, 5.55, 5.35), (5.45, 5.50, 5.55), (5.50, 5.45, 5.25), (5.65, 5.60, 5.40),
    (5.70, 5.65, 5.55), (6.30, 6.30, 6.25),
]
ROUNDING_METHODS = ["Round Out", "Narrow Angle", "Wide Angle"]

# R, ?wilcox.test: Hollander & Wolfe (1973), 29f., Hamilton depression scale factor of
# 9 patients at the first (x) and second (y) visit after the start of a therapy.
DEPRESSION_X = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30]
DEPRESSION_Y = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29]

# R, datasets::sleep (src/library/datasets/data/sleep.R): Student (1908), extra hours of
# sleep of 10 patients under drug 1 and drug 2.
SLEEP_DRUG_1 = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0]
SLEEP_DRUG_2 = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4]


def thesis_wilcoxon(a: Any, b: Any) -> Any:
    """scipy's Wilcoxon as the procedure calls it by default (the normal approximation
    without continuity correction, the thesis's reading)."""
    return stats.wilcoxon(a, b, method="approx", correction=False)


def run(samples: dict[str, Any], **kwargs: Any) -> GroupAnalysis:
    return analyse(samples, comparison="algorithm", group=GROUP, metric="m", **kwargs)


def brute_a12(a: list[float], b: list[float]) -> float:
    """P(a > b) + P(a = b) / 2 by counting every couple."""
    wins = sum((x > y) + 0.5 * (x == y) for x in a for y in b)
    return wins / (len(a) * len(b))


def normal_levels(seed: int = 1, trials: int = 30) -> dict[str, list[float]]:
    """Three normal levels with equal variance and shifted means, paired by a trial
    effect: the parametric path."""
    rng = np.random.default_rng(seed)
    trial = rng.normal(0.0, 1.0, trials)
    return {f"L{j}": list(10 + trial + 0.6 * j + rng.normal(0.0, 1.0, trials))
            for j in range(3)}


def success_rates(seed: int = 0) -> dict[str, list[float]]:
    """Three levels of success rates in {0, 1/30, ..., 1}, the best at the ceiling:
    skewed, tied and of unequal variance, so the non-parametric path."""
    rng = np.random.default_rng(seed)
    return {f"L{j}": list(rng.binomial(30, p, 30) / 30) for j, p in enumerate((0.6, 0.9, 0.98))}


def exponential_levels(seed: int = 1) -> dict[str, list[float]]:
    rng = np.random.default_rng(seed)
    return {f"L{j}": list(rng.exponential(1.0 + j, 30)) for j in range(3)}


def rm_anova_direct(samples: dict[str, list[float]]) -> tuple[float, float]:
    n = len(next(iter(samples.values())))
    frame = pd.DataFrame([{"subject": t, "within": level, "value": values[t]}
                          for level, values in samples.items() for t in range(n)])
    row = AnovaRM(frame, "value", "subject", within=["within"]).fit().anova_table.iloc[0]
    return row["F Value"], row["Pr > F"]


def ks_direct(x: list[float]) -> float:
    v = np.asarray(x)
    return stats.kstest((v - v.mean()) / v.std(ddof=1), "norm").pvalue


def check_medians(result: GroupAnalysis, samples: dict[str, list[float]], seed: int) -> None:
    for level, values in samples.items():
        assert result.medians[level] == np.median(values)
        ci = stats.bootstrap((np.asarray(values),), np.median, confidence_level=0.95,
                             method="percentile", n_resamples=2000,
                             random_state=np.random.default_rng(seed)).confidence_interval
        assert result.median_ci[level] == (ci.low, ci.high)


def check_pairwise(result: GroupAnalysis, samples: dict[str, list[float]], test: Any) -> None:
    """Every pair against `test` (scipy's) called directly, Bonferroni and A12."""
    levels = list(samples)
    pairs = [(a, b) for i, a in enumerate(levels) for b in levels[i + 1:]]
    assert [(p.a, p.b) for p in result.pairwise] == pairs
    direct = [test(samples[a], samples[b]) for a, b in pairs]
    adjusted = multipletests([d.pvalue for d in direct], method="bonferroni")[1]
    assert result.alpha_adjusted == pytest.approx(0.05 / 3)
    for pair, d, p_adj in zip(result.pairwise, direct, adjusted, strict=True):
        assert pair.statistic == pytest.approx(d.statistic, rel=1e-12)
        assert pair.p == pytest.approx(d.pvalue, rel=1e-12)
        assert pair.p_adjusted == pytest.approx(p_adj, rel=1e-12)
        assert pair.p_adjusted == pytest.approx(min(1.0, 3 * d.pvalue), rel=1e-12)
        assert pair.significant == (d.pvalue < 0.05 / 3)
        assert pair.a12 == pytest.approx(brute_a12(samples[pair.a], samples[pair.b]))


# ---------------------------------------------------------------- agreement with scipy


def test_parametric_path_agrees_with_scipy_and_statsmodels() -> None:
    samples = normal_levels()
    result = run(samples, seed=7)
    assert result.n == 30 and result.levels == ["L0", "L1", "L2"]
    for level, values in samples.items():
        assert result.normality_p[level] == pytest.approx(ks_direct(values), rel=1e-12)
    assert result.all_normal
    assert result.levene_p == pytest.approx(stats.levene(*samples.values()).pvalue, rel=1e-12)
    assert result.levene_p is not None and result.levene_p >= 0.05
    f_value, p_value = rm_anova_direct(samples)
    assert result.omnibus_test == "rm_anova"
    assert result.omnibus_statistic == pytest.approx(f_value, rel=1e-12)
    assert result.omnibus_p == pytest.approx(p_value, rel=1e-12)
    assert result.omnibus_p is not None and result.omnibus_p < 0.05 and result.omnibus_significant
    assert {p.test for p in result.pairwise} == {"paired_t"}
    check_pairwise(result, samples, stats.ttest_rel)
    assert [p.significant for p in result.pairwise] == [False, True, True]
    check_medians(result, samples, seed=7)
    assert result.notes == []


@pytest.mark.parametrize("make", [success_rates, exponential_levels])
def test_non_parametric_path_agrees_with_scipy(make: Any) -> None:
    samples = make()
    result = run(samples)
    for level, values in samples.items():
        assert result.normality_p[level] == pytest.approx(ks_direct(values), rel=1e-12)
    assert not result.all_normal
    friedman = stats.friedmanchisquare(*samples.values())
    assert result.omnibus_test == "friedman"
    assert result.omnibus_statistic == pytest.approx(friedman.statistic, rel=1e-12)
    assert result.omnibus_p == pytest.approx(friedman.pvalue, rel=1e-12)
    assert result.omnibus_p is not None and result.omnibus_p < 0.05
    assert {p.test for p in result.pairwise} == {"wilcoxon"}
    check_pairwise(result, samples, thesis_wilcoxon)
    check_medians(result, samples, seed=0)


def test_a_non_significant_omnibus_test_runs_no_pairwise_test() -> None:
    rng = np.random.default_rng(4)
    samples = {f"L{j}": list(rng.exponential(1.0, 30)) for j in range(3)}  # one distribution
    result = run(samples)
    assert result.omnibus_test == "friedman"
    assert result.omnibus_p == pytest.approx(
        stats.friedmanchisquare(*samples.values()).pvalue, rel=1e-12)
    assert result.omnibus_p is not None and result.omnibus_p >= 0.05
    assert not result.omnibus_significant
    assert result.pairwise == []
    assert result.alpha_adjusted == pytest.approx(0.05 / 3)


def test_unequal_variances_take_the_non_parametric_path_even_when_normal() -> None:
    rng = np.random.default_rng(5)
    samples = {"narrow": list(rng.normal(0, 1, 30)), "wide": list(rng.normal(0, 8, 30))}
    result = run(samples)
    assert result.all_normal
    assert result.levene_p == pytest.approx(stats.levene(*samples.values()).pvalue)
    assert result.levene_p is not None and result.levene_p < 0.05
    assert result.omnibus_test is None and result.omnibus_p is None
    assert result.omnibus_significant  # two levels: the pairwise test is the test
    (pair,) = result.pairwise
    assert pair.test == "wilcoxon"
    assert pair.p == pytest.approx(thesis_wilcoxon(samples["narrow"], samples["wide"]).pvalue)
    assert result.alpha_adjusted == 0.05


@pytest.mark.parametrize("normality", ["lilliefors", "shapiro", "ks_raw"])
def test_the_other_normality_tests_are_statsmodels_and_scipy(normality: str) -> None:
    samples = exponential_levels(seed=0)
    result = run(samples, normality=normality)
    assert result.normality_test == normality
    expected_of = {"lilliefors": lambda v: lilliefors(v, dist="norm", pvalmethod="table")[1],
                   "shapiro": lambda v: stats.shapiro(v).pvalue,
                   "ks_raw": lambda v: stats.kstest(v, "norm").pvalue}
    for level, values in samples.items():
        expected = expected_of[normality](values)
        assert result.normality_p[level] == pytest.approx(expected, rel=1e-12)
    assert not result.all_normal  # KS would have called L0 normal (p = 0.12)


def test_ks_raw_rejects_a_normal_sample_off_the_unit_scale() -> None:
    """The thesis's reading of KS (docs/reproduction.md): N(300, 40) sizes are "not normal"
    against N(0, 1), though the z-scored KS keeps them normal."""
    rng = np.random.default_rng(3)
    samples = {"a": rng.normal(300, 40, 30), "b": rng.normal(280, 40, 30)}
    assert run(samples).all_normal
    raw = run(samples, normality="ks_raw")
    assert not raw.all_normal and max(raw.normality_p.values()) < 1e-6
    assert raw.pairwise[0].test == "wilcoxon"


# ---------------------------------------------------------------- published examples


def test_friedman_reproduces_rs_rounding_times_example() -> None:
    """R's friedman.test help page, RoundingTimes (Hollander & Wolfe 1973, p. 140ff.);
    R's saved output (tests/Examples/stats-Ex.Rout.save):
    "Friedman chi-squared = 11.1429, df = 2, p-value = 0.003805".

    On these data every sample passes KS and Levene does not reject (p = 0.89), so
    the procedure itself takes the dependent ANOVA; the Friedman figures are checked
    with the non-parametric path forced."""
    samples = {m: [row[j] for row in ROUNDING_TIMES] for j, m in enumerate(ROUNDING_METHODS)}
    chosen = run(samples)
    assert chosen.all_normal and chosen.omnibus_test == "rm_anova"
    forced = run(samples, parametric=False)
    assert forced.n == 22 and forced.omnibus_test == "friedman"
    assert forced.omnibus_statistic == pytest.approx(11.1429, abs=5e-5)
    assert forced.omnibus_p == pytest.approx(0.003805, abs=5e-7)
    assert forced.omnibus_significant and "non-parametric tests forced" in forced.notes
    assert [p.test for p in forced.pairwise] == ["wilcoxon"] * 3


def test_wilcoxon_reproduces_rs_depression_example() -> None:
    """R's wilcox.test help page, Hamilton depression scores (Hollander & Wolfe 1973,
    29f.); R's saved output (tests/Examples/stats-Ex.Rout.save):
    wilcox.test(x, y, paired = TRUE, alternative = "greater"): "V = 40, p-value = 0.01953"
    and wilcox.test(y - x, alternative = "less"): "V = 5, p-value = 0.01953".

    The procedure's test is two-sided: p = 2 × 0.01953125 = 0.0390625 (exact, 9 pairs
    without ties), and scipy's two-sided statistic is the smaller rank sum, V = 5 (of
    40 + 5 = 9·10/2). Both samples pass KS, so the Wilcoxon path is forced, with R's
    exact p-value (the procedure's default is the thesis's normal approximation)."""
    result = run({"first visit": DEPRESSION_X, "second visit": DEPRESSION_Y},
                 parametric=False, wilcoxon="exact")
    (pair,) = result.pairwise
    assert pair.test == "wilcoxon" and (pair.a, pair.b) == ("first visit", "second visit")
    assert pair.statistic == 5.0
    assert pair.p == pytest.approx(0.0390625, rel=1e-9)
    assert pair.p / 2 == pytest.approx(0.01953, abs=5e-6)
    assert pair.significant  # 0.039 < 0.05, the one pair's alpha


def test_paired_t_reproduces_rs_sleep_example() -> None:
    """R's sleep help page (datasets), Student's (1908) sleep data:
    with(sleep, t.test(extra[group == 1], extra[group == 2], paired = TRUE)); R's saved
    output (tests/Examples/datasets-Ex.Rout.save): "t = -4.0621, df = 9,
    p-value = 0.002833". Both samples pass KS and Levene (p = 0.62): the procedure
    chooses the paired t-test by itself."""
    result = run({"drug 1": SLEEP_DRUG_1, "drug 2": SLEEP_DRUG_2})
    assert result.all_normal and result.levene_p is not None and result.levene_p >= 0.05
    (pair,) = result.pairwise
    assert pair.test == "paired_t"
    assert pair.statistic == pytest.approx(-4.0621, abs=5e-5)
    assert pair.p == pytest.approx(0.002833, abs=5e-7)
    assert pair.significant and result.notes == []


# ---------------------------------------------------------------- A12


@pytest.mark.parametrize(("a", "b"), [
    ([3, 1, 4, 1, 5], [2, 7, 1, 8, 2]),
    ([0.5, 0.5, 0.6, 0.9], [0.5, 0.4, 0.9, 0.9]),  # ties count half
    ([10, 20, 30], [1, 2, 30]),
])
def test_a12_is_the_brute_force_count(a: list[float], b: list[float]) -> None:
    (pair,) = run({"a": a, "b": b}).pairwise
    assert pair.a12 == pytest.approx(brute_a12(a, b), abs=1e-15)
    (reverse,) = run({"b": b, "a": a}).pairwise
    assert reverse.a12 == pytest.approx(1 - pair.a12, abs=1e-15)


def test_a12_is_one_half_for_identical_samples_and_one_for_dominance() -> None:
    same = [0.2, 0.4, 0.4, 0.9]
    (pair,) = run({"a": same, "b": list(same)}).pairwise
    assert pair.a12 == 0.5
    (pair,) = run({"a": [5, 6, 7, 9], "b": [1, 2, 3, 4]}).pairwise
    assert pair.a12 == 1.0
    (pair,) = run({"a": [1, 2, 3, 4], "b": [5, 6, 7, 9]}).pairwise
    assert pair.a12 == 0.0


# ---------------------------------------------------------------- degenerate inputs


def test_identical_levels_give_p_one_with_notes() -> None:
    values = [0.2, 0.5, 0.5, 0.9, 1.0, 0.7]
    for parametric in (None, True, False):
        result = run({"a": values, "b": list(values), "c": list(values)}, parametric=parametric)
        assert result.omnibus_p == 1.0 and not result.omnibus_significant
        assert result.omnibus_statistic is not None and math.isnan(result.omnibus_statistic)
        assert any("same values in every trial" in note for note in result.notes)
        assert result.pairwise == []
    (pair,) = run({"a": values, "b": list(values)}, parametric=False).pairwise
    assert pair.p == 1.0 and pair.p_adjusted == 1.0 and not pair.significant
    assert math.isnan(pair.statistic) and pair.note == "all differences are zero"
    assert pair.a12 == 0.5
    (pair,) = run({"a": values, "b": list(values)}, parametric=True).pairwise
    assert pair.test == "paired_t" and pair.p == 1.0 and math.isnan(pair.statistic)


def test_one_identical_pair_among_significant_ones() -> None:
    rng = np.random.default_rng(2)
    base = list(rng.exponential(1.0, 12))
    samples = {"a": base, "b": list(base), "c": [v + 5 for v in base]}
    result = run(samples, parametric=False)
    assert result.omnibus_p == pytest.approx(stats.friedmanchisquare(*samples.values()).pvalue)
    assert result.omnibus_p is not None and result.omnibus_p < 0.05
    ab, ac, bc = result.pairwise
    assert (ab.p, ab.note, ab.a12) == (1.0, "all differences are zero", 0.5)
    assert ac.p == pytest.approx(thesis_wilcoxon(base, samples["c"]).pvalue) and ac.note == ""
    # the p-value of the identical pair still counts in Bonferroni's correction
    assert ac.p_adjusted == pytest.approx(3 * ac.p) and ac.significant and bc.significant


def test_a_constant_sample_is_not_normal_and_its_interval_is_a_point() -> None:
    result = run({"always": [1.0] * 10, "varies": [0.1 * i for i in range(10)]})
    assert result.normality_p["always"] == 0.0 and not result.all_normal
    assert any("always: constant sample" in note for note in result.notes)
    assert result.medians["always"] == 1.0 and result.median_ci["always"] == (1.0, 1.0)
    assert result.pairwise[0].test == "wilcoxon"


def test_trials_without_a_value_are_dropped_from_every_level() -> None:
    samples = normal_levels(seed=4, trials=12)
    holed: dict[str, list[float | None]] = {level: list(v) for level, v in samples.items()}
    holed["L0"][2] = None
    holed["L2"][7] = math.nan
    holed["L1"][7] = None  # the same trial twice counts once
    kept = [t for t in range(12) if t not in (2, 7)]
    result = run(holed)
    assert result.n == 10
    assert "2 of 12 trials dropped: no value in every level" in result.notes
    expected = run({level: [v[t] for t in kept] for level, v in samples.items()})
    assert result.to_dict() == {**expected.to_dict(), "notes": result.notes}
    assert len(result.notes) == len(expected.notes) + 1


def test_fewer_than_three_paired_trials_run_no_test_but_give_medians() -> None:
    result = run({"a": [1.0, None, 3.0, None], "b": [2.0, 5.0, None, None]})
    assert result.n == 1
    assert result.normality_p == {} and result.levene_p is None
    assert result.omnibus_test is None and result.omnibus_p is None
    assert result.pairwise == [] and not result.omnibus_significant
    assert result.medians == {"a": 1.0, "b": 2.0}
    assert result.median_ci == {"a": (1.0, 1.0), "b": (2.0, 2.0)}
    assert result.notes == ["3 of 4 trials dropped: no value in every level",
                            "1 paired trials left, fewer than 3: no test was run"]
    empty = run({"a": [None, None], "b": [1.0, 2.0]})
    assert empty.n == 0 and empty.medians == {} and empty.median_ci == {}


def test_bad_arguments_name_the_problem() -> None:
    with pytest.raises(ValueError, match=r"level 'b' has 2 values but 'a' has 3"):
        run({"a": [1, 2, 3], "b": [1, 2]})
    with pytest.raises(ValueError,
                       match=r"normality='anderson'.*'ks', 'ks_raw', 'lilliefors', 'shapiro'"):
        run({"a": [1, 2, 3], "b": [1, 2, 4]}, normality="anderson")
    with pytest.raises(ValueError, match="at least 2 levels"):
        run({"a": [1, 2, 3]})


def test_lilliefors_needs_four_values() -> None:
    result = run({"a": [1.0, 2.0, 4.0], "b": [2.0, 3.0, 7.0]}, normality="lilliefors")
    assert all(math.isnan(p) for p in result.normality_p.values()) and not result.all_normal
    assert sum("Lilliefors test not run" in note for note in result.notes) == 2
    assert result.pairwise[0].test == "wilcoxon"


# ---------------------------------------------------------------- rows


def campaign_rows() -> list[dict[str, Any]]:
    """Two environments × three algorithms × 8 trials, two metrics; the rows come
    trial-major (not grouped), "gp" has no row for trial 5 in "windy", and trial 3 of
    "ei" in "stable" has no median duration."""
    rng = np.random.default_rng(9)
    rows = []
    for trial, environment, algorithm in product(range(8), ["stable", "windy"],
                                                 ["gsyngp", "gp", "ei"]):
        if (environment, algorithm, trial) == ("windy", "gp", 5):
            continue
        duration = None if (environment, algorithm, trial) == ("stable", "ei", 3) else float(
            rng.uniform(100, 300))
        rows.append({"trial": trial, "environment": environment, "start": "corner",
                     "algorithm": algorithm, "success_rate": float(rng.binomial(30, 0.7) / 30),
                     "median_duration_s": duration})
    return rows


def test_analyse_rows_groups_and_orders() -> None:
    rows = campaign_rows()
    metrics = ["success_rate", "median_duration_s"]
    analyses = analyse_rows(rows, factor="algorithm", within=["environment", "start"],
                            metrics=metrics)
    assert [(a.group["environment"], a.metric) for a in analyses] == [
        ("stable", "success_rate"), ("stable", "median_duration_s"),
        ("windy", "success_rate"), ("windy", "median_duration_s")]
    assert all(a.group == {"environment": a.group["environment"], "start": "corner"}
               for a in analyses)
    assert all(a.comparison == "algorithm" for a in analyses)
    assert all(a.levels == ["gsyngp", "gp", "ei"] for a in analyses)
    assert [a.n for a in analyses] == [8, 7, 7, 7]
    assert "1 of 8 trials dropped: no value in every level" in analyses[1].notes
    # each is `analyse` on the samples aligned by trial
    windy = {lv: [next((r["success_rate"] for r in rows if r["environment"] == "windy"
                        and r["algorithm"] == lv and r["trial"] == t), None) for t in range(8)]
             for lv in ["gsyngp", "gp", "ei"]}
    expected = analyse(windy, comparison="algorithm",
                       group={"environment": "windy", "start": "corner"},
                       metric="success_rate")
    assert analyses[2] == expected


def test_analyse_rows_takes_the_given_levels_in_their_order() -> None:
    analyses = analyse_rows(campaign_rows(), factor="algorithm", within=["environment"],
                            metrics=["success_rate"], levels=["ei", "gsyngp"])
    assert [a.group for a in analyses] == [{"environment": "stable"}, {"environment": "windy"}]
    assert all(a.levels == ["ei", "gsyngp"] and a.n == 8 for a in analyses)  # "gp" ignored
    assert all(len(a.pairwise) == 1 and (a.pairwise[0].a, a.pairwise[0].b) == ("ei", "gsyngp")
               for a in analyses)


def test_analyse_rows_names_a_missing_key_and_a_duplicate() -> None:
    rows = campaign_rows()
    del rows[4]["start"]
    with pytest.raises(ValueError, match=r"row 4 has no 'start'"):
        analyse_rows(rows, factor="algorithm", within=["environment", "start"],
                     metrics=["success_rate"])
    rows = campaign_rows()
    with pytest.raises(ValueError, match=r"row 0 has no 'tree_size'"):
        analyse_rows(rows, factor="algorithm", within=["environment"], metrics=["tree_size"])
    with pytest.raises(ValueError, match=r"two rows for trial 0 of algorithm='gsyngp'"):
        analyse_rows([*rows, dict(rows[0])], factor="algorithm", within=["environment"],
                     metrics=["success_rate"])
    with pytest.raises(ValueError, match="normality"):
        analyse_rows([], factor="algorithm", within=[], metrics=[], normality="KS")


def test_pairs_follow_level_order() -> None:
    samples = {name: list(np.arange(6.0) + shift) for name, shift in
               zip("dcba", (0.0, 0.1, 0.35, 0.7), strict=True)}
    result = run(samples, parametric=False)
    assert [(p.a, p.b) for p in result.pairwise] == [
        ("d", "c"), ("d", "b"), ("d", "a"), ("c", "b"), ("c", "a"), ("b", "a")]
    assert all(p.a12 < 0.5 for p in result.pairwise)  # each level is below the later ones


def test_wilcoxon_p_values_are_the_theses_normal_approximation() -> None:
    """Thesis Table 3.10 gives 1.73e-06 for pairs where all 30 differences have one sign
    (e.g. SFT, G1 - SGP sizes): z = 232.5 / sqrt(30·31·61/24) = 4.78 without continuity
    correction. The exact p of that case is 2 / 2^30 = 1.86e-09."""
    rng = np.random.default_rng(3)
    small = rng.uniform(20, 60, 30)
    samples = {"g1": list(small), "sgp": list(small + rng.uniform(50, 150, 30))}
    approx = run(samples, parametric=False)
    assert approx.wilcoxon_method == "approx"
    assert f"{approx.pairwise[0].p:.2e}" == "1.73e-06"
    exact = run(samples, parametric=False, wilcoxon="exact")
    assert exact.pairwise[0].p == pytest.approx(2 / 2**30, rel=1e-9)
    with pytest.raises(ValueError, match="wilcoxon='normal': allowed values are"):
        run(samples, wilcoxon="normal")
