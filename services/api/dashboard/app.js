// plumeforge dashboard: runs, a run's live curves, controller and trajectory replay, the
// controller editor, and workers. Plain ES modules, no build step, no third-party code.
// Everything comes from the REST API; live updates come from one EventSource (/api/events).
import { LineChart } from "./chart.js";
import { COLOURBAR_CSS, ROBOT_COLOURS, Replay } from "./replay.js";

const view = document.getElementById("view");
const flashBox = document.getElementById("flash");
const tokenInput = document.getElementById("token");
const streamBadge = document.getElementById("stream");
const ACTIVE = ["queued", "running"];

// ---------------------------------------------------------------- small helpers
/** el("div", {class: "x", onclick: f}, child, "text", ...) */
function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else if (k === "dataset") Object.assign(node.dataset, v);
    else node.setAttribute(k, v === true ? "" : v);
  }
  node.append(...children.flat().filter((c) => c !== null && c !== undefined && c !== false));
  return node;
}

const num = (v, digits = 4) => (v === null || v === undefined || !Number.isFinite(v) ? "—"
  : Number(v).toFixed(digits));
const pct = (v) => (v === null || v === undefined ? "—" : `${(100 * v).toFixed(0)} %`);
const rate = (g) => (g && g.seconds > 0 ? g.evaluations / g.seconds : null);
const clock = (t) => (t ? new Date(t * 1000).toLocaleTimeString() : "—");

export class ApiError extends Error {
  constructor(status, body) {
    const detail = body?.detail;
    const text = Array.isArray(detail)
      ? detail.map((d) => `${(d.loc || []).join(".")}: ${d.msg}`).join("\n")
      : (detail || `HTTP ${status}`);
    super(text);
    this.status = status;
  }
}

