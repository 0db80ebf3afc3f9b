// Online change: check (dry run) or apply the running project's changed file, and the
// last change from status.online_change. The PLC reads the file itself (its own, the
// one plc run was given); the answer is the change set or the reasons it was refused.
import { el, setText } from "./format.js";
import { postJson } from "./connection.js";

// One line per part of a change set, as plc online-change prints them.
export function changeLines(record) {
  const change = record?.change;
  if (!change) return [];
  const b = change.blocks, v = change.variables, out = [];
  for (const key of ["added", "removed", "code_changed", "wiring_changed"]) {
    if (b[key].length) out.push(`blocks ${key.replace("_", " ")}: ${b[key].join(", ")}`);
  }
  for (const [block, params] of Object.entries(b.params_changed)) {
    for (const [p, d] of Object.entries(params)) out.push(`parameter ${block}.${p}: ${JSON.stringify(d.from)} -> ${JSON.stringify(d.to)}`);
  }
  for (const key of ["added", "removed"]) {
    if (v[key].length) out.push(`variables ${key}: ${v[key].join(", ")}`);
  }
  for (const [task, lists] of Object.entries(change.tasks)) out.push(`task ${task}: ${lists.after.join(", ")}`);
  return out;
}

export class OnlineChangeView {
  constructor(controls) {
    this.controls = controls;
    this.result = document.getElementById("online-change-result");
    this.last = document.getElementById("online-change-last");
    this.count = null;
    document.getElementById("online-change-check").addEventListener("click", () => this.ask(true));
    document.getElementById("online-change-apply").addEventListener("click", () => this.ask(false));
  }

  update(status) {
    const oc = status?.online_change;
    if (!oc || oc.count === this.count) return;
    this.count = oc.count;
    const last = oc.last;
    setText(this.last, last ? `${oc.count} applied; last: ${last.outcome} by ${last.by} at ${last.wall_time}` : "none yet");
  }

  async ask(dryRun) {
    const what = dryRun ? "online change check" : "online change";
    setText(this.result, `${what}: loading and checking the project...`);
    const res = await postJson("/api/online-change", { dry_run: dryRun });
    const record = res.body ?? {};
    const lines = record.outcome ? [...(record.errors ?? []), ...changeLines(record)] : [];
    this.result.replaceChildren(...lines.map((line) => el("div", { class: "mono" }, line)));
    if (res.ok) {
      const sw = record.switch;
      const text = record.outcome === "applied" ? `online change applied at cycle ${sw.cycle} (switch ${sw.switch_ms.toFixed(3)} ms)`
        : record.outcome === "dry_run" ? "dry run: nothing changed (the change set is below)" : "nothing to change";
      this.controls.show(text, true);
    } else {
      this.controls.showRefusal(what, res);
    }
  }
}
