// The pause / resume / cancel buttons of a run (the runs list and the run view).
import { api, flash } from "./api.js";
import { el } from "./dom.js";

export const ACTIVE = ["queued", "running"];

/** The run's three buttons; `after` runs once an action was accepted. */
export function controlButtons(run, after) {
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
