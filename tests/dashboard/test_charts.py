"""The charts' own tools in real Chromium: every LineChart puts a toolbar before its canvas
(no view changes needed); its hover box gives the API's generation values; a drag zooms x
(y fits what is shown), a double-click restores it, and the zoom outlives new data; the
log y axis; the PNG, SVG, CSV and JSON downloads hold the chart and its data; and the
tables' CSV / JSON downloads quote per RFC 4180. Any console error fails (see conftest)."""

from __future__ import annotations

import csv
import io
import json
import re
import struct
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import Page, expect

from tests.api.stack import Stack
from tests.dashboard.conftest import Watched, screenshot

FITNESS = "#chart-fitness"
SERIES = {"best": "best_fitness", "mean": "mean_fitness", "median": "median_fitness"}
SVG = "{http://www.w3.org/2000/svg}"


def _floats(page: Page, sel: str, attr: str) -> list[float]:
    return [float(v) for v in (page.get_attribute(sel, attr) or "").split(",")]


def _at(page: Page, sel: str, x: float, frac: float = 0.5) -> tuple[float, float]:
    """The page point over data x (at `frac` of the plot's height) on chart `sel`."""
    box = page.locator(sel).bounding_box()
    assert box is not None
    left, top, pw, ph = _floats(page, sel, "data-plot")
    lo, hi = _floats(page, sel, "data-xrange")
    return box["x"] + left + (x - lo) / (hi - lo) * pw, box["y"] + top + frac * ph


def _drag(page: Page, selector: str, x0: float, x1: float, steps: int) -> None:
    """Drag across the chart `selector` from data x `x0` to `x1` (a zoom)."""
    page.mouse.move(*_at(page, selector, x0))
    page.mouse.down()
    page.mouse.move(*_at(page, selector, x1), steps=steps)
    page.mouse.up()


def _download(page: Page, button: Any) -> tuple[str, bytes]:
    with page.expect_download() as d:
        button.click()
    return d.value.suggested_filename, Path(d.value.path()).read_bytes()


def _svg_points(d: str) -> list[tuple[float, float]]:
    return [(float(x), float(y)) for x, y in re.findall(r"[ML](-?[\d.]+) (-?[\d.]+)", d)]


