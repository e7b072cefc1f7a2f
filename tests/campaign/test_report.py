"""A campaign's report files: the rows load back with pandas and json, the statistics are
strict JSON, the figures have the thesis's layout (a panel per group, a grid over
environment × start, a box per level with its median), and the report shows the p-value
tables with the thesis's marks; the HTML page works alone in real Chromium.

The analyses are written by hand (numbers chosen to be recognisable), not computed, so
these tests depend on the report alone.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import statistics
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from PIL import Image
from playwright.sync_api import Browser, sync_playwright

from common.campaign import GroupAnalysis, PairwiseResult, write_report
from common.campaign._report import draw_figure, panel_grid
from tests.browser import CHROMIUM_ARGS, chromium_path

ENVIRONMENTS = ["stable", "windy"]
STARTS = ["corner", "center"]
ALGORITHMS = ["g1", "g2", "gp"]
TRIALS = 6
METRICS = {"success_rate": "validation success rate",
           "median_duration_s": "median duration of successful searches (s)"}
TITLE = "Campaign <G1 & G2>"


def success(env: str, start: str, alg: str, trial: int) -> float:
    return round(0.5 + 0.2 * ALGORITHMS.index(alg) + 0.01 * trial - 0.1 * (env == "windy")
                 - 0.05 * (start == "center"), 4)


def duration(env: str, start: str, alg: str, trial: int) -> float | None:
    if (env, start, alg, trial) == ("windy", "center", "gp", 0):
        return None  # no successful search in that trial
    return 100.0 + 10 * ALGORITHMS.index(alg) + trial + 20 * (env == "windy")


def make_rows() -> list[dict[str, Any]]:
    rows = []
    for env in ENVIRONMENTS:
        for start in STARTS:
            for alg in ALGORITHMS:
                for trial in range(TRIALS):
                    rows.append({"cell": f"{alg}/{env}/{start}", "trial": trial,
                                 "seed": 1000 + trial, "run_id": f"{alg}-{env}-{start}-{trial}",
                                 "algorithm": alg, "environment": env, "start": start,
                                 "success_rate": success(env, start, alg, trial),
                                 "median_duration_s": duration(env, start, alg, trial)})
    return rows


def values(rows: list[dict[str, Any]], metric: str, **where: str) -> list[float]:
    return [r[metric] for r in rows if all(r[k] == v for k, v in where.items())
            and r[metric] is not None]


def pair(a: str, b: str, p: float, a12: float, *, alpha_adjusted: float,
         note: str = "") -> PairwiseResult:
    return PairwiseResult(a, b, "wilcoxon", 3.0, p, min(1.0, p * 0.05 / alpha_adjusted),
                          p < alpha_adjusted, a12, note)


def analysis(rows: list[dict[str, Any]], comparison: str, group: dict[str, str], metric: str,
             levels: list[str], **fields: Any) -> GroupAnalysis:
    """A hand-made analysis whose medians and CIs (min..max) come from the rows."""
    samples = {lv: values(rows, metric, **group, **{comparison: lv}) for lv in levels}
    pairs = len(levels) * (len(levels) - 1) // 2
    base: dict[str, Any] = dict(
        comparison=comparison, group=group, metric=metric, levels=levels,
        n=min(len(s) for s in samples.values()), alpha=0.05, normality_test="lilliefors",
        normality_p={lv: 0.4 for lv in levels}, all_normal=False, levene_p=0.5,
        omnibus_test="friedman" if len(levels) > 2 else None,
        omnibus_p=0.21 if len(levels) > 2 else None, omnibus_significant=len(levels) == 2,
        alpha_adjusted=0.05 / pairs, pairwise=[],
        medians={lv: statistics.median(s) for lv, s in samples.items()},
        median_ci={lv: (min(s), max(s)) for lv, s in samples.items()})
    base.update(fields)
    return GroupAnalysis(**base)


def make_analyses(rows: list[dict[str, Any]]) -> list[GroupAnalysis]:
    """algorithm × {success_rate, median_duration_s} over the 2 × 2 groups, then start
    (two levels) × success_rate over environment × algorithm."""
    adj = 0.05 / 3
    out = [
        analysis(rows, "algorithm", {"environment": "stable", "start": "corner"},
                 "success_rate", ALGORITHMS, omnibus_p=3.81e-03, omnibus_significant=True,
                 pairwise=[pair("g1", "g2", 1.23e-03, 0.08, alpha_adjusted=adj),
                           pair("g1", "gp", 4.4e-04, 0.0, alpha_adjusted=adj),
                           pair("g2", "gp", 0.0291, 0.31, alpha_adjusted=adj)]),
        analysis(rows, "algorithm", {"environment": "stable", "start": "center"},
                 "success_rate", ALGORITHMS),
        analysis(rows, "algorithm", {"environment": "windy", "start": "corner"},
                 "success_rate", ALGORITHMS, omnibus_test="rm_anova", omnibus_p=2.5e-05,
                 omnibus_significant=True, all_normal=True, levene_p=math.nan,
                 notes=["all levels normal: dependent ANOVA"],
                 pairwise=[pair("g1", "g2", 0.5, 0.55, alpha_adjusted=adj),
                           pair("g1", "gp", 0.012, 0.2, alpha_adjusted=adj),
                           pair("g2", "gp", 1.0, 0.5, alpha_adjusted=adj,
                                note="all differences are zero")]),
        analysis(rows, "algorithm", {"environment": "windy", "start": "center"},
                 "success_rate", ALGORITHMS,
                 normality_p={"g1": 0.4, "g2": 0.3, "gp": 1.0e-03}),
    ]
    out += [analysis(rows, "algorithm", {"environment": e, "start": s}, "median_duration_s",
                     ALGORITHMS) for e in ENVIRONMENTS for s in STARTS]
    out += [analysis(rows, "start", {"environment": e, "algorithm": a}, "success_rate", STARTS,
                     pairwise=[pair("corner", "center", 3.1e-02, 0.72, alpha_adjusted=0.05)])
            for e in ENVIRONMENTS for a in ALGORITHMS]
    return out


FIGURES = {"algorithm_success_rate": 4, "algorithm_median_duration_s": 4,
           "start_success_rate": 6}


@pytest.fixture(scope="module")
def rows() -> list[dict[str, Any]]:
    return make_rows()


@pytest.fixture(scope="module")
def analyses(rows: list[dict[str, Any]]) -> list[GroupAnalysis]:
    return make_analyses(rows)


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory, rows: list[dict[str, Any]],
           analyses: list[GroupAnalysis]) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("campaign") / "report"  # not there yet: created
    return write_report(out, title=TITLE, rows=rows, analyses=analyses, metrics=METRICS,
                        description="Three algorithms.\n\nSix trials per cell.")


def test_every_file_is_written_and_returned(report: dict[str, Path]) -> None:
    figures = {f"figures/{stem}.{ext}" for stem in FIGURES for ext in ("png", "svg")}
    assert set(report) == {"results.csv", "results.json", "stats.json", "report.md",
                           "report.html"} | figures
    for name, path in report.items():
        assert path.is_file() and path.stat().st_size > 0, name
        assert path.as_posix().endswith(name)


def test_results_csv_loads_with_pandas(report: dict[str, Path],
                                       rows: list[dict[str, Any]]) -> None:
    df = pd.read_csv(report["results.csv"])
    assert len(df) == len(rows) == 2 * 2 * 3 * TRIALS
    assert list(df.columns) == list(rows[0])
    assert df["success_rate"].tolist() == [r["success_rate"] for r in rows]
    first = df.iloc[0]
    assert (first["cell"], first["trial"], first["seed"]) == ("g1/stable/corner", 0, 1000)
    assert first["success_rate"] == 0.5 and first["median_duration_s"] == 100.0
    missing = df[(df["environment"] == "windy") & (df["start"] == "center")
                 & (df["algorithm"] == "gp")]
    assert math.isnan(missing["median_duration_s"].iloc[0])  # None: an empty field
    assert missing["median_duration_s"].iloc[1] == 20 + 120 + 1


def test_results_json_round_trips(report: dict[str, Path], rows: list[dict[str, Any]]) -> None:
    assert json.loads(report["results.json"].read_text()) == rows
    df = pd.read_json(report["results.json"])
    assert len(df) == len(rows)
    assert df["median_duration_s"].isna().sum() == 1
    assert df.loc[5, "success_rate"] == pytest.approx(0.55)


def test_stats_json_is_strict_json(report: dict[str, Path],
                                   analyses: list[GroupAnalysis]) -> None:
    def no_constants(name: str) -> None:
        raise AssertionError(f"{name} is not JSON")

    stats = json.loads(report["stats.json"].read_text(), parse_constant=no_constants)
    assert len(stats) == len(analyses) == 4 + 4 + 6
    assert stats[0]["group"] == {"environment": "stable", "start": "corner"}
    assert stats[0]["pairwise"][0]["p"] == 1.23e-03
    assert stats[0]["median_ci"]["g1"] == [0.5, 0.55]
    assert stats[2]["levene_p"] is None  # NaN


def test_figures_are_pngs_and_svgs_with_a_panel_per_group(report: dict[str, Path]) -> None:
    for stem, panels in FIGURES.items():
        with Image.open(report[f"figures/{stem}.png"]) as img:
            assert img.format == "PNG"
            width, height = img.size
        assert 600 < width < 3000 and 600 < height < 3000, (stem, img.size)
        svg = report[f"figures/{stem}.svg"].read_text()
        assert svg.count('<g id="axes_') == panels, stem
    with Image.open(report["figures/start_success_rate.png"]) as img:  # 3 rows × 2 columns
        assert img.size[1] > img.size[0]


def test_the_figure_is_a_grid_with_shared_limits(rows: list[dict[str, Any]],
                                                 analyses: list[GroupAnalysis]) -> None:
    fig = draw_figure(rows, analyses[:4], label="validation success rate")
    titles = [ax.get_title() for ax in fig.axes]
    # rows = starts, columns = environments
    assert titles == ["stable, corner", "windy, corner", "stable, center", "windy, center"]
    assert {ax.get_ylim() for ax in fig.axes} == {(-0.03, 1.03)}
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ALGORITHMS
    assert fig.axes[0].get_ylabel() == "validation success rate"
    medians = [float(t.get_text()) for t in fig.axes[0].texts]
    assert medians == pytest.approx([0.525, 0.725, 0.925])

    fig = draw_figure(rows, analyses[4:8], label="duration (s)")
    limits = {ax.get_ylim() for ax in fig.axes}
    assert len(limits) == 1
    low, high = limits.pop()
    assert low <= 100 and high >= 145
    gp_center = [float(t.get_text()) for t in fig.axes[3].texts][2]  # trial 0 missing
    assert gp_center == statistics.median([140.0 + t for t in range(1, TRIALS)]) == 143


def test_groups_that_are_no_full_grid_are_one_row() -> None:
    grid = [{"environment": "stable", "start": "corner"},
            {"environment": "stable", "start": "center"},
            {"environment": "windy", "start": "corner"}]
    assert panel_grid(grid) == [[0, 1, 2]]
    assert panel_grid([{"environment": "stable"}, {"environment": "windy"}]) == [[0, 1]]
    assert panel_grid([*grid, {"environment": "windy", "start": "center"}]) == [[0, 2], [1, 3]]


def test_markdown_report(report: dict[str, Path]) -> None:
    md = report["report.md"].read_text()
    assert md.startswith(f"# {TITLE}\n")
    assert "Six trials per cell." in md
    for label in ["stable, corner", "stable, center", "windy, corner", "windy, center",
                  "stable, g1", "windy, gp"]:
        assert label in md
    for a, b in [("g1", "g2"), ("g1", "gp"), ("g2", "gp"), ("corner", "center")]:
        assert f"| {a} vs {b} |" in md
    assert "| g1 vs g2 | **1.23e-03** (0.08) | — | 5.00e-01 (0.55) | — |" in md
    assert "| omnibus | **3.81e-03** (Friedman) | 2.10e-01 (Friedman) | " \
           "**2.50e-05** (dependent ANOVA) | 2.10e-01 (Friedman) |" in md
    assert "| gp | 4.00e-01 | 4.00e-01 | 4.00e-01 | **1.00e-03** |" in md  # normality
    assert "Bonferroni: significance at 0.05 / 3 = 1.67e-02" in md
    assert "Bonferroni: significance at 0.05 / 1 = 5.00e-02" in md
    assert "| g2 vs gp | 2.91e-02 (0.31) |" in md  # 0.029 > 0.0167: not marked
    assert "| windy, center | 0.375 [0.35, 0.4] | 0.575 [0.55, 0.6] | 0.775 [0.75, 0.8] | 6 |" \
           in md  # the summary: median [CI], n
    assert "| windy, center | 122 [120, 125] | 132 [130, 135] | 143 [141, 145] | 5 |" in md
    assert "| g1 vs gp | **4.40e-04** (0.00) | — | **1.20e-02** (0.20) | — |" in md
    assert "- windy, corner: all levels normal: dependent ANOVA" in md
    assert "- windy, corner, g2 vs gp: all differences are zero" in md
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert links == [f"figures/{stem}.png" for stem in FIGURES]
    assert all((report["report.md"].parent / link).is_file() for link in links)



def test_comparisons_of_other_levels_of_one_factor_get_their_own_sections(
        tmp_path: Path, rows: list[dict[str, Any]]) -> None:
    """The thesis's separate tables over one campaign (e.g. IDB/EI/G, then G/EI/GPI)."""
    group = {"environment": "stable", "start": "corner"}
    analyses = [analysis(rows, "algorithm", group, "success_rate", ["g1", "g2"]),
                analysis(rows, "algorithm", group, "success_rate", ["g2", "gp"]),
                analysis(rows, "start", {"environment": "stable", "algorithm": "g1"},
                         "success_rate", STARTS)]
    written = write_report(tmp_path, title="t", rows=rows, analyses=analyses, metrics=METRICS)
    md = written["report.md"].read_text()
    headings = [line for line in md.splitlines() if line.startswith("## ")]
    assert headings == ["## Summary",
                        "## validation success rate by algorithm (g1, g2)",
                        "## validation success rate by algorithm (g2, gp)",
                        "## validation success rate by start"]
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert links == ["figures/algorithm_g1_g2_success_rate.png",
                     "figures/algorithm_g2_gp_success_rate.png",
                     "figures/start_success_rate.png"]
    assert "| g1 vs g2 |" in md and "| g2 vs gp |" in md and "| g1 vs gp |" not in md

    # written again over the same directory with fewer comparisons: no stale figure stays
    again = write_report(tmp_path, title="t", rows=rows, analyses=analyses[2:], metrics=METRICS)
    figures = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert figures == ["start_success_rate.png", "start_success_rate.svg"]
    assert {f"figures/{name}" for name in figures} <= set(again)


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium_path(), headless=True,
                              args=CHROMIUM_ARGS)
        yield b
        b.close()


