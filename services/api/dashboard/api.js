// The REST API client: JSON over fetch, the token from the header's field, and the flash
// box that says what went wrong (or what was sent).
const flashBox = document.getElementById("flash");
const tokenInput = document.getElementById("token");

tokenInput.value = localStorage.getItem("plumeforge.token") || "";
tokenInput.addEventListener("change", () => localStorage.setItem("plumeforge.token",
                                                                  tokenInput.value.trim()));

export class ApiError extends Error {
  constructor(status, body) {
    const detail = body?.detail;
    const text = Array.isArray(detail)
      ? detail.map((d) => `${(d.loc || []).join(".")}: ${d.msg}`).join("\n")
      : (detail || `HTTP ${status}`);
    super(text);
    this.status = status;
  }
}

/** JSON over fetch; mutating requests carry the token when one is entered. */
export async function api(path, { method = "GET", body } = {}) {
  const headers = {};
  if (body !== undefined) headers["Content-Type"] = "application/json";
  const token = tokenInput.value.trim();
  if (token && method !== "GET") headers.Authorization = `Bearer ${token}`;
  const r = await fetch(path, { method, headers,
                                body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await r.text();
  const data = text ? JSON.parse(text) : null;
  if (!r.ok) throw new ApiError(r.status, data);
  return data;
}

/** Show `message` in the flash box (an error stays 12 s, information 5 s). */
export function flash(message, kind = "error") {
  flashBox.textContent = message;
  flashBox.className = `flash ${kind === "error" ? "" : "info"}`;
  flashBox.hidden = false;
  clearTimeout(flash.timer);
  flash.timer = setTimeout(clearFlash, kind === "error" ? 12000 : 5000);
}

/** Hide the flash box: what it said was about the page that is gone when the route changes
 * (this module's listener runs before the router's, which may flash about the new page). */
export function clearFlash() {
  clearTimeout(flash.timer);
  flashBox.hidden = true;
}
window.addEventListener("hashchange", clearFlash);

/** How many workers are live now. */
export async function liveWorkers() {
  const w = await api("/api/workers?live=true");
  return w.workers.length;
}
