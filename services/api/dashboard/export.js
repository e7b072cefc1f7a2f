// Downloads: any table (and any chart's data) as CSV or JSON, and a file of any kind.
// Views put `tableDownloads(name, () => ({columns, rows}))` beside a table; the charts'
// own CSV and JSON buttons are the same thing over their series.
import { el } from "./dom.js";

/** A file name from any label: "Fitness (s)" -> "fitness-s". */
export function slug(text, fallback = "table") {
  return String(text ?? "").normalize("NFKD").toLowerCase().replace(/[^a-z0-9]+/g, "-")
    .replace(/^-+|-+$/g, "") || fallback;
}

/** Save `data` (text or a Blob) as a file named `filename`. */
export function download(filename, mime, data) {
  const blob = data instanceof Blob ? data : new Blob([data], { type: mime });
  const url = URL.createObjectURL(blob);
  const a = el("a", { href: url, download: filename, hidden: true });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 30_000); // after the browser has read it
}

function checked(table) {
  const { columns, rows } = table || {};
  if (!Array.isArray(columns) || !Array.isArray(rows)) {
    throw new Error("a table is {columns: [names], rows: [[values], ...]}");
  }
  rows.forEach((r, i) => {
    if (!Array.isArray(r) || r.length !== columns.length) {
      throw new Error(`table row ${i} has ${Array.isArray(r) ? r.length : "no"} fields; `
        + `the table has ${columns.length} columns`);
    }
  });
  return { columns, rows };
}

const plain = (v) => (v === undefined || (typeof v === "number" && !Number.isFinite(v))
  ? null : v);

/** One CSV field (RFC 4180): quoted when it holds a comma, a quote or a line break. */
export function csvField(v) {
  v = plain(v);
  const s = v === null ? "" : String(v);
  return /[",\r\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

/** The table as CSV (RFC 4180): a header line, then a line per row, CRLF line ends. */
export function toCsv(table) {
  const { columns, rows } = checked(table);
  return [columns, ...rows].map((r) => r.map(csvField).join(",")).join("\r\n") + "\r\n";
}

/** The table as JSON: an array with an object per row, keyed by the column names. */
export function toJson(table) {
  const { columns, rows } = checked(table);
  return JSON.stringify(rows.map((r) => Object.fromEntries(
    columns.map((c, i) => [c, plain(r[i])]))), null, 1);
}

/** "CSV" and "JSON" buttons that download `get()`'s table as `name`.csv / .json. */
export function tableDownloads(name, get) {
  const button = (kind, mime, text) => el("button", { type: "button", "data-export": kind,
    title: `download as ${kind.toUpperCase()}`,
    onclick: () => download(`${slug(name)}.${kind}`, mime, text(get())) }, kind.toUpperCase());
  return el("span", { class: "downloads" },
    button("csv", "text/csv;charset=utf-8", toCsv),
    button("json", "application/json", toJson));
}

/** What a rendered <table> shows, as {columns, rows}: its header cells' text and each body
 * row's cells' text (a row spanning the whole table, such as "no run yet", is left out).
 * For the tables whose cells are the data as shown; tables of raw numbers pass their own
 * `get` to tableDownloads instead. */
export function tableOf(table) {
  const columns = [...table.querySelectorAll("thead th")].map((th) => th.textContent.trim());
  const rows = [...table.querySelectorAll("tbody tr")]
    .map((tr) => [...tr.children].map((td) => td.textContent.trim()))
    .filter((cells) => cells.length === columns.length);
  return { columns, rows };
}

/** tableDownloads of what `table` shows (tableOf), read when a button is pressed. */
export function shownTableDownloads(name, table) {
  return tableDownloads(name, () => tableOf(table));
}

/** shownTableDownloads after each table of `root` named in `tables` ({id: file name}). */
export function addShownDownloads(root, tables) {
  for (const [id, name] of Object.entries(tables)) {
    const table = root.querySelector(`#${id}`);
    (table.closest(".scroll") || table).after(shownTableDownloads(name, table));
  }
}
