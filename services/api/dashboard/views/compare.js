// #/compare/RUN,RUN,...: several runs side by side: their best and mean fitness curves
// overlaid (one series per run, x = generation, live while they run), and a table with a
// row per experiment parameter any of them has (the rows that differ marked) and per
// metric (best fitness, generations, validation success and median time, evaluations/s),
// a column per run, downloadable as CSV/JSON. Runs whose fitness measures different
// things are said to, above the charts.
import { api } from "../api.js";
import { LineChart } from "../chart.js";
import { el, num, pct } from "../dom.js";
import { tableDownloads } from "../export.js";

/** {"a": 1, "b": {"c": 2}} -> [["a", 1], ["b.c", 2]] */
function flat(obj, prefix = "") {
  return Object.entries(obj).flatMap(([k, v]) => (v && typeof v === "object" && !Array.isArray(v)
    ? flat(v, `${prefix}${k}.`) : [[`${prefix}${k}`, v]]));
}
const shown = (v) => (v === null || v === undefined ? "—"
  : typeof v === "object" ? JSON.stringify(v) : String(v));

/** The stored validation of the run's final best (the run's own, else its latest). */
async function validationOf(run) {
  if (run.validation !== undefined) return run.validation;
  const v = await api(`/api/runs/${run.run_id}/validations`);
  return v.stored.reduce((a, b) => (!a || b.generation >= a.generation ? b : a), null);
}

const METRICS = [
  ["title", (r) => r.run.method.title],
  ["fitness measure", (r) => r.run.method.fitness_label],
  ["state", (r) => r.run.status],
  ["generations done", (r) => r.run.generations_done, true],
  ["best fitness", (r) => r.run.best_fitness, true, (v) => num(v)],
  ["final mean fitness", (r) => r.gens.at(-1)?.mean_fitness ?? null, true, (v) => num(v)],
  ["validation success", (r) => r.validation?.success_rate ?? null, true, pct],
  ["validation instances", (r) => r.validation?.instances ?? null, true],
  ["validation median time (s)", (r) => r.validation?.median_duration_s ?? null, true,
   (v) => num(v, 1)],
  ["evaluations", (r) => r.gens.reduce((s, g) => s + g.evaluations, 0), true],
  ["evaluations/s", (r) => {
    const secs = r.gens.reduce((s, g) => s + g.seconds, 0);
    return secs > 0 ? r.gens.reduce((s, g) => s + g.evaluations, 0) / secs : null;
  }, true, (v) => num(v, 0)],
];

