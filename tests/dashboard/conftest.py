"""Real Chromium (Debian's, driven by Playwright) against a real `plumeforge up` stack.

The stack serves the dashboard and the API with a token set (so every button that
changes something goes through the token path), on SQLite, with Zenoh and one
local worker. Every page is watched: a console error, a failed request or an
uncaught exception fails the test that caused it.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import Browser, Page, Playwright, sync_playwright

from tests.api.stack import Stack, experiment, running_stack, wait_run
from tests.browser import CHROMIUM_ARGS, chromium_path

TOKEN = "dashboard-test-token"
# git-ignored: a test run leaves the tracked docs/screenshots/ alone; `make screenshots`
# runs these tests and copies the pictures from here into docs/screenshots/
SCREENSHOTS = Path(__file__).resolve().parents[2] / "build" / "screenshots"
WIDE = {"width": 1280, "height": 800}
NARROW = {"width": 390, "height": 844}



@pytest.fixture(scope="session")
def playwright() -> Iterator[Playwright]:
    with sync_playwright() as p:
        yield p


@pytest.fixture(scope="session")
def browser(playwright: Playwright) -> Iterator[Browser]:
    b = playwright.chromium.launch(executable_path=chromium_path(), headless=True,
                                   args=CHROMIUM_ARGS)
    yield b
    b.close()


@pytest.fixture(scope="session")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    with running_stack(tmp_path_factory.mktemp("dashboard"),
                       env={"PLUMEFORGE_API_TOKEN": TOKEN}) as s:
        yield s


@pytest.fixture
def api(stack: Stack) -> Iterator[httpx.Client]:
    with stack.client(TOKEN) as c:
        yield c


@pytest.fixture(scope="session")
def finished_run(stack: Stack) -> dict[str, Any]:
    """A small run (population 30, 4 generations), finished and validated on 3 instances."""
    with stack.client(TOKEN) as c:
        r = c.post("/api/runs", json=experiment(name="finished_small", generations=4))
        assert r.status_code == 201, r.text
        run = wait_run(c, r.json()["run_id"])
    assert run["status"] == "finished", run
    return run


@dataclass
class Watched:
    """A page and every problem it reported."""

    page: Page
    problems: list[str] = field(default_factory=list)

    def goto(self, stack: Stack, route: str) -> Page:
        """Open `route` (a hash route) and wait until its view says it is ready: the page
        marks a rendered view with its own route, so a route differing from the last one by
        its hash alone never passes on the previous view's mark."""
        self.page.goto(f"{stack.url}/{route}")
        self.page.wait_for_selector(f"#view[data-ready='{route}']", timeout=60_000)
        return self.page

    def set_token(self) -> None:
        self.page.fill("#token", TOKEN)
        self.page.dispatch_event("#token", "change")


def _watch(browser: Browser, viewport: dict[str, int]) -> Iterator[Watched]:
    context = browser.new_context(viewport=viewport)  # type: ignore[arg-type]
    page = context.new_page()
    w = Watched(page)
    page.on("console", lambda m: w.problems.append(f"console {m.type}: {m.text}")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: w.problems.append(f"page error: {e}"))
    # an aborted request (the page closing under a fetch or the event stream) is no fault
    page.on("requestfailed", lambda r: w.problems.append(
        f"request failed: {r.url} {r.failure}") if r.failure != "net::ERR_ABORTED" else None)
    yield w
    context.close()
    assert w.problems == [], "\n".join(w.problems)


@pytest.fixture
def watched(browser: Browser) -> Iterator[Watched]:
    yield from _watch(browser, WIDE)


@pytest.fixture
def narrow(browser: Browser) -> Iterator[Watched]:
    yield from _watch(browser, NARROW)


def screenshot(target: Any, name: str) -> Path:
    """Keep a picture of a view in build/screenshots/ (`make screenshots` copies them to
    docs/screenshots/, which the README shows)."""
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{name}.png"
    target.screenshot(path=str(path))
    return path
