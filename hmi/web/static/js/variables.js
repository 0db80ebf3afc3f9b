// Variables: every variable with value, unit, type, area, quality; filterable.
import { el, setText, formatValue, formatNumber, qualityName, nameMatches } from "./format.js";

export class VariablesView {
  constructor(info) {
    this.info = info;
    this.body = document.getElementById("var-body");
    this.filter = document.getElementById("var-filter");
    this.count = document.getElementById("var-count");
    this.rows = new Map();
    this.filter.addEventListener("input", () => this.applyFilter());
    for (const name of Object.keys(info).sort()) this.row(name);
    this.applyFilter();
  }

  row(name) {
    let r = this.rows.get(name);
    if (r) return r;
    const meta = this.info[name] ?? {};
    const shape = Array.isArray(meta.shape) && meta.shape.length ? `[${meta.shape.join("×")}]` : "";
    const cells = {
      value: el("td", { class: "value" }, "—"),
      quality: el("td", {}, el("span", { class: "q q-BAD" }, "—")),
      ts: el("td", { class: "num" }, "—"),
    };
    const tr = el("tr", { "data-name": name },
      el("td", { title: meta.writable ? "writable" : "" }, name, meta.writable ? " ✎" : ""),
      cells.value, el("td", {}, meta.unit ?? ""), el("td", { class: "mono" }, `${meta.type ?? ""}${shape}`),
      el("td", {}, meta.area ?? ""), cells.quality, cells.ts);
    r = { tr, cells, quality: -1 };
    this.rows.set(name, r);
    // Keep the table sorted when a name appears that variable_info did not list.
    const after = [...this.rows.keys()].sort().find((n) => n > name && this.rows.get(n).tr.isConnected);
    if (after) this.body.insertBefore(tr, this.rows.get(after).tr); else this.body.append(tr);
    return r;
  }

  update(values) {
    for (const [name, sample] of values) {
      const r = this.row(name);
      const [value, q, ts] = sample;
      setText(r.cells.value, formatValue(value));
      r.cells.value.title = Array.isArray(value) ? formatValue(value, value.length) : "";
      if (q !== r.quality) {
        r.quality = q;
        const qn = qualityName(q);
        r.cells.quality.replaceChildren(el("span", { class: `q q-${qn}` }, qn));
        r.tr.dataset.quality = qn;
      }
      setText(r.cells.ts, ts === null || ts === undefined ? "—" : formatNumber(ts, 3));
    }
    this.applyFilter();
  }

  // Rows of forced variables carry the class "forced" (and data-forced) until released.
  markForced(names) {
    for (const [name, r] of this.rows) {
      const forced = names.has(name);
      if (r.tr.classList.contains("forced") !== forced) {
        r.tr.classList.toggle("forced", forced);
        if (forced) r.tr.dataset.forced = "true"; else delete r.tr.dataset.forced;
      }
    }
  }

  applyFilter() {
    const pattern = this.filter.value.trim();
    let shown = 0;
    for (const [name, r] of this.rows) {
      const hide = !nameMatches(name, pattern);
      if (r.tr.classList.contains("hidden") !== hide) r.tr.classList.toggle("hidden", hide);
      if (!hide) shown++;
    }
    setText(this.count, pattern ? `${shown} of ${this.rows.size}` : `${this.rows.size}`);
  }
}
