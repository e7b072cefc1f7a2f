// #/campaigns: every campaign with its progress; #/campaigns/ID: one campaign followed live
// (runs done, evaluations/s, ETA), its trials, and its report (boxplots per cell, the
// p-value tables with significant cells marked) redrawn as trials finish. The report is
// the one `plumeforge campaign report` writes, served by GET /api/campaigns/ID/report, and
// the pairwise tests it ran (GET /api/campaigns/ID/stats). #/campaigns also has the form
// that starts one: a base template, a factor and its levels, trials, a few fields set in
// every cell, the compared metrics and the statistics' options.
import { api, flash } from "../api.js";
import { el, clock, num, pct, statusBadge } from "../dom.js";
import { addShownDownloads } from "../export.js";
import { checkAll, field, resolve, schema, showProblems } from "./start-form.js";

const REPORT_EVERY_MS = 10000; // the report is recomputed at most this often while live

const TESTS = { wilcoxon: "Wilcoxon signed-rank", paired_t: "paired t" };
/** A p-value as the report writes it (3 significant digits): 3.81e-03. */
const pValue = (p) => p.toExponential(2).replace(/e([+-])(\d)$/, (_, sign, d) => `e${sign}0${d}`);

const progressText = (p) => `${p.done} / ${p.total} runs done`
  + (p.failed ? `, ${p.failed} failed` : "") + (p.running ? `, ${p.running} running` : "");

export async function campaignsView(ctx) {
  const view = ctx.view;
  const tbody = el("tbody");
  view.append(el("h1", {}, "Campaigns"),
    el("section", { class: "card" },
      el("p", { class: "muted" }, "A campaign runs every cell of a grid of experiments in "
        + "paired trials and compares them as the thesis does. Start one above, with "
        + "`plumeforge campaign submit NAME` or with POST /api/campaigns (docs/campaigns.md)."),
      el("div", { class: "scroll" }, el("table", { id: "campaigns" },
        el("thead", {}, el("tr", {}, ...["Campaign", "Id", "State", "Runs", "Created"].map(
          (h, i) => el("th", { class: i === 3 ? "num" : undefined }, h)))), tbody))));
  addShownDownloads(view, { campaigns: "campaigns" });
  async function refresh() {
    const campaigns = await api("/api/campaigns");
    if (!ctx.alive) return;
    tbody.replaceChildren(...campaigns.map((c) => el("tr", { "data-campaign": c.campaign_id },
      el("td", {}, el("a", { href: `#/campaigns/${c.campaign_id}` }, c.name)),
      el("td", { class: "mono" }, c.campaign_id), el("td", {}, statusBadge(c.status)),
      el("td", { class: "num" }, `${c.progress.done} / ${c.progress.total}`),
      el("td", {}, clock(c.created_at)))));
    if (!campaigns.length) {
      tbody.append(el("tr", {}, el("td", { colspan: "5", class: "muted" }, "no campaign yet")));
    }
  }
  ctx.on("campaign_status", refresh);
  ctx.on("campaign_trial", refresh);
  await refresh();
  view.querySelector("section.card").before(el("section", { class: "card" },
    el("h2", {}, "Start a campaign"), await campaignForm()));
}

const SET_FIELDS = ["population", "generations", "evaluations", "validation_instances"];

/** The form that starts a campaign of one factor: its levels are the allowed values of
 * the experiment field (an enum: ticked; a number: typed, comma-separated). */
