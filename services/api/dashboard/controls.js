// The pause / resume / cancel buttons of a run (the runs list and the run view).
import { api, flash } from "./api.js";
import { el } from "./dom.js";

export const ACTIVE = ["queued", "running"];

/** The run's three buttons; `after` runs once an action was accepted. The buttons stay
 * the same elements for the page's life: `.update(run)` only sets which are enabled, so a
 * click is never lost to a re-render between generations. */
export function controlButtons(run, after) {
  let current = run;
  const act = (action) => async () => {
    try {
      await api(`/api/runs/${current.run_id}/${action}`, { method: "POST" });
      flash(`${action} sent to run ${current.name}`, "info");
      await after?.();
    } catch (err) { flash(`${action} refused: ${err.message}`); }
  };
  const button = (action, label) => el("button", { onclick: act(action),
                                                   "data-action": action }, label);
  const pause = button("pause", "Pause");
  const resume = button("resume", "Resume");
  const cancel = button("cancel", "Cancel");
  const box = el("span", { class: "actions" }, pause, resume, cancel);
  box.update = (r) => {
    current = r;
    pause.disabled = !ACTIVE.includes(r.status);
    resume.disabled = !["paused", "failed"].includes(r.status);  // from the last commit
    cancel.disabled = ![...ACTIVE, "paused"].includes(r.status);
  };
  box.update(run);
  return box;
}
