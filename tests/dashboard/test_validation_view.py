"""The run view's validation section and the editor's refusals, in real Chromium.

The section shows each validation's success rate with its Wilson 95% interval, the random
walk on the same instances, one row per instance (CSV download), and names the best's
generation as the "Best controller" card does. A text the API refuses starts no validation,
and the refusal's flash goes when the route changes.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import httpx
from playwright.sync_api import expect

from common.config import ExperimentConfig
from common.controllers import compile_controller, load_named_controller, validate
from common.evolution import method_of
from tests.api.stack import Stack
from tests.dashboard.conftest import Watched, screenshot

REFUSED = ("console error: Failed to load resource: the server responded with a status of "
           "422 (Unprocessable Entity)")


def _percent(x: float) -> str:
    return str(math.floor(100 * x + 0.5))  # as JavaScript's toFixed(0) rounds here


def _shown(v: dict[str, Any]) -> str:
    return (f"{_percent(v['success_rate'])} % (95 % CI {_percent(v['success_ci_low'])}–"
            f"{_percent(v['success_ci_high'])} %)")


def test_run_view_shows_intervals_the_random_walk_and_each_instance(
        stack: Stack, watched: Watched, api: httpx.Client,
        finished_run: dict[str, Any]) -> None:
    run_id = finished_run["run_id"]
    [stored] = api.get(f"/api/runs/{run_id}/validations").json()["stored"]
    best = api.get(f"/api/runs/{run_id}/best").json()
    page = watched.goto(stack, f"#/runs/{run_id}")
    # the card and the validation row name the same generation: where the best was found
    expect(page.locator("#best-title")).to_have_text(
        f"Best controller (final, generation {best['generation']})")
    row = page.locator(f"#validations tr[data-validation=final-{stored['generation']}]")
    expect(row.locator("td").first).to_have_text(f"final best (generation {best['generation']})")
    expect(row.locator("[data-col=success]")).to_have_text(_shown(stored))
    expect(row.locator("[data-col=successes]")).to_have_text(str(stored["successes"]))
    # the random walk on the same instances, as the library validates it
    n = stored["instances"]
    scenario = method_of(ExperimentConfig.model_validate(finished_run["experiment"])).scenario
    walk = validate(compile_controller(*load_named_controller("random_walk")), scenario,
                    n).summary()
    base = page.locator(f"#validations tr[data-validation=baseline-{n}]")
    expect(base.locator("td").first).to_have_text("random walk (baseline)")
    expect(base.locator("[data-col=success]")).to_have_text(_shown(walk))
    expect(base.locator("[data-col=successes]")).to_have_text(str(walk["successes"]))
    expect(page.locator("#validations p.note")).to_contain_text("Diversity (m): how differently")
    # one row per instance, under <details>, and the same rows as CSV
    details = page.locator(f"#validations details[data-validation=final-{stored['generation']}]")
    details.locator("summary").click()
    expect(details.locator("tbody tr")).to_have_count(n)
    expect(details.locator("td[data-col=success]", has_text="yes")).to_have_count(
        stored["successes"])
    with page.expect_download() as d:
        details.locator("[data-export=csv]").click()
    rows = list(csv.DictReader(io.StringIO(Path(d.value.path()).read_text(encoding="utf-8"))))
    assert [int(r["instance"]) for r in rows] == list(range(n))
    assert sum(float(r["success"]) for r in rows) == stored["success_rate"] * n
    assert [float(r["time_s"]) for r in rows] == [e["time_s"] for e in stored["episodes"]]
    screenshot(page.locator("#validations").locator(".."), "validation")


def test_a_refused_text_starts_nothing_and_its_flash_goes_with_the_page(
        stack: Stack, watched: Watched, api: httpx.Client,
        finished_run: dict[str, Any]) -> None:
    run_id = finished_run["run_id"]
    page = watched.goto(stack, f"#/runs/{run_id}/editor")
    watched.set_token()
    best = api.get(f"/api/runs/{run_id}/best").json()
    # the tree is edited in its simplified form, and the evolved card shows that form too
    expect(page.locator("#edited")).to_have_value(best["code_simplified"])
    expect(page.locator("#evolved")).to_have_text(best["code_simplified"])
    before = len(api.get(f"/api/runs/{run_id}/validations").json()["requested"])
    page.fill("#edited", "1 flyToTheMoon()")
    page.click("#validate")
    expect(page.locator("#flash")).to_be_visible()
    expect(page.locator("#flash")).to_contain_text("validation refused")
    expect(page.locator("#validate")).to_be_enabled()  # the click's handler is done
    assert len(api.get(f"/api/runs/{run_id}/validations").json()["requested"]) == before
    assert watched.problems.count(REFUSED) == 1, watched.problems  # the one 422 asked for
    watched.problems.remove(REFUSED)
    page.click(f"a[href='#/runs/{run_id}']")
    page.wait_for_selector(f"#view[data-ready='#/runs/{run_id}']")
    expect(page.locator("#flash")).to_be_hidden()
