// Watch window: variables picked with a filter, each with its value, quality, forced
// marker and a sparkline of its recent samples. The list is kept in this browser's
// localStorage and sent to the stream, which then carries those variables every tick.
import { el, setText, formatValue, qualityName, nameMatches } from "./format.js";
import { prepareCanvas, COLORS } from "./canvas.js";

// As many as the stream accepts from one page (hmi/web/stream.py, MAX_WATCH_NAMES).
export const MAX_WATCH = 64;
const MAX_MATCHES = 40;
const SPARK_WINDOW_S = 30;
const SPARK_POINTS = 1200;
const FORCED_COLOR = "#ff9d3c";

// localStorage is per origin (scheme, host, port) already; the project's title in the
// key keeps two projects served in turn at one address apart too.
export function watchStorageKey(title) {
  return `plcHmiWatch:${location.host}:${title}`;
}

function loadNames(key) {
  try {
    const saved = JSON.parse(localStorage.getItem(key) ?? "[]");
    if (!Array.isArray(saved)) return [];
    return [...new Set(saved.filter((n) => typeof n === "string" && n))].slice(0, MAX_WATCH);
  } catch {
    return [];
  }
}

// A sample's value as a sparkline point: numbers and BOOLs (0/1); null for the rest.
function plotted(value) {
  if (typeof value === "boolean") return value ? 1 : 0;
  return typeof value === "number" && Number.isFinite(value) ? value : null;
}

export class WatchView {
  constructor(info, values, title, notify) {
    this.info = info;
    this.values = values;
    this.notify = notify;
    this.key = watchStorageKey(title);
    this.stream = null;
    this.forced = new Set();
    this.now = null;
    this.rows = new Map();
    this.body = document.getElementById("watch-body");
    this.count = document.getElementById("watch-count");
    this.filter = document.getElementById("watch-filter");
    this.matches = document.getElementById("watch-matches");
    this.filter.addEventListener("input", () => this.showMatches());
    this.filter.addEventListener("keydown", (ev) => {
      if (ev.key === "Enter") { ev.preventDefault(); this.addTyped(); }
    });
    document.getElementById("watch-clear").addEventListener("click", () => this.clear());
    for (const name of loadNames(this.key)) this.row(name);
    this.render();
  }

  // The stream's handle; the list is sent now and whenever it changes.
  attach(stream) {
    this.stream = stream;
    this.subscribe();
  }

  subscribe() {
    if (this.stream) this.stream.send({ type: "watch", names: [...this.rows.keys()] });
  }

  names() {
    return [...this.rows.keys()];
  }

  add(name) {
    if (this.rows.has(name)) return;
    if (this.rows.size >= MAX_WATCH) {
      this.notify(`watch: ${MAX_WATCH} variables at most; remove one first`, false);
      return;
    }
    this.row(name);
    this.changed();
  }

  remove(name) {
    const r = this.rows.get(name);
    if (!r) return;
    r.tr.remove();
    this.rows.delete(name);
    this.changed();
  }

  clear() {
    for (const r of this.rows.values()) r.tr.remove();
    this.rows.clear();
    this.changed();
  }

  changed() {
    try {
      localStorage.setItem(this.key, JSON.stringify(this.names()));
    } catch { /* storage full or disabled: the list lasts as long as the page */ }
    this.subscribe();
    this.render();
  }

  // Enter in the filter: the exact name typed, else the only match.
  addTyped() {
    const text = this.filter.value.trim();
    if (!text) return;
    const all = Object.keys(this.info);
    const hits = all.includes(text) ? [text] : all.filter((n) => nameMatches(n, text));
    if (hits.length === 1) this.add(hits[0]);
    else this.notify(hits.length ? `watch: ${hits.length} variables match ${text}; click one`
      : `watch: no variable matches ${text}`, false);
  }

  row(name) {
    const meta = this.info[name];
    const cells = {
      value: el("td", { class: "value" }, meta ? "—" : "not in this PLC"),
      quality: el("td", {}, el("span", { class: "q q-BAD" }, "—")),
      spark: el("canvas", { class: "spark", "data-points": "0" }),
    };
    const remove = el("button", { type: "button", class: "ghost btn-remove", "data-remove": name,
      "aria-label": `stop watching ${name}`, title: "stop watching" }, "×");
    remove.addEventListener("click", () => this.remove(name));
    const unit = meta?.unit ? ` ${meta.unit}` : "";
    const tr = el("tr", { "data-watch": name },
      el("td", { class: "name", title: name }, name), cells.value,
      el("td", { class: "unit" }, unit), cells.quality, el("td", { class: "spark-cell" }, cells.spark),
      el("td", {}, remove));
    const r = { tr, cells, quality: -1, t: [], v: [] };
    this.rows.set(name, r);
    this.body.append(tr);
    const sample = this.values.get(name);
    if (sample) this.show(r, sample);
    if (this.forced.has(name)) this.markRow(r, true);
    return r;
  }

