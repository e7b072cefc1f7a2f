"""The dashboard's ES modules: every module app.js imports (directly or not) is served as
JavaScript, nested folders included; no module decides by the method's name (what differs
between methods comes from the run's `method` view); and an EI run's pages and a GP run's
pages show what their views say (parameters without code tabs; a tree with both tabs)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import expect

from tests.api.stack import Stack, wait_run
from tests.dashboard.conftest import TOKEN, Watched

DASHBOARD_DIR = Path(__file__).resolve().parents[2] / "services" / "api" / "dashboard"
IMPORT = re.compile(r"""^\s*import\s[^;]*?from\s+["'](\.{1,2}/[^"']+)["']""", re.M | re.S)


def module_graph(root: Path) -> set[str]:
    """The dashboard-relative paths of app.js and every module it imports, transitively."""
    seen: set[str] = set()
    todo = ["app.js"]
    while todo:
        rel = todo.pop()
        if rel in seen:
            continue
        seen.add(rel)
        text = (root / rel).read_text(encoding="utf-8")
        for spec in IMPORT.findall(text):
            target = (root / rel).parent / spec
            todo.append(target.resolve().relative_to(root.resolve()).as_posix())
    return seen


def test_every_module_is_imported_and_served_as_javascript(stack: Stack) -> None:
    on_disk = {p.relative_to(DASHBOARD_DIR).as_posix() for p in DASHBOARD_DIR.rglob("*.js")}
    graph = module_graph(DASHBOARD_DIR)
    assert graph == on_disk, f"not imported: {on_disk - graph}; missing: {graph - on_disk}"
    assert any("/" in m for m in graph)  # the views live in a subfolder: it is served too
    with httpx.Client(base_url=stack.url, timeout=30) as c:
        for module in sorted(graph):
            r = c.get(f"/{module}")
            assert r.status_code == 200, module
            assert "javascript" in r.headers["content-type"], (module, r.headers)
            assert r.text == (DASHBOARD_DIR / module).read_text(encoding="utf-8"), module


def test_no_module_decides_by_the_method_name() -> None:
    files = sorted(DASHBOARD_DIR.rglob("*.js")) + sorted(DASHBOARD_DIR.rglob("*.html"))
    assert len(files) > 5
    for path in files:
        text = path.read_text(encoding="utf-8")
        for banned in ("method ===", ".method !==", ".method.toUpperCase"):
            assert banned not in text, f"{path.relative_to(DASHBOARD_DIR)} has {banned!r}"


@pytest.fixture(scope="module")
def ei_run(stack: Stack) -> dict[str, Any]:
    """A tiny finished EI run (population 10, 1 generation, 2 validation instances)."""
    with stack.client(TOKEN) as c:
        exp = c.get("/api/experiments/ei_short").json()
        exp.update(method="ei", population=10, generations=1, evaluations=1,
                   validation_instances=2)
        r = c.post("/api/runs", json=exp, params={"name": "ei_page"})
        assert r.status_code == 201, r.text
        run = wait_run(c, r.json()["run_id"], timeout=300)
    assert run["status"] == "finished", run
    return run


def test_ei_run_pages_follow_the_method_view(stack: Stack, watched: Watched,
                                             api: httpx.Client,
                                             ei_run: dict[str, Any]) -> None:
    run_id = ei_run["run_id"]
    method = ei_run["method"]
    assert (method["name"], method["individual"], method["code_views"]) == (
        "ei", "parameters", ["plain"])
    page = watched.goto(stack, f"#/runs/{run_id}")
    best = api.get(f"/api/runs/{run_id}/best").json()
    expect(page.locator("#best-title")).to_have_text(
        f"Best parameters (final, generation {best['generation']})")
    expect(page.locator("[data-mode]")).to_have_count(0)  # no simplified / plain tabs
    expect(page.locator("#best-code")).to_have_text(best["code"])
    exp = ei_run["experiment"]
    expect(page.locator("#view p.muted").first).to_contain_text(
        f"{method['title']} · {exp['environment']} / {exp['start']} · ")
    page = watched.goto(stack, f"#/runs/{run_id}/editor")
    expect(page.locator("#view p.muted").first).to_have_text(
        f"{method['edit_hint']}, then validate the evolved and the edited controller on the "
        f"same instances 0..N−1 of {exp['environment']} / {exp['start']}.")
    expect(page.locator("#edited")).to_have_value(best["code"])
    expect(page.locator("#edited")).to_have_attribute("style", "min-height:5rem")


def test_tree_run_pages_follow_the_method_view(stack: Stack, watched: Watched,
                                               api: httpx.Client,
                                               finished_run: dict[str, Any]) -> None:
    run_id = finished_run["run_id"]
    method = finished_run["method"]
    assert (method["title"], method["individual"], method["code_views"]) == (
        "GP g1", "controller", ["simplified", "plain"])
    page = watched.goto(stack, f"#/runs/{run_id}")
    best = api.get(f"/api/runs/{run_id}/best").json()
    expect(page.locator("#best-title")).to_have_text(
        f"Best controller (final, generation {best['generation']})")
    expect(page.locator("[data-mode]")).to_have_text(["simplified", "plain"])
    expect(page.locator("[data-mode=simplified]")).to_have_attribute("aria-pressed", "true")
    expect(page.locator("#view p.muted").first).to_contain_text("GP g1 · stable / corner · ")
    page = watched.goto(stack, f"#/runs/{run_id}/editor")
    expect(page.locator("#view p.muted").first).to_contain_text(
        "Change any parameter (or the tree itself) in the thesis's notation, then validate "
        "the evolved and the edited controller")
    expect(page.locator("#edited")).to_have_value(best["code_simplified"])
    assert page.get_attribute("#edited", "style") is None  # the stylesheet's full height
