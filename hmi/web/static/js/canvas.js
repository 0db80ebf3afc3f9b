// Canvas sizing for sharp drawing on any pixel ratio.

// Resize the backing store to the element's CSS size; returns {ctx, w, h} in CSS px.
export function prepareCanvas(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const rect = canvas.getBoundingClientRect();
  const w = Math.max(1, Math.round(rect.width));
  const h = Math.max(1, Math.round(rect.height));
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
  }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, w, h);
  return { ctx, w, h };
}

// Tick values for an axis: about n "nice" steps (1, 2, 5 x 10^k) over [lo, hi].
export function niceTicks(lo, hi, n = 5) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / n;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) ?? raw;
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push(Number(t.toPrecision(12)));
  return ticks;
}

export const COLORS = {
  text: "#dde5ee",
  muted: "#8797a8",
  grid: "#243040",
  frame: "#3b4b5c",
  ee: "#b9c4d0",
  est: "#ff9d3c",
  true: "#3ecf7a",
  cable: "#5b7085",
  accent: "#4aa3ff",
};

export const SERIES = ["#4aa3ff", "#ff9d3c", "#3ecf7a", "#d77cf2", "#f2d15c", "#5ce1e6", "#f25f5c", "#a0b2c4"];
