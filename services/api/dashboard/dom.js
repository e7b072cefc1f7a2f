// DOM and formatting helpers shared by the views.

/** el("div", {class: "x", onclick: f}, child, "text", ...) */
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else if (k === "dataset") Object.assign(node.dataset, v);
    else node.setAttribute(k, v === true ? "" : v);
  }
  node.append(...children.flat().filter((c) => c !== null && c !== undefined && c !== false));
  return node;
}

export const num = (v, digits = 4) => (v === null || v === undefined || !Number.isFinite(v)
  ? "—" : Number(v).toFixed(digits));
export const pct = (v) => (v === null || v === undefined ? "—" : `${(100 * v).toFixed(0)} %`);
/** A generation's evaluations per second (null when it has no duration). */
export const rate = (g) => (g && g.seconds > 0 ? g.evaluations / g.seconds : null);
export const clock = (t) => (t ? new Date(t * 1000).toLocaleTimeString() : "—");

export const statusBadge = (s) => el("span", { class: `status ${s}` }, s);
