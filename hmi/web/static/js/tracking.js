// Tracking: the cable robot workspace from above, in the global frame (mm, y up).
import { prepareCanvas, COLORS, niceTicks } from "./canvas.js";
import { formatNumber, setText } from "./format.js";

function num(values, name) {
  if (!name) return null;
  const s = values.get(name);
  return s && typeof s[0] === "number" && Number.isFinite(s[0]) ? s[0] : null;
}

export class TrackingView {
  constructor(cfg, missing) {
    this.cfg = cfg;
    this.canvas = document.getElementById("tracking-canvas");
    this.readout = document.getElementById("tracking-readout");
    this.missing = missing.filter((n) => [cfg.ee_x, cfg.ee_y, cfg.magnet_x, cfg.magnet_y, cfg.true_x, cfg.true_y].includes(n));
    this.trails = { ee: [], est: [], true: [] };
    this.lastTime = null;
    this.current = {};
    const xs = cfg.anchors_mm.map((a) => a[0]);
    const ys = cfg.anchors_mm.map((a) => a[1]);
    this.bounds = { x0: Math.min(...xs), x1: Math.max(...xs), y0: Math.min(...ys), y1: Math.max(...ys) };
    this.centre = [xs.reduce((a, b) => a + b, 0) / xs.length, ys.reduce((a, b) => a + b, 0) / ys.length];
  }

  update(values, timeS) {
    const c = this.cfg;
    // PLC time going back means a restart: old trails would draw a false jump.
    if (this.lastTime !== null && timeS < this.lastTime) for (const k in this.trails) this.trails[k] = [];
    const moved = this.lastTime === null || timeS !== this.lastTime;
    this.lastTime = timeS;
    const pts = {
      ee: [num(values, c.ee_x), num(values, c.ee_y)],
      est: [num(values, c.magnet_x), num(values, c.magnet_y)],
      true: [num(values, c.true_x), num(values, c.true_y)],
    };
    this.current = pts;
    if (!moved) return;
    for (const [k, p] of Object.entries(pts)) {
      if (p[0] === null || p[1] === null) continue;
      const trail = this.trails[k];
      trail.push(p);
      if (trail.length > c.trail_points) trail.splice(0, trail.length - c.trail_points);
    }
  }

