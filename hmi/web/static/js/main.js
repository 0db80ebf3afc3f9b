// Entry point: load the layout and variable info, build the views, follow the stream.
import { getJson, openStream, takeTokenFromFragment, getToken, setToken } from "./connection.js";
import { setText } from "./format.js";
import { Overview } from "./overview.js";
import { Controls } from "./controls.js";
import { TrackingView } from "./tracking.js";
import { SensorsView } from "./sensors.js";
import { TrendsView } from "./trends.js";
import { VariablesView } from "./variables.js";
import { ForcesView } from "./forces.js";
import { OnlineChangeView } from "./online_change.js";
import { WatchView } from "./watch.js";

const store = { values: new Map(), status: null, timeS: 0, cycle: 0, messages: 0 };
// Exposed for tests and for debugging from the console.
window.hmi = store;

function setupToken() {
  takeTokenFromFragment();
  const input = document.getElementById("token-input");
  const state = document.getElementById("token-state");
  const show = () => {
    const has = Boolean(getToken());
    setText(state, has ? "token set" : "no token");
    state.classList.toggle("set", has);
  };
  document.getElementById("token-form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    setToken(input.value.trim());
    input.value = "";
    show();
  });
  document.getElementById("token-forget").addEventListener("click", () => { setToken(""); show(); });
  show();
}

async function main() {
  setupToken();
  const [layout, variables] = await Promise.all([getJson("/api/layout"), getJson("/api/variables")]);
  const info = {};
  for (const [name, v] of Object.entries(variables)) {
    info[name] = v;
    store.values.set(name, [v.value, v.quality, v.timestamp_s]);
  }
  document.title = `${layout.title} — HMI`;
  setText(document.getElementById("title"), layout.title);
  const missing = layout.missing ?? [];

  const overview = new Overview();
  const controls = new Controls(store);
  controls.build(layout.parameters ?? [], info);
  const views = [];
  if (layout.tracking) views.push(new TrackingView(layout.tracking, missing));
  else document.getElementById("tracking").classList.add("unconfigured");
  if (layout.sensors) views.push(new SensorsView(layout.sensors, missing));
  else document.getElementById("sensors").classList.add("unconfigured");
  if ((layout.trends ?? []).length) views.push(new TrendsView(layout.trends, layout.trend_window_s ?? 60, info));
  else document.getElementById("trends").classList.add("unconfigured");
  const table = new VariablesView(info);
  table.update(store.values);
  const forces = new ForcesView(info, table, controls);
  const onlineChange = new OnlineChangeView(controls);
  const watch = new WatchView(info, store.values, layout.title, (text, ok) => controls.show(text, ok));

  let dirty = true;
  const frame = () => {
    if (dirty) {
      dirty = false;
      for (const v of views) v.draw();
      watch.draw();
    }
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
  window.addEventListener("resize", () => { dirty = true; });

  const conn = document.getElementById("conn");
  const stream = openStream((msg) => {
    if (msg.type === "watch_refused") controls.show(`watch refused: ${msg.error}`, false);
    if (msg.type !== "update") return;
    store.messages += 1;
    store.status = msg.status;
    store.timeS = msg.time_s;
    store.cycle = msg.cycle;
    const fresh = new Map(Object.entries(msg.values ?? {}));
    for (const [k, v] of fresh) store.values.set(k, v);
    overview.update(msg.status);
    controls.update(store.values);
    for (const v of views) v.update(store.values, msg.time_s);
    table.update(msg.full ? store.values : fresh);
    forces.update(msg.status, store.values);
    onlineChange.update(msg.status);
    watch.update(fresh, msg.time_s, msg.status);
    dirty = true;
  }, (live) => {
    setText(conn, live ? "live" : "offline");
    conn.className = `conn ${live ? "conn-live" : "conn-offline"}`;
    // A new connection knows nothing of this page's list.
    if (live) watch.subscribe();
  });
  watch.attach(stream);
}

main().catch((err) => {
  const m = document.getElementById("message");
  m.textContent = `HMI failed to start: ${err.message}`;
  m.className = "message error";
});
