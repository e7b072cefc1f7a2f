// #/runs/RUN/editor: the best individual's text, editable; the evolved and the edited one
// validated side by side on the same instances 0..N−1.
import { api, flash } from "../api.js";
import { el, num, pct } from "../dom.js";

export async function editorView(ctx, runId) {
  const view = ctx.view;
  const run = await api(`/api/runs/${runId}`);
  const exp = run.experiment;
  view.append(el("p", {}, el("a", { href: `#/runs/${runId}` }, `← ${run.name}`)),
              el("h1", {}, `Controller editor: ${run.name}`));
  if (!run.generations_done) {
    view.append(el("p", { class: "card" }, "This run has no committed generation yet."));
    return;
  }
  const best = await api(`/api/runs/${runId}/best`);
  const method = run.method; // the method's own view: what an individual is, how to edit it
  // a parameter vector is one short line; a tree takes the stylesheet's full height
  const text = el("textarea", { class: "code", id: "edited", spellcheck: "false",
    style: method.individual === "parameters" ? "min-height:5rem" : undefined });
  text.value = best.code;
  const instances = el("input", { type: "number", id: "instances", min: "1", max: "1000",
                                  value: String(Math.min(10, exp.validation_instances ?? 10)) });
  const go = el("button", { class: "primary", id: "validate" }, "Validate both");
  const results = { original: el("div", { class: "result", id: "result-original" }),
                    edited: el("div", { class: "result", id: "result-edited" }) };
  const verdict = el("p", { id: "verdict", class: "big" });
  view.append(
    el("p", { class: "muted" }, `${method.edit_hint}, then validate `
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
