// #/runs: every run, followed live, in a table sorted by any column (click its header),
// filtered by any column (the boxes under the headers), tagged, downloadable as CSV/JSON;
// rows ticked go to the compare view or get a tag. Above it, the full start form
// (views/start-form.js): a template, then every field of the experiment.
import { api, flash, liveWorkers } from "../api.js";
import { controlButtons } from "../controls.js";
import { el, num, pct, rate, statusBadge } from "../dom.js";
import { tableDownloads } from "../export.js";
import { experimentForm } from "./start-form.js";

/** "fitness F2 (lower is better)" -> "fitness F2": the unit beside a best value. */
const unit = (label) => label.replace(/\s*\(.*\)\s*$/, "");
const created = (t) => (t ? new Date(t * 1000).toLocaleString() : "—");

// key, header, numeric?, the sort value, the text (filter, CSV); `cell` draws it
const COLUMNS = [
  { key: "name", label: "Run", value: (r) => r.run.name,
    cell: (r) => el("a", { href: `#/runs/${r.run.run_id}` }, r.run.name) },
  { key: "id", label: "Id", value: (r) => r.run.run_id, css: "muted" },
  { key: "tags", label: "Tags", value: (r) => (r.run.tags || []).join("; ") },
  { key: "method", label: "Method", value: (r) => r.run.method.title },
  { key: "environment", label: "Environment", value: (r) => r.run.experiment.environment },
  { key: "start", label: "Start", value: (r) => r.run.experiment.start },
  { key: "robots", label: "Robots", num: true, value: (r) => r.run.experiment.robots },
  { key: "status", label: "State", value: (r) => r.run.status,
    cell: (r) => statusBadge(r.run.status) },
  { key: "generation", label: "Generation", num: true, value: (r) => r.run.generations_done,
    text: (r) => `${r.run.generations_done} / ${r.run.generations}`,
    csv: [["Generations done", (r) => r.run.generations_done],
          ["Generations", (r) => r.run.generations]] },
  // the best value always with what it measures: GP fitness and an RMSE never share a
  // unit silently; sorted by what it measures first, then by value
  { key: "best", label: "Best (measure)", num: true, value: (r) => r.run.best_fitness,
    group: (r) => r.run.method.fitness_label,
    text: (r) => (r.run.best_fitness === null ? "—"
      : `${num(r.run.best_fitness)} ${unit(r.run.method.fitness_label)}`),
    cell: (r) => [el("span", { "data-col": "best" }, num(r.run.best_fitness)),
                  r.run.best_fitness === null ? null : " ",
                  r.run.best_fitness === null ? null : el("small", { class: "unit",
                    "data-unit": r.run.method.fitness_label }, unit(r.run.method.fitness_label))],
    title: (r) => r.run.method.fitness_label,
    csv: [["Best", (r) => r.run.best_fitness],
          ["Best measure", (r) => r.run.method.fitness_label]] },
  { key: "success", label: "Validation success", num: true,
    value: (r) => r.run.validation?.success_rate ?? null,
    text: (r) => pct(r.run.validation?.success_rate),
    title: (r) => (r.run.validation ? `on ${r.run.validation.instances} instances` : null),
    csv: [["Validation success rate", (r) => r.run.validation?.success_rate ?? null]] },
  { key: "rate", label: "Evaluations/s", num: true, value: (r) => rate(r.last),
    text: (r) => (r.last ? num(rate(r.last), 0) : "—") },
  { key: "workers", label: "Workers", num: true,
    value: (r, w) => (r.run.status === "running" ? w : null),
    text: (r, w) => (r.run.status === "running" ? String(w) : "—") },
  { key: "created", label: "Created", value: (r) => r.run.created_at,
    text: (r) => created(r.run.created_at), num: true,
    csv: [["Created", (r) => new Date(r.run.created_at * 1000).toISOString()]] },
];
const textOf = (c, r, w) => (c.text ? c.text(r, w) : String(c.value(r, w) ?? "—"));

