// Line charts on a <canvas>: axes with ticks, axis titles with units, a legend.
// Redrawn on resize (ResizeObserver) and whenever the data changes (setData).
// The first time a chart is drawn in the page it puts its own toolbar right before its
// canvas, so every view's charts have it: hover values, drag-to-zoom on x (double-click
// or "reset zoom" restores), a log y axis, and PNG / SVG / CSV / JSON downloads. One
// layout is drawn by two pens, the canvas and an SVG document, so the SVG is the chart.
import { el } from "./dom.js";
import { download, slug, tableDownloads } from "./export.js";

export const COLOURS = ["#0072b2", "#e69f00", "#009e73", "#d55e00", "#cc79a7", "#56b4e9",
                        "#7f6d00", "#000000"];
const FONT = "12px system-ui, sans-serif";
const INK = "#1d232b", MUTED = "#5b6675", GRID = "#e3e7ec";

/** "Nice" tick values inside [lo, hi] (about `count` of them); with `cover`, the first
 * and last ticks are the nice values just outside, so an axis can end on them. */
export function ticks(lo, hi, count = 5, cover = false) {
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) return [];
  if (hi - lo < 1e-12) { const d = Math.abs(lo) * 0.05 || 1; lo -= d; hi += d; }
  const raw = (hi - lo) / Math.max(1, count);
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const out = [];
  const first = (cover ? Math.floor(lo / step + 1e-9) : Math.ceil(lo / step - 1e-9)) * step;
  const last = cover ? Math.ceil(hi / step - 1e-9) * step : hi;
  for (let v = first; v <= last + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return out;
}

/** Ticks of a log axis covering [lo, hi] (both > 0): the powers of 10 (every n-th of
 * them for a wide range), with 2 and 5 in between when the range spans two decades or
 * less; the first and last ticks enclose the range. */
export function logTicks(lo, hi, count = 5) {
  if (!(lo > 0) || !(hi > 0) || !Number.isFinite(lo) || !Number.isFinite(hi)) return [];
  if (hi / lo < 1 + 1e-9) { lo /= 1.1; hi *= 1.1; }
  const nice = (v) => Number(v.toPrecision(12));
  let a = Math.floor(Math.log10(lo) + 1e-9), b = Math.ceil(Math.log10(hi) - 1e-9);
  if (b - a <= 2) {
    const all = [];
    for (let k = a; k <= b; k++) for (const m of [1, 2, 5]) all.push(nice(m * 10 ** k));
    const i = all.findLastIndex((v) => v <= lo * (1 + 1e-9));
    const j = all.findIndex((v) => v >= hi * (1 - 1e-9));
    return all.slice(i, j + 1);
  }
  const step = Math.ceil((b - a) / Math.max(1, count)); // decades per tick
  a = Math.floor(a / step) * step; b = Math.ceil(b / step) * step;
  const out = [];
  for (let k = a; k <= b; k += step) out.push(nice(10 ** k));
  return out;
}

/** A tick label: few digits, no float noise. */
export function fmt(v) {
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(1);
  if (a >= 100) return v.toFixed(0);
  return String(Number(v.toPrecision(3)));
}

/** A value in the hover box: five significant digits. */
export function fmtValue(v) {
  if (!finite(v)) return "—";
  const a = Math.abs(v);
  if (a !== 0 && (a >= 1e6 || a < 1e-4)) return v.toExponential(4);
  return String(Number(v.toPrecision(5)));
}

/** Labels of evenly spaced ticks: all with the decimals their step needs, so ticks close
 * together (a curve varying in its fourth digit) still read apart. */
function tickLabels(vs) {
  const big = Math.max(0, ...vs.map(Math.abs));
  if (vs.length < 2 || big >= 1e6 || big < 1e-3) return vs.map(fmt);
  const step = Math.abs(vs[1] - vs[0]);
  let d = 0;
  while (d < 12 && Math.abs(step * 10 ** d - Math.round(step * 10 ** d)) > 1e-6) d++;
  return vs.map((v) => (v === 0 ? "0" : v.toFixed(d)));
}

const finite = (y) => y !== null && y !== undefined && Number.isFinite(y);

function extent(values) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) { if (v < lo) lo = v; if (v > hi) hi = v; }
  return [lo, hi];
}

