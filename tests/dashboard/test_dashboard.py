"""The dashboard in real Chromium against a real stack: every view, live updates, the
trajectory replay, the controller editor, workers joining and leaving, narrow windows.

Each test's page fails the test on any console error, uncaught exception or failed
request (see conftest). Screenshots of each view go to build/screenshots/ (git-ignored;
`make screenshots` copies them into docs/screenshots/). No test asserts how fast
anything is: how long a committed generation takes to reach the screen is printed
by bench/dashboard_latency.py.
"""

from __future__ import annotations

import csv
import io
import re
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import expect

from tests.api.stack import Stack, experiment, finish_validation, wait_run
from tests.dashboard.conftest import NARROW, Watched, screenshot
from tests.services.procs import spawn, stop

LONG = 5000  # generations of the runs the tests watch live


def wait_for(check: Any, timeout: float = 60, what: str = "condition") -> Any:
    end = time.time() + timeout
    while time.time() < end:
        value = check()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture
def long_run(api: httpx.Client) -> Iterator[dict[str, Any]]:
    """A run long enough to watch, cancelled at the end: LONG generations, several
    minutes even with the evaluation cache answering most of a converged population."""
    r = api.post("/api/runs", json=experiment(name="live", population=30, generations=LONG,
                                              evaluations=1, seed=21))
    assert r.status_code == 201, r.text
    run = r.json()
    yield run
    if api.get(f"/api/runs/{run['run_id']}").json()["status"] not in ("finished", "cancelled"):
        api.post(f"/api/runs/{run['run_id']}/cancel")
    wait_run(api, run["run_id"], until=("finished", "cancelled", "failed"))


def test_runs_view_starts_a_run_from_a_template(stack: Stack, watched: Watched,
                                                api: httpx.Client) -> None:
    page = watched.goto(stack, "#/runs")
    watched.set_token()
    # choosing a template fills in its own population, generations and seed
    ei = api.get("/api/experiments/ei_short").json()
    page.select_option("#template", "ei_short")
    expect(page.locator("input[name=population]")).to_have_value(str(ei["population"]))
    expect(page.locator("input[name=generations]")).to_have_value(str(ei["generations"]))
    page.select_option("#template", "quick")
    expect(page.locator(".template-desc")).to_contain_text("GSynGP G1")
    expect(page.locator("input[name=population]")).to_have_value("200")
    page.fill("input[name=name]", "from_template")
    page.fill("input[name=population]", "24")
    page.fill("input[name=generations]", "2")
    page.fill("input[name=seed]", "17")
    page.click("form.start button[type=submit]")
    row = page.locator("tr[data-run]", has_text="from_template")
    row.wait_for(timeout=15_000)
    run_id = row.get_attribute("data-run")
    run = api.get(f"/api/runs/{run_id}").json()
    template = api.get("/api/experiments/quick").json()
    assert run["name"] == "from_template"
    assert (run["experiment"]["population"], run["experiment"]["generations"],
            run["experiment"]["seed"]) == (24, 2, 17)
    assert run["experiment"]["algorithm"] == template["algorithm"] == "g1"
    assert run["experiment"]["evaluations"] == template["evaluations"]
    # the row follows the run live: its generation count reaches 2 / 2 without a reload
    expect(row.locator("[data-col=generation]")).to_have_text("2 / 2", timeout=180_000)
    final = wait_run(api, str(run_id))
    expect(row.locator("[data-col=best]")).to_have_text(f"{final['best_fitness']:.4f}",
                                                        timeout=10_000)
    screenshot(page, "runs")


