// Forms built from the API's JSON schemas (GET /api/schema/experiment, /api/schema/campaign):
// one input per field with the schema's allowed values (a select for an enum, a number box
// with its min / max), read back as JSON, checked by the browser before anything is sent;
// a 422 from the API is shown on the field it names. `experimentForm` is the runs view's
// full start form: a template fills every field, each stays editable, grouped into the
// fields every method reads and the chosen method's own, which switch with the method.
import { api, flash } from "../api.js";
import { el } from "../dom.js";

let schemas = {}; // path -> promise of the schema, fetched once per page
export function schema(kind) {
  const path = `/api/schema/${kind}`;
  schemas[path] ??= api(path).catch((err) => { delete schemas[path]; throw err; });
  return schemas[path];
}

/** The property with its `$ref` resolved and a nullable `anyOf` unwrapped. */
export function resolve(prop, defs = {}) {
  let p = prop, nullable = false;
  if (p.anyOf) {
    nullable = p.anyOf.some((b) => b.type === "null");
    p = { ...p.anyOf.find((b) => b.type !== "null"), default: p.default, title: p.title };
  }
  if (p.$ref) p = { ...defs[p.$ref.split("/").pop()], default: p.default };
  return { ...p, nullable };
}

/** "10 … 100000", "> 0", "> 0, ≤ 10": the bounds a number must keep. */
function range(prop) {
  const p = { ...prop };
  if (p.maximum > Number.MAX_SAFE_INTEGER) delete p.maximum; // a seed: no bound to read
  if (p.minimum !== undefined && p.maximum !== undefined) return `${p.minimum} … ${p.maximum}`;
  return [["minimum", "≥"], ["exclusiveMinimum", ">"], ["maximum", "≤"],
          ["exclusiveMaximum", "<"]].filter(([k]) => p[k] !== undefined)
    .map(([k, sign]) => `${sign} ${p[k]}`).join(", ");
}

/** One field: {key, input, box (label + input + range + error line), get(), set(v)}.
 * `choices` overrides the schema's enum (e.g. the starts of the chosen environment). */
export function field(key, prop, { label = key, choices } = {}) {
  const p = prop;
  const options = choices ?? p.enum;
  let input;
  if (options) {
    input = el("select", { name: key },
      ...(p.nullable ? [el("option", { value: "" }, "—")] : []),
      ...options.map((v) => el("option", { value: String(v) }, String(v))));
  } else if (p.type === "integer" || p.type === "number") {
    input = el("input", { type: "number", name: key, required: !p.nullable,
                          step: p.type === "integer" ? "1" : "any",
                          min: p.minimum ?? p.exclusiveMinimum,
                          max: p.maximum ?? p.exclusiveMaximum });
  } else if (p.type === "boolean") {
    input = el("input", { type: "checkbox", name: key });
  } else {
    input = el("input", { name: key, maxlength: p.maxLength,
                          required: !p.nullable && p.minLength > 0 });
  }
  const error = el("span", { class: "field-error", "data-error": key, hidden: true });
  const hint = range(p);
  const box = el("label", { class: "field", title: p.description || p.title || key },
                 label, input, hint ? el("small", { class: "range" }, hint) : null, error);
  const f = {
    key, input, box, prop: p,
    get() {
      if (p.type === "boolean") return input.checked;
      const v = input.value.trim();
      if (v === "") return p.nullable ? null : undefined;
      if (p.type === "integer" || p.type === "number") return Number(v);
      return v;
    },
    set(v) {
      if (p.type === "boolean") input.checked = Boolean(v);
      else input.value = v === null || v === undefined ? "" : String(v);
      f.fail(null);
    },
    /** The browser's verdict, plus the exclusive bounds it cannot express; shown. */
    check() {
      input.setCustomValidity("");
      const v = f.get();
      // the schema's pattern is a Python regex: checked here, not by the `pattern`
      // attribute, which reads it with the v flag ("[a-z.-]" is an error there)
      if (typeof v === "string" && p.pattern && !new RegExp(p.pattern).test(v)) {
        input.setCustomValidity(`must match ${p.pattern}`);
      } else if (typeof v === "number" && input.validity.valid) {
        if (p.exclusiveMinimum !== undefined && v <= p.exclusiveMinimum) {
          input.setCustomValidity(`must be greater than ${p.exclusiveMinimum}`);
        } else if (p.exclusiveMaximum !== undefined && v >= p.exclusiveMaximum) {
          input.setCustomValidity(`must be less than ${p.exclusiveMaximum}`);
        }
      }
      const ok = input.checkValidity();
      f.fail(ok ? null : input.validationMessage);
      return ok;
    },
    fail(message) {
      error.hidden = !message;
      error.textContent = message ? `${key}: ${message}` : "";
      if (message) input.setAttribute("aria-invalid", "true");
      else input.removeAttribute("aria-invalid");
    },
  };
  input.addEventListener("input", () => f.fail(null));
  return f;
}

/** Check every field; false (each bad one marked, the flash naming them) if any fails. */
export function checkAll(fields) {
  const bad = fields.filter((f) => !f.check());
  if (bad.length) flash(`fix ${bad.map((f) => f.key).join(", ")}:\n${
    bad.map((f) => `${f.key}: ${f.input.validationMessage}`).join("\n")}`);
  return !bad.length;
}

/** Show a refused request's problems (ApiError lines "body.a.b: msg") on the fields they
 * name; those naming no field go to `box`. */
export function showProblems(err, fields, box) {
  const byKey = new Map(fields.map((f) => [f.key, f]));
  const rest = [];
  for (const line of err.message.split("\n")) {
    const m = /^body\.([\w.]+): (.*)$/.exec(line);
    const f = m && byKey.get(m[1]);
    if (f) f.fail(m[2]); else rest.push(line);
  }
  box.textContent = rest.join("\n");
  box.hidden = !rest.length;
}