def test_run_charts_hover_zoom_log_and_downloads(stack: Stack, watched: Watched,
                                                  api: httpx.Client,
                                                  finished_run: dict[str, Any]) -> None:
    run_id = finished_run["run_id"]
    gens = api.get(f"/api/runs/{run_id}/generations").json()
    assert len(gens) == 4
    page = watched.goto(stack, f"#/runs/{run_id}")
    # each of the run view's four charts got its toolbar, right before its canvas
    expect(page.locator(".chart-box > .chart-tools + canvas.chart")).to_have_count(4)
    tools = page.locator(f".chart-box:has({FITNESS}) .chart-tools")
    expect(tools.locator("[data-export]")).to_have_text(["PNG", "SVG", "CSV", "JSON"])
    assert _floats(page, FITNESS, "data-xrange") == [0, 3]
    assert page.get_attribute(FITNESS, "data-scale") == "linear"
    # y fits the data (5 % to spare each side): the curves fill the plot's height
    values = [g[k] for g in gens for k in SERIES.values()]
    y0, y1 = _floats(page, FITNESS, "data-yrange")
    assert y0 <= min(values) and max(values) <= y1
    assert (max(values) - min(values)) / (y1 - y0) == pytest.approx(1 / 1.1), (values, y0, y1)

    # hover: the box names the nearest generation and each series' value there
    tip = page.locator(f".chart-box:has({FITNESS}) .chart-tip")
    for g in gens:
        near = 0.2 if g["generation"] < 3 else -0.2  # nearer it than any other generation
        page.mouse.move(*_at(page, FITNESS, g["generation"] + near))
        expect(tip).to_have_attribute("data-x", str(g["generation"]))
        expect(tip.locator(".chart-tip-x")).to_have_text(f"generation {g['generation']}")
        for name, key in SERIES.items():
            row = tip.locator(f"[data-series='{name}']")
            assert float(row.get_attribute("data-value") or "nan") == g[key]
            shown = float(row.locator("b").inner_text())
            assert shown == pytest.approx(g[key], rel=1e-4), (name, g)
        if g["generation"] == 1:
            screenshot(page.locator(".card", has=page.locator(FITNESS)), "chart-tools")
    page.mouse.move(5, 5)
    expect(tip).to_be_hidden()

    # drag across generations 0.6 .. 2.4: x zooms to that, y fits generations 1 and 2
    reset = tools.locator("[data-chart=reset]")
    expect(reset).to_be_hidden()
    _drag(page, FITNESS, 0.6, 2.4, steps=5)
    lo, hi = _floats(page, FITNESS, "data-xrange")
    assert lo == pytest.approx(0.6, abs=0.05) and hi == pytest.approx(2.4, abs=0.05)
    shown_values = [g[k] for g in gens[1:3] for k in SERIES.values()]
    z0, z1 = _floats(page, FITNESS, "data-yrange")
    assert z0 <= min(shown_values) and max(shown_values) <= z1
    assert z1 - z0 <= y1 - y0
    expect(reset).to_be_visible()
    page.mouse.move(*_at(page, FITNESS, 1.2))
    expect(tip).to_have_attribute("data-x", "1")
    page.mouse.dblclick(*_at(page, FITNESS, 1.5))
    assert _floats(page, FITNESS, "data-xrange") == [0, 3]
    expect(reset).to_be_hidden()

    # log y: fitness here is above 0, so it is offered; on and off again
    assert min(values) > 0
    log = tools.locator("[data-chart=log]")
    log.click()
    assert page.get_attribute(FITNESS, "data-scale") == "log"
    expect(log).to_have_attribute("aria-pressed", "true")
    l0, l1 = _floats(page, FITNESS, "data-yrange")
    assert 0 < l0 <= min(values) and max(values) <= l1
    log.click()
    assert page.get_attribute(FITNESS, "data-scale") == "linear"

    # downloads: PNG, SVG of the same layout, and the data as CSV and JSON
    page.mouse.move(5, 5)
    name, png = _download(page, tools.locator("[data-export=png]"))
    assert name == "chart-fitness.png"
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    width, height = struct.unpack(">II", png[16:24])  # the IHDR chunk: the canvas's pixels
    assert [width, height] == page.evaluate(
        f"[document.querySelector('{FITNESS}').width, document.querySelector('{FITNESS}').height]")

    name, svg = _download(page, tools.locator("[data-export=svg]"))
    assert name == "chart-fitness.svg"
    root = ET.fromstring(svg)
    assert root.tag == f"{SVG}svg"
    texts = [t.text for t in root.iter(f"{SVG}text")]
    assert "generation" in texts and finished_run["method"]["fitness_label"] in texts
    assert {"best", "mean", "median"} <= set(texts)  # the legend
    paths = {p.get("data-series"): p.get("d") or "" for p in root.iter(f"{SVG}path")
             if p.get("data-series")}
    assert list(paths) == list(SERIES)
    left, top, pw, ph = _floats(page, FITNESS, "data-plot")
    for series, key in SERIES.items():  # each point where the canvas's scales put it
        points = _svg_points(paths[series])
        assert len(points) == len(gens)
        for (x, y), g in zip(points, gens, strict=True):
            assert x == pytest.approx(left + g["generation"] / 3 * pw, abs=0.01)
            assert y == pytest.approx(top + ph - (g[key] - y0) / (y1 - y0) * ph, abs=0.01)

    name, raw = _download(page, tools.locator("[data-export=csv]"))
    assert name == "chart-fitness.csv"
    rows = list(csv.reader(io.StringIO(raw.decode())))
    assert rows[0] == ["generation", *SERIES]
    assert [[float(v) for v in r] for r in rows[1:]] == [
        [g["generation"], *(g[k] for k in SERIES.values())] for g in gens]

    name, raw = _download(page, tools.locator("[data-export=json]"))
    assert name == "chart-fitness.json"
    assert json.loads(raw) == [{"generation": g["generation"],
                                **{s: g[k] for s, k in SERIES.items()}} for g in gens]


