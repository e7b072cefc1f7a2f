// plumeforge dashboard: runs, a run's live curves, controller and trajectory replay, the
// controller editor, runs compared side by side, campaigns, and workers. Plain ES modules, no build step, no third-party code.
// Everything comes from the REST API; live updates come from one EventSource (/api/events).
// This module is the router: it reads the hash, gives the view a fresh context and tears
// the previous one down. Each view is its own module under views/.
import { flash } from "./api.js";
import { el } from "./dom.js";
import { connect, subscribe } from "./events.js";
import { campaignView, campaignsView } from "./views/campaigns.js";
import { compareView } from "./views/compare.js";
import { editorView } from "./views/editor.js";
import { runView } from "./views/run.js";
import { runsView } from "./views/runs.js";
import { workersView } from "./views/workers.js";

const view = document.getElementById("view");
let current = null; // the view on screen: {cleanups: [], alive: bool}

/** What a view gets: its own root element, and ways to listen or poll that stop with it.
 * A view still awaiting the API when the route changes writes only into its own root,
 * which is no longer in the page. */
function context(root) {
  const ctx = {
    view: root, alive: true, cleanups: [],
    // a failed update says so in the page, never as an unhandled rejection
    guard(fn) {
      return (...args) => {
        if (!ctx.alive) return;
        Promise.resolve().then(() => fn(...args)).catch((err) => {
          if (ctx.alive) flash(`could not update: ${err.message}`);
        });
      };
    },
    on(kind, fn) { ctx.cleanups.push(subscribe(kind, ctx.guard(fn))); },
    every(ms, fn) { const id = setInterval(ctx.guard(fn), ms);
                    ctx.cleanups.push(() => clearInterval(id)); },
    keep(thing) { ctx.cleanups.push(() => thing.destroy()); return thing; },
  };
  return ctx;
}

async function route() {
  if (current) { current.alive = false; current.cleanups.forEach((f) => f()); }
  const root = el("div", { class: "route" });
  const ctx = context(root);
  current = ctx;
  const hash = location.hash || "#/runs";
  const parts = hash.slice(2).split("/");
  for (const a of document.querySelectorAll("nav a[data-nav]")) {
    if (a.dataset.nav === parts[0]) a.setAttribute("aria-current", "page");
    else a.removeAttribute("aria-current");
  }
  view.replaceChildren(root);
  delete view.dataset.ready; // set to this route once its view has rendered
  view.dataset.view = parts[0] === "runs" && parts[1] ? (parts[2] || "run")
    : parts[0] === "campaigns" && parts[1] ? "campaign" : parts[0];
  try {
    if (parts[0] === "workers") await workersView(ctx);
    else if (parts[0] === "compare") await compareView(ctx, parts[1]);
    else if (parts[0] === "campaigns" && parts[1]) await campaignView(ctx, parts[1]);
    else if (parts[0] === "campaigns") await campaignsView(ctx);
    else if (parts[0] === "runs" && parts[1] && parts[2] === "editor") {
      await editorView(ctx, parts[1]);
    } else if (parts[0] === "runs" && parts[1]) await runView(ctx, parts[1]);
    else await runsView(ctx);
    if (ctx.alive) view.dataset.ready = hash;
  } catch (err) {
    if (ctx.alive) view.append(el("p", { class: "card" }, `Could not load: ${err.message}`));
  }
}

window.addEventListener("hashchange", route);
connect();
route();
