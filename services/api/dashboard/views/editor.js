// #/runs/RUN/editor: the best individual's text, editable; the evolved and the edited one
// validated side by side on the same instances 0..N−1, and paired instance by instance.
import { api, flash } from "../api.js";
import { el, num } from "../dom.js";
import { successText } from "./run.js";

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
  // a tree is edited in its simplified form (no introns) when the method has one
  const code = method.code_views.includes("simplified") ? best.code_simplified : best.code;
  // a parameter vector is one short line; a tree takes the stylesheet's full height
  const text = el("textarea", { class: "code", id: "edited", spellcheck: "false",
    style: method.individual === "parameters" ? "min-height:5rem" : undefined });
  text.value = code;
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
         el("pre", { class: "code", id: "evolved" }, code)),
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
      el("dt", {}, "success rate (95 % CI)"),
      el("dd", { class: "big", "data-success": String(r.success_rate) }, successText(r)),
      el("dt", {}, "successes"), el("dd", {}, `${r.successes} of ${r.instances}`),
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
  /** "edited − evolved: −20 percentage points (McNemar exact p = 0.50, 5 paired
   * instances: not significant)", from the API's pairing of the two validations. */
  async function judge(edited, evolved) {
    const { comparisons } = await api(`/api/runs/${runId}/validations`);
    const pair = comparisons.find((c) => (c.a === edited.validation_id
      && c.b === evolved.validation_id) || (c.a === evolved.validation_id
      && c.b === edited.validation_id));
    const d = edited.result.success_rate - evolved.result.success_rate;
    const points = `${d > 0 ? "+" : d < 0 ? "−" : ""}${Math.abs(100 * d).toFixed(0)}`;
    const test = pair ? ` (McNemar exact p = ${pair.mcnemar_p.toFixed(2)}, ${pair.instances} `
      + `paired instances: ${pair.mcnemar_p < 0.05 ? "significant at 5 %" : "not significant"})`
      : "";
    verdict.dataset.p = pair ? String(pair.mcnemar_p) : "";
    verdict.textContent = `edited − evolved: ${points} percentage points${test}`;
  }
  go.addEventListener("click", async () => {
    const n = Number(instances.value);
    verdict.textContent = "";
    go.disabled = true;
    try {
      // the edited text first: refused (it does not parse), nothing is started
      const edited = await api(`/api/runs/${runId}/validations`, { method: "POST",
        body: { instances: n, controller: text.value } });
      const evolved = await api(`/api/runs/${runId}/validations`, { method: "POST",
        body: { instances: n, generation: best.generation } });
      const [a, b] = await Promise.all([poll(results.original, evolved),
                                        poll(results.edited, edited)]);
      if (a.result && b.result && ctx.alive) await judge(b, a);
    } catch (err) { flash(`validation refused:\n${err.message}`); }
    go.disabled = false;
  });
}
