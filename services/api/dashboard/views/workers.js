// #/workers: live and past workers, throughput over time, joins and leaves as they happen.
import { api } from "../api.js";
import { LineChart } from "../chart.js";
import { el, clock, num } from "../dom.js";
import { shownTableDownloads } from "../export.js";
import { ROBOT_COLOURS } from "../replay.js";

export async function workersView(ctx) {
  const view = ctx.view;
  const summary = el("dl", { class: "stats" });
  const tbody = el("tbody");
  const table = el("table", { id: "workers" },
    el("thead", {}, el("tr", {}, ...["Worker", "Host", "Processes", "Evaluations",
      "Mean evaluations/s", "Jobs in flight", "Joined", "Left", "Trust"].map((h, i) =>
      el("th", { class: i >= 2 && i <= 5 ? "num" : undefined }, h)))), tbody);
  const canvas = el("canvas", { class: "chart", id: "chart-workers" });
  const log = el("ol", { class: "log", id: "worker-log" });
  view.append(el("h1", {}, "Workers"), summary,
    el("section", { class: "card" }, el("h2", {}, "Throughput"), canvas,
       el("p", { class: "muted" }, "evaluations finished per second, from the workers' "
         + "counts sampled every 2 s while this page is open")),
    el("section", { class: "card" }, el("div", { class: "scroll" }, table),
       shownTableDownloads("workers", table)),
    el("section", { class: "card" }, el("h2", {}, "Joins and leaves"), log));
  const t0 = Date.now() / 1000;
  const history = new Map(); // worker id -> [[t, evals/s]]
  const counts = new Map(); // worker id -> [t, evaluations] of the previous sample
  const total = [];
  const chart = ctx.keep(new LineChart(canvas, { xLabel: "time since this page opened (s)",
    yLabel: "evaluations per second (1/s)", yMin: 0, series: [{ name: "all workers" }] }));
  async function refresh() {
    const w = await api("/api/workers");
    if (!ctx.alive) return;
    const now = Date.now() / 1000 - t0;
    const live = w.workers.filter((x) => x.live);
    summary.replaceChildren(...[["live workers", live.length, "live"],
      ["live processes", w.live_processes, "processes"],
      ["jobs pending", w.jobs_pending, "pending"],
      ["jobs in flight", w.jobs_in_flight, "in-flight"],
      ["results verified", `${w.verified.checked} (${w.verified.mismatches} wrong)`,
       "verified"]].map(([k, v, id]) =>
      el("div", {}, el("dt", {}, k), el("dd", { "data-stat": id }, String(v)))));
    tbody.replaceChildren(...w.workers.map((x) => el("tr",
      { "data-worker": x.worker_id, "data-live": String(x.live),
        "data-quarantined": String(Boolean(x.quarantined)) },
      el("td", {}, x.worker_id), el("td", {}, x.host),
      el("td", { class: "num" }, String(x.processes)),
      el("td", { class: "num" }, String(x.evaluations)),
      el("td", { class: "num" }, num(x.throughput_evals_per_s, 0)),
      el("td", { class: "num" }, String(x.jobs_in_flight)),
      el("td", {}, clock(x.joined_at)), el("td", {}, x.live ? "live" : clock(x.left_at)),
      el("td", { "data-col": "trust" }, x.quarantined
        ? el("span", { class: "status failed", title: x.quarantined.why },
             `quarantined ${clock(x.quarantined.at)}`) : "trusted"))));
    if (!w.workers.length) {
      tbody.append(el("tr", {}, el("td", { colspan: "9", class: "muted" },
        "no worker has joined: start one with `plumeforge worker --connect tcp/HOST:7447`")));
    }
    // throughput now: evaluations done since the previous sample, per second
    let sum = 0;
    for (const x of live) {
      const prev = counts.get(x.worker_id);
      counts.set(x.worker_id, [now, x.evaluations]);
      if (!prev || now <= prev[0]) continue;
      const r = Math.max(0, (x.evaluations - prev[1]) / (now - prev[0]));
      if (!history.has(x.worker_id)) history.set(x.worker_id, []);
      history.get(x.worker_id).push([now, r]);
      sum += r;
    }
    if (counts.size) total.push([now, sum]);
    const ids = [...history.keys()].slice(0, 7);
    chart.series = [{ name: "all workers", colour: "#17212b", points: total },
      ...ids.map((id, i) => ({ name: id, colour: ROBOT_COLOURS[i], points: history.get(id) }))];
    chart.draw();
  }
  const what = { worker_joined: () => "joined", worker_left: () => "left",
                 worker_quarantined: (e) => `quarantined: ${e.why}` };
  const note = (kind) => (e) => {
    log.prepend(el("li", { "data-kind": kind }, `${new Date().toLocaleTimeString()} — `
                   + `${e.worker_id} ${what[kind](e)}`));
    return refresh();
  };
  for (const kind of Object.keys(what)) ctx.on(kind, note(kind));
  ctx.every(2000, refresh);
  await refresh();
}
