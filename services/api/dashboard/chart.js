// Line charts on a <canvas>: axes with ticks, axis titles with units, a legend.
// Redrawn on resize (ResizeObserver) and whenever the data changes (chart.update()).

export const COLOURS = ["#0072b2", "#e69f00", "#009e73", "#d55e00", "#cc79a7", "#56b4e9",
                        "#7f6d00", "#000000"];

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

/** A tick label: few digits, no float noise. */
export function fmt(v) {
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(1);
  if (a >= 100) return v.toFixed(0);
  return String(Number(v.toPrecision(3)));
}

export class LineChart {
  /** opts: {xLabel, yLabel, series: [{name, colour?}], yMin?, yMax?, integerX?} */
  constructor(canvas, opts) {
    this.canvas = canvas;
    this.opts = opts;
    this.series = opts.series.map((s, i) => ({ colour: COLOURS[i % COLOURS.length], ...s,
                                               points: [] }));
    this.observer = new ResizeObserver(() => this.draw());
    this.observer.observe(canvas);
  }

  /** Replace every series' points: data[i] = [[x, y], ...] (null y values are gaps). */
  setData(data) {
    data.forEach((pts, i) => { this.series[i].points = pts; });
    this.draw();
  }

  destroy() { this.observer.disconnect(); }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth, h = c.clientHeight;
    if (!w || !h) return;
    c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    g.font = "12px system-ui, sans-serif";
    const pts = this.series.flatMap((s) => s.points.filter((p) => p[1] != null &&
                                                             Number.isFinite(p[1])));
    const left = 58, right = 12, top = 26, bottom = 40;
    const pw = w - left - right, ph = h - top - bottom;
    // legend
    let lx = left;
    for (const s of this.series) {
      g.fillStyle = s.colour; g.fillRect(lx, 8, 12, 3);
      g.fillStyle = "#1d232b"; g.textBaseline = "middle"; g.textAlign = "left";
      g.fillText(s.name, lx + 16, 10);
      lx += 24 + g.measureText(s.name).width;
    }
    let x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (pts.length) {
      x0 = Math.min(...pts.map((p) => p[0])); x1 = Math.max(...pts.map((p) => p[0]));
      y0 = Math.min(...pts.map((p) => p[1])); y1 = Math.max(...pts.map((p) => p[1]));
    }
    if (this.opts.yMin !== undefined) y0 = Math.min(y0, this.opts.yMin);
    if (this.opts.yMax !== undefined) y1 = Math.max(y1, this.opts.yMax);
    if (this.opts.yMin !== undefined && y1 - y0 < 1e-12) y1 = y0 + 1; // all at the floor
    if (x1 - x0 < 1) x1 = x0 + 1;
    const yt = ticks(y0, y1, Math.max(2, Math.floor(ph / 45)), true);
    if (yt.length) { y0 = Math.min(y0, yt[0]); y1 = Math.max(y1, yt[yt.length - 1]); }
    let xt = ticks(x0, x1, Math.max(2, Math.floor(pw / 70)));
    if (this.opts.integerX) xt = xt.filter((v) => Number.isInteger(v));
    const X = (v) => left + ((v - x0) / (x1 - x0)) * pw;
    const Y = (v) => top + ph - ((v - y0) / (y1 - y0 || 1)) * ph;
    // grid and ticks
    g.strokeStyle = "#e3e7ec"; g.lineWidth = 1; g.fillStyle = "#5b6675";
    g.textAlign = "right"; g.textBaseline = "middle";
    for (const v of yt) {
      const y = Math.round(Y(v)) + 0.5;
      g.beginPath(); g.moveTo(left, y); g.lineTo(left + pw, y); g.stroke();
      g.fillText(fmt(v), left - 6, y);
    }
    g.textAlign = "center"; g.textBaseline = "top";
    for (const v of xt) {
      const x = Math.round(X(v)) + 0.5;
      g.beginPath(); g.moveTo(x, top); g.lineTo(x, top + ph); g.stroke();
      g.fillText(fmt(v), x, top + ph + 5);
    }
    g.strokeStyle = "#5b6675";
    g.beginPath(); g.moveTo(left, top); g.lineTo(left, top + ph); g.lineTo(left + pw, top + ph);
    g.stroke();
    // axis titles (with units)
    g.fillStyle = "#1d232b";
    g.fillText(this.opts.xLabel, left + pw / 2, h - 16);
    g.save(); g.translate(13, top + ph / 2); g.rotate(-Math.PI / 2);
    g.textBaseline = "middle"; g.fillText(this.opts.yLabel, 0, 0); g.restore();
    // series
    for (const s of this.series) {
      g.strokeStyle = s.colour; g.fillStyle = s.colour; g.lineWidth = 2;
      g.beginPath();
      let pen = false;
      for (const [x, y] of s.points) {
        if (y == null || !Number.isFinite(y)) { pen = false; continue; }
        if (pen) g.lineTo(X(x), Y(y)); else g.moveTo(X(x), Y(y));
        pen = true;
      }
      g.stroke();
      if (s.points.length <= 25) {
        for (const [x, y] of s.points) {
          if (y == null || !Number.isFinite(y)) continue;
          g.beginPath(); g.arc(X(x), Y(y), 2.5, 0, 2 * Math.PI); g.fill();
        }
      }
    }
    if (!pts.length) {
      g.fillStyle = "#5b6675"; g.textAlign = "center"; g.textBaseline = "middle";
      g.fillText("no generation yet", left + pw / 2, top + ph / 2);
    }
  }
}
