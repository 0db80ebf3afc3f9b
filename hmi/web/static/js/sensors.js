// Sensors: measured and fitted Bz of the Hall array as heatmaps on one colour scale.
import { prepareCanvas, COLORS } from "./canvas.js";
import { formatNumber, setText } from "./format.js";

// Diverging map (blue negative, white zero, red positive): the sign of Bz matters.
const STOPS = [
  [-1, [33, 102, 172]], [-0.5, [103, 169, 207]], [0, [247, 247, 247]], [0.5, [239, 138, 98]], [1, [178, 24, 43]],
];

function colour(u) {
  const t = Math.max(-1, Math.min(1, u));
  for (let i = 1; i < STOPS.length; i++) {
    const [t1, c1] = STOPS[i];
    const [t0, c0] = STOPS[i - 1];
    if (t <= t1) {
      const f = (t - t0) / (t1 - t0);
      return c0.map((c, k) => Math.round(c + f * (c1[k] - c)));
    }
  }
  return STOPS[STOPS.length - 1][1];
}

const rgb = (c) => `rgb(${c[0]},${c[1]},${c[2]})`;

function arrayOf(values, name) {
  if (!name) return null;
  const s = values.get(name);
  return s && Array.isArray(s[0]) ? s[0] : null;
}

export class SensorsView {
  constructor(cfg, missing) {
    this.cfg = cfg;
    this.canvas = document.getElementById("sensors-canvas");
    this.readout = document.getElementById("sensors-readout");
    this.missing = missing.filter((n) => n === cfg.field || n === cfg.fitted);
    this.field = null;
    this.fitted = null;
  }

  update(values) {
    this.field = arrayOf(values, this.cfg.field);
    this.fitted = arrayOf(values, this.cfg.fitted);
  }

  draw() {
    const { ctx, w, h } = prepareCanvas(this.canvas);
    const { rows, cols } = this.cfg;
    const n = rows * cols;
    const maps = [["measured", this.field]];
    if (this.cfg.fitted) maps.push(["fitted", this.fitted]);
    let vmax = 0;
    for (const [, a] of maps) if (a) for (const v of a) if (Number.isFinite(v)) vmax = Math.max(vmax, Math.abs(v));
    vmax = vmax > 0 ? vmax : 1;

    const barW = 62;
    const gap = 18;
    const top = 22;
    const cell = Math.max(4, Math.min((w - barW - gap * (maps.length + 1)) / (maps.length * cols), (h - top - 26) / rows));
    const gridW = cell * cols;
    const gridH = cell * rows;
    let x0 = gap;
    ctx.font = "11px sans-serif";
    for (const [label, a] of maps) {
      ctx.fillStyle = COLORS.muted;
      ctx.textAlign = "center";
      ctx.textBaseline = "bottom";
      ctx.fillText(label, x0 + gridW / 2, top - 6);
      if (!a || a.length !== n) {
        ctx.strokeStyle = COLORS.frame;
        ctx.strokeRect(x0 + 0.5, top + 0.5, gridW, gridH);
        ctx.textBaseline = "middle";
        ctx.fillText(a ? `expected ${n} values, found ${a.length}` : "no data", x0 + gridW / 2, top + gridH / 2);
      } else {
        for (let iy = 0; iy < rows; iy++) {
          for (let ix = 0; ix < cols; ix++) {
            const v = a[cols * iy + ix];
            // Channel cols*iy+ix; iy grows along +y, drawn upward as in the array frame.
            const cx = x0 + ix * cell;
            const cy = top + (rows - 1 - iy) * cell;
            ctx.fillStyle = Number.isFinite(v) ? rgb(colour(v / vmax)) : "#444";
            ctx.fillRect(cx, cy, cell - 1, cell - 1);
            if (cell >= 30) {
              const u = Number.isFinite(v) ? Math.abs(v / vmax) : 0;
              ctx.fillStyle = u > 0.6 ? "#fff" : "#111";
              ctx.textAlign = "center";
              ctx.textBaseline = "middle";
              ctx.font = `${Math.min(12, cell / 4)}px sans-serif`;
              ctx.fillText(Number.isFinite(v) ? v.toFixed(2) : "—", cx + cell / 2, cy + cell / 2);
            }
          }
        }
      }
      ctx.fillStyle = COLORS.muted;
      ctx.font = "10px sans-serif";
      ctx.textAlign = "left";
      ctx.textBaseline = "top";
      ctx.fillText(`x → (${this.cfg.pitch_mm} mm pitch)`, x0, top + gridH + 4);
      x0 += gridW + gap;
    }

    // Colour bar, symmetric about zero.
    const bx = x0 + 2;
    const bw = 12;
    for (let i = 0; i < gridH; i++) {
      ctx.fillStyle = rgb(colour(1 - (2 * i) / gridH));
      ctx.fillRect(bx, top + i, bw, 1.5);
    }
    ctx.strokeStyle = COLORS.frame;
    ctx.strokeRect(bx + 0.5, top + 0.5, bw, gridH);
    ctx.fillStyle = COLORS.text;
    ctx.font = "10px sans-serif";
    ctx.textAlign = "left";
    ctx.textBaseline = "middle";
    ctx.fillText(`+${formatNumber(vmax, 2)}`, bx + bw + 3, top + 4);
    ctx.fillText("0", bx + bw + 3, top + gridH / 2);
    ctx.fillText(`−${formatNumber(vmax, 2)}`, bx + bw + 3, top + gridH - 4);
    ctx.fillStyle = COLORS.muted;
    ctx.textBaseline = "bottom";
    ctx.fillText("mT", bx, top - 6);

    const parts = [];
    if (this.field && this.fitted && this.field.length === this.fitted.length) {
      let ss = 0;
      for (let i = 0; i < this.field.length; i++) ss += (this.field[i] - this.fitted[i]) ** 2;
      parts.push(`rms(measured − fitted) ${formatNumber(Math.sqrt(ss / this.field.length), 4)} mT`);
    }
    if (this.field) parts.push(`peak |Bz| ${formatNumber(Math.max(...this.field.map(Math.abs)), 3)} mT`);
    if (this.missing.length) parts.push(`not bound: ${this.missing.join(", ")}`);
    setText(this.readout, parts.join("   ") || "waiting for data");
  }
}