/** Draws on a canvas 2D context (in CSS pixels). */
class CanvasPen {
  constructor(g) { this.g = g; g.font = FONT; }
  measure(s) { return this.g.measureText(s).width; }
  rect(x, y, w, h, fill) { this.g.fillStyle = fill; this.g.fillRect(x, y, w, h); }
  path(segments, colour, width) {
    const g = this.g;
    g.strokeStyle = colour; g.lineWidth = width; g.lineJoin = "round";
    g.beginPath();
    for (const seg of segments) seg.forEach(([x, y], i) => (i ? g.lineTo(x, y) : g.moveTo(x, y)));
    g.stroke();
  }
  dots(points, r, fill) {
    const g = this.g;
    g.fillStyle = fill;
    for (const [x, y] of points) { g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI); g.fill(); }
  }
  text(s, x, y, { align = "center", baseline = "middle", colour = INK, rotate = 0 } = {}) {
    const g = this.g;
    g.save(); g.translate(x, y); g.rotate((rotate * Math.PI) / 180);
    g.fillStyle = colour; g.textAlign = align; g.textBaseline = baseline;
    g.fillText(s, 0, 0); g.restore();
  }
  clip(x, y, w, h, draw) {
    const g = this.g;
    g.save(); g.beginPath(); g.rect(x, y, w, h); g.clip(); draw(); g.restore();
  }
}