export async function compareView(ctx, idList) {
  const view = ctx.view;
  const ids = [...new Set((idList || "").split(",").map((s) => s.trim()).filter(Boolean))];
  view.append(el("h1", {}, "Compare runs"));
  if (ids.length < 1) {
    view.append(el("p", { class: "card" }, "Tick two runs or more in the ",
                   el("a", { href: "#/runs" }, "runs table"), " and press Compare selected."));
    return;
  }
  const runs = await Promise.all(ids.map(async (id) => {
    const [run, gens] = await Promise.all([api(`/api/runs/${encodeURIComponent(id)}`),
                                           api(`/api/runs/${encodeURIComponent(id)}/generations`)]);
    return { run, gens, validation: await validationOf(run) };
  }));
  const names = runs.map((r) => r.run.name);
  const label = (r) => (names.filter((n) => n === r.run.name).length > 1
    ? `${r.run.name} (${r.run.run_id})` : r.run.name);
  const measures = [...new Set(runs.map((r) => r.run.method.fitness_label))];
  const warning = measures.length > 1 ? el("p", { class: "warning", id: "units-warning" },
    "These runs' fitness measure different things, so their curves share an axis but not a "
    + "unit: " + measures.map((m) => `${m} (${runs.filter((r) => r.run.method.fitness_label
      === m).map(label).join(", ")})`).join("; ") + ".") : null;
  const yOf = (what) => (measures.length > 1 ? `${what} (different measures, see above)`
    : `${what} ${measures[0]}`);
  const canvases = { best: el("canvas", { class: "chart", id: "compare-best" }),
                     mean: el("canvas", { class: "chart", id: "compare-mean" }) };
  const charts = Object.fromEntries(Object.entries(canvases).map(([k, c]) => {
    const chart = ctx.keep(new LineChart(c, { xLabel: "generation", integerX: true,
      yLabel: yOf(k === "best" ? "best" : "mean"), name: `compare-${k}`,
      series: runs.map((r) => ({ name: label(r) })) }));
    c.chart = chart; // what the chart holds, for a test to read
    return [k, chart];
  }));
  const tbody = el("tbody");
  const columns = ["", ...runs.map(label)];
  const table = el("table", { id: "compare-table" },
    el("thead", {}, el("tr", {}, ...columns.map((c, i) => el("th", {
      class: i ? "num" : undefined }, i ? el("a", { href: `#/runs/${runs[i - 1].run.run_id}` },
                                             c) : c)))), tbody);
  let rowsNow = [];
  view.append(el("p", { class: "muted" }, `${runs.length} runs: `,
                 ...runs.flatMap((r, i) => [i ? ", " : "",
                   el("a", { href: `#/runs/${r.run.run_id}` }, label(r))])),
    ...(warning ? [warning] : []),
    el("div", { class: "two" },
       el("section", { class: "card" }, el("h2", {}, "Best fitness per generation"),
          canvases.best),
       el("section", { class: "card" }, el("h2", {}, "Mean fitness per generation"),
          canvases.mean)),
    el("section", { class: "card" }, el("div", { class: "table-tools" },
      el("h2", {}, "Parameters and metrics"),
      el("span", { class: "muted" }, "rows that differ between the runs are marked"),
      tableDownloads("compare", () => ({
        columns: ["row", "kind", ...runs.map(label), "differs"],
        rows: rowsNow.map((r) => [r.key, r.kind, ...r.values.map((v) => v ?? null),
                                  r.differs]) }))),
    el("div", { class: "scroll" }, table)));

  function draw() {
    charts.best.setData(runs.map((r) => r.gens.map((g) => [g.generation, g.best_fitness])));
    charts.mean.setData(runs.map((r) => r.gens.map((g) => [g.generation, g.mean_fitness])));
    const params = [...new Set(runs.flatMap((r) => flat(r.run.experiment).map(([k]) => k)))];
    const exps = runs.map((r) => new Map(flat(r.run.experiment)));
    rowsNow = [
      ...params.map((key) => ({ key, kind: "parameter",
                                values: exps.map((m) => (m.has(key) ? m.get(key) : null)) })),
      ...METRICS.map(([key, f, numeric, fmt]) => ({ key, kind: "metric", numeric, fmt,
                                                   values: runs.map(f) })),
    ].map((r) => ({ ...r, differs: new Set(r.values.map((v) => JSON.stringify(v ?? null))).size
                                   > 1 }));
    const heading = (kind, text) => el("tr", { class: "section" }, el("th", {
      colspan: String(runs.length + 1) }, text));
    tbody.replaceChildren(...rowsNow.flatMap((r, i) => [
      r.kind !== rowsNow[i - 1]?.kind ? heading(r.kind, r.kind === "parameter"
        ? "experiment parameters" : "metrics") : null,
      el("tr", { "data-row": r.key,
      "data-kind": r.kind, class: r.differs ? "differs" : undefined,
      title: r.differs ? "differs between the runs" : undefined },
      el("th", { scope: "row" }, r.key),
      ...r.values.map((v) => el("td", { class: r.numeric ? "num" : undefined },
                                r.fmt && v !== null ? r.fmt(v) : shown(v))))]).filter(Boolean));
  }
  draw();
  ctx.on("generation", (g) => {
    const r = runs.find((x) => x.run.run_id === g.run_id);
    if (!r || r.gens.some((x) => x.generation === g.generation)) return;
    r.gens.push(g);
    r.run = { ...r.run, generations_done: g.generation + 1,
              best_fitness: Math.min(r.run.best_fitness ?? Infinity, g.best_fitness) };
    draw();
  });
  ctx.on("run_status", async (e) => {
    const r = runs.find((x) => x.run.run_id === e.run_id);
    if (!r) return;
    r.run = await api(`/api/runs/${r.run.run_id}`);
    r.validation = await validationOf(r.run);
    if (ctx.alive) draw();
  });
}
