"""The researcher's workbench in real Chromium against the real stack: the full start form
(every field of the experiment schema, its ranges, the API's 422 on the field it names),
the runs table (sorting, filters, tags, CSV), the compare view (overlaid curves, the
side-by-side table, downloads) and a campaign started from its form, followed to its
boxplots and its Wilcoxon p-values.

Every page fails its test on a console error, a failed request or an uncaught exception
(conftest). The runs are tiny (population 10, a few generations, 2-3 validation
instances), so each test stays within seconds of the one worker's time.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import Page, expect

from tests.api.stack import Stack, experiment, wait_run
from tests.dashboard.conftest import NARROW, TOKEN, Watched, screenshot

TINY = {"population": 10, "generations": 2, "evaluations": 1, "validation_instances": 2}


def _post_runs(page: Page) -> list[str]:
    """The POST /api/runs requests the page makes, collected as they happen."""
    posts: list[str] = []
    page.on("request", lambda r: posts.append(r.url) if r.method == "POST"
            and "/api/runs" in r.url and r.url.split("?")[0].endswith("/api/runs") else None)
    return posts


def _download(page: Page, selector: str) -> tuple[str, str]:
    with page.expect_download() as d:
        page.click(selector)
    return d.value.suggested_filename, Path(d.value.path()).read_text(encoding="utf-8")


REFUSED = ("console error: Failed to load resource: the server responded with a status of "
           "422 (Unprocessable Entity)")


def _expected_refusal(watched: Watched) -> None:
    """The browser logs the one 422 the test asked for as a console error: that one is
    wanted (and must be there); any other problem still fails the test."""
    assert watched.problems.count(REFUSED) == 1, watched.problems
    watched.problems.remove(REFUSED)


def test_full_start_form_sends_every_typed_field(stack: Stack, watched: Watched,
                                                 api: httpx.Client) -> None:
    page = watched.goto(stack, "#/runs")
    watched.set_token()
    posts = _post_runs(page)
    template = api.get("/api/experiments/quick").json()
    schema = api.get("/api/schema/experiment").json()
    # the template fills every field, with the schema's ranges and allowed values
    expect(page.locator("#template")).to_have_value("quick")
    for key in ("population", "robots", "elite_size", "crossover_rate"):
        expect(page.locator(f"[name={key}]")).to_have_value(str(template[key]))
    robots = schema["schema"]["properties"]["robots"]
    assert page.get_attribute("input[name=robots]", "min") == str(robots["minimum"])
    assert page.get_attribute("input[name=robots]", "max") == str(robots["maximum"])
    assert page.locator("select[name=environment] option").all_inner_texts() == sorted(
        schema["starts"])
    assert page.locator("select[name=fitness] option").all_inner_texts() == ["F1", "F2", "F3"]
    expect(page.locator("#template-desc")).to_have_text(template["description"])
    # the method's own fields switch with the method, keeping what was typed
    page.select_option("select[name=algorithm]", "sgp")
    page.select_option("select[name=method]", "ei")
    expect(page.locator("#method-fields [name=ga_mutation_rate]")).to_have_count(1)
    expect(page.locator("#method-fields [name='infotaxis.cell_m']")).to_have_count(1)
    expect(page.locator("#method-fields [name=algorithm]")).to_have_count(0)
    page.select_option("select[name=method]", "gp")
    expect(page.locator("select[name=algorithm]")).to_have_value("sgp")
    typed: dict[str, Any] = {"environment": "meandering", "start": "border", "fitness": "F1",
                             "algorithm": "sgp", "mutation": "chapter3"}
    for key, value in typed.items():
        if key != "algorithm":
            page.select_option(f"select[name={key}]", value)
    numbers = {"robots": 2, "population": 10, "generations": 1, "evaluations": 1, "seed": 4,
               "validation_instances": 2, "elite_size": 1, "init_max_depth": 4,
               "mutation_rate": 0.25, "crossover_rate": 0.6}
    for key, value in numbers.items():
        page.fill(f"input[name={key}]", str(value))
    typed.update(numbers)
    # a template's description does not follow other settings
    expect(page.locator("#template-desc")).to_contain_text("modified from template quick")
    expect(page.locator("#template-desc")).to_contain_text("robots 1 → 2")
    screenshot(page.locator("form.start"), "start-form")

    # out of the schema's range: the browser refuses it, naming the field; nothing is sent
    page.fill("input[name=robots]", "65")
    page.click("form.start button[type=submit]")
    expect(page.locator("[data-error=robots]")).to_be_visible()
    expect(page.locator("[data-error=robots]")).to_contain_text("robots:")
    assert page.locator("input[name=robots]").get_attribute("aria-invalid") == "true"
    assert posts == []
    page.fill("input[name=robots]", "2")
    expect(page.locator("[data-error=robots]")).to_be_hidden()
    # what only the API knows (an elite leaving no offspring): its 422, on that field
    runs_before = api.get("/api/runs?limit=1000").json()["total"]
    page.fill("input[name=elite_size]", "20")
    page.click("form.start button[type=submit]")
    error = page.locator("[data-error=elite_size]")
    expect(error).to_be_visible(timeout=10_000)
    expect(error).to_contain_text("elite_size: population_size 10 leaves no room")
    assert len(posts) == 1
    assert api.get("/api/runs?limit=1000").json()["total"] == runs_before
    _expected_refusal(watched)
    page.fill("input[name=elite_size]", "1")

    page.fill("input[name=name]", "typed_run")
    page.click("form.start button[type=submit]")
    row = page.locator("tr[data-run]", has_text="typed_run")
    row.wait_for(timeout=15_000)
    run = api.get(f"/api/runs/{row.get_attribute('data-run')}").json()
    assert run["name"] == "typed_run"
    assert {k: run["experiment"][k] for k in typed} == typed
    assert run["experiment"]["method"] == "gp"
    assert run["experiment"]["description"].startswith("modified from template quick:")
    # what was not touched is the template's
    assert run["experiment"]["primitives"] == template["primitives"]
    assert run["experiment"]["instance_pool"] == template["instance_pool"]
    expect(row.locator("[data-col=method]")).to_have_text(run["method"]["title"])
    expect(row.locator("[data-col=environment]")).to_have_text("meandering")
    expect(row.locator("[data-col=robots]")).to_have_text("2")


@pytest.fixture(scope="module")
def sortable(stack: Stack) -> list[dict[str, Any]]:
    """Three runs with 1, 2 and 10 robots, cancelled at once (their rows are what counts)."""
    out = []
    with stack.client(TOKEN) as c:
        for robots in (2, 10, 1):
            r = c.post("/api/runs", json=experiment(name=f"sortme_{robots}", robots=robots,
                                                    **TINY))
            assert r.status_code == 201, r.text
            c.post(f"/api/runs/{r.json()['run_id']}/cancel")
            out.append(wait_run(c, r.json()["run_id"]))
    return out


def _column(page: Page, key: str) -> list[str]:
    return page.locator(f"#runs tbody td[data-col={key}]").all_inner_texts()


def test_runs_table_sorts_filters_tags_and_downloads(
        stack: Stack, watched: Watched, api: httpx.Client,
        sortable: list[dict[str, Any]]) -> None:
    page = watched.goto(stack, "#/runs")
    watched.set_token()
    headers = page.locator("#runs thead th[data-sort]").all_inner_texts()
    for h in ("Method", "Environment", "Start", "Robots", "Validation success", "Created",
              "Tags", "Best (measure)"):
        assert h in headers, headers
    page.fill("[data-filter=name]", "sortme_")
    expect(page.locator("#runs tbody tr[data-run]")).to_have_count(3)
    # numbers sort as numbers (10 after 2), both ways
    page.click("th[data-sort=robots] button")
    assert _column(page, "robots") == ["1", "2", "10"]
    assert page.get_attribute("th[data-sort=robots]", "aria-sort") == "ascending"
    page.click("th[data-sort=robots] button")
    assert _column(page, "robots") == ["10", "2", "1"]
    # a numeric filter narrows the rows
    page.fill("[data-filter=robots]", ">1")
    assert _column(page, "robots") == ["10", "2"]
    page.fill("[data-filter=robots]", "")
    # every run's best says what it measures
    for run in sortable:
        cell = page.locator(f"tr[data-run='{run['run_id']}'] [data-col=best-cell]")
        assert cell.get_attribute("title") == run["method"]["fitness_label"] != ""

    # tags set in the page round-trip through the API
    ids = {r["name"]: r["run_id"] for r in sortable}
    for name in ("sortme_1", "sortme_2"):
        page.check(f"input[data-select='{ids[name]}']")
    page.fill("#tag-input", "wb-pair")
    page.click("#add-tag")
    expect(page.locator("#runs .tag[data-tag=wb-pair]")).to_have_count(2)
    screenshot(page.locator("section.card", has=page.locator("#runs")), "runs-table")
    tagged = api.get("/api/runs", params={"tag": "wb-pair", "limit": 1000}).json()["runs"]
    assert sorted(r["run_id"] for r in tagged) == sorted([ids["sortme_1"], ids["sortme_2"]])
    page.click(f"tr[data-run='{ids['sortme_2']}'] .tag[data-tag=wb-pair] button.untag")
    expect(page.locator("#runs .tag[data-tag=wb-pair]")).to_have_count(1)
    tagged = api.get("/api/runs", params={"tag": "wb-pair"}).json()["runs"]
    assert [r["run_id"] for r in tagged] == [ids["sortme_1"]]
    page.fill("[data-filter=tags]", "wb-pair")
    expect(page.locator("#runs tbody tr[data-run]")).to_have_count(1)
    # the download is the table shown: the filtered rows, values unformatted
    name, text = _download(page, ".table-tools [data-export=csv]")
    assert name == "runs.csv"
    rows = list(csv.DictReader(io.StringIO(text)))
    assert [(r["Run"], r["Robots"], r["Tags"]) for r in rows] == [("sortme_1", "1", "wb-pair")]
    assert rows[0]["Id"] == ids["sortme_1"] and rows[0]["State"] == "cancelled"


@pytest.fixture(scope="module")
def two_finished(stack: Stack) -> list[dict[str, Any]]:
    """Two small finished runs differing in population, generations and seed."""
    with stack.client(TOKEN) as c:
        ids = []
        for name, pop, gens, seed in (("cmp_a", 10, 3, 1), ("cmp_b", 12, 2, 2)):
            r = c.post("/api/runs", json=experiment(name=name, population=pop,
                                                    generations=gens, seed=seed,
                                                    evaluations=1, validation_instances=2))
            assert r.status_code == 201, r.text
            ids.append(r.json()["run_id"])
        runs = [wait_run(c, i) for i in ids]
    assert [r["status"] for r in runs] == ["finished", "finished"], runs
    return runs


def test_compare_view_overlays_the_curves_and_tables_the_differences(
        stack: Stack, watched: Watched, api: httpx.Client,
        two_finished: list[dict[str, Any]]) -> None:
    page = watched.goto(stack, "#/runs")
    page.fill("[data-filter=name]", "cmp_")
    expect(page.locator("#runs tbody tr[data-run]")).to_have_count(2)
    expect(page.locator("#compare-selected")).to_be_disabled()
    for run in two_finished:  # a best value shows its measure beside it
        row = page.locator(f"tr[data-run='{run['run_id']}']")
        expect(row.locator("[data-col=best]")).to_have_text(f"{run['best_fitness']:.4f}")
        expect(row.locator(".unit")).to_have_text(run["method"]["fitness_label"].split(" (")[0])
    for run in two_finished:
        page.check(f"input[data-select='{run['run_id']}']")
    page.click("#compare-selected")
    ids = ",".join(r["run_id"] for r in two_finished)
    page.wait_for_selector(f"#view[data-ready='#/compare/{ids}']", timeout=30_000)
    # one series per run, holding that run's generations
    series = page.evaluate("document.querySelector('#compare-best').chart.series"
                           ".map((s) => ({name: s.name, points: s.points}))")
    assert [s["name"] for s in series] == ["cmp_a", "cmp_b"]
    gens = [api.get(f"/api/runs/{r['run_id']}/generations").json() for r in two_finished]
    assert [[p[0] for p in s["points"]] for s in series] == [[0, 1, 2], [0, 1]]
    for s, g in zip(series, gens, strict=True):
        assert s["points"] == [[x["generation"], x["best_fitness"]] for x in g]
    expect(page.locator("#units-warning")).to_have_count(0)  # one fitness measure
    # the rows that differ are marked, the others not
    for key in ("population", "generations", "seed"):
        expect(page.locator(f"#compare-table tr[data-row={key}]")).to_have_class("differs")
    for key in ("fitness", "environment", "algorithm"):
        assert page.get_attribute(f"#compare-table tr[data-row={key}]", "class") is None
    best = page.locator("#compare-table tr[data-row='best fitness'] td").all_inner_texts()
    assert best == [f"{r['best_fitness']:.4f}" for r in two_finished]
    success = page.locator("#compare-table tr[data-row='validation success'] td")
    assert success.all_inner_texts() == [
        f"{100 * r['validation']['success_rate']:.0f} %" for r in two_finished]
    screenshot(page, "compare")
    # the table's CSV: a row per parameter and metric, a column per run, unformatted
    name, text = _download(page, ".table-tools > .downloads [data-export=csv]")
    assert name == "compare.csv"
    rows = {r["row"]: r for r in csv.DictReader(io.StringIO(text))}
    assert (rows["population"]["cmp_a"], rows["population"]["cmp_b"],
            rows["population"]["differs"]) == ("10", "12", "true")
    assert rows["fitness"]["differs"] == "false" and rows["fitness"]["kind"] == "parameter"
    assert float(rows["best fitness"]["cmp_b"]) == two_finished[1]["best_fitness"]
    # the chart's own exports: its series as CSV, the drawing as SVG
    chart = page.locator(".chart-box", has=page.locator("#compare-best"))
    name, text = _download(page, f"{_css(chart)} [data-export=csv]")
    assert name == "compare-best.csv"
    table = list(csv.reader(io.StringIO(text)))
    assert table[0] == ["generation", "cmp_a", "cmp_b"] and len(table) == 4
    assert float(table[3][1]) == gens[0][2]["best_fitness"] and table[3][2] == ""
    name, svg = _download(page, f"{_css(chart)} [data-export=svg]")
    assert name == "compare-best.svg" and "<svg" in svg and "cmp_a" in svg


def _css(locator: Any) -> str:
    """A selector for the chart box the locator found (tagged for the test)."""
    locator.evaluate("(e) => e.setAttribute('data-test', 'target')")
    return "[data-test=target]"


def test_compare_view_says_when_runs_measure_different_things(
        stack: Stack, watched: Watched, api: httpx.Client,
        two_finished: list[dict[str, Any]]) -> None:
    idb = api.get("/api/experiments/idb_short").json()
    idb.update(population=10, generations=1, evaluations=1, validation_instances=2)
    r = api.post("/api/runs", json=idb, params={"name": "cmp_idb"})
    assert r.status_code == 201, r.text
    run = wait_run(api, r.json()["run_id"])
    assert run["method"]["fitness_label"] != two_finished[0]["method"]["fitness_label"]
    route = f"#/compare/{two_finished[0]['run_id']},{run['run_id']}"
    page = watched.goto(stack, route)
    warning = page.locator("#units-warning")
    expect(warning).to_contain_text(run["method"]["fitness_label"])
    expect(warning).to_contain_text(two_finished[0]["method"]["fitness_label"])
    expect(page.locator("#compare-table tr[data-row='fitness measure']")).to_have_class(
        "differs")


def test_campaign_from_the_form_to_boxplots_and_wilcoxon(stack: Stack, watched: Watched,
                                                         api: httpx.Client) -> None:
    """2 algorithms × 10 paired trials, typed into the page (no API call creates it), then
    the boxplots and the Wilcoxon signed-rank p-values, in the page."""
    page = watched.goto(stack, "#/campaigns")
    watched.set_token()
    form = page.locator("#campaign-form")
    form.locator("input[name=name]").fill("wb_campaign")
    form.locator("#campaign-base").select_option("quick")
    form.locator("input[name=trials]").fill("10")
    form.locator("#campaign-factor").select_option("algorithm")
    for level in ("sgp", "g1", "gr", "gh"):
        box = form.locator(f"input[name=level][value={level}]")
        if level in ("g1", "sgp"):
            box.check()
        else:
            box.uncheck()
    for key, value in {"population": 10, "generations": 2, "evaluations": 1,
                       "validation_instances": 3}.items():
        form.locator(f"input[name='set.{key}']").fill(str(value))
    form.locator("input[name=metric][value=tree_size]").check()
    # the thesis's reading of normality (the raw values against N(0, 1)) rejects it for
    # these samples, so the pairs get the Wilcoxon signed-rank test
    form.locator("select[name=normality]").select_option("ks_raw")
    expect(page.locator("#campaign-size")).to_have_text("2 levels × 10 trials = 20 runs")
    # a value out of range is refused in the page, naming the field
    form.locator("input[name=trials]").fill("0")
    form.locator("button[type=submit]").click()
    expect(page.locator("[data-error=trials]")).to_contain_text("trials:")
    assert page.url.endswith("#/campaigns")
    form.locator("input[name=trials]").fill("10")
    screenshot(form, "campaign-form")
    form.locator("button[type=submit]").click()
    page.wait_for_url("**/#/campaigns/*", timeout=15_000)
    cid = page.url.rsplit("/", 1)[1]
    page.wait_for_selector(f"#view[data-ready='#/campaigns/{cid}']", timeout=30_000)
    config = api.get(f"/api/campaigns/{cid}").json()["config"]
    assert config["factors"] == {"algorithm": ["sgp", "g1"]}  # in the schema's order
    assert (config["trials"], config["normality"]) == (10, "ks_raw")
    assert config["set"] == {"population": 10, "generations": 2, "evaluations": 1,
                             "validation_instances": 3}
    ((compared),) = config["compare"]
    assert (compared["factor"], compared["metrics"]) == ("algorithm",
                                                         ["success_rate", "tree_size"])
    expect(page.locator("#view > .route")).to_have_attribute("data-status", "finished",
                                                             timeout=120_000)
    expect(page.locator("[data-stat=done]")).to_have_text("20 / 20")
    # the report: a boxplot per metric and its pairwise p-value table
    frame = page.frame_locator("#campaign-report")
    expect(frame.locator("figure svg")).to_have_count(2, timeout=60_000)
    pair = frame.locator("tr", has_text="sgp vs g1")
    expect(pair).to_have_count(2)
    # the tests table: Wilcoxon signed-rank, the API's p-values, each in [0, 1]
    stats = api.get(f"/api/campaigns/{cid}/stats").json()
    expect(page.locator("#campaign-tests tbody tr[data-test]")).to_have_count(2,
                                                                              timeout=30_000)
    shown = page.locator("#campaign-tests tbody tr[data-test]")
    for i, analysis in enumerate(stats):
        (pairwise,) = analysis["pairwise"]
        assert pairwise["test"] == "wilcoxon" and analysis["n"] == 10
        assert pairwise["note"] == ""  # a real test: some paired differences are not zero
        row = shown.nth(i)
        assert row.get_attribute("data-metric") == analysis["metric"]
        expect(row.locator("td").nth(3)).to_have_text("Wilcoxon signed-rank")
        p = float(row.locator("td[data-p]").get_attribute("data-p") or "nan")
        assert 0 <= p <= 1 and p == pairwise["p"]
        # written as the report writes it, and the report's pairwise table has it
        expect(row.locator("td[data-p]")).to_have_text(f"{p:.2e}")
        expect(pair.nth(i)).to_contain_text(f"{p:.2e}")
    screenshot(page.locator("section.card", has=page.locator("#campaign-tests")),
               "campaign-tests")


def test_workbench_views_fit_a_narrow_window(stack: Stack, narrow: Watched,
                                             two_finished: list[dict[str, Any]]) -> None:
    for route in (f"#/compare/{','.join(r['run_id'] for r in two_finished)}", "#/campaigns",
                  "#/runs"):
        page = narrow.goto(stack, route)
        width = page.evaluate("document.documentElement.scrollWidth")
        assert width <= NARROW["width"], f"{route} is {width} px wide"
