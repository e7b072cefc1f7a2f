// #/runs: every run with its state, followed live, and the form that starts a run from a
// bundled template (GET /api/experiments).
import { api, flash, liveWorkers } from "../api.js";
import { controlButtons } from "../controls.js";
import { el, num, rate, statusBadge } from "../dom.js";

export async function runsView(ctx) {
  const view = ctx.view;
  const templateSelect = el("select", { name: "template", id: "template" });
  const desc = el("p", { class: "template-desc" });
  const fields = {
    name: el("input", { name: "name", placeholder: "optional", maxlength: "200" }),
    population: el("input", { type: "number", name: "population", min: "2", step: "1" }),
    generations: el("input", { type: "number", name: "generations", min: "1", step: "1" }),
    seed: el("input", { type: "number", name: "seed", min: "0", step: "1" }),
  };
  let template = null, chosen = null;
  const form = el("form", { class: "start", onsubmit: async (e) => {
    e.preventDefault();
    const body = { ...template };
    for (const k of ["population", "generations", "seed"]) body[k] = Number(fields[k].value);
    const name = fields.name.value.trim();
    try {
      const run = await api(`/api/runs${name ? `?name=${encodeURIComponent(name)}` : ""}`,
                            { method: "POST", body });
      flash(`run ${run.name} (${run.run_id}) started`, "info");
      await refresh();
    } catch (err) { flash(`the run was refused:\n${err.message}`); }
  } },
  el("label", {}, "experiment template", templateSelect),
  el("label", {}, "name", fields.name), el("label", {}, "population", fields.population),
  el("label", {}, "generations", fields.generations), el("label", {}, "seed", fields.seed),
  el("button", { class: "primary", type: "submit" }, "Start run"), desc);
  const tbody = el("tbody");
  const table = el("table", { id: "runs" },
    el("thead", {}, el("tr", {}, ...["Run", "Id", "State", "Generation", "Best fitness",
                                      "Evaluations/s", "Workers", ""].map((h, i) =>
      el("th", { class: i >= 3 && i <= 6 ? "num" : undefined }, h)))), tbody);
  view.append(el("h1", {}, "Runs"),
              el("section", { class: "card" }, el("h2", {}, "Start a run"), form),
              el("section", { class: "card" }, el("div", { class: "scroll" }, table)));

  const templates = await api("/api/experiments");
  templateSelect.append(...templates.map((t) => el("option", { value: t.name },
    `${t.name} — ${t.method} ${t.environment}`)));
  async function choose() {
    if (chosen === templateSelect.value) return; // the same one again: keep what was typed
    chosen = templateSelect.value;
    template = await api(`/api/experiments/${chosen}`);
    for (const k of ["population", "generations", "seed"]) fields[k].value = template[k];
    desc.textContent = template.description || "";
  }
  templateSelect.addEventListener("change", ctx.guard(choose));
  templateSelect.value = templates.some((t) => t.name === "quick") ? "quick" : templates[0].name;
  await choose();

  const rows = new Map(); // run_id -> {run, last generation}
  let workers = 0;
  function render() {
    tbody.replaceChildren(...[...rows.values()].map(({ run, last }) => el("tr",
      { "data-run": run.run_id },
      el("td", {}, el("a", { href: `#/runs/${run.run_id}` }, run.name)),
      el("td", { class: "muted" }, run.run_id),
      el("td", {}, statusBadge(run.status)),
      el("td", { class: "num", "data-col": "generation" },
         `${run.generations_done} / ${run.generations}`),
      el("td", { class: "num", "data-col": "best" }, num(run.best_fitness)),
      el("td", { class: "num", "data-col": "rate" }, last ? num(rate(last), 0) : "—"),
      el("td", { class: "num", "data-col": "workers" },
         run.status === "running" ? String(workers) : "—"),
      el("td", {}, controlButtons(run, refresh)))));
    if (!rows.size) {
      tbody.append(el("tr", {}, el("td", { colspan: "8", class: "muted" },
                                   "no run yet: start one above")));
    }
  }
  async function refresh() {
    const [page, w] = await Promise.all([api("/api/runs?limit=1000"), liveWorkers()]);
    workers = w;
    const fresh = await Promise.all(page.runs.map(async (run) => {
      let last = rows.get(run.run_id)?.last ?? null;
      if (run.generations_done > 0 && (!last || last.generation < run.generations_done - 1)) {
        const gens = await api(`/api/runs/${run.run_id}/generations?after=${
          run.generations_done - 2}`);
        last = gens[gens.length - 1] ?? null;
      }
      return [run.run_id, { run, last }];
    }));
    rows.clear(); // in the API's order
    for (const [id, row] of fresh) rows.set(id, row);
    if (ctx.alive) render();
  }
  await refresh();
  ctx.on("generation", (g) => {
    const row = rows.get(g.run_id);
    if (!row) return refresh();
    row.last = g;
    row.run = { ...row.run, generations_done: g.generation + 1,
                best_fitness: row.run.best_fitness === null ? g.best_fitness
                  : Math.min(row.run.best_fitness, g.best_fitness) };
    render();
  });
  ctx.on("run_status", refresh);
  ctx.on("worker_joined", refresh);
  ctx.on("worker_left", refresh);
  ctx.every(10000, refresh); // runs submitted by other clients appear without an event too
}
