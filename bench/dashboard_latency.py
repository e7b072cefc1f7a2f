"""Dashboard benchmark: `python bench/dashboard_latency.py [generations]` prints how long a
committed generation takes to reach the screen, and how long the views take to load.

It starts a real `plumeforge up` (temporary SQLite file, Zenoh, one worker) and a
headless Debian Chromium (Playwright, executable_path), submits a run (population 30,
1 evaluation), and opens the run view. For each generation committed after the page
loaded it reads when the page drew it (`window.plumeforgeShown`) and compares it with
the generation's `committed_at`; both clocks are this machine's. It also times loading
the run view with its replay (trajectory, plume map and filament track) and the other
views. The last line is one JSON object.
"""

import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
from playwright.sync_api import sync_playwright

ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main(generations: int = 20) -> None:
    chromium = os.environ.get("PLUMEFORGE_CHROMIUM") or shutil.which("chromium")
    if not chromium:
        sys.exit("needs Debian's chromium (apt-get install chromium)")
    tmp = Path(tempfile.mkdtemp())
    port = _port()
    up = subprocess.Popen([sys.executable, "-m", "plumeforge", "up", "--workers", "1",
                           "--db", str(tmp / "bench.db"), "--zenoh",
                           f"tcp/127.0.0.1:{_port()}", "--port", str(port)],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                          start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        with httpx.Client(base_url=base, timeout=60) as api:
            end = time.time() + 120
            while True:
                try:
                    api.get("/api/health")
                    break
                except httpx.TransportError:
                    if time.time() > end:
                        raise
                    time.sleep(0.2)
            exp = {"name": "latency", "algorithm": "g1", "environment": "stable", "start": "corner",
                   "fitness": "F2", "evaluations": 1, "population": 30,
                   "generations": generations + 400, "seed": 4, "validation_instances": 1}
            r = api.post("/api/runs", json=exp)
            if r.status_code != 201:
                sys.exit(f"run refused: {r.text}")
            rid = r.json()["run_id"]
            while api.get(f"/api/runs/{rid}").json()["generations_done"] < 2:
                time.sleep(0.2)
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=chromium, headless=True, args=ARGS)
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                loads = {}
                for name, route in (("runs", "#/runs"), ("workers", "#/workers"),
                                    ("run_with_replay", f"#/runs/{rid}")):
                    t0 = time.perf_counter()
                    page.goto(f"{base}/{route}")
                    page.wait_for_selector("#view[data-ready='1']", timeout=60_000)
                    if name == "run_with_replay":
                        page.wait_for_selector("#replay", timeout=60_000)
                    loads[name] = round((time.perf_counter() - t0) * 1000, 1)
                page.wait_for_function(
                    f"Object.keys(window.plumeforgeShown).length >= {generations}",
                    timeout=600_000)
                shown = page.evaluate("window.plumeforgeShown")
                browser.close()
            api.post(f"/api/runs/{rid}/cancel")
            committed = {g["generation"]: g["committed_at"]
                         for g in api.get(f"/api/runs/{rid}/generations").json()}
    finally:
        up.terminate()
        up.wait(60)
        shutil.rmtree(tmp, ignore_errors=True)
    delays = sorted((shown[k] - committed[int(k)]) * 1000 for k in shown)
    out = {"generations_seen_live": len(delays),
           "commit_to_screen_ms_median": round(statistics.median(delays), 1),
           "commit_to_screen_ms_p90": round(delays[int(0.9 * (len(delays) - 1))], 1),
           "commit_to_screen_ms_max": round(delays[-1], 1),
           **{f"load_{k}_ms": v for k, v in loads.items()}}
    for k, v in out.items():
        print(f"{k:32s} {v}")
    print(json.dumps(out))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
