// Formatting and small DOM helpers shared by the views.

export const QUALITY = ["GOOD", "STALE", "BAD"];

export function qualityName(q) {
  return QUALITY[q] ?? "BAD";
}

// Numbers in engineering displays: fixed decimals in the usual range, exponent outside.
export function formatNumber(x, digits = 3) {
  if (x === null || x === undefined) return "—";
  if (typeof x !== "number") return String(x);
  if (!Number.isFinite(x)) return String(x);
  if (Number.isInteger(x) && Math.abs(x) < 1e9) return String(x);
  const a = Math.abs(x);
  if (a !== 0 && (a >= 1e6 || a < 1e-3)) return x.toExponential(2);
  return x.toFixed(digits);
}

export function formatValue(v, maxItems = 6) {
  if (v === null || v === undefined) return "—";
  if (typeof v === "boolean") return v ? "TRUE" : "FALSE";
  if (Array.isArray(v)) {
    const head = v.slice(0, maxItems).map((x) => formatNumber(x, 3)).join(", ");
    return v.length > maxItems ? `[${head}, … ] (${v.length})` : `[${head}]`;
  }
  return formatNumber(v);
}

// Create an element: el("td", {class: "num"}, "text", child...)
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else node.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children) node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return node;
}

// Write text only when it changed, so a 10 Hz stream does not churn the DOM.
export function setText(node, text) {
  if (node && node.textContent !== text) node.textContent = text;
}

// Case-insensitive substring match, or a glob when the pattern holds * or ?.
export function nameMatches(name, pattern) {
  if (!pattern) return true;
  const p = pattern.toLowerCase();
  const n = name.toLowerCase();
  if (!/[*?]/.test(p)) return n.includes(p);
  const re = new RegExp("^" + p.replace(/[.+^${}()|[\]\\]/g, "\\$&").replace(/\*/g, ".*").replace(/\?/g, ".") + "$");
  return re.test(n);
}
