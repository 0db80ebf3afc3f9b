// Trends: chosen variables over the last window of PLC time, on one canvas.
import { prepareCanvas, COLORS, SERIES, niceTicks } from "./canvas.js";
import { el, setText, formatNumber } from "./format.js";

// "name" or "name[i]" -> a function reading that number from the values map.
function reader(entry) {
  const m = /^(.+)\[(\d+)\]$/.exec(entry);
  const name = m ? m[1] : entry;
  const index = m ? Number(m[2]) : null;
  return (values) => {
    const s = values.get(name);
    if (!s) return null;
    let v = s[0];
    if (index !== null) v = Array.isArray(v) ? v[index] : null;
    else if (Array.isArray(v)) v = v[0];
    if (typeof v === "boolean") v = v ? 1 : 0;
    return typeof v === "number" && Number.isFinite(v) ? v : null;
  };
}

export class TrendsView {
  constructor(entries, windowS, info) {
    this.windowS = windowS;
    this.canvas = document.getElementById("trends-canvas");
    setText(document.getElementById("trends-window"), `last ${formatNumber(windowS, 0)} s`);
    const legend = document.getElementById("trends-legend");
    this.series = entries.map((entry, i) => {
      const base = entry.replace(/\[\d+\]$/, "");
      const unit = info[base]?.unit ?? "";
      const val = el("span", { class: "val" }, "—");
      const swatch = el("i", { class: "sw" });
      // CSSOM, not a style attribute: the page's CSP forbids inline styles.
      swatch.style.background = SERIES[i % SERIES.length];
      legend.append(el("span", { "data-trend": entry }, swatch, entry, unit ? ` (${unit})` : "", val));
      return { entry, read: reader(entry), color: SERIES[i % SERIES.length], t: [], v: [], val, missing: !info[base] };
    });
    this.now = null;
  }

  update(values, timeS) {
    if (this.now !== null && timeS < this.now) for (const s of this.series) { s.t = []; s.v = []; }
    if (this.now !== null && timeS === this.now) return;
    this.now = timeS;
    for (const s of this.series) {
      const v = s.read(values);
      setText(s.val, s.missing ? "not bound" : formatNumber(v, 3));
      if (v === null) continue;
      s.t.push(timeS);
      s.v.push(v);
      let drop = 0;
      while (drop < s.t.length && s.t[drop] < timeS - this.windowS) drop++;
      if (drop) { s.t.splice(0, drop); s.v.splice(0, drop); }
    }
  }

  draw() {
    const { ctx, w, h } = prepareCanvas(this.canvas);
    const pad = { l: 54, r: 10, t: 10, b: 24 };
    let lo = Infinity;
    let hi = -Infinity;
    for (const s of this.series) for (const v of s.v) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!Number.isFinite(lo)) { lo = -1; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
    const margin = (hi - lo) * 0.06;
    lo -= margin;
    hi += margin;
    const now = this.now ?? 0;
    const X = (t) => pad.l + ((t - (now - this.windowS)) / this.windowS) * (w - pad.l - pad.r);
    const Y = (v) => h - pad.b - ((v - lo) / (hi - lo)) * (h - pad.t - pad.b);

    ctx.font = "10px sans-serif";
    ctx.lineWidth = 1;
    for (const v of niceTicks(lo, hi, 5)) {
      ctx.strokeStyle = COLORS.grid;
      ctx.beginPath(); ctx.moveTo(pad.l, Y(v) + 0.5); ctx.lineTo(w - pad.r, Y(v) + 0.5); ctx.stroke();
      ctx.fillStyle = COLORS.muted; ctx.textAlign = "right"; ctx.textBaseline = "middle";
      ctx.fillText(formatNumber(v, Math.abs(hi - lo) < 10 ? 2 : 0), pad.l - 6, Y(v));
    }
    for (const dt of niceTicks(-this.windowS, 0, 6)) {
      const x = X(now + dt);
      ctx.strokeStyle = COLORS.grid;
      ctx.beginPath(); ctx.moveTo(x + 0.5, pad.t); ctx.lineTo(x + 0.5, h - pad.b); ctx.stroke();
      ctx.fillStyle = COLORS.muted; ctx.textAlign = "center"; ctx.textBaseline = "top";
      ctx.fillText(dt === 0 ? "now" : `${dt} s`, x, h - pad.b + 5);
    }
    ctx.strokeStyle = COLORS.frame;
    ctx.strokeRect(pad.l + 0.5, pad.t + 0.5, w - pad.l - pad.r, h - pad.t - pad.b);

    ctx.save();
    ctx.beginPath();
    ctx.rect(pad.l, pad.t, w - pad.l - pad.r, h - pad.t - pad.b);
    ctx.clip();
    ctx.lineWidth = 1.5;
    for (const s of this.series) {
      if (s.t.length < 2) continue;
      ctx.strokeStyle = s.color;
      ctx.beginPath();
      for (let i = 0; i < s.t.length; i++) {
        const x = X(s.t[i]);
        const y = Y(s.v[i]);
        if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
      }
      ctx.stroke();
    }
    ctx.restore();
    if (!this.series.length) {
      ctx.fillStyle = COLORS.muted; ctx.textAlign = "center";
      ctx.fillText("no trends in the layout", w / 2, h / 2);
    }
  }
}
