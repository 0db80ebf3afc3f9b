// Overview: PLC state in the header, the fault list, task statistics and devices.
import { el, setText, formatNumber } from "./format.js";
import { prepareCanvas, COLORS, niceTicks } from "./canvas.js";

const STAT_KEYS = ["last", "mean", "p50", "p99", "max"];

export class Overview {
  constructor() {
    this.badge = document.getElementById("plc-state");
    this.time = document.getElementById("plc-time");
    this.cycles = document.getElementById("plc-cycles");
    this.faultCount = document.getElementById("plc-fault-count");
    this.faultsBody = document.getElementById("faults-body");
    this.tasks = document.getElementById("tasks");
    this.devices = document.getElementById("devices");
    this.taskCards = new Map();
    this.faultsKey = "";
    this.devicesKey = "";
  }

  update(status) {
    if (!status) return;
    const state = String(status.plc_state ?? "?");
    setText(this.badge, state);
    const cls = `state-badge state-${["RUN", "STOP", "ERROR"].includes(state) ? state : "unknown"}`;
    if (this.badge.className !== cls) this.badge.className = cls;
    setText(this.time, `${formatNumber(status.time_s ?? 0, 2)} s`);
    setText(this.cycles, String(status.cycles ?? "—"));
    const faults = status.faults ?? [];
    const open = faults.filter((f) => !f.acknowledged).length;
    setText(this.faultCount, faults.length ? `${open} open / ${faults.length}` : "0");
    this.renderFaults(faults);
    this.renderTasks(status.tasks ?? {});
    this.renderDevices(status.devices ?? {});
  }

  renderFaults(faults) {
    const key = JSON.stringify(faults);
    if (key === this.faultsKey) return;
    this.faultsKey = key;
    const rows = [];
    // Newest first: that is the one the operator is looking for.
    for (const f of [...faults].reverse()) {
      const sev = String(f.severity ?? "");
      rows.push(el("tr", { class: f.acknowledged ? "acked" : "" },
        el("td", { class: "num" }, formatNumber(f.time_s ?? 0, 2)),
        el("td", { class: `sev-${sev}` }, sev),
        el("td", {}, String(f.source ?? "")),
        el("td", { class: "mono" }, String(f.code ?? "")),
        el("td", {}, String(f.message ?? "")),
        el("td", {}, f.acknowledged ? "yes" : "no")));
    }
    if (!rows.length) rows.push(el("tr", { class: "empty" }, el("td", { colspan: 6 }, "no faults")));
    this.faultsBody.replaceChildren(...rows);
  }

  renderTasks(tasks) {
    for (const [name, t] of Object.entries(tasks)) {
      let card = this.taskCards.get(name);
      if (!card) {
        card = this.makeTaskCard(name);
        this.taskCards.set(name, card);
        this.tasks.append(card.root);
      }
      setText(card.meta, `${formatNumber(t.interval_ms ?? 0, 1)} ms · ${t.cycles ?? 0} cycles · ` +
        `${t.overruns ?? 0} overruns · ${t.watchdog_trips ?? 0} watchdog trips`);
      for (const [row, stats] of [["exec", t.exec_ms ?? {}], ["late", t.lateness_ms ?? {}]]) {
        for (const k of STAT_KEYS) {
          const v = stats[k];
          setText(card.cells[`${row}.${k}`], v === undefined || v === null ? "—" : formatNumber(v, 3));
        }
      }
      drawHistogram(card.canvas, t.histogram ?? {}, t.interval_ms);
    }
  }

  makeTaskCard(name) {
    const meta = el("span", { class: "task-meta" });
    const canvas = el("canvas", { "aria-label": `execution time histogram of ${name}` });
    const table = el("table", { class: "task-stats" });
    const cells = {};
    table.append(el("tr", {}, el("td", { class: "k" }, "ms"), ...STAT_KEYS.map((k) => el("td", { class: "k num" }, k))));
    for (const [row, label] of [["exec", "execution"], ["late", "lateness"]]) {
      const tr = el("tr", {}, el("td", { class: "k" }, label));
      for (const k of STAT_KEYS) {
        cells[`${row}.${k}`] = el("td", { class: "num" }, "—");
        tr.append(cells[`${row}.${k}`]);
      }
      table.append(tr);
    }
    const root = el("div", { class: "task", "data-task": name },
      el("div", { class: "task-head" }, el("span", { class: "task-name" }, name), meta),
      el("div", { class: "task-body" }, table, canvas));
    return { root, meta, cells, canvas };
  }