const esc = (s) => String(s).replace(/[&<>"']/g, (ch) => `&#${ch.charCodeAt(0)};`);
const n2 = (v) => String(Math.round(v * 100) / 100);

/** Writes the same drawing as an SVG document; text is measured by the canvas's font. */
class SvgPen {
  constructor(measure) { this.measure = measure; this.out = []; this.clips = 0; }
  rect(x, y, w, h, fill) {
    this.out.push(`<rect x="${n2(x)}" y="${n2(y)}" width="${n2(w)}" height="${n2(h)}" `
      + `fill="${fill}"/>`);
  }
  path(segments, colour, width, name) {
    const d = segments.map((seg) => seg.map(([x, y], i) => `${i ? "L" : "M"}${n2(x)} ${n2(y)}`)
      .join("")).join("");
    this.out.push(`<path${name === undefined ? "" : ` data-series="${esc(name)}"`} d="${d}" `
      + `fill="none" stroke="${colour}" stroke-width="${width}" stroke-linejoin="round"/>`);
  }
  dots(points, r, fill) {
    for (const [x, y] of points) {
      this.out.push(`<circle cx="${n2(x)}" cy="${n2(y)}" r="${r}" fill="${fill}"/>`);
    }
  }
  text(s, x, y, { align = "center", baseline = "middle", colour = INK, rotate = 0 } = {}) {
    const anchor = { left: "start", right: "end", center: "middle" }[align];
    const base = { middle: "central", top: "hanging" }[baseline];
    const turn = rotate ? ` transform="rotate(${rotate} ${n2(x)} ${n2(y)})"` : "";
    this.out.push(`<text x="${n2(x)}" y="${n2(y)}" text-anchor="${anchor}" `
      + `dominant-baseline="${base}" fill="${colour}"${turn}>${esc(s)}</text>`);
  }
  clip(x, y, w, h, draw) {
    const id = `plot-${++this.clips}`;
    this.out.push(`<clipPath id="${id}"><rect x="${n2(x)}" y="${n2(y)}" width="${n2(w)}" `
      + `height="${n2(h)}"/></clipPath><g clip-path="url(#${id})">`);
    draw();
    this.out.push("</g>");
  }
  document(w, h) {
    return `<?xml version="1.0" encoding="UTF-8"?>\n<svg xmlns="http://www.w3.org/2000/svg" `
      + `width="${w}" height="${h}" viewBox="0 0 ${w} ${h}" font-family="system-ui, sans-serif" `
      + `font-size="12">\n${this.out.join("\n")}\n</svg>\n`;
  }
}

export class LineChart {
  /** opts: {xLabel, yLabel, series: [{name, colour?}], yMin?, yMax?, integerX?, name?}
   * (`name` names the downloaded files; by default the canvas's id, else the y label) */
  constructor(canvas, opts) {
    this.canvas = canvas;
    this.opts = opts;
    this.series = opts.series.map((s, i) => ({ colour: COLOURS[i % COLOURS.length], ...s,
                                               points: [] }));
    this.zoom = null; // [lo, hi] of x while zoomed in (kept across setData)
    this.log = false; // log y axis
    this.hover = null; // the x value under the pointer
    this.drag = null; // {a, b}: the pixels a zoom drag spans
    this.box = null; // the wrapper holding the toolbar, the canvas and the hover box
    this.observer = new ResizeObserver(() => this.draw());
    this.observer.observe(canvas);
    canvas.addEventListener("pointerdown", (e) => this.pointerDown(e));
    canvas.addEventListener("pointermove", (e) => this.pointerMove(e));
    canvas.addEventListener("pointerup", (e) => this.pointerUp(e));
    canvas.addEventListener("pointerleave", () => {
      if (this.drag || this.hover === null) return;
      this.hover = null; this.draw();
    });
    canvas.addEventListener("dblclick", () => this.resetZoom());
  }

  /** Replace every series' points: data[i] = [[x, y], ...] (null y values are gaps). */
  setData(data) {
    data.forEach((pts, i) => { this.series[i].points = pts; });
    this.draw();
  }

  destroy() { this.observer.disconnect(); }

  resetZoom() { this.zoom = null; this.draw(); }

  /** The base name of this chart's downloads. */
  name() { return slug(this.opts.name || this.canvas.id || this.opts.yLabel, "chart"); }

  /** The series as a table: x (titled by the x label), then a column per series. */
  table() {
    const xs = [...new Set(this.series.flatMap((s) => s.points.map((p) => p[0])))]
      .sort((a, b) => a - b);
    const byX = this.series.map((s) => new Map(s.points.map((p) => [p[0], p[1]])));
    return { columns: [this.opts.xLabel, ...this.series.map((s) => s.name)],
             rows: xs.map((x) => [x, ...byX.map((m) => (finite(m.get(x)) ? m.get(x) : null))]) };
  }

  /** The chart as an SVG document, drawn from the same layout as the canvas. */
  svg() {
    const c = this.canvas;
    const w = c.clientWidth || 640, h = c.clientHeight || 240;
    const g = c.getContext("2d");
    g.font = FONT;
    const pen = new SvgPen((s) => g.measureText(s).width);
    this.render(pen, this.layout(w, h));
    return pen.document(w, h);
  }

  savePng() {
    this.hover = null; this.drag = null;
    this.draw(); // without the hover guide
    this.canvas.toBlob((blob) => download(`${this.name()}.png`, "image/png", blob), "image/png");
  }

  mount() {
    const button = (label, attrs, onclick) => el("button", { type: "button", ...attrs, onclick },
                                                 label);
    this.tools = {
      reset: button("reset zoom", { "data-chart": "reset", hidden: true,
                                    title: "show every x again (or double-click the chart)" },
                    () => this.resetZoom()),
      log: button("log y", { "data-chart": "log", "aria-pressed": "false",
                             title: "log y axis (when every value shown is above 0)" },
                  () => { this.log = !this.log; this.draw(); }),
    };
    this.tip = el("div", { class: "chart-tip", hidden: true });
    this.box = el("div", { class: "chart-box" });
    this.canvas.before(this.box);
    this.box.append(el("div", { class: "chart-tools" },
      this.tools.reset, this.tools.log,
      button("PNG", { "data-export": "png", title: "save as a PNG picture" },
             () => this.savePng()),
      button("SVG", { "data-export": "svg", title: "save as an SVG drawing" },
             () => download(`${this.name()}.svg`, "image/svg+xml", this.svg())),
      tableDownloads(this.name(), () => this.table())), this.canvas, this.tip);
  }

  /** Where everything goes in a w × h picture: ranges, ticks and scales (both pens). */
  layout(w, h) {
    const left = 58, right = 12, top = 26, bottom = 40;
    const pw = Math.max(1, w - left - right), ph = Math.max(1, h - top - bottom);
    const all = this.series.flatMap((s) => s.points.filter((p) => finite(p[1])));
    let [x0, x1] = all.length ? extent(all.map((p) => p[0])) : [0, 1];
    if (x1 - x0 < 1) x1 = x0 + 1;
    if (this.zoom) [x0, x1] = this.zoom;
    const shown = all.filter((p) => p[0] >= x0 && p[0] <= x1);
    const positive = shown.length > 0 && shown.every((p) => p[1] > 0);
    const count = Math.max(2, Math.floor(ph / 40));
    let y0, y1, yt, ytLabels;
    if (this.log) {
      const ys = shown.map((p) => p[1]).filter((y) => y > 0);
      yt = ys.length ? logTicks(...extent(ys), count) : [1, 10];
      ytLabels = yt.map(fmt);
      [y0, y1] = [yt[0], yt[yt.length - 1]];
    } else {
      // y fits the points shown, 5 % to spare, but for a floor (yMin) or ceiling (yMax)
      // the data reaches; zoomed in, y fits the points shown alone
      [y0, y1] = shown.length ? extent(shown.map((p) => p[1])) : [0, 1];
      const floor = !this.zoom && this.opts.yMin !== undefined && this.opts.yMin <= y0 + 1e-12;
      const ceiling = !this.zoom && this.opts.yMax !== undefined && this.opts.yMax >= y1 - 1e-12;
      if (!this.zoom && this.opts.yMin !== undefined) y0 = Math.min(y0, this.opts.yMin);
      if (!this.zoom && this.opts.yMax !== undefined) y1 = Math.max(y1, this.opts.yMax);
      if (floor && y1 - y0 < 1e-12) y1 = y0 + 1; // all at the floor
      if (y1 - y0 < 1e-12) { const d = Math.abs(y0) * 0.05 || 1; y0 -= d; y1 += d; }
      const spare = (y1 - y0) * 0.05;
      if (!floor) y0 -= spare;
      if (!ceiling) y1 += spare;
      yt = ticks(y0, y1, count);
      ytLabels = tickLabels(yt);
    }
    let xt = ticks(x0, x1, Math.max(2, Math.floor(pw / 70)));
    if (this.opts.integerX) xt = xt.filter((v) => Number.isInteger(v));
    const ly0 = Math.log10(y0), ly1 = Math.log10(y1);
    const X = (v) => left + ((v - x0) / (x1 - x0)) * pw;
    const Y = this.log ? (v) => top + ph - ((Math.log10(v) - ly0) / (ly1 - ly0 || 1)) * ph
      : (v) => top + ph - ((v - y0) / (y1 - y0 || 1)) * ph;
    return { w, h, left, top, pw, ph, x0, x1, y0, y1, xt, yt, ytLabels, X, Y, positive,
             xtLabels: tickLabels(xt), any: all.length > 0, log: this.log,
             invX: (px) => x0 + ((px - left) / pw) * (x1 - x0) };
  }

  /** Draw the chart (not the hover guide) with `pen`. */
  render(pen, L) {
    const { w, h, left, top, pw, ph } = L;
    pen.rect(0, 0, w, h, "#ffffff");
    let lx = left; // legend
    for (const s of this.series) {
      pen.rect(lx, 8, 12, 3, s.colour);
      pen.text(s.name, lx + 16, 10, { align: "left" });
      lx += 24 + pen.measure(s.name);
    }
    L.yt.forEach((v, i) => { // grid and ticks
      const y = Math.round(L.Y(v)) + 0.5;
      pen.path([[[left, y], [left + pw, y]]], GRID, 1);
      pen.text(L.ytLabels[i], left - 6, y, { align: "right", colour: MUTED });
    });
    L.xt.forEach((v, i) => {
      const x = Math.round(L.X(v)) + 0.5;
      pen.path([[[x, top], [x, top + ph]]], GRID, 1);
      pen.text(L.xtLabels[i], x, top + ph + 5, { baseline: "top", colour: MUTED });
    });
    pen.path([[[left, top], [left, top + ph], [left + pw, top + ph]]], MUTED, 1);
    // axis titles (with units)
    pen.text(this.opts.xLabel, left + pw / 2, h - 16, { baseline: "top" });
    pen.text(this.opts.yLabel, 13, top + ph / 2, { rotate: -90 });
    const lines = () => {
      for (const s of this.series) {
        const segments = [];
        let seg = null;
        for (const [x, y] of s.points) {
          if (!finite(y) || (L.log && y <= 0)) { seg = null; continue; } // gaps
          if (!seg) segments.push(seg = []);
          seg.push([L.X(x), L.Y(y)]);
        }
        pen.path(segments, s.colour, 2, s.name);
        const dots = segments.flat().filter(([x]) => x >= left - 1e-6 && x <= left + pw + 1e-6);
        if (dots.length <= 25) pen.dots(dots, 2.5, s.colour);
      }
    };
    if (this.zoom) pen.clip(left, top - 3, pw, ph + 6, lines); else lines();
    if (!L.any) pen.text("no generation yet", left + pw / 2, top + ph / 2, { colour: MUTED });
  }

  draw() {
    const c = this.canvas;
    if (!this.box && c.isConnected) this.mount();
    const dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth, h = c.clientHeight;
    if (!w || !h) return;
    c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    const pen = new CanvasPen(g);
    const L = this.layout(w, h);
    this.L = L;
    this.render(pen, L);
    if (this.drag) {
      const [a, b] = [this.drag.a, this.drag.b].sort((p, q) => p - q);
      pen.rect(a, L.top, b - a, L.ph, "rgba(0, 114, 178, 0.15)");
    }
    const hovered = this.hover !== null && this.hover >= L.x0 && this.hover <= L.x1;
    if (hovered) {
      const x = L.X(this.hover);
      pen.path([[[x, L.top], [x, L.top + L.ph]]], MUTED, 1);
      for (const s of this.series) {
        const p = s.points.find((q) => q[0] === this.hover);
        if (p && finite(p[1]) && (!L.log || p[1] > 0)) pen.dots([[x, L.Y(p[1])]], 4, s.colour);
      }
    }
    this.showTip(hovered ? this.hover : null);
    Object.assign(c.dataset, { scale: L.log ? "log" : "linear", xrange: `${L.x0},${L.x1}`,
                               yrange: `${L.y0},${L.y1}`,
                               plot: `${L.left},${L.top},${L.pw},${L.ph}` });
    if (this.tools) {
      this.tools.reset.hidden = !this.zoom;
      this.tools.log.disabled = !this.log && !L.positive;
      this.tools.log.setAttribute("aria-pressed", String(this.log));
    }
  }

  /** The hover box: the x, and each series' value there. */
  showTip(x) {
    if (!this.tip) return;
    if (x === null) { this.tip.hidden = true; delete this.tip.dataset.x; return; }
    const L = this.L;
    this.tip.dataset.x = String(x);
    this.tip.replaceChildren(
      el("div", { class: "chart-tip-x" }, `${this.opts.xLabel} ${this.opts.integerX
        ? String(x) : fmtValue(x)}`),
      ...this.series.map((s) => {
        const p = s.points.find((q) => q[0] === x);
        const y = p && finite(p[1]) ? p[1] : null;
        return el("div", { "data-series": s.name, "data-value": y === null ? "" : String(y) },
          el("i", { style: `background:${s.colour}` }), `${s.name} `,
          el("b", {}, fmtValue(y)));
      }));
    this.tip.hidden = false;
    const px = this.canvas.offsetLeft + L.X(x);
    const wide = this.tip.offsetWidth;
    const right = px + 12 + wide <= this.box.clientWidth;
    this.tip.style.left = `${right ? px + 12 : Math.max(0, px - 12 - wide)}px`;
    // above the curves there, or below them when they are in the plot's upper half
    const ys = this.series.map((s) => s.points.find((q) => q[0] === x)?.[1])
      .filter((y) => finite(y) && (!L.log || y > 0)).map(L.Y);
    const high = ys.length && ys.reduce((a, b) => a + b, 0) / ys.length < L.top + L.ph / 2;
    const top = high ? L.top + L.ph - 4 - this.tip.offsetHeight : L.top + 4;
    this.tip.style.top = `${this.canvas.offsetTop + top}px`;
  }

  /** The pointer's x on the canvas, held inside the plot. */
  plotX(e) {
    const L = this.L;
    const x = e.clientX - this.canvas.getBoundingClientRect().left;
    return Math.min(L.left + L.pw, Math.max(L.left, x));
  }

  pointerDown(e) {
    if (!this.L || e.button !== 0) return;
    const y = e.clientY - this.canvas.getBoundingClientRect().top;
    if (y < this.L.top || y > this.L.top + this.L.ph) return;
    const x = this.plotX(e);
    this.drag = { a: x, b: x };
    this.hover = null;
    this.canvas.setPointerCapture(e.pointerId);
    e.preventDefault();
  }

  pointerMove(e) {
    if (!this.L) return;
    if (this.drag) { this.drag.b = this.plotX(e); this.draw(); return; }
    const at = this.L.invX(this.plotX(e));
    let near = null;
    for (const s of this.series) {
      for (const [x, y] of s.points) {
        if (finite(y) && x >= this.L.x0 && x <= this.L.x1
            && (near === null || Math.abs(x - at) < Math.abs(near - at))) near = x;
      }
    }
    if (near !== this.hover) { this.hover = near; this.draw(); }
  }

  pointerUp() {
    if (!this.drag) return;
    const [a, b] = [this.drag.a, this.drag.b].sort((p, q) => p - q);
    this.drag = null;
    if (b - a >= 5) { // a drag, not a click: zoom to what it spans
      let lo = this.L.invX(a), hi = this.L.invX(b);
      if (this.opts.integerX && hi - lo < 1) { // at least one generation wide
        const m = (lo + hi) / 2; lo = m - 0.5; hi = m + 0.5;
      }
      this.zoom = [lo, hi];
    }
    this.draw();
  }
}