/** A filter box's test: "<3", ">= 0.5", "=2" compare a numeric column's value, anything
 * else is a case-insensitive part of the cell's text (a tag's column: of any tag). */
function matcher(c, query) {
  const q = query.trim();
  if (!q) return null;
  const m = /^(<=|>=|<|>|=)\s*(-?[\d.]+(?:e-?\d+)?)$/i.exec(q);
  if (c.num && m) {
    const x = Number(m[2]);
    const ops = { "<": (v) => v < x, "<=": (v) => v <= x, ">": (v) => v > x,
                  ">=": (v) => v >= x, "=": (v) => v === x };
    return (r, w) => { const v = c.value(r, w); return v !== null && v !== undefined
                                                       && ops[m[1]](v); };
  }
  const lower = q.toLowerCase();
  return (r, w) => textOf(c, r, w).toLowerCase().includes(lower);
}

function compare(c, a, b, w) {
  if (c.group) {
    const g = String(c.group(a)).localeCompare(String(c.group(b)));
    if (g) return g;
  }
  const x = c.value(a, w), y = c.value(b, w);
  if (x === null || x === undefined) return y === null || y === undefined ? 0 : 1;
  if (y === null || y === undefined) return -1; // no value: last either way
  return c.num ? x - y : String(x).localeCompare(String(y), undefined, { numeric: true });
}