  draw() {
    const { ctx, w, h } = prepareCanvas(this.canvas);
    const b = this.bounds;
    const spanX = b.x1 - b.x0 || 1;
    const spanY = b.y1 - b.y0 || 1;
    const pad = 34;
    const s = Math.min((w - 2 * pad) / spanX, (h - 2 * pad) / spanY);
    const ox = (w - s * spanX) / 2;
    const oy = (h - s * spanY) / 2;
    const X = (x) => ox + (x - b.x0) * s;
    const Y = (y) => h - oy - (y - b.y0) * s;

    // Grid every "nice" step, labelled on the left and bottom edges.
    ctx.lineWidth = 1;
    ctx.font = "10px sans-serif";
    ctx.fillStyle = COLORS.muted;
    ctx.strokeStyle = COLORS.grid;
    const tx = niceTicks(b.x0, b.x1, 8);
    const ty = niceTicks(b.y0, b.y1, 8);
    for (const t of tx) {
      ctx.beginPath(); ctx.moveTo(X(t) + 0.5, Y(b.y0)); ctx.lineTo(X(t) + 0.5, Y(b.y1)); ctx.stroke();
      ctx.textAlign = "center"; ctx.textBaseline = "top"; ctx.fillText(String(t), X(t), Y(b.y0) + 6);
    }
    for (const t of ty) {
      ctx.beginPath(); ctx.moveTo(X(b.x0), Y(t) + 0.5); ctx.lineTo(X(b.x1), Y(t) + 0.5); ctx.stroke();
      ctx.textAlign = "right"; ctx.textBaseline = "middle"; ctx.fillText(String(t), X(b.x0) - 6, Y(t));
    }

    // Frame through the anchors, in the given order.
    const anchors = this.cfg.anchors_mm;
    ctx.strokeStyle = COLORS.frame;
    ctx.lineWidth = 2;
    ctx.beginPath();
    anchors.forEach((a, i) => (i ? ctx.lineTo(X(a[0]), Y(a[1])) : ctx.moveTo(X(a[0]), Y(a[1]))));
    ctx.closePath();
    ctx.stroke();

    const [ex, ey] = this.current.ee ?? [null, null];
    const half = this.cfg.ee_size_mm / 2;
    if (ex !== null && ey !== null) {
      // Each cable ends at the end-effector corner that faces its anchor.
      ctx.strokeStyle = COLORS.cable;
      ctx.lineWidth = 1.5;
      for (const a of anchors) {
        const cx = ex + Math.sign(a[0] - this.centre[0]) * half;
        const cy = ey + Math.sign(a[1] - this.centre[1]) * half;
        ctx.beginPath(); ctx.moveTo(X(a[0]), Y(a[1])); ctx.lineTo(X(cx), Y(cy)); ctx.stroke();
      }
    }
    for (const a of anchors) {
      ctx.fillStyle = COLORS.frame;
      ctx.beginPath(); ctx.arc(X(a[0]), Y(a[1]), 5, 0, 2 * Math.PI); ctx.fill();
      ctx.strokeStyle = COLORS.muted; ctx.lineWidth = 1; ctx.stroke();
    }

    this.drawTrail(ctx, this.trails.ee, COLORS.ee, X, Y, 0.35);
    this.drawTrail(ctx, this.trails.true, COLORS.true, X, Y, 0.5);
    this.drawTrail(ctx, this.trails.est, COLORS.est, X, Y, 0.6);

    if (ex !== null && ey !== null) {
      ctx.fillStyle = "rgba(185, 196, 208, 0.18)";
      ctx.strokeStyle = COLORS.ee;
      ctx.lineWidth = 1.5;
      const side = Math.max(4, 2 * half * s);
      ctx.fillRect(X(ex) - side / 2, Y(ey) - side / 2, side, side);
      ctx.strokeRect(X(ex) - side / 2, Y(ey) - side / 2, side, side);
    }
    const [trx, try_] = this.current.true ?? [null, null];
    if (trx !== null && try_ !== null) {
      ctx.strokeStyle = COLORS.true;
      ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(X(trx), Y(try_), 7, 0, 2 * Math.PI); ctx.stroke();
    }
    const [mx, my] = this.current.est ?? [null, null];
    if (mx !== null && my !== null) {
      ctx.fillStyle = COLORS.est;
      ctx.beginPath(); ctx.arc(X(mx), Y(my), 4.5, 0, 2 * Math.PI); ctx.fill();
    }

    const parts = [];
    if (ex !== null) parts.push(`EE (${formatNumber(ex, 1)}, ${formatNumber(ey, 1)})`);
    if (mx !== null) parts.push(`est (${formatNumber(mx, 1)}, ${formatNumber(my, 1)})`);
    if (trx !== null) parts.push(`true (${formatNumber(trx, 1)}, ${formatNumber(try_, 1)})`);
    if (mx !== null && trx !== null) parts.push(`error ${formatNumber(Math.hypot(mx - trx, my - try_), 2)} mm`);
    if (this.missing.length) parts.push(`not bound: ${this.missing.join(", ")}`);
    setText(this.readout, parts.join("   ") || "waiting for data");
  }

  drawTrail(ctx, trail, color, X, Y, alpha) {
    if (trail.length < 2) return;
    ctx.save();
    ctx.globalAlpha = alpha;
    ctx.strokeStyle = color;
    ctx.lineWidth = 1.2;
    ctx.beginPath();
    trail.forEach((p, i) => (i ? ctx.lineTo(X(p[0]), Y(p[1])) : ctx.moveTo(X(p[0]), Y(p[1]))));
    ctx.stroke();
    ctx.restore();
  }
}