  render() {
    const n = this.rows.size;
    setText(this.count, n ? `${n} of ${MAX_WATCH}` : "empty");
    const empty = this.body.querySelector("tr.empty");
    if (n === 0 && !empty) {
      this.body.append(el("tr", { class: "empty" },
        el("td", { colspan: "6" }, "nothing watched: find variables on the left")));
    } else if (n > 0 && empty) empty.remove();
    this.showMatches();
  }

  showMatches() {
    const pattern = this.filter.value.trim();
    if (!pattern) {
      this.matches.replaceChildren(el("p", { class: "muted" },
        `type part of a name or a glob (lm.*) among ${Object.keys(this.info).length} variables`));
      return;
    }
    const hits = Object.keys(this.info).filter((n) => nameMatches(n, pattern)).sort();
    const buttons = hits.slice(0, MAX_MATCHES).map((name) => {
      const watched = this.rows.has(name);
      const b = el("button", { type: "button", class: "watch-add", "data-add": name, disabled: watched,
        title: watched ? "watched" : `watch ${name}` }, watched ? `✓ ${name}` : `+ ${name}`);
      b.addEventListener("click", () => this.add(name));
      return b;
    });
    const more = hits.length > MAX_MATCHES ? [el("p", { class: "muted" },
      `and ${hits.length - MAX_MATCHES} more: narrow the filter`)] : [];
    this.matches.replaceChildren(...(hits.length ? buttons : [el("p", { class: "muted" }, "no match")]),
      ...more);
  }

  show(r, sample) {
    const [value, q] = sample;
    setText(r.cells.value, formatValue(value));
    r.cells.value.title = Array.isArray(value) ? formatValue(value, value.length) : "";
    if (q !== r.quality) {
      r.quality = q;
      const qn = qualityName(q);
      r.cells.quality.replaceChildren(el("span", { class: `q q-${qn}` }, qn));
      r.tr.dataset.quality = qn;
    }
  }

  markRow(r, forced) {
    if (r.tr.classList.contains("forced") === forced) return;
    r.tr.classList.toggle("forced", forced);
    if (forced) r.tr.dataset.forced = "true"; else delete r.tr.dataset.forced;
  }

  // One stream message: `fresh` holds the values it carried, `timeS` its PLC time.
  update(fresh, timeS, status) {
    this.forced = new Set(status?.forces?.names ?? []);
    if (this.now !== null && timeS < this.now) {
      // The PLC restarted: its old samples would draw backwards.
      for (const r of this.rows.values()) { r.t = []; r.v = []; }
    }
    const advanced = this.now === null || timeS > this.now;
    this.now = timeS;
    for (const [name, r] of this.rows) {
      this.markRow(r, this.forced.has(name));
      const sample = fresh.get(name);
      if (!sample) continue;
      this.show(r, sample);
      const v = plotted(sample[0]);
      if (!advanced || v === null) continue;
      r.t.push(timeS);
      r.v.push(v);
      let drop = 0;
      while (drop < r.t.length && (r.t[drop] < timeS - SPARK_WINDOW_S || r.t.length - drop > SPARK_POINTS)) drop++;
      if (drop) { r.t.splice(0, drop); r.v.splice(0, drop); }
    }
  }

  // Every row on every frame drawn: the time axis moves with the PLC's time.
  draw() {
    for (const r of this.rows.values()) this.drawSpark(r);
  }

  // Sample and hold: a PLC value stays what it was until the next sample.
  drawSpark(r) {
    const { ctx, w, h } = prepareCanvas(r.cells.spark);
    r.cells.spark.dataset.points = String(r.t.length);
    if (!r.t.length || this.now === null) return;
    let lo = Math.min(...r.v);
    let hi = Math.max(...r.v);
    if (hi - lo < 1e-12) { lo -= 1; hi += 1; }
    const pad = 2;
    const X = (t) => pad + ((t - (this.now - SPARK_WINDOW_S)) / SPARK_WINDOW_S) * (w - 2 * pad);
    const Y = (v) => h - pad - ((v - lo) / (hi - lo)) * (h - 2 * pad);
    ctx.strokeStyle = r.tr.classList.contains("forced") ? FORCED_COLOR : COLORS.accent;
    ctx.lineWidth = 1.25;
    ctx.beginPath();
    ctx.moveTo(X(r.t[0]), Y(r.v[0]));
    for (let i = 1; i < r.t.length; i++) {
      ctx.lineTo(X(r.t[i]), Y(r.v[i - 1]));
      ctx.lineTo(X(r.t[i]), Y(r.v[i]));
    }
    ctx.stroke();
    ctx.fillStyle = ctx.strokeStyle;
    ctx.beginPath();
    ctx.arc(X(r.t[r.t.length - 1]), Y(r.v[r.v.length - 1]), 2, 0, 2 * Math.PI);
    ctx.fill();
  }
}