  renderDevices(devices) {
    const key = JSON.stringify(Object.entries(devices).map(([n, d]) => [n, d.kind, d.quality]));
    if (key === this.devicesKey) return;
    this.devicesKey = key;
    const items = Object.entries(devices).map(([name, d]) => {
      const q = String(d.quality ?? "BAD");
      return el("span", { class: "device", title: JSON.stringify(d.stats ?? {}) },
        el("span", { class: `q q-${q}` }, q), ` ${name}`, el("span", { class: "kind" }, String(d.kind ?? "")));
    });
    if (!items.length) items.push(el("span", { class: "muted" }, "no devices"));
    this.devices.replaceChildren(...items);
  }
}

// Execution-time histogram: bars over the occupied bins of edges_ms, on a log axis when
// they span more than a decade (a real PLC's bins are log-spaced), with the task interval
// as a red line if in range.
function drawHistogram(canvas, hist, intervalMs) {
  const { ctx, w, h } = prepareCanvas(canvas);
  let edges = hist.edges_ms ?? [];
  let counts = hist.counts ?? [];
  const first = counts.findIndex((c) => c > 0);
  let last = counts.length - 1;
  while (last >= 0 && !(counts[last] > 0)) last--;
  if (edges.length !== counts.length + 1 || first < 0) {
    ctx.fillStyle = COLORS.muted;
    ctx.font = "11px sans-serif";
    ctx.fillText("no histogram", 6, h / 2);
    return;
  }
  edges = edges.slice(first, last + 2);
  counts = counts.slice(first, last + 1);
  const pad = { l: 4, r: 4, t: 4, b: 16 };
  const lo = edges[0];
  const hi = edges[edges.length - 1];
  const log = lo > 0 && hi / lo > 10;
  const f = log ? Math.log10 : (v) => v;
  const span = f(hi) - f(lo) || 1;
  const x = (v) => pad.l + ((f(v) - f(lo)) / span) * (w - pad.l - pad.r);
  const max = Math.max(1, ...counts);
  ctx.fillStyle = COLORS.accent;
  for (let i = 0; i < counts.length; i++) {
    const x0 = x(edges[i]);
    const x1 = x(edges[i + 1]);
    // Square root height keeps rare long cycles visible beside the bulk.
    const bh = (Math.sqrt(counts[i]) / Math.sqrt(max)) * (h - pad.t - pad.b);
    ctx.fillRect(x0 + 0.5, h - pad.b - bh, Math.max(1, x1 - x0 - 1), bh);
  }
  ctx.strokeStyle = COLORS.frame;
  ctx.beginPath(); ctx.moveTo(pad.l, h - pad.b + 0.5); ctx.lineTo(w - pad.r, h - pad.b + 0.5); ctx.stroke();
  ctx.fillStyle = COLORS.muted;
  ctx.font = "10px sans-serif";
  ctx.textBaseline = "top";
  const ticks = log ? logTicks(lo, hi) : niceTicks(lo, hi, 4);
  for (const t of ticks) {
    const tx = x(t);
    ctx.textAlign = tx < 12 ? "left" : tx > w - 12 ? "right" : "center";
    ctx.fillText(`${formatNumber(t, t < 1 ? 2 : 1)}`, tx, h - pad.b + 3);
  }
  ctx.textAlign = "right";
  ctx.textBaseline = "top";
  ctx.fillText(`exec ms${log ? ", log" : ""} (√count)`, w - pad.r, pad.t);
  if (intervalMs > lo && intervalMs < hi) {
    ctx.strokeStyle = "#f25f5c";
    ctx.beginPath(); ctx.moveTo(x(intervalMs), pad.t); ctx.lineTo(x(intervalMs), h - pad.b); ctx.stroke();
  }
}

// 1-2-5 ticks inside [lo, hi] for a log axis.
function logTicks(lo, hi) {
  const out = [];
  for (let e = Math.floor(Math.log10(lo)); e <= Math.ceil(Math.log10(hi)); e++) {
    for (const m of [1, 2, 5]) {
      const t = m * 10 ** e;
      if (t >= lo && t <= hi) out.push(t);
    }
  }
  return out.length > 6 ? out.filter((t) => String(t).replace(/[0.]/g, "").startsWith("1")) : out;
}