def test_chart_log_gaps_zoom_over_new_data_and_table_csv(stack: Stack,
                                                         watched: Watched) -> None:
    page = watched.goto(stack, "#/workers")
    expect(page.locator(".chart-box:has(#chart-workers) .chart-tools")).to_have_count(1)
    # a chart of its own, from the module itself: a zero and a gap in its data
    page.evaluate("""async () => {
      const { LineChart } = await import("/chart.js");
      const c = document.createElement("canvas");
      c.className = "chart"; c.id = "chart-test"; c.style.width = "600px";
      document.getElementById("view").prepend(c); // on screen, for the pointer
      window.testChart = new LineChart(c, { xLabel: "x (s)", yLabel: "y (1/s)",
                                            series: [{ name: "a" }, { name: "b" }] });
      window.testChart.setData([[[0, 0], [1, 10], [2, 100]], [[0, 1], [1, 2], [2, null]]]);
    }""")
    sel = "#chart-test"
    tools = page.locator(f".chart-box:has({sel}) .chart-tools")
    log = tools.locator("[data-chart=log]")
    expect(log).to_be_disabled()  # the 0 at x = 0 has no logarithm
    _drag(page, sel, 0.5, 2, steps=4)
    lo, hi = _floats(page, sel, "data-xrange")
    assert lo == pytest.approx(0.5, abs=0.02) and hi == pytest.approx(2, abs=0.02)
    expect(log).to_be_enabled()  # 10, 100 and 2 are shown: all above 0
    log.click()
    assert page.get_attribute(sel, "data-scale") == "log"
    assert _floats(page, sel, "data-yrange") == [2, 100]  # the 1-2-5 ticks around 2 .. 100
    # new data (as a live run brings) keeps the zoom and the log axis
    page.evaluate("window.testChart.setData([[[0, 0], [1, 10], [2, 100], [3, 1000]],"
                  " [[0, 1], [1, 2], [2, null], [3, 3]]])")
    assert _floats(page, sel, "data-xrange") == [lo, hi]
    assert page.get_attribute(sel, "data-scale") == "log"
    tools.locator("[data-chart=reset]").click()
    assert _floats(page, sel, "data-xrange") == [0, 3]
    assert _floats(page, sel, "data-yrange") == [1, 1000]  # decades; the 0 is left out
    svg = ET.fromstring(page.evaluate("window.testChart.svg()"))
    paths = {p.get("data-series"): p.get("d") or "" for p in svg.iter(f"{SVG}path")
             if p.get("data-series")}
    assert paths["a"].count("M") == 1 and len(_svg_points(paths["a"])) == 3  # 0: a gap
    assert paths["b"].count("M") == 2 and len(_svg_points(paths["b"])) == 3  # null: a gap
    expect(log).to_be_enabled()  # on: it can always be turned off
    log.click()
    expect(log).to_be_disabled()

    # a table's downloads: RFC 4180 quoting of a comma, a quote and a line break
    page.evaluate("""async () => {
      const { tableDownloads } = await import("/export.js");
      const box = tableDownloads("Runs, all", () => ({ columns: ["name", "note", "n"],
        rows: [["a,b", 'say "hi"\\nthen', 1.5], ["plain", null, -2]] }));
      box.id = "table-test";
      document.getElementById("view").append(box);
    }""")
    name, raw = _download(page, page.locator("#table-test [data-export=csv]"))
    assert name == "runs-all.csv"
    assert raw.decode() == ('name,note,n\r\n"a,b","say ""hi""\nthen",1.5\r\nplain,,-2\r\n')
    assert list(csv.reader(io.StringIO(raw.decode(), newline=""))) == [
        ["name", "note", "n"], ["a,b", 'say "hi"\nthen', "1.5"], ["plain", "", "-2"]]
    name, raw = _download(page, page.locator("#table-test [data-export=json]"))
    assert name == "runs-all.json"
    assert json.loads(raw) == [{"name": "a,b", "note": 'say "hi"\nthen', "n": 1.5},
                               {"name": "plain", "note": None, "n": -2}]
    # a row that does not fit the columns is refused, naming the row
    message = page.evaluate("""async () => {
      const { toCsv } = await import("/export.js");
      try { toCsv({ columns: ["a"], rows: [[1], [1, 2]] }); return "accepted"; }
      catch (e) { return e.message; } }""")
    assert message == "table row 1 has 2 fields; the table has 1 columns"