async function campaignForm() {
  const [exp, camp, templates] = await Promise.all([schema("experiment"), schema("campaign"),
                                                    api("/api/experiments")]);
  const props = exp.schema.properties, defs = exp.schema.$defs;
  const cs = camp.schema.properties;
  const own = (key, extra) => field(key, resolve(cs[key], camp.schema.$defs), extra);
  const name = own("name"), description = own("description"), trials = own("trials");
  const firstSeed = own("first_seed"), alpha = own("alpha");
  const normality = own("normality"), wilcoxon = own("wilcoxon");
  name.set("campaign");
  for (const f of [trials, firstSeed, alpha, normality, wilcoxon]) f.set(f.prop.default);
  const base = el("select", { name: "base", id: "campaign-base" }, ...templates.map((t) =>
    el("option", { value: t.name }, `${t.name} — ${t.method} ${t.environment}`)));
  base.value = templates.some((t) => t.name === "quick") ? "quick" : templates[0].name;
  // a factor is any field with a fixed set of values or a number (not free text)
  const factorKeys = Object.keys(props).filter((k) => {
    const p = resolve(props[k], defs);
    return p.enum || p.type === "integer" || p.type === "number";
  });
  const factor = el("select", { name: "factor", id: "campaign-factor" },
                    ...factorKeys.map((k) => el("option", { value: k }, k)));
  factor.value = "algorithm";
  const levelsBox = el("div", { class: "levels", id: "campaign-levels" });
  let levels = () => [];
  function showLevels() {
    const p = resolve(props[factor.value], defs);
    if (p.enum) {
      const boxes = p.enum.map((v, i) => el("input", { type: "checkbox", name: "level",
                                                      value: v, checked: i < 2 }));
      levelsBox.replaceChildren(el("span", { class: "muted" }, "levels"),
        ...boxes.map((b) => el("label", { class: "check" }, b, b.value)));
      levels = () => boxes.filter((b) => b.checked).map((b) => b.value);
    } else {
      const input = el("input", { name: "levels", placeholder: "e.g. 1, 3, 5" });
      levelsBox.replaceChildren(el("label", { class: "field" },
        `levels (comma-separated, ${p.minimum ?? "…"} … ${p.maximum ?? "…"})`, input));
      levels = () => input.value.split(",").map((v) => v.trim()).filter(Boolean).map(Number);
    }
  }
  factor.addEventListener("change", showLevels);
  showLevels();
  const sets = SET_FIELDS.map((k) => field(`set.${k}`, { ...resolve(props[k], defs),
                                                         nullable: true }, { label: k }));
  async function showBase() { // an empty box keeps the base's value, shown greyed
    const t = await api(`/api/experiments/${encodeURIComponent(base.value)}`);
    for (const f of sets) f.input.placeholder = String(t[f.key.slice(4)] ?? "");
  }
  base.addEventListener("change", () => showBase().catch((err) => flash(err.message)));
  await showBase();
  const metrics = Object.entries(camp.metrics).map(([k, label], i) => el("input", {
    type: "checkbox", name: "metric", value: k, checked: i === 0, title: label }));
  const problems = el("p", { class: "form-error", id: "campaign-problems", hidden: true });
  const size = el("span", { class: "muted", id: "campaign-size" });
  const fields = [name, description, trials, firstSeed, alpha, normality, wilcoxon, ...sets];

  function config() {
    const set = Object.fromEntries(sets.map((f) => [f.key.slice(4), f.get()])
      .filter(([, v]) => v !== null && v !== undefined));
    const chosen = metrics.filter((m) => m.checked).map((m) => m.value);
    return { name: name.get(), description: description.get() || "", base: base.value,
             set, factors: { [factor.value]: levels() }, trials: trials.get(),
             first_seed: firstSeed.get(), alpha: alpha.get(), normality: normality.get(),
             wilcoxon: wilcoxon.get(),
             compare: [{ factor: factor.value, ...(chosen.length ? { metrics: chosen } : {}) }] };
  }
  const form = el("form", { class: "start full", id: "campaign-form", novalidate: true,
    oninput: () => {
      const n = levels().length, t = trials.get();
      size.textContent = `${n} levels × ${t ?? "?"} trials = ${n * (t ?? 0)} runs`;
    },
    onsubmit: async (e) => {
      e.preventDefault();
      problems.hidden = true;
      if (!checkAll(fields)) return;
      try {
        const c = await api("/api/campaigns", { method: "POST", body: config() });
        flash(`campaign ${c.name} (${c.campaign_id}) started`, "info");
        location.hash = `#/campaigns/${c.campaign_id}`;
      } catch (err) {
        showProblems(err, fields, problems);
        flash(`the campaign was refused:\n${err.message}`);
      }
    } },
    el("div", { class: "form-row" }, name.box,
       el("label", { class: "field" }, "base template", base), trials.box, firstSeed.box,
       el("button", { class: "primary", type: "submit" }, "Start campaign"), size),
    el("div", { class: "form-row" }, description.box),
    el("fieldset", { class: "group" }, el("legend", {}, "factor"),
       el("label", { class: "field" }, "compare", factor), levelsBox),
    el("fieldset", { class: "group" }, el("legend", {}, "set in every cell"),
       ...sets.map((f) => f.box)),
    el("fieldset", { class: "group" }, el("legend", {}, "statistics"),
       el("div", { class: "levels" }, el("span", { class: "muted" }, "metrics"),
          ...metrics.map((m) => el("label", { class: "check", title: m.title }, m, m.value))),
       normality.box, wilcoxon.box, alpha.box),
    problems);
  form.dispatchEvent(new Event("input"));
  return form;
}

