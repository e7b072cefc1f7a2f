// The run view's trajectory replay: the choice of a stored trajectory (the best of each
// generation, the final validation's episodes) and its replay over the instance's plume.
import { api } from "../api.js";
import { el } from "../dom.js";
import { COLOURBAR_CSS, ROBOT_COLOURS, Replay } from "../replay.js";

/** The panel's parts (`select`, `box`) and `load()`, which re-reads the stored list. */
export function trajectoryPanel(ctx, runId, exp, env) {
  const replayBox = el("div", { id: "replay-box" });
  const trajSelect = el("select", { id: "trajectory" });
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

  return { select: trajSelect, box: replayBox, load: loadTrajectories };
}