def test_run_view_is_live_and_its_buttons_control_the_run(
        stack: Stack, watched: Watched, api: httpx.Client, long_run: dict[str, Any]) -> None:
    run_id = long_run["run_id"]
    wait_for(lambda: api.get(f"/api/runs/{run_id}").json()["generations_done"] >= 1, 180,
             "the first generation")
    page = watched.goto(stack, f"#/runs/{run_id}")
    page.evaluate("window.sameDocument = true")

    def view_then_api() -> tuple[int, list[int], int]:
        """What the view draws (its generation count, and the generations that came by
        events), then what the API reports, read in that order: the view is never ahead."""
        drawn, live = page.evaluate(
            "[Number(document.querySelector('#view > .route').dataset.generations), "
            "Object.keys(window.plumeforgeShown).map(Number)]")
        reported = int(api.get(f"/api/runs/{run_id}").json()["generations_done"])
        assert drawn <= reported and all(g < reported for g in live), (
            f"the view draws {drawn} generations (from events: {live}) but the API "
            f"reports {reported}")
        return int(drawn), [int(g) for g in live], reported

    loaded, _, _ = view_then_api()
    assert loaded >= 1
    # what the page's first fetch drew; after it come events, and gap fetches for the events
    # that went by while it loaded
    fetched = int(page.get_attribute("#view > .route", "data-fetched") or -1)
    assert 1 <= fetched <= loaded
    # three generations committed after the page loaded: each is drawn once the API
    # reports it, never before (the bounds only keep a broken page from hanging the test)
    for count in range(loaded + 1, loaded + 4):
        wait_for(lambda n=count: view_then_api()[2] >= n, 120,
                 f"the API to report generation {count - 1}")
        wait_for(lambda n=count: view_then_api()[0] >= n, 60,
                 f"the run view to draw generation {count - 1}, which the API reports")

    def three_from_events() -> list[int] | None:
        live = view_then_api()[1]
        return live if len(live) >= 3 else None

    # they came by the event stream, and only those committed after the load did
    live = wait_for(three_from_events, 120, "three generations drawn from events")
    assert min(live) >= fetched, (live, fetched)
    assert page.evaluate("window.sameDocument") is True  # no reload happened
    # pause from the view: the run stops after its generation, the view says so
    watched.set_token()
    page.click("[data-action=pause]")
    expect(page.locator("h1 .status")).to_have_text("paused", timeout=60_000)
    run = api.get(f"/api/runs/{run_id}").json()
    assert run["status"] == "paused"
    expect(page.locator("[data-stat=generation]")).to_have_text(
        f"{run['generations_done']} / {LONG}", timeout=10_000)
    expect(page.locator("[data-stat=best]")).to_have_text(f"{run['best_fitness']:.4f}")
    assert int(page.get_attribute("#view > .route", "data-generations") or 0) == run[
        "generations_done"]
    best = api.get(f"/api/runs/{run_id}/best").json()
    expect(page.locator("#best-code")).to_have_text(best["code_simplified"])
    page.click("[data-mode=plain]")
    expect(page.locator("#best-code")).to_have_text(best["code"])
    screenshot(page, "run")
    page.click("[data-action=resume]")
    expect(page.locator("h1 .status")).to_have_text("running", timeout=30_000)
    done = run["generations_done"]
    wait_for(lambda: api.get(f"/api/runs/{run_id}").json()["generations_done"] > done, 120,
             "a generation after resume")
    page.click("[data-action=cancel]")
    expect(page.locator("h1 .status")).to_have_text("cancelled", timeout=60_000)
    assert api.get(f"/api/runs/{run_id}").json()["status"] == "cancelled"


def _robot_pixel(page: Any, px: float, py: float) -> list[int]:
    rgba: list[int] = page.evaluate(
        """([x, y]) => { const c = document.querySelector('#replay');
             const d = window.devicePixelRatio || 1;
             return Array.from(c.getContext('2d').getImageData(Math.round(x * d),
                                                               Math.round(y * d), 1, 1).data); }""",
        [px, py])
    return rgba


