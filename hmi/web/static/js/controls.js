// Controls: lifecycle commands and parameter writes, both sent with the bearer token.
import { el, setText, formatValue, formatNumber } from "./format.js";
import { postJson } from "./connection.js";

export class Controls {
  constructor(store) {
    this.store = store;
    this.message = document.getElementById("message");
    this.params = document.getElementById("params");
    this.rows = new Map();
    for (const button of document.querySelectorAll("button[data-command]")) {
      button.addEventListener("click", () => this.command(button.dataset.command));
    }
    document.getElementById("faults-ack").addEventListener("click", () => this.command("ack"));
  }

  show(text, ok) {
    this.message.textContent = text;
    this.message.className = `message ${ok ? "ok" : "error"}`;
  }

  showRefusal(what, res) {
    const reason = res.body?.error ?? "refused";
    const hint = res.status === 401 ? " — enter the token at the top" : res.status === 403 && /token/.test(reason) ? " — check the token" : "";
    this.show(`${what} refused (${res.status || "no answer"}): ${reason}${hint}`, false);
  }

  async command(name) {
    const res = await postJson("/api/command", { command: name });
    if (res.ok) this.show(`${name} sent`, true);
    else this.showRefusal(name, res);
  }

  build(names, info) {
    this.rows.clear();
    if (!names.length) return;
    const rows = [];
    for (const name of names) {
      const meta = info[name];
      const current = el("span", { class: "current" }, "—");
      const label = el("span", { class: "name", title: name }, name);
      if (!meta) {
        rows.push(el("div", { class: "param", "data-param": name }, label, current,
          el("span", { class: "note" }, "not bound"), el("span")));
        this.rows.set(name, { current });
        continue;
      }
      const limits = meta.min !== null && meta.min !== undefined || meta.max !== null && meta.max !== undefined
        ? `[${formatNumber(meta.min ?? -Infinity, 3)} … ${formatNumber(meta.max ?? Infinity, 3)}] ${meta.unit ?? ""}`
        : (meta.unit ?? "");
      label.append(el("span", { class: "limits" }, limits));
      const isBool = meta.type === "BOOL";
      const input = isBool
        ? el("input", { type: "checkbox", "aria-label": name })
        : el("input", { type: "number", step: "any", "aria-label": name, min: meta.min ?? undefined, max: meta.max ?? undefined });
      const button = el("button", { type: "button", disabled: !meta.writable }, "Set");
      if (!meta.writable) input.disabled = true;
      button.addEventListener("click", () => this.write(name, meta, input));
      input.addEventListener("keydown", (ev) => { if (ev.key === "Enter") this.write(name, meta, input); });
      rows.push(el("div", { class: "param", "data-param": name }, label, current, input, button));
      this.rows.set(name, { current, input, primed: false });
    }
    this.params.replaceChildren(...rows);
  }

  update(values) {
    for (const [name, row] of this.rows) {
      const sample = values.get(name);
      if (!sample) continue;
      setText(row.current, formatValue(sample[0]));
      // Fill the input once with the live value, never while the operator types.
      if (row.input && !row.primed && document.activeElement !== row.input) {
        if (row.input.type === "checkbox") row.input.checked = Boolean(sample[0]);
        else if (typeof sample[0] === "number") row.input.value = String(sample[0]);
        row.primed = true;
      }
    }
  }

  async write(name, meta, input) {
    let value;
    if (input.type === "checkbox") value = input.checked;
    else {
      value = Number(input.value);
      const lo = meta.min ?? -Infinity;
      const hi = meta.max ?? Infinity;
      if (input.value.trim() === "" || !Number.isFinite(value)) {
        input.classList.add("invalid");
        this.show(`${name}: enter a number`, false);
        return;
      }
      if (value < lo || value > hi) {
        input.classList.add("invalid");
        this.show(`${name}: ${value} is outside [${lo}, ${hi}]`, false);
        return;
      }
      if (meta.type && !/REAL/.test(meta.type) && !Number.isInteger(value)) {
        input.classList.add("invalid");
        this.show(`${name}: ${meta.type} needs an integer`, false);
        return;
      }
    }
    input.classList.remove("invalid");
    const res = await postJson(`/api/variables/${encodeURIComponent(name)}`, { value });
    if (res.ok) this.show(`${name} ← ${formatValue(value)} written`, true);
    else {
      input.classList.add("invalid");
      this.showRefusal(`write ${name}`, res);
    }
  }
}