export async function runsView(ctx) {
  const view = ctx.view;
  const rows = new Map(); // run_id -> {run, last generation}
  const selected = new Set();
  const filters = new Map(); // column key -> predicate
  let sort = { key: null, dir: 1 }, workers = 0;

  const form = await experimentForm(ctx, () => refresh());
  const tbody = el("tbody");
  const heads = COLUMNS.map((c) => el("th", { class: c.num ? "num" : undefined,
                                              "data-sort": c.key, "aria-sort": "none" },
    el("button", { type: "button", class: "sort", title: `sort by ${c.label}`,
                   onclick: () => {
                     sort = { key: c.key, dir: sort.key === c.key ? -sort.dir : 1 };
                     render();
                   } }, c.label)));
  const filterRow = el("tr", { class: "filters" }, el("th", {}),
    ...COLUMNS.map((c) => el("th", {}, c.key === "workers" ? null : el("input", {
      type: "search", "data-filter": c.key, "aria-label": `filter ${c.label}`,
      placeholder: "filter", title: c.num ? "a part of the text, or <, <=, >, >=, = a number"
        : "a part of the text",
      oninput: (e) => { const f = matcher(c, e.target.value);
                        if (f) filters.set(c.key, f); else filters.delete(c.key);
                        render(); } }))), el("th", {}));
  const allBox = el("input", { type: "checkbox", "aria-label": "select every row shown",
    onchange: (e) => { for (const r of shown()) {
      if (e.target.checked) selected.add(r.run.run_id); else selected.delete(r.run.run_id); }
    render(); } });
  const table = el("table", { id: "runs" }, el("thead", {},
    el("tr", {}, el("th", {}, allBox), ...heads, el("th", {})), filterRow), tbody);
  const count = el("span", { class: "muted", id: "runs-count" });
  const compareButton = el("button", { type: "button", id: "compare-selected",
    onclick: () => { location.hash = `#/compare/${[...selected].join(",")}`; } },
    "Compare selected");
  const tagInput = el("input", { id: "tag-input", placeholder: "tag", maxlength: "32",
                                 "aria-label": "tag for the selected runs" });
  const tagAction = (add) => ctx.guard(async () => {
    const tag = tagInput.value.trim();
    if (!tag) { flash("type a tag first"); return; }
    await Promise.all([...selected].map((id) => {
      const tags = rows.get(id)?.run.tags || [];
      return setTags(id, add ? [...new Set([...tags, tag])] : tags.filter((t) => t !== tag));
    }));
    flash(`tag ${tag} ${add ? "added to" : "removed from"} ${selected.size} run(s)`, "info");
  });
  const addTag = el("button", { type: "button", id: "add-tag", onclick: tagAction(true) },
                    "Add tag");
  const removeTag = el("button", { type: "button", id: "remove-tag",
                                   onclick: tagAction(false) }, "Remove tag");
  const toolbar = el("div", { class: "table-tools" }, compareButton, tagInput, addTag,
    removeTag, count, tableDownloads("runs", () => {
      const cols = COLUMNS.flatMap((c) => c.csv || [[c.label, (r, w) => (c.num ? c.value(r, w)
                                                                       : textOf(c, r, w))]]);
      return { columns: cols.map(([label]) => label),
               rows: shown().map((r) => cols.map(([, f]) => f(r, workers) ?? null)) };
    }));
  view.append(el("h1", {}, "Runs"),
              el("section", { class: "card" }, el("h2", {}, "Start a run"), form),
              el("section", { class: "card" }, toolbar, el("div", { class: "scroll" }, table)));

  async function setTags(id, tags) {
    try {
      const run = await api(`/api/runs/${id}`, { method: "PATCH", body: { tags } });
      const row = rows.get(id);
      if (row) row.run = { ...row.run, ...run };
      render();
    } catch (err) { flash(`the tags of ${id} were refused:\n${err.message}`); }
  }
  function shown() {
    const out = [...rows.values()].filter((r) => [...filters.values()].every(
      (f) => f(r, workers)));
    const c = COLUMNS.find((x) => x.key === sort.key);
    if (c) out.sort((a, b) => sort.dir * compare(c, a, b, workers));
    return out;
  }
  function tagCell(r) {
    return el("span", { class: "tags" }, ...(r.run.tags || []).map((t) => el("span",
      { class: "tag", "data-tag": t }, t, el("button", { type: "button", class: "untag",
        title: `remove the tag ${t}`, "aria-label": `remove ${t}`,
        onclick: () => setTags(r.run.run_id, r.run.tags.filter((x) => x !== t)) }, "×"))));
  }
  function render() {
    for (const th of heads) {
      th.setAttribute("aria-sort", th.dataset.sort !== sort.key ? "none"
        : sort.dir > 0 ? "ascending" : "descending");
    }
    const list = shown();
    tbody.replaceChildren(...list.map((r) => el("tr", { "data-run": r.run.run_id },
      el("td", {}, el("input", { type: "checkbox", "data-select": r.run.run_id,
        "aria-label": `select ${r.run.name}`, checked: selected.has(r.run.run_id),
        onchange: (e) => { if (e.target.checked) selected.add(r.run.run_id);
                           else selected.delete(r.run.run_id);
                           update(); } })),
      ...COLUMNS.map((c) => el("td", {
        class: [c.num ? "num" : "", c.css || ""].join(" ").trim() || undefined,
        "data-col": c.key === "best" ? "best-cell" : c.key, title: c.title?.(r) },
        c.key === "tags" ? tagCell(r) : c.cell ? c.cell(r) : textOf(c, r, workers))),
      el("td", {}, controlButtons(r.run, refresh)))));
    if (!list.length) {
      tbody.append(el("tr", {}, el("td", { colspan: String(COLUMNS.length + 2),
        class: "muted" }, rows.size ? "no run matches the filters"
          : "no run yet: start one above")));
    }
    update();
  }
  function update() {
    for (const id of [...selected]) if (!rows.has(id)) selected.delete(id);
    compareButton.disabled = selected.size < 2;
    addTag.disabled = removeTag.disabled = selected.size === 0;
    compareButton.textContent = `Compare selected (${selected.size})`;
    count.textContent = `${tbody.querySelectorAll("tr[data-run]").length} of ${rows.size} runs`;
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