export async function campaignView(ctx, id) {
  const view = ctx.view;
  const base = `/api/campaigns/${encodeURIComponent(id)}`;
  const title = el("h1", {});
  const summary = el("dl", { class: "stats" });
  const bar = el("progress", { id: "campaign-progress", max: "1", value: "0" });
  const cancel = el("button", { type: "button", id: "cancel-campaign", onclick: ctx.guard(
    async () => {
      await api(`${base}/cancel`, { method: "POST" });
      flash("campaign cancelled", "info");
      await refresh();
    }) }, "Cancel");
  const links = el("p", { class: "links" },
    el("a", { href: `${base}/report`, target: "_blank", rel: "noopener" }, "Report (HTML)"),
    el("a", { href: `${base}/results.csv`, download: `${id}.csv`, id: "results-csv" },
       "Results (CSV)"),
    el("a", { href: `${base}/runs`, target: "_blank", rel: "noopener" }, "Trials (JSON)"),
    el("a", { href: `${base}/stats`, target: "_blank", rel: "noopener" }, "Statistics (JSON)"));
  const tbody = el("tbody");
  const report = el("iframe", { id: "campaign-report", class: "report", title: "report" });
  const testsBody = el("tbody");
  view.append(title, el("p", { class: "muted", id: "campaign-description" }),
    el("section", { class: "card" }, summary, bar, el("div", { class: "actions" }, cancel),
       links),
    el("section", { class: "card" }, el("h2", {}, "Report"),
       el("p", { class: "muted" }, "the statistics of the trials finished so far, redrawn "
         + "as trials finish"), report),
    el("section", { class: "card" }, el("h2", {}, "Pairwise tests"),
       el("p", { class: "muted" }, "the test the procedure chose for each pair of levels "
         + "(paired t when every level passed the normality test and Levene, else Wilcoxon "
         + "signed-rank), its two-sided p, Bonferroni's reading and A12"),
       el("div", { class: "scroll" }, el("table", { id: "campaign-tests" },
         el("thead", {}, el("tr", {}, ...["Metric", "Group", "Pair", "Test", "n", "p",
           "p (Bonferroni)", "Significant", "A12", "Note"].map((h, i) =>
           el("th", { class: i >= 4 && i <= 8 && i !== 7 ? "num" : undefined }, h)))),
         testsBody))),
    el("section", { class: "card" }, el("h2", {}, "Trials"),
      el("div", { class: "scroll" }, el("table", { id: "trials" },
        el("thead", {}, el("tr", {}, ...["Cell", "Trial", "Seed", "Run", "State",
          "Success rate", "Median duration (s)"].map((h, i) =>
          el("th", { class: i >= 5 ? "num" : undefined }, h)))), tbody))));

  addShownDownloads(view, { "campaign-tests": `${id}-tests`, trials: `${id}-trials` });
  let shownTrials = -1, lastReport = 0; // the trials the report on screen shows
  async function refresh() {
    const [c, rows] = await Promise.all([api(base), api(`${base}/runs`)]);
    if (!ctx.alive) return;
    const p = c.progress;
    title.replaceChildren(`Campaign ${c.name} `, statusBadge(c.status));
    view.querySelector("#campaign-description").textContent = c.config.description || "";
    summary.replaceChildren(...[["runs done", `${p.done} / ${p.total}`, "done"],
      ["failed", p.failed, "failed"], ["running", p.running, "running"],
      ["evaluations/s", num(p.evaluations_per_s, 0), "rate"],
      ["ETA", p.eta_s === null ? "—" : `${(p.eta_s / 60).toFixed(1)} min`, "eta"]].map(
      ([k, v, key]) => el("div", {}, el("dt", {}, k), el("dd", { "data-stat": key },
                                                       String(v)))));
    bar.max = String(Math.max(1, p.total));
    bar.value = String(p.done);
    bar.title = progressText(p);
    cancel.hidden = c.status !== "running";
    tbody.replaceChildren(...rows.map((r) => el("tr", { "data-run": r.run_id },
      el("td", {}, r.cell), el("td", { class: "num" }, String(r.trial)),
      el("td", { class: "num" }, String(r.seed)),
      el("td", {}, r.run_id ? el("a", { href: `#/runs/${r.run_id}` }, r.run_id) : "—"),
      el("td", {}, statusBadge(r.status)),
      el("td", { class: "num" }, pct(r.success_rate)),
      el("td", { class: "num" }, num(r.median_duration_s, 1)))));
    const finished = rows.filter((r) => r.status === "finished").length;
    // the report again when trials have finished since, at most every REPORT_EVERY_MS
    // while the campaign runs, and once more when it ends
    const due = finished !== shownTrials && (shownTrials < 0 || c.status !== "running"
                                              || Date.now() - lastReport >= REPORT_EVERY_MS);
    if (due) {
      shownTrials = finished;
      lastReport = Date.now();
      report.src = `${base}/report?trials=${finished}`;
      showTests(await api(`${base}/stats`));
    }
    view.dataset.trials = String(finished);
    view.dataset.status = c.status;
  }
  function showTests(analyses) {
    const rows = analyses.flatMap((a) => a.pairwise.map((r) => el("tr", {
      "data-metric": a.metric, "data-test": r.test },
      el("td", {}, a.metric),
      el("td", {}, Object.entries(a.group).map(([k, v]) => `${k}=${v}`).join(", ") || "all"),
      el("td", {}, `${r.a} vs ${r.b}`), el("td", {}, TESTS[r.test] || r.test),
      el("td", { class: "num" }, String(a.n)),
      el("td", { class: "num", "data-p": String(r.p) }, pValue(r.p)),
      el("td", { class: "num" }, pValue(r.p_adjusted)),
      el("td", {}, r.significant ? `yes (p < ${pValue(a.alpha_adjusted)})` : "no"),
      el("td", { class: "num" }, num(r.a12, 2)), el("td", { class: "muted" }, r.note))));
    testsBody.replaceChildren(...rows);
    if (!rows.length) {
      testsBody.append(el("tr", {}, el("td", { colspan: "10", class: "muted" },
        analyses.length ? "no pairwise test: the omnibus test did not reject, or too few "
          + "paired trials (the report's notes say which)" : "no trial finished yet")));
    }
  }
  const mine = (e) => (e.campaign_id === id ? refresh() : undefined);
  ctx.on("campaign_trial", mine);
  ctx.on("campaign_status", mine);
  ctx.every(5000, refresh); // ETA and running counts change between trials too
  await refresh();
}