def test_replay_draws_the_stored_trajectory(stack: Stack, watched: Watched,
                                            api: httpx.Client,
                                            finished_run: dict[str, Any]) -> None:
    run_id = finished_run["run_id"]
    page = watched.goto(stack, f"#/runs/{run_id}")
    page.wait_for_selector("#replay")
    options = page.eval_on_selector_all("#trajectory option", "os => os.map(o => o.value)")
    stored = api.get(f"/api/runs/{run_id}/trajectories").json()
    assert sorted(options) == sorted(f"{t['kind']}/{t['generation']}/{t['index']}"
                                     for t in stored)
    assert any(o.startswith("validation/") for o in options)
    for key in [page.input_value("#trajectory"),
                next(o for o in options if o.startswith("validation/"))]:
        page.select_option("#trajectory", key)
        page.wait_for_function(f"window.plumeforgeReplay && window.plumeforgeReplay.key "
                               f"=== '{key}'", timeout=30_000)
        traj = api.get(f"/api/runs/{run_id}/trajectories/{key}").json()
        points = traj["points"]
        fil = api.get(f"/api/environments/{finished_run['experiment']['environment']}"
                      "/filaments", params={"seed": traj["meta"]["instance_seed"]}).json()
        meta = traj["meta"]
        steps = meta["steps"] if "steps" in meta else round(meta["time_s"] / fil["dt_s"])
        last = int(page.get_attribute("#scrub", "max") or -1)
        assert last == min(steps, len(points) - 1)
        seen = []
        for k in sorted({0, 1, last // 3, last // 2, last}):
            page.fill("#scrub", str(k))
            assert page.get_attribute("#replay", "data-frame") == str(k)
            drawn = page.evaluate("window.plumeforgeReplay.drawn")
            assert len(drawn) == len(points[k])
            for r, d in enumerate(drawn):
                assert d["x_m"] == pytest.approx(points[k][r][0], abs=1e-6)
                assert d["y_m"] == pytest.approx(points[k][r][1], abs=1e-6)
                colour = [int(d["colour"][i:i + 2], 16) for i in (1, 3, 5)]
                assert _robot_pixel(page, d["px"], d["py"])[:3] == pytest.approx(colour, abs=12)
                seen.append((d["x_m"], d["y_m"], d["px"], d["py"]))
            assert page.evaluate("window.plumeforgeReplay.drawnFilaments") == (
                fil["offsets"][k + 1] - fil["offsets"][k])
            expect(page.locator("#replay-time")).to_contain_text(f"t = {k * fil['dt_s']:.1f} s")
        # one scale for x and y, y pointing up: pixels are a similarity of metres
        (x0, y0, px0, py0), (x1, y1, px1, py1) = min(seen), max(seen)
        if abs(x1 - x0) > 0.5 and abs(y1 - y0) > 0.5:
            assert (px1 - px0) / (x1 - x0) == pytest.approx(-(py1 - py0) / (y1 - y0), rel=1e-3)
    page.fill("#scrub", "0")
    page.click("#play")
    page.wait_for_function("Number(document.querySelector('#replay').dataset.frame) > 10",
                           timeout=10_000)
    page.click("#play")  # pause
    frame = page.get_attribute("#replay", "data-frame")
    time.sleep(0.3)
    assert page.get_attribute("#replay", "data-frame") == frame
    page.fill("#scrub", str(last // 2))
    screenshot(page.locator("#replay-box"), "replay")


def test_editor_validates_the_edited_controller_side_by_side(
        stack: Stack, watched: Watched, api: httpx.Client,
        finished_run: dict[str, Any]) -> None:
    run_id = finished_run["run_id"]
    page = watched.goto(stack, f"#/runs/{run_id}/editor")
    watched.set_token()
    original = page.input_value("#edited")
    best = api.get(f"/api/runs/{run_id}/best").json()
    assert original == best["code_simplified"]  # edited without the introns
    # the chapter-6 move: change one parameter value (or, if the tree has none, the tree)
    edited, n = re.subn(r"= (-?\d+(\.\d+)?)", "= 0.75", original, count=1)
    if not n:
        edited = "moveUpwind(d = 0.75)"
    page.fill("#edited", edited)
    page.fill("#instances", "3")
    page.click("#validate")
    shown = {}
    for side in ("original", "edited"):
        cell = page.locator(f"#result-{side} [data-success]")
        cell.wait_for(timeout=180_000)
        shown[side] = float(cell.get_attribute("data-success") or "nan")
        assert re.fullmatch(r"\d+ % \(95 % CI \d+–\d+ %\)", cell.inner_text())
    expect(page.locator("#verdict")).to_contain_text("percentage points (McNemar exact p = ")
    # what the page shows is what the API computed, and the same as a fresh validation
    requested = api.get(f"/api/runs/{run_id}/validations").json()["requested"]
    by_source = {j["source"]: j for j in requested if j["instances"] == 3}
    assert by_source["controller"]["result"]["success_rate"] == shown["edited"]
    assert by_source[f"best of generation {best['generation']}"]["result"][
        "success_rate"] == shown["original"]
    # the verdict's p-value is the API's exact McNemar test of these two, paired
    ids = {by_source["controller"]["validation_id"],
           by_source[f"best of generation {best['generation']}"]["validation_id"]}
    [pair] = [c for c in api.get(f"/api/runs/{run_id}/validations").json()["comparisons"]
              if {c["a"], c["b"]} == ids]
    assert float(page.get_attribute("#verdict", "data-p") or "nan") == pair["mcnemar_p"]
    again = api.post(f"/api/runs/{run_id}/validations", json={"instances": 3,
                                                              "controller": edited})
    assert again.status_code == 202, again.text
    assert finish_validation(api, run_id, again.json())["result"]["success_rate"] == shown["edited"]
    screenshot(page, "editor")


def test_workers_view_shows_joins_and_leaves_live(stack: Stack, watched: Watched,
                                                  api: httpx.Client, tmp_path: Path) -> None:
    page = watched.goto(stack, "#/workers")
    before = {w["worker_id"] for w in api.get("/api/workers?live=true").json()["workers"]}
    expect(page.locator("tr[data-live=true]")).to_have_count(len(before))
    proc = spawn("worker", "--connect", stack.zenoh, "--processes", "1",
                 log=tmp_path / "worker")
    try:
        new = wait_for(lambda: {w["worker_id"] for w in
                                api.get("/api/workers?live=true").json()["workers"]} - before,
                       90, "the second worker to join")
        (worker_id,) = new
        row = page.locator(f"tr[data-worker='{worker_id}']")
        expect(row).to_have_attribute("data-live", "true", timeout=5_000)
        expect(page.locator("li[data-kind=worker_joined]", has_text=worker_id)).to_have_count(1)
        expect(page.locator("[data-stat=live]")).to_have_text(str(len(before) + 1))
        # work for both: the new worker's evaluations show in its row as they happen
        r = api.post("/api/runs", json=experiment(name="for_workers", population=60,
                                                  generations=LONG, seed=8))
        assert r.status_code == 201, r.text

        def evaluations() -> int:
            return int(next(w for w in api.get("/api/workers?live=true").json()["workers"]
                            if w["worker_id"] == worker_id)["evaluations"])

        wait_for(lambda: evaluations() > 0, 120, "the new worker's first evaluations")
        page.wait_for_function(f"Number(document.querySelector(\"tr[data-worker='{worker_id}'] "
                               "td:nth-child(4)\").textContent) > 0", timeout=5_000)
        time.sleep(4.5)  # two more throughput samples on the chart
        screenshot(page, "workers")
        api.post(f"/api/runs/{r.json()['run_id']}/cancel")
        wait_run(api, r.json()["run_id"])
    finally:
        stop(proc)
    expect(page.locator("li[data-kind=worker_left]", has_text=worker_id)).to_have_count(
        1, timeout=30_000)
    expect(row).to_have_attribute("data-live", "false", timeout=5_000)
    expect(page.locator("[data-stat=live]")).to_have_text(str(len(before)))
    # the table as shown, downloaded: a row per worker, its trust and left columns
    with page.expect_download() as got:
        page.locator(".scroll:has(#workers) + .downloads [data-export=csv]").click()
    rows = list(csv.DictReader(io.StringIO(Path(got.value.path()).read_text())))
    shown = {w["worker_id"]: w for w in api.get("/api/workers").json()["workers"]}
    assert {r["Worker"] for r in rows} == set(shown)
    assert {r["Trust"] for r in rows} == {"trusted"}
    assert [r["Left"] == "live" for r in rows if r["Worker"] == worker_id] == [False]


def test_every_view_fits_a_narrow_window(stack: Stack, narrow: Watched,
                                         finished_run: dict[str, Any]) -> None:
    run_id = finished_run["run_id"]
    for route in ("#/runs", f"#/runs/{run_id}", f"#/runs/{run_id}/editor", "#/workers",
                  "#/campaigns"):
        page = narrow.goto(stack, route)
        width = page.evaluate("document.documentElement.scrollWidth")
        assert width <= NARROW["width"], f"{route} is {width} px wide"
        if route == f"#/runs/{run_id}":
            page.wait_for_selector("#replay")
            screenshot(page, "run-narrow")


def test_campaign_view_follows_a_campaign_to_its_report_and_csv(
        stack: Stack, watched: Watched, api: httpx.Client) -> None:
    config = {"name": "dash_campaign", "description": "two algorithms, three paired trials",
              "base": experiment(name="dash", population=20, generations=2),
              "factors": {"algorithm": ["g1", "sgp"]}, "trials": 3,
              "compare": [{"factor": "algorithm", "metrics": ["success_rate", "best_fitness"]}]}
    r = api.post("/api/campaigns", json=config)
    assert r.status_code == 201, r.text
    cid = r.json()["campaign_id"]
    page = watched.goto(stack, "#/campaigns")
    expect(page.locator(f"tr[data-campaign='{cid}']")).to_have_count(1)
    page.click(f"tr[data-campaign='{cid}'] a")
    page.wait_for_selector(f"#view[data-ready='#/campaigns/{cid}']", timeout=30_000)
    expect(page.locator("#campaign-description")).to_have_text(config["description"])
    # followed live to its end: every trial listed, the progress full, cancel gone
    expect(page.locator("#view > .route")).to_have_attribute("data-status", "finished",
                                                             timeout=240_000)
    expect(page.locator("#trials tbody tr")).to_have_count(6)
    expect(page.locator("[data-stat=done]")).to_have_text("6 / 6")
    assert page.locator("#campaign-progress").get_attribute("value") == "6"
    expect(page.locator("#cancel-campaign")).to_be_hidden()
    # the report of all six trials: a boxplot figure per compared metric, the p-values
    assert page.locator("#campaign-report").get_attribute("src").endswith("?trials=6")
    frame = page.frame_locator("#campaign-report")
    n_of_first_group = frame.locator("table").first.locator("tr").nth(1).locator("td").last
    expect(n_of_first_group).to_have_text("3", timeout=60_000)  # 3 paired trials, not fewer
    expect(frame.locator("svg")).to_have_count(2)
    expect(frame.locator("tr", has_text="g1 vs sgp")).to_have_count(2)  # a table per metric
    # the CSV link downloads the trials, one row each
    with page.expect_download() as download:
        page.click("#results-csv")
    lines = Path(download.value.path()).read_text().splitlines()
    assert len(lines) == 7 and "success_rate" in lines[0].split(",")
    screenshot(page, "campaign")
