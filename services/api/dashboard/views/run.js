// #/runs/RUN: the run, live: its stats, the four charts per generation, the best individual
// so far, the trajectory replay (replay-panel.js) and the validation results. Whatever
// depends on the run's method comes from the run's `method`, the method's own view.
import { api, liveWorkers } from "../api.js";
import { LineChart } from "../chart.js";
import { controlButtons } from "../controls.js";
import { el, num, pct, rate, statusBadge } from "../dom.js";
import { shownTableDownloads, tableDownloads } from "../export.js";
import { trajectoryPanel } from "./replay-panel.js";

export async function runView(ctx, runId) {
  const view = ctx.view;
  let run = await api(`/api/runs/${runId}`);
  const exp = run.experiment;
  const method = run.method; // {title, individual, size_unit, fitness_label, code_views, ...}
  const gens = await api(`/api/runs/${runId}/generations`);
  // how many the first fetch drew (read by tests: later ones come by events or gap fetches)
  view.dataset.fetched = String(gens.length);
  const env = await api(`/api/environments/${exp.environment}`);

  const head = el("div");
  const stats = el("dl", { class: "stats" });
  const charts = {
    fitness: el("canvas", { class: "chart", id: "chart-fitness" }),
    size: el("canvas", { class: "chart", id: "chart-size" }),
    diversity: el("canvas", { class: "chart", id: "chart-diversity" }),
    rate: el("canvas", { class: "chart", id: "chart-rate" }),
  };
  const c = {
    fitness: ctx.keep(new LineChart(charts.fitness, { xLabel: "generation",
      yLabel: method.fitness_label, integerX: true,
      series: [{ name: "best" }, { name: "mean" }, { name: "median" }] })),
    size: ctx.keep(new LineChart(charts.size, { xLabel: "generation", yLabel: method.size_unit,
      integerX: true, yMin: 0, series: [{ name: "mean" }, { name: "best individual" }] })),
    diversity: ctx.keep(new LineChart(charts.diversity, { xLabel: "generation",
      yLabel: "distinct genotypes (fraction)", integerX: true, yMin: 0, yMax: 1,
      series: [{ name: "diversity" }] })),
    rate: ctx.keep(new LineChart(charts.rate, { xLabel: "generation",
      yLabel: "evaluations per second (1/s)", integerX: true, yMin: 0,
      series: [{ name: "evaluations/s" }] })),
  };
  const codeBox = el("pre", { class: "code", id: "best-code" }, "no generation yet");
  const codeInfo = el("p", { class: "muted", id: "best-info" });
  // the text forms the method has (trees: simplified and plain); the first is shown first
  let codeMode = method.code_views[0];
  let best = null;
  const tabs = el("div", { class: "tabs" },
    ...method.code_views.map((m) => el("button", { "data-mode": m,
      "aria-pressed": String(m === codeMode),
      onclick: () => { codeMode = m; showCode(); } }, m)));
  const bestTitle = el("h2", { id: "best-title" }, `Best ${method.individual} so far`);
  const validationBox = el("div", { id: "validations" });
  const trajectories = trajectoryPanel(ctx, runId, exp, env);

  view.append(head, stats,
    el("section", { class: "grid" },
      ...Object.entries(charts).map(([k, cv]) => el("div", { class: "card" },
        el("h2", {}, { fitness: "Fitness", size: "Size", diversity: "Diversity",
                       rate: "Throughput" }[k]), cv))),
    el("section", { class: "card", style: "margin-top:1rem" },
      bestTitle, codeInfo,
      method.code_views.length > 1 ? tabs : null, codeBox,
      el("p", {}, el("a", { href: `#/runs/${runId}/editor`, id: "edit-link" },
                     "Edit its parameters and validate →"))),
    el("section", { class: "card" }, el("h2", {}, "Trajectory replay"),
      el("label", { class: "field" }, "trajectory", trajectories.select), trajectories.box),
    el("section", { class: "card" }, el("h2", {}, "Validation"), validationBox));

  let workers = await liveWorkers(); // re-read on worker events only
  const heading = el("h1", {});
  const controls = controlButtons(run, () => refreshRun());
  head.replaceChildren(heading, el("p", { class: "muted" }, `${method.title} · `
    + `${exp.environment} / ${exp.start} · ${exp.robots} robot(s) · ${exp.fitness} × `
    + `${exp.evaluations} evaluations · population ${exp.population} · seed ${run.seed}`
    + ` · run ${run.run_id}`), controls);
  function renderHead() {
    const last = gens[gens.length - 1];
    heading.replaceChildren(`${run.name} `, statusBadge(run.status));
    controls.update(run);
    stats.replaceChildren(
      ...[["generation", `${run.generations_done} / ${run.generations}`, "generation"],
          ["best fitness", num(run.best_fitness), "best"],
          ["evaluations/s (last generation)", last ? num(rate(last), 0) : "—", "rate"],
          ["live workers", String(workers), "workers"],
          ["message", run.message || "—", "message"]].map(([k, v, id]) =>
        el("div", {}, el("dt", {}, k), el("dd", { "data-stat": id }, v))));
  }
  async function refreshRun() {
    run = await api(`/api/runs/${runId}`);
    if (ctx.alive) renderHead();
  }
  function drawCharts() {
    const gx = (f) => gens.map((g) => [g.generation, f(g)]);
    c.fitness.setData([gx((g) => g.best_fitness), gx((g) => g.mean_fitness),
                       gx((g) => g.median_fitness)]);
    c.size.setData([gx((g) => g.mean_size), gx((g) => g.best_size)]);
    c.diversity.setData([gx((g) => g.extra?.diversity ?? null)]);
    c.rate.setData([gx(rate)]);
    view.dataset.generations = String(gens.length);
  }
  function showCode() {
    for (const b of tabs.children) {
      b.setAttribute("aria-pressed", String(b.dataset.mode === codeMode));
    }
    if (!best) return;
    // the final best once the run is over: the one its own validation validated
    bestTitle.textContent = run.status === "finished"
      ? `Best ${method.individual} (final, generation ${best.generation})`
      : `Best ${method.individual} so far (generation ${best.generation})`;
    codeBox.textContent = codeMode === "simplified" ? best.code_simplified : best.code;
    codeInfo.textContent = `generation ${best.generation}, individual ${best.index}: fitness `
      + `${num(best.fitness)}, size ${best.size}`;
  }
  async function loadBest() {
    if (!run.generations_done) return;
    best = await api(`/api/runs/${runId}/best`);
    if (ctx.alive) showCode();
  }

  // the run's own validation, the requested ones, and after the first of each N the random
  // walk on the same instances; each with its per-instance rows (CSV / JSON) under <details>
  async function loadValidations() {
    const v = await api(`/api/runs/${runId}/validations`);
    const rows = [
      ...v.stored.map((s) => ({ key: `final-${s.generation}`, ...s,
        what: s.best_generation === null
          ? `final population's best (after generation ${s.generation})`
          : `final best (generation ${s.best_generation})`, walk: s.baseline })),
      ...v.requested.filter((j) => j.status !== "running").map((j) => ({
        key: j.validation_id, what: `${j.source} (requested)`, ...(j.result || {}),
        instances: j.instances, failed: j.error, walk: j.result?.baseline })),
    ];
    if (!rows.length) {
      validationBox.replaceChildren(el("p", { class: "muted" },
        run.status === "finished" ? "no validation stored"
          : "the final best is validated when the run finishes"));
      return;
    }
    const shownN = new Set();
    const all = rows.flatMap((r) => {
      if (!r.walk || shownN.has(r.instances)) return [r];
      shownN.add(r.instances);
      return [r, { key: `baseline-${r.instances}`, what: "random walk (baseline)",
                   isBaseline: true, ...r.walk }];
    });
    const found = v.stored.find((s) => s.best_generation !== null);
    const summaryTable = el("table", { id: "validation-summary" },
      el("thead", {}, el("tr", {}, ...["validated", "instances", "successes",
        "success rate (95 % CI)", "mean time to source (s)", "median time to source (s)",
        "diversity (m)"].map((h) => el("th", {}, h)))),
      el("tbody", {}, ...all.map((r) => el("tr", { "data-validation": r.key,
                                                   class: r.isBaseline ? "baseline" : null },
        el("td", {}, r.what), el("td", {}, String(r.instances ?? "—")),
        el("td", { "data-col": "successes" }, r.failed ? "—" : String(r.successes ?? "—")),
        el("td", { "data-col": "success", "data-success": r.failed ? null : r.success_rate },
           r.failed ? `failed: ${r.failed}` : successText(r)),
        el("td", {}, num(r.mean_duration_s, 1)), el("td", {}, num(r.median_duration_s, 1)),
        el("td", {}, num(r.diversity_m, 1))))));
    validationBox.replaceChildren(el("div", { class: "scroll" }, summaryTable),
      shownTableDownloads(`validations-${runId}`, summaryTable),
    el("p", { class: "muted note" }, "Success rate: the fraction of the N instances "
      + "(0..N−1, the same for every row) on which a robot reached the source, with its "
      + "Wilson 95 % confidence interval. Times are those of the successful searches. "
      + "Diversity (m): how differently the N searches went, the mean Euclidean distance "
      + "between two searches' paths (each path a vector of positions). Random walk: "
      + "configs/controllers/random_walk.txt, one random step at a time with no sensing, "
      + "what chance alone reaches."
      + (found ? ` The run's own validation is of its final population's best, the `
        + `${method.individual} above, found in generation ${found.best_generation}.` : "")),
    ...all.filter((r) => r.episodes?.length).map((r) => perInstance(r)));
  }
  function perInstance(r) {
    const keys = Object.keys(r.episodes[0]);
    const label = { success: "success", time_s: "search time (s)",
                    distance_m: "final distance to source (m)",
                    fitness: `fitness (${exp.fitness})` };
    const table = () => ({ columns: ["instance", ...keys],
                           rows: r.episodes.map((e, k) => [k, ...keys.map((x) => e[x])]) });
    return el("details", { class: "instances", "data-validation": r.key },
      el("summary", {}, `Per instance: ${r.what}, ${r.episodes.length} instances`),
      el("div", { class: "table-tools" },
         tableDownloads(`validation-${runId}-${r.key}`, table)),
      el("div", { class: "scroll" }, el("table", {},
        el("thead", {}, el("tr", {}, el("th", {}, "instance"),
          ...keys.map((x) => el("th", {}, label[x] ?? x)))),
        el("tbody", {}, ...r.episodes.map((e, k) => el("tr", {}, el("td", {}, String(k)),
          ...keys.map((x) => el("td", { "data-col": x }, x === "success"
            ? (e[x] ? "yes" : "no") : num(e[x], x === "fitness" ? 4 : 2)))))))));
  }

  if (!ctx.alive) return; // the route changed while this view loaded: it stops here
  // generation -> epoch seconds it was drawn, for those that came live (read by tests)
  const shown = {};
  window.plumeforgeShown = shown;
  renderHead();
  drawCharts();
  await Promise.all([loadBest(), trajectories.load(), loadValidations()]);

  ctx.on("generation", async (g) => {
    if (g.run_id !== runId || gens.some((x) => x.generation === g.generation)) return;
    const lastKnown = gens.length ? gens[gens.length - 1].generation : -1;
    if (g.generation > lastKnown + 1) { // missed while loading: fetch the gap
      const gap = await api(`/api/runs/${runId}/generations?after=${lastKnown}`);
      for (const x of gap) if (!gens.some((y) => y.generation === x.generation)) gens.push(x);
    }
    // another event's gap fetch, awaited meanwhile, may have brought this generation in
    // already: then it was drawn by that fetch, not by this event
    const byEvent = !gens.some((x) => x.generation === g.generation);
    if (byEvent) gens.push(g);
    gens.sort((a, b) => a.generation - b.generation);
    run = { ...run, generations_done: Math.max(run.generations_done, g.generation + 1),
            best_fitness: run.best_fitness === null ? g.best_fitness
              : Math.min(run.best_fitness, g.best_fitness) };
    drawCharts();
    if (byEvent) shown[g.generation] = Date.now() / 1000; // when it reached the screen
    renderHead();
    if (!best || g.best_fitness <= best.fitness) await loadBest();
    await trajectories.load();
  });
  ctx.on("run_rewound", async (r) => { // a liar's results undone: its generations are gone
    if (r.run_id !== runId) return;
    gens.splice(0, gens.length, ...gens.filter((x) => x.generation < r.generation));
    for (const g of Object.keys(shown)) if (Number(g) >= r.generation) delete shown[g];
    await refreshRun();
    drawCharts();
    renderHead();
    await loadBest();
    await trajectories.load();
  });
  ctx.on("run_status", async (s) => {
    if (s.run_id !== runId) return;
    await refreshRun();
    showCode();
    if (s.status === "finished") { await loadValidations(); await trajectories.load(); }
  });
  const onWorkers = async () => { workers = await liveWorkers(); renderHead(); };
  ctx.on("worker_joined", onWorkers);
  ctx.on("worker_left", onWorkers);
}

/** "80 % (95 % CI 49–94 %)": a validation's success rate and its Wilson interval. */
export function successText(r) {
  if (r.success_ci_low === undefined || r.success_ci_low === null) return pct(r.success_rate);
  return `${pct(r.success_rate)} (95 % CI ${(100 * r.success_ci_low).toFixed(0)}–`
    + `${(100 * r.success_ci_high).toFixed(0)} %)`;
}