/** JSON over fetch; mutating requests carry the token when one is entered. */
async function api(path, { method = "GET", body } = {}) {
  const headers = {};
  if (body !== undefined) headers["Content-Type"] = "application/json";
  const token = tokenInput.value.trim();
  if (token && method !== "GET") headers.Authorization = `Bearer ${token}`;
  const r = await fetch(path, { method, headers,
                                body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await r.text();
  const data = text ? JSON.parse(text) : null;
  if (!r.ok) throw new ApiError(r.status, data);
  return data;
}

function flash(message, kind = "error") {
  flashBox.textContent = message;
  flashBox.className = `flash ${kind === "error" ? "" : "info"}`;
  flashBox.hidden = false;
  clearTimeout(flash.timer);
  flash.timer = setTimeout(() => { flashBox.hidden = true; }, kind === "error" ? 12000 : 5000);
}

tokenInput.value = localStorage.getItem("plumeforge.token") || "";
tokenInput.addEventListener("change", () => localStorage.setItem("plumeforge.token",
                                                                  tokenInput.value.trim()));

// ---------------------------------------------------------------- live events
const bus = new EventTarget();
const KINDS = ["run_status", "generation", "worker_joined", "worker_left"];

function connect() {
  const source = new EventSource("/api/events");
  source.onopen = () => { streamBadge.dataset.state = "live"; streamBadge.textContent = "live"; };
  source.onerror = () => {
    streamBadge.dataset.state = "down"; streamBadge.textContent = "reconnecting…";
  };
  for (const kind of KINDS) {
    source.addEventListener(kind, (e) => {
      bus.dispatchEvent(new CustomEvent(kind, { detail: JSON.parse(e.data) }));
    });
  }
}

// ---------------------------------------------------------------- routing
let current = null; // the view on screen: {cleanups: [], alive: bool}

function context() {
  const ctx = {
    alive: true, cleanups: [],
    // a failed update says so in the page, never as an unhandled rejection
    guard(fn) {
      return (...args) => {
        if (!ctx.alive) return;
        Promise.resolve().then(() => fn(...args)).catch((err) => {
          if (ctx.alive) flash(`could not update: ${err.message}`);
        });
      };
    },
    on(kind, fn) {
      const run = ctx.guard(fn);
      const h = (e) => run(e.detail);
      bus.addEventListener(kind, h);
      ctx.cleanups.push(() => bus.removeEventListener(kind, h));
    },
    every(ms, fn) { const id = setInterval(ctx.guard(fn), ms);
                    ctx.cleanups.push(() => clearInterval(id)); },
    keep(thing) { ctx.cleanups.push(() => thing.destroy()); return thing; },
  };
  return ctx;
}

async function route() {
  if (current) { current.alive = false; current.cleanups.forEach((f) => f()); }
  const ctx = context();
  current = ctx;
  const hash = location.hash || "#/runs";
  const parts = hash.slice(2).split("/");
  for (const a of document.querySelectorAll("nav a[data-nav]")) {
    if (a.dataset.nav === parts[0]) a.setAttribute("aria-current", "page");
    else a.removeAttribute("aria-current");
  }
  view.replaceChildren();
  view.dataset.view = parts[0] === "runs" && parts[1] ? (parts[2] || "run") : parts[0];
  try {
    if (parts[0] === "workers") await workersView(ctx);
    else if (parts[0] === "runs" && parts[1] && parts[2] === "editor") {
      await editorView(ctx, parts[1]);
    } else if (parts[0] === "runs" && parts[1]) await runView(ctx, parts[1]);
    else await runsView(ctx);
    if (ctx.alive) view.dataset.ready = "1";
  } catch (err) {
    if (ctx.alive) view.append(el("p", { class: "card" }, `Could not load: ${err.message}`));
  }
}

// ---------------------------------------------------------------- shared pieces
function controlButtons(run, after) {
  const act = (action) => async () => {
    try {
      await api(`/api/runs/${run.run_id}/${action}`, { method: "POST" });
      flash(`${action} sent to run ${run.name}`, "info");
      await after?.();
    } catch (err) { flash(`${action} refused: ${err.message}`); }
  };
  return el("span", { class: "actions" },
    el("button", { onclick: act("pause"), disabled: !ACTIVE.includes(run.status),
                   "data-action": "pause" }, "Pause"),
    el("button", { onclick: act("resume"), disabled: run.status !== "paused",
                   "data-action": "resume" }, "Resume"),
    el("button", { onclick: act("cancel"),
                   disabled: ![...ACTIVE, "paused"].includes(run.status),
                   "data-action": "cancel" }, "Cancel"));
}

const statusBadge = (s) => el("span", { class: `status ${s}` }, s);

async function liveWorkers() {
  const w = await api("/api/workers?live=true");
  return w.workers.length;
}

// ---------------------------------------------------------------- runs view
async function runsView(ctx) {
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

// ---------------------------------------------------------------- run view

async function runView(ctx, runId) {
  let run = await api(`/api/runs/${runId}`);
  const exp = run.experiment;
  const gens = await api(`/api/runs/${runId}/generations`);
  const env = await api(`/api/environments/${exp.environment}`);
  const controllerText = exp.method === "ei" || exp.method === "idb" ? "parameters" : "controller";

  const head = el("div");
  const stats = el("dl", { class: "stats" });
  const charts = {
    fitness: el("canvas", { class: "chart", id: "chart-fitness" }),
    size: el("canvas", { class: "chart", id: "chart-size" }),
    diversity: el("canvas", { class: "chart", id: "chart-diversity" }),
    rate: el("canvas", { class: "chart", id: "chart-rate" }),
  };
  const sizeUnit = controllerText === "controller" ? "tree size (nodes)" : "genes";
  const c = {
    fitness: ctx.keep(new LineChart(charts.fitness, { xLabel: "generation",
      yLabel: exp.method === "idb" ? "detection-map RMSE (lower is better)"
        : `fitness ${exp.fitness} (lower is better)`, integerX: true,
      series: [{ name: "best" }, { name: "mean" }, { name: "median" }] })),
    size: ctx.keep(new LineChart(charts.size, { xLabel: "generation", yLabel: sizeUnit,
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
  let codeMode = "simplified";
  let best = null;
  const tabs = el("div", { class: "tabs" },
    ...["simplified", "plain"].map((m) => el("button", { "data-mode": m,
      "aria-pressed": String(m === codeMode),
      onclick: () => { codeMode = m; showCode(); } }, m)));
  const validationBox = el("div", { id: "validations" });
  const replayBox = el("div", { id: "replay-box" });
  const trajSelect = el("select", { id: "trajectory" });

  view.append(head, stats,
    el("section", { class: "grid" },
      ...Object.entries(charts).map(([k, cv]) => el("div", { class: "card" },
        el("h2", {}, { fitness: "Fitness", size: "Size", diversity: "Diversity",
                       rate: "Throughput" }[k]), cv))),
    el("section", { class: "card", style: "margin-top:1rem" },
      el("h2", {}, `Best ${controllerText} so far`), codeInfo,
      controllerText === "controller" ? tabs : null, codeBox,
      el("p", {}, el("a", { href: `#/runs/${runId}/editor`, id: "edit-link" },
                     "Edit its parameters and validate →"))),
    el("section", { class: "card" }, el("h2", {}, "Trajectory replay"),
      el("label", { class: "field" }, "trajectory", trajSelect), replayBox),
    el("section", { class: "card" }, el("h2", {}, "Validation"), validationBox));

  let workers = await liveWorkers(); // re-read on worker events only
  function renderHead() {
    const last = gens[gens.length - 1];
    head.replaceChildren(el("h1", {}, `${run.name} `, statusBadge(run.status)),
      el("p", { class: "muted" }, `${exp.method.toUpperCase()}${
        controllerText === "controller" ? ` ${exp.algorithm}` : ""} · `
        + `${exp.environment} / ${exp.start} · ${exp.robots} robot(s) · ${exp.fitness} × `
        + `${exp.evaluations} evaluations · population ${exp.population} · seed ${run.seed}`
        + ` · run ${run.run_id}`),
      controlButtons(run, refreshRun));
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
    codeBox.textContent = codeMode === "plain" ? best.code : best.code_simplified;
    codeInfo.textContent = `generation ${best.generation}, individual ${best.index}: fitness `
      + `${num(best.fitness)}, size ${best.size}`;
  }
  async function loadBest() {
    if (!run.generations_done) return;
    best = await api(`/api/runs/${runId}/best`);
    if (ctx.alive) showCode();
  }

  // --- replay
  const caches = { maps: new Map(), fils: new Map() };
  let replay = null;
  let userChose = false;
  async function loadTrajectories() {
    const list = await api(`/api/runs/${runId}/trajectories`);
    const chosen = trajSelect.value;
    trajSelect.replaceChildren(...list.slice().reverse().map((t) => el("option",
      { value: `${t.kind}/${t.generation}/${t.index}` },
      t.kind === "best" ? `best of generation ${t.generation}`
        : `validation of generation ${t.generation}, instance ${t.meta.instance_seed ?? t.index}`
          + (t.meta.success ? " (found)" : ""))));
    if (!list.length) {
      replayBox.replaceChildren(el("p", { class: "muted" }, "no trajectory stored yet"));
      return;
    }
    if (userChose && [...trajSelect.options].some((o) => o.value === chosen)) {
      trajSelect.value = chosen;
    } else if (!replay || !replay.playing) {
      const newest = list.filter((t) => t.kind === "best").pop() || list[list.length - 1];
      const value = `${newest.kind}/${newest.generation}/${newest.index}`;
      if (value !== replay?.key) { trajSelect.value = value; await showReplay(); }
      else trajSelect.value = value;
    } else trajSelect.value = chosen;
  }
  trajSelect.addEventListener("change", ctx.guard(() => {
    userChose = true;
    return showReplay();
  }));

  // best-of-generation trajectories store the steps run; validation ones the search time
  const stepsRun = (t) => t.meta.steps ?? (t.meta.time_s !== undefined
    ? Math.round(t.meta.time_s / env.dt_s) : t.points.length - 1);
  async function cached(map, key, path) {
    if (!map.has(key)) map.set(key, api(path));
    return map.get(key);
  }
  async function showReplay() {
    const key = trajSelect.value;
    const t = await api(`/api/runs/${runId}/trajectories/${key}`);
    const seed = t.meta.instance_seed ?? 0;
    const cell = env.arena.width_m / 80;
    const [map, fil] = await Promise.all([
      cached(caches.maps, seed, `/api/environments/${env.name}/map?seed=${seed}&cell_m=${cell}`),
      cached(caches.fils, seed, `/api/environments/${env.name}/filaments?seed=${seed}`)]);
    if (!ctx.alive || trajSelect.value !== key) return;
    replay?.destroy();
    const canvas = el("canvas", { class: "replay", id: "replay" });
    const scrub = el("input", { type: "range", min: "0", step: "1", id: "scrub",
                                "aria-label": "time" });
    const clockText = el("span", { id: "replay-time", class: "muted" });
    const playBtn = el("button", { id: "play" }, "Play");
    const speed = el("select", { id: "speed", "aria-label": "speed" },
      ...[1, 5, 20, 60].map((s) => el("option", { value: String(s), selected: s === 20 },
                                       `${s}× real time`)));
    const legend = el("ul", { class: "legend" },
      ...t.points[0].map((_, r) => el("li", {}, el("span", { class: "swatch",
        style: `background:${ROBOT_COLOURS[r % ROBOT_COLOURS.length]}` }), `robot ${r + 1}`)),
      el("li", {}, el("span", { class: "swatch", style: "border:2px solid #f0e442" }),
         "ring: the robot senses odour"),
      el("li", {}, el("span", { class: "swatch", style: "background:rgba(60,40,90,.35)" }),
         "live filaments of this frame"),
      el("li", {}, el("span", { class: "swatch", style: "border:2px dashed #00784f" }),
         `start region (${t.meta.start ?? exp.start})`),
      el("li", {}, "✕ source; dashed circle: success radius "
         + `${env.success_radius_m} m`),
      el("li", { style: "display:block" }, "time-averaged concentration (ng/m³, log scale)",
         el("div", { style: `height:12px;background:${COLOURBAR_CSS};margin-top:3px` }),
         el("div", { style: "display:flex;justify-content:space-between" },
            el("span", { "data-end": "min" }), el("span", { "data-end": "max" })),
      ),
      el("li", { class: "muted" }, `outcome: ${t.meta.success ? "source found" : "not found"}`
         + `, ${(stepsRun(t) * env.dt_s).toFixed(1)} s`));
    replayBox.replaceChildren(el("div", { class: "replay-wrap" },
      el("div", {}, canvas, el("div", { class: "controls" }, playBtn, speed, scrub, clockText)),
      legend));
    replay = new Replay(canvas, { env, map, filaments: fil, points: t.points,
                                  steps: stepsRun(t), start: t.meta.start ?? exp.start,
                                  onFrame: (rp) => {
                                    scrub.value = String(rp.frame);
                                    clockText.textContent = `t = ${(rp.frame * env.dt_s)
                                      .toFixed(1)} s / ${(rp.last * env.dt_s).toFixed(1)} s`;
                                    playBtn.textContent = rp.playing ? "Pause" : "Play";
                                  } });
    replay.key = key;
    replay.trajectory = t;
    window.plumeforgeReplay = replay;
    ctx.cleanups.push(() => replay?.destroy());
    const [lo, hi] = replay.range;
    legend.querySelector('[data-end="min"]').textContent = `≤ ${lo.toPrecision(2)}`;
    legend.querySelector('[data-end="max"]').textContent = hi.toPrecision(3);
    scrub.max = String(replay.last);
    replay.speed = Number(speed.value);
    speed.addEventListener("change", () => { replay.speed = Number(speed.value); });
    scrub.addEventListener("input", () => replay.seek(Number(scrub.value)));
    playBtn.addEventListener("click", () => (replay.playing ? replay.pause() : replay.play()));
    replay.draw();
  }

  async function loadValidations() {
    const v = await api(`/api/runs/${runId}/validations`);
    const rows = [
      ...v.stored.map((s) => ({ what: `final best (generation ${s.generation})`, ...s })),
      ...v.requested.filter((j) => j.status !== "running").map((j) => ({
        what: `${j.source} (requested)`, ...(j.result || {}), failed: j.error })),
    ];
    if (!rows.length) {
      validationBox.replaceChildren(el("p", { class: "muted" },
        run.status === "finished" ? "no validation stored"
          : "the final best is validated when the run finishes"));
      return;
    }
    validationBox.replaceChildren(el("div", { class: "scroll" }, el("table", {},
      el("thead", {}, el("tr", {}, ...["validated", "instances", "success rate",
        "mean time to source (s)", "median time (s)"].map((h) => el("th", {}, h)))),
      el("tbody", {}, ...rows.map((r) => el("tr", {}, el("td", {}, r.what),
        el("td", {}, String(r.instances ?? "—")),
        el("td", { "data-col": "success" }, r.failed ? `failed: ${r.failed}` : pct(r.success_rate)),
        el("td", {}, num(r.mean_duration_s, 1)), el("td", {}, num(r.median_duration_s, 1))))))));
  }

  renderHead();
  drawCharts();
  await Promise.all([loadBest(), loadTrajectories(), loadValidations()]);
  const shown = {}; // generation -> epoch seconds it was drawn, for those that came live
  window.plumeforgeShown = shown;

  ctx.on("generation", async (g) => {
    if (g.run_id !== runId || gens.some((x) => x.generation === g.generation)) return;
    const lastKnown = gens.length ? gens[gens.length - 1].generation : -1;
    if (g.generation > lastKnown + 1) { // missed while loading: fetch the gap
      const gap = await api(`/api/runs/${runId}/generations?after=${lastKnown}`);
      for (const x of gap) if (!gens.some((y) => y.generation === x.generation)) gens.push(x);
    }
    if (!gens.some((x) => x.generation === g.generation)) gens.push(g);
    gens.sort((a, b) => a.generation - b.generation);
    run = { ...run, generations_done: Math.max(run.generations_done, g.generation + 1),
            best_fitness: run.best_fitness === null ? g.best_fitness
              : Math.min(run.best_fitness, g.best_fitness) };
    drawCharts();
    shown[g.generation] = Date.now() / 1000; // when it reached the screen (read by tests)
    renderHead();
    if (!best || g.best_fitness <= best.fitness) await loadBest();
    await loadTrajectories();
  });
  ctx.on("run_status", async (s) => {
    if (s.run_id !== runId) return;
    await refreshRun();
    if (s.status === "finished") { await loadValidations(); await loadTrajectories(); }
  });
  const onWorkers = async () => { workers = await liveWorkers(); renderHead(); };
  ctx.on("worker_joined", onWorkers);
  ctx.on("worker_left", onWorkers);
}

// ---------------------------------------------------------------- controller editor
async function editorView(ctx, runId) {
  const run = await api(`/api/runs/${runId}`);
  const exp = run.experiment;
  view.append(el("p", {}, el("a", { href: `#/runs/${runId}` }, `← ${run.name}`)),
              el("h1", {}, `Controller editor: ${run.name}`));
  if (!run.generations_done) {
    view.append(el("p", { class: "card" }, "This run has no committed generation yet."));
    return;
  }
  const best = await api(`/api/runs/${runId}/best`);
  const infotaxis = exp.method === "ei" || exp.method === "idb";
  const text = el("textarea", { class: "code", id: "edited", spellcheck: "false",
                                style: infotaxis ? "min-height:5rem" : undefined });
  text.value = best.code;
  const instances = el("input", { type: "number", id: "instances", min: "1", max: "1000",
                                  value: String(Math.min(10, exp.validation_instances ?? 10)) });
  const go = el("button", { class: "primary", id: "validate" }, "Validate both");
  const results = { original: el("div", { class: "result", id: "result-original" }),
                    edited: el("div", { class: "result", id: "result-edited" }) };
  const verdict = el("p", { id: "verdict", class: "big" });
  view.append(
    el("p", { class: "muted" }, (infotaxis
      ? "Change Infotaxis's parameters (Df in m²/s, R in 1/s, tau in s), then validate "
      : "Change any parameter (or the tree itself) in the thesis's notation, then validate ")
      + "the evolved and the edited controller on the same instances 0..N−1 "
      + `of ${exp.environment} / ${exp.start}.`),
    el("div", { class: "controls card" }, el("label", { class: "field" },
      "validation instances (N)", instances), go, verdict),
    el("section", { class: "two" },
      el("div", { class: "card" }, el("h2", {}, `Evolved: best of generation ${best.generation}`
        + ` (fitness ${num(best.fitness)})`), results.original,
         el("pre", { class: "code" }, best.code)),
      el("div", { class: "card" }, el("h2", {}, "Edited"), results.edited, text)));

  function show(box, job) {
    if (job.status === "running") {
      box.replaceChildren(el("p", { class: "muted" },
                             `validating on ${job.instances} instances…`));
      return;
    }
    if (job.status === "failed") {
      box.replaceChildren(el("p", {}, `validation failed: ${job.error}`));
      return;
    }
    const r = job.result;
    box.replaceChildren(el("dl", {},
      el("dt", {}, "success rate"),
      el("dd", { class: "big", "data-success": String(r.success_rate) }, pct(r.success_rate)),
      el("dt", {}, "instances"), el("dd", {}, String(r.instances)),
      el("dt", {}, "mean time to source"), el("dd", {}, `${num(r.mean_duration_s, 1)} s`),
      el("dt", {}, "median time to source"), el("dd", {}, `${num(r.median_duration_s, 1)} s`),
      el("dt", {}, "times of the successes"),
      el("dd", {}, r.durations_s.length ? r.durations_s.map((d) => d.toFixed(0)).join(", ")
        + " s" : "—")));
  }
  async function poll(box, job) {
    show(box, job);
    while (ctx.alive && job.status === "running") {
      await new Promise((ok) => setTimeout(ok, 400));
      job = await api(`/api/runs/${runId}/validations/${job.validation_id}`);
      if (ctx.alive) show(box, job);
    }
    return job;
  }
  go.addEventListener("click", async () => {
    const n = Number(instances.value);
    verdict.textContent = "";
    go.disabled = true;
    try {
      const bodies = { original: { instances: n, generation: best.generation },
                       edited: { instances: n, controller: text.value } };
      const started = await Promise.all(["original", "edited"].map((k) =>
        api(`/api/runs/${runId}/validations`, { method: "POST", body: bodies[k] })));
      const [a, b] = await Promise.all([poll(results.original, started[0]),
                                        poll(results.edited, started[1])]);
      if (a.result && b.result) {
        const d = b.result.success_rate - a.result.success_rate;
        verdict.textContent = `edited − evolved: ${d >= 0 ? "+" : ""}${(100 * d).toFixed(0)} `
          + "percentage points";
      }
    } catch (err) { flash(`validation refused:\n${err.message}`); }
    go.disabled = false;
  });
}

// ---------------------------------------------------------------- workers view
async function workersView(ctx) {
  const summary = el("dl", { class: "stats" });
  const tbody = el("tbody");
  const canvas = el("canvas", { class: "chart", id: "chart-workers" });
  const log = el("ol", { class: "log", id: "worker-log" });
  view.append(el("h1", {}, "Workers"), summary,
    el("section", { class: "card" }, el("h2", {}, "Throughput"), canvas,
       el("p", { class: "muted" }, "evaluations finished per second, from the workers' "
         + "counts sampled every 2 s while this page is open")),
    el("section", { class: "card" }, el("div", { class: "scroll" }, el("table", { id: "workers" },
      el("thead", {}, el("tr", {}, ...["Worker", "Host", "Processes", "Evaluations",
        "Mean evaluations/s", "Jobs in flight", "Joined", "Left"].map((h, i) =>
        el("th", { class: i >= 2 && i <= 5 ? "num" : undefined }, h)))), tbody))),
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
      ["jobs in flight", w.jobs_in_flight, "in-flight"]].map(([k, v, id]) =>
      el("div", {}, el("dt", {}, k), el("dd", { "data-stat": id }, String(v)))));
    tbody.replaceChildren(...w.workers.map((x) => el("tr",
      { "data-worker": x.worker_id, "data-live": String(x.live) },
      el("td", {}, x.worker_id), el("td", {}, x.host),
      el("td", { class: "num" }, String(x.processes)),
      el("td", { class: "num" }, String(x.evaluations)),
      el("td", { class: "num" }, num(x.throughput_evals_per_s, 0)),
      el("td", { class: "num" }, String(x.jobs_in_flight)),
      el("td", {}, clock(x.joined_at)), el("td", {}, x.live ? "live" : clock(x.left_at)))));
    if (!w.workers.length) {
      tbody.append(el("tr", {}, el("td", { colspan: "8", class: "muted" },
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
  const note = (kind) => (e) => {
    log.prepend(el("li", { "data-kind": kind }, `${new Date().toLocaleTimeString()} — `
                   + `${e.worker_id} ${kind === "worker_joined" ? "joined" : "left"}`));
    return refresh();
  };
  ctx.on("worker_joined", note("worker_joined"));
  ctx.on("worker_left", note("worker_left"));
  ctx.every(2000, refresh);
  await refresh();
}

window.addEventListener("hashchange", route);
connect();
route();
