// The live event stream: one EventSource on /api/events for the whole page, its state in
// the header's badge, and its events re-dispatched to whoever subscribed.
const streamBadge = document.getElementById("stream");
const bus = new EventTarget();
const KINDS = ["run_status", "generation", "run_rewound", "worker_joined", "worker_left",
               "worker_quarantined", "campaign_trial", "campaign_status"];

/** Open the stream (the browser re-opens a dropped one by itself). */
export function connect() {
  const source = new EventSource("/api/events");
  source.onopen = () => { streamBadge.dataset.state = "live"; streamBadge.textContent = "live"; };
  source.onerror = () => {
    streamBadge.dataset.state = "down"; streamBadge.textContent = "reconnecting…";
  };
  for (const kind of KINDS) {
    source.addEventListener(kind, (e) => {
      bus.dispatchEvent(new CustomEvent(kind, { detail: JSON.parse(e.data) }));
    });
  }
}

/** Call `fn(data)` on every event of `kind`; returns the function that unsubscribes. */
export function subscribe(kind, fn) {
  const h = (e) => fn(e.detail);
  bus.addEventListener(kind, h);
  return () => bus.removeEventListener(kind, h);
}
