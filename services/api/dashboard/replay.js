// Trajectory replay: the robots of one stored trajectory animated over the instance's
// time-averaged concentration map, with that frame's live filaments, the obstacles, the
// start regions and the source. World metres map to canvas pixels with y up.
import { fmt, ticks } from "./chart.js";

export const ROBOT_COLOURS = ["#0072b2", "#009e73", "#cc79a7", "#56b4e9", "#d55e00",
                              "#7f6d00", "#000000", "#e69f00"];
// white → yellow → orange → red → dark red: concentration (log scale)
const STOPS = [[255, 255, 255], [255, 237, 160], [254, 178, 76], [240, 59, 32], [128, 0, 38]];
export const COLOURBAR_CSS = `linear-gradient(to right, ${STOPS.map(
  (s) => `rgb(${s.join(",")})`).join(", ")})`;

function colour(t) {
  const u = Math.min(1, Math.max(0, t)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(u)), f = u - i;
  return STOPS[i].map((c, k) => Math.round(c + (STOPS[i + 1][k] - c) * f));
}

/** Log-scale range of a concentration map: [lo, hi] in ng/m³ (lo = hi/1e4 at least). */
export function mapRange(rows) {
  let hi = 0;
  for (const row of rows) for (const v of row) if (v > hi) hi = v;
  return [Math.max(hi * 1e-4, 1e-6), Math.max(hi, 1e-6)];
}

export class Replay {
  /**
   * env: environment config JSON; map: /map JSON; filaments: /filaments JSON;
   * points: [steps][robots][x_m, y_m, sensing]; steps: steps the episode ran;
   * start: the name of the start region set (drawn dashed).
   */
  constructor(canvas, { env, map, filaments, points, steps, start, onFrame }) {
    this.canvas = canvas;
    this.env = env; this.map = map; this.fil = filaments; this.points = points;
    this.last = Math.max(0, Math.min(points.length - 1, steps ?? points.length - 1));
    this.dt = env.dt_s;
    this.frame = 0; this.speed = 20; this.playing = false; this.onFrame = onFrame;
    this.drawn = []; this.startName = start;
    this.background = this.renderMap();
    const W = env.arena.width_m, H = env.arena.height_m;
    canvas.style.aspectRatio = `${W + 0.12 * W} / ${H + 0.12 * W}`;
    this.observer = new ResizeObserver(() => this.draw());
    this.observer.observe(canvas);
  }

  destroy() { this.pause(); this.observer.disconnect(); }

  renderMap() {
    const rows = this.map.mean_concentration, ny = rows.length, nx = rows[0].length;
    const [lo, hi] = mapRange(rows);
    this.range = [lo, hi];
    const off = document.createElement("canvas");
    off.width = nx; off.height = ny;
    const g = off.getContext("2d"), img = g.createImageData(nx, ny);
    const span = Math.log10(hi / lo) || 1;
    for (let iy = 0; iy < ny; iy++) {
      for (let ix = 0; ix < nx; ix++) {
        const v = rows[iy][ix];
        const t = v > lo ? Math.log10(v / lo) / span : 0;
        const [r, gg, b] = colour(t);
        const k = 4 * ((ny - 1 - iy) * nx + ix); // row 0 of the map is y = 0 (bottom)
        img.data[k] = r; img.data[k + 1] = gg; img.data[k + 2] = b; img.data[k + 3] = 255;
      }
    }
    g.putImageData(img, 0, 0);
    return off;
  }

  /** The pixel transform for the current canvas size. */
  layout() {
    const c = this.canvas, w = c.clientWidth, h = c.clientHeight;
    const W = this.env.arena.width_m, H = this.env.arena.height_m;
    const left = 46, bottom = 38, top = 8, right = 10;
    const s = Math.min((w - left - right) / W, (h - top - bottom) / H);
    return { w, h, s, left, top, W, H,
             X: (x) => left + x * s, Y: (y) => top + (H - y) * s };
  }

  seek(frame) {
    this.frame = Math.max(0, Math.min(this.last, Math.round(frame)));
    this.draw();
  }

  play() {
    if (this.playing) return;
    if (this.frame >= this.last) this.frame = 0;
    this.playing = true;
    let prev = performance.now(), carry = 0;
    const tick = (now) => {
      if (!this.playing) return;
      carry += ((now - prev) / 1000) * this.speed / this.dt;
      prev = now;
      const step = Math.floor(carry);
      if (step > 0) { carry -= step; this.seek(this.frame + step); }
      if (this.frame >= this.last) { this.pause(); return; }
      this.raf = requestAnimationFrame(tick);
    };
    this.raf = requestAnimationFrame(tick);
    this.onFrame?.(this);
  }

  pause() {
    this.playing = false;
    if (this.raf) cancelAnimationFrame(this.raf);
    this.onFrame?.(this);
  }

