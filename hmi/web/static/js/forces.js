// Forces: the banner while any variable is forced, and the panel to force and release.
// The forced names come with every status (status.forces); who forced what and since
// when from GET /api/forces, asked again whenever the set of names changes.
import { el, setText, formatValue } from "./format.js";
import { getJson, postJson } from "./connection.js";

// The text of a value field as the API takes it: JSON (1.5, true, [1, 2]), TRUE/FALSE,
// else the text itself (a STRING variable).
export function parseForceValue(text) {
  const t = text.trim();
  if (/^(true|false)$/i.test(t)) return t.toLowerCase() === "true";
  try { return JSON.parse(t); } catch { return t; }
}

export class ForcesView {
  constructor(info, table, controls) {
    this.info = info;
    this.table = table;
    this.controls = controls;
    this.banner = document.getElementById("force-banner");
    this.bannerText = document.getElementById("force-banner-text");
    this.list = document.getElementById("force-list");
    this.count = document.getElementById("force-count");
    this.name = document.getElementById("force-name");
    this.value = document.getElementById("force-value");
    this.key = null;
    this.entries = new Map();
    const names = document.getElementById("force-names");
    names.replaceChildren(...Object.keys(info).filter((n) => info[n].area !== "P").sort()
      .map((n) => el("option", { value: n })));
    document.getElementById("force-form").addEventListener("submit", (ev) => {
      ev.preventDefault();
      this.force();
    });
    document.getElementById("force-release-all").addEventListener("click", () => this.releaseAll());
    document.getElementById("force-banner-release").addEventListener("click", () => this.releaseAll());
  }

  update(status, values) {
    const forces = status?.forces ?? { count: 0, names: [], suspended: [] };
    const names = forces.names ?? [];
    const key = names.join("\n");
    if (key !== this.key) {
      this.key = key;
      this.render(names, forces.suspended ?? []);
      this.table.markForced(new Set(names));
      this.refresh();
    }
    for (const [name, row] of this.entries) {
      const sample = values.get(name);
      if (sample) setText(row.current, formatValue(sample[0]));
    }
  }

  render(names, suspended) {
    const n = names.length;
    this.banner.hidden = n === 0;
    const held = suspended.length ? ` (outputs held at their safe values in ERROR: ${suspended.join(", ")})` : "";
    setText(this.bannerText, n === 0 ? "" : `${n} ${n === 1 ? "variable" : "variables"} forced: ${names.join(", ")}${held}`);
    document.body.classList.toggle("forcing", n > 0);
    setText(this.count, n ? `${n} active` : "none active");
    this.entries.clear();
    if (!n) {
      this.list.replaceChildren(el("p", { class: "muted" }, "no variables forced"));
      return;
    }
    const rows = names.map((name) => {
      const current = el("span", { class: "current mono" }, "—");
      const by = el("span", { class: "by" }, "");
      const release = el("button", { type: "button", class: "btn-release", "data-release": name }, "Release");
      release.addEventListener("click", () => this.release(name));
      this.entries.set(name, { current, by });
      return el("div", { class: "force", "data-force": name },
        el("span", { class: "name mono", title: name }, name), current, by, release);
    });
    this.list.replaceChildren(...rows);
  }

  async refresh() {
    try {
      const answer = await getJson("/api/forces");
      for (const f of answer.forces ?? []) {
        const row = this.entries.get(f.name);
        if (row) {
          setText(row.by, `by ${f.by}`);
          row.by.title = `since ${f.since} (${f.point})`;
        }
      }
    } catch { /* the next change of names asks again */ }
  }

  async force() {
    const name = this.name.value.trim();
    if (!name) {
      this.controls.show("force: enter a variable name", false);
      return;
    }
    if (!this.info[name]) {
      this.controls.show(`force: unknown variable ${name}`, false);
      return;
    }
    const value = parseForceValue(this.value.value);
    const res = await postJson("/api/forces", { name, value });
    if (res.ok) this.controls.show(`${name} forced to ${formatValue(res.body.force.value)}`, true);
    else this.controls.showRefusal(`force ${name}`, res);
  }

  async release(name) {
    const res = await postJson("/api/forces/release", { name });
    if (res.ok) this.controls.show(`${name} released`, true);
    else this.controls.showRefusal(`release ${name}`, res);
  }

  async releaseAll() {
    const res = await postJson("/api/forces/release", { all: true });
    if (res.ok) this.controls.show(`released ${res.body.released.length} force(s)`, true);
    else this.controls.showRefusal("release all", res);
  }
}