def test_html_report_works_alone_in_chromium(report: dict[str, Path], browser: Browser,
                                             tmp_path: Path) -> None:
    alone = tmp_path / "moved.html"  # the page alone, without its figures folder
    shutil.copy(report["report.html"], alone)
    text = alone.read_text()
    assert text.count("<svg") == len(FIGURES)
    assert "&lt;G1 &amp; G2&gt;" in text
    assert not re.search(r"""(?:src|href)=["'](?!#|data:)|url\((?!#)""", text)

    problems: list[str] = []
    context = browser.new_context()
    page = context.new_page()
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url} {r.failure}"))
    page.goto(alone.as_uri(), wait_until="load")
    try:
        assert page.title() == TITLE
        assert page.locator("figure svg").count() == len(FIGURES)
        box = page.locator("figure svg").first.bounding_box()
        assert box is not None and box["width"] > 300 and box["height"] > 200
        cells = page.locator("td").all_inner_texts()
        assert "1.23e-03 (0.08)" in cells and "3.10e-02 (0.72)" in cells
        assert cells.count("—") >= 3 * 4  # stable/center, windy/center and durations
        marked = page.locator("td strong").all_inner_texts()
        assert {"1.23e-03", "4.40e-04", "3.81e-03", "2.50e-05", "1.00e-03"} <= set(marked)
        assert "2.91e-02" not in marked
        notes = page.locator("p.note").all_inner_texts()
        assert "Bonferroni: significance at 0.05 / 3 = 1.67e-02" in notes
    finally:
        context.close()
    assert problems == [], "\n".join(problems)