  draw() {
    const c = this.canvas, dpr = window.devicePixelRatio || 1;
    const L = this.layout();
    if (!L.w || !L.h || L.s <= 0) return;
    c.width = Math.round(L.w * dpr); c.height = Math.round(L.h * dpr);
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, L.w, L.h);
    const { X, Y, s } = L;
    g.imageSmoothingEnabled = true;
    g.drawImage(this.background, X(0), Y(L.H), L.W * s, L.H * s);
    this.drawAxes(g, L);
    // start regions (dashed) and obstacles (grey)
    const start = this.env.start_regions?.[this.startName] || [];
    g.setLineDash([5, 4]); g.strokeStyle = "#00784f"; g.lineWidth = 1.5;
    for (const r of start) {
      g.strokeRect(X(r.x_min), Y(r.y_max), (r.x_max - r.x_min) * s, (r.y_max - r.y_min) * s);
    }
    g.setLineDash([]);
    g.fillStyle = "#6b7480";
    for (const o of this.env.arena.obstacles) {
      if (o.kind === "circle") {
        g.beginPath(); g.arc(X(o.x), Y(o.y), o.radius_m * s, 0, 2 * Math.PI); g.fill();
      } else {
        g.fillRect(X(o.x_min), Y(o.y_max), (o.x_max - o.x_min) * s, (o.y_max - o.y_min) * s);
      }
    }
    // this frame's filaments
    const f = this.fil, k = Math.min(f.frames - 1, Math.floor(this.frame / f.stride));
    g.fillStyle = "rgba(60, 40, 90, 0.16)"; g.strokeStyle = "rgba(60, 40, 90, 0.55)";
    g.lineWidth = 1;
    this.drawnFilaments = f.offsets[k + 1] - f.offsets[k];
    for (let i = f.offsets[k]; i < f.offsets[k + 1]; i++) {
      g.beginPath(); g.arc(X(f.x[i]), Y(f.y[i]), Math.max(1.5, f.r[i] * s), 0, 2 * Math.PI);
      g.fill(); g.stroke();
    }
    // the source and its success radius
    for (const [sx, sy] of this.map.sources) {
      g.setLineDash([3, 3]); g.strokeStyle = "#17212b"; g.lineWidth = 1.2;
      g.beginPath(); g.arc(X(sx), Y(sy), this.env.success_radius_m * s, 0, 2 * Math.PI);
      g.stroke(); g.setLineDash([]);
      g.lineWidth = 2.5; g.beginPath();
      g.moveTo(X(sx) - 7, Y(sy) - 7); g.lineTo(X(sx) + 7, Y(sy) + 7);
      g.moveTo(X(sx) + 7, Y(sy) - 7); g.lineTo(X(sx) - 7, Y(sy) + 7); g.stroke();
    }
    // paths so far and the robots now
    const robots = this.points[0].length;
    const radius = Math.max(5, this.env.robot.radius_m * s);
    this.drawn = [];
    for (let r = 0; r < robots; r++) {
      const col = ROBOT_COLOURS[r % ROBOT_COLOURS.length];
      g.strokeStyle = col; g.lineWidth = 1.6; g.globalAlpha = 0.8; g.beginPath();
      for (let t = 0; t <= this.frame; t++) {
        const [x, y] = this.points[t][r];
        if (t) g.lineTo(X(x), Y(y)); else g.moveTo(X(x), Y(y));
      }
      g.stroke(); g.globalAlpha = 1;
      const [x, y, sensing] = this.points[this.frame][r];
      g.fillStyle = col; g.strokeStyle = sensing > 0 ? "#f0e442" : "#ffffff"; g.lineWidth = 2;
      g.beginPath(); g.arc(X(x), Y(y), radius, 0, 2 * Math.PI); g.fill(); g.stroke();
      this.drawn.push({ robot: r, x_m: x, y_m: y, px: X(x), py: Y(y), colour: col });
    }
    c.dataset.frame = String(this.frame);
    this.onFrame?.(this);
  }

  drawAxes(g, L) {
    const { X, Y } = L;
    g.strokeStyle = "#5b6675"; g.fillStyle = "#5b6675"; g.lineWidth = 1;
    g.font = "12px system-ui, sans-serif";
    g.strokeRect(X(0), Y(L.H), L.W * L.s, L.H * L.s);
    g.textAlign = "center"; g.textBaseline = "top";
    for (const v of ticks(0, L.W, 6)) {
      g.beginPath(); g.moveTo(X(v), Y(0)); g.lineTo(X(v), Y(0) + 4); g.stroke();
      g.fillText(fmt(v), X(v), Y(0) + 6);
    }
    g.fillStyle = "#1d232b"; g.fillText("x (m), wind blows towards +x", X(L.W / 2), Y(0) + 21);
    g.fillStyle = "#5b6675"; g.textAlign = "right"; g.textBaseline = "middle";
    for (const v of ticks(0, L.H, 6)) {
      g.beginPath(); g.moveTo(X(0) - 4, Y(v)); g.lineTo(X(0), Y(v)); g.stroke();
      g.fillText(fmt(v), X(0) - 6, Y(v));
    }
    g.save(); g.translate(11, Y(L.H / 2)); g.rotate(-Math.PI / 2); g.textAlign = "center";
    g.fillStyle = "#1d232b"; g.fillText("y (m)", 0, 0); g.restore();
  }
}
