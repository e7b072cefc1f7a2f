// #/campaigns: every campaign with its progress; #/campaigns/ID: one campaign followed live
// (runs done, evaluations/s, ETA), its trials, and its report (boxplots per cell, the
// p-value tables with significant cells marked) redrawn as trials finish. The report is
// the one `plumeforge campaign report` writes, served by GET /api/campaigns/ID/report.
import { api, flash } from "../api.js";
import { el, clock, num, pct, statusBadge } from "../dom.js";

const REPORT_EVERY_MS = 10000; // the report is recomputed at most this often while live

const progressText = (p) => `${p.done} / ${p.total} runs done`
  + (p.failed ? `, ${p.failed} failed` : "") + (p.running ? `, ${p.running} running` : "");

export async function campaignsView(ctx) {
  const view = ctx.view;
  const tbody = el("tbody");
  view.append(el("h1", {}, "Campaigns"),
    el("section", { class: "card" },
      el("p", { class: "muted" }, "A campaign runs every cell of a grid of experiments in "
        + "paired trials and compares them as the thesis does. Start one with `plumeforge "
        + "campaign submit NAME` or POST /api/campaigns (docs/campaigns.md)."),
      el("div", { class: "scroll" }, el("table", { id: "campaigns" },
        el("thead", {}, el("tr", {}, ...["Campaign", "Id", "State", "Runs", "Created"].map(
          (h, i) => el("th", { class: i === 3 ? "num" : undefined }, h)))), tbody))));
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
  view.append(title, el("p", { class: "muted", id: "campaign-description" }),
    el("section", { class: "card" }, summary, bar, el("div", { class: "actions" }, cancel),
       links),
    el("section", { class: "card" }, el("h2", {}, "Report"),
       el("p", { class: "muted" }, "the statistics of the trials finished so far, redrawn "
         + "as trials finish"), report),
    el("section", { class: "card" }, el("h2", {}, "Trials"),
      el("div", { class: "scroll" }, el("table", { id: "trials" },
        el("thead", {}, el("tr", {}, ...["Cell", "Trial", "Seed", "Run", "State",
          "Success rate", "Median duration (s)"].map((h, i) =>
          el("th", { class: i >= 5 ? "num" : undefined }, h)))), tbody))));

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
    }
    view.dataset.trials = String(finished);
    view.dataset.status = c.status;
  }
  const mine = (e) => (e.campaign_id === id ? refresh() : undefined);
  ctx.on("campaign_trial", mine);
  ctx.on("campaign_status", mine);
  ctx.every(5000, refresh); // ETA and running counts change between trials too
  await refresh();
}