const get = (obj, path) => path.split(".").reduce((o, k) => (o == null ? undefined : o[k]), obj);
function put(obj, path, value) {
  const keys = path.split(".");
  const last = keys.pop();
  let o = obj;
  for (const k of keys) o = o[k] ??= {};
  if (value === undefined) delete o[last]; else o[last] = value;
}

/** The fields of `keys` in schema `s`: an object property becomes its own fields, named
 * "parent.child", in a fieldset. */
function fieldsOf(keys, s, extra = {}) {
  const out = [], boxes = [];
  for (const key of keys) {
    const p = resolve(s.properties[key], s.$defs);
    if (p.type === "object" && p.properties) {
      const inner = Object.keys(p.properties).map((k) => field(`${key}.${k}`,
        resolve(p.properties[k], s.$defs), { label: k }));
      out.push(...inner);
      boxes.push(el("fieldset", { class: "sub", "data-group": key }, el("legend", {}, key),
                    ...inner.map((f) => f.box)));
    } else {
      const f = field(key, p, extra[key]);
      out.push(f);
      boxes.push(f.box);
    }
  }
  return { fields: out, boxes };
}

/** The full start form of a run. `started(run)` is called with the created run. */
export async function experimentForm(ctx, started) {
  const [info, templates] = await Promise.all([schema("experiment"), api("/api/experiments")]);
  const s = info.schema;
  const templateSelect = el("select", { name: "template", id: "template" },
    ...templates.map((t) => el("option", { value: t.name }, `${t.name} — ${t.method} ${
      t.environment}`)));
  const runName = el("input", { name: "name", placeholder: "optional", maxlength: "200" });
  const desc = el("p", { class: "template-desc", id: "template-desc" });
  const problems = el("p", { class: "form-error", id: "start-problems", hidden: true });
  const common = fieldsOf(info.shared.filter((k) => !["name", "description"].includes(k)), s);
  const byKey = new Map(common.fields.map((f) => [f.key, f]));
  const methodField = byKey.get("method"), envField = byKey.get("environment");
  const ownBox = el("fieldset", { class: "group", id: "method-fields" });
  let own = [], template = null, chosen = null, values = {};

  const allFields = () => [...common.fields, ...own];
  function remember() { for (const f of allFields()) { const v = f.get(); put(values, f.key, v); } }
  function showMethod() { // the chosen method's own fields, keeping what was typed
    const name = methodField.get();
    const built = fieldsOf(info.methods[name] || [], s);
    own = built.fields;
    for (const f of own) f.set(get(values, f.key) ?? f.prop.default);
    ownBox.replaceChildren(el("legend", {}, `${name} parameters`), ...built.boxes);
    if (!own.length) ownBox.append(el("p", { class: "muted" }, "none"));
  }
  function showStarts() { // only the starts the chosen environment defines
    const startField = byKey.get("start");
    const keep = startField.get();
    const starts = info.starts[envField.get()] || [];
    startField.input.replaceChildren(...starts.map((v) => el("option", { value: v }, v)));
    startField.input.value = starts.includes(keep) ? keep : starts[0];
  }
  /** The body to POST: the template's name, every shown field, and a description that is
   * the template's only while nothing differs from it. */
  function body() {
    const out = { name: template.name };
    for (const f of allFields()) put(out, f.key, f.get());
    const changed = allFields().filter((f) => {
      const a = get(out, f.key), b = get(template, f.key) ?? f.prop.default;
      return (a ?? null) !== (b ?? null);
    }).map((f) => `${f.key} ${get(template, f.key) ?? f.prop.default ?? "—"} → ${
      get(out, f.key) ?? "—"}`);
    out.description = changed.length
      ? `modified from template ${template.name}: ${changed.join(", ")}`.slice(0, 2000)
      : template.description || "";
    return out;
  }
  const describe = () => { desc.textContent = template ? body().description : ""; };

  async function choose() {
    if (chosen === templateSelect.value) return; // the same one again: keep what was typed
    chosen = templateSelect.value;
    template = await api(`/api/experiments/${encodeURIComponent(chosen)}`);
    values = structuredClone(template);
    for (const f of common.fields) f.set(get(values, f.key) ?? f.prop.default);
    showStarts();
    byKey.get("start").set(template.start);
    showMethod();
    describe();
  }
  templateSelect.addEventListener("change", ctx.guard(choose));
  methodField.input.addEventListener("change", () => { remember(); showMethod(); });
  envField.input.addEventListener("change", showStarts);

  const form = el("form", { class: "start full", novalidate: true, onsubmit: async (e) => {
    e.preventDefault();
    problems.hidden = true;
    if (!checkAll(allFields())) return;
    const name = runName.value.trim();
    try {
      const run = await api(`/api/runs${name ? `?name=${encodeURIComponent(name)}` : ""}`,
                            { method: "POST", body: body() });
      flash(`run ${run.name} (${run.run_id}) started`, "info");
      await started(run);
    } catch (err) {
      showProblems(err, allFields(), problems);
      flash(`the run was refused:\n${err.message}`);
    }
  } },
  el("div", { class: "form-row" },
     el("label", { class: "field" }, "experiment template", templateSelect),
     el("label", { class: "field" }, "name", runName),
     el("button", { class: "primary", type: "submit" }, "Start run")),
  desc,
  el("fieldset", { class: "group", id: "common-fields" }, el("legend", {}, "every method"),
     ...common.boxes),
  ownBox, problems);
  form.addEventListener("input", describe);
  form.addEventListener("change", describe);
  templateSelect.value = templates.some((t) => t.name === "quick") ? "quick" : templates[0].name;
  await choose();
  return form;
}
