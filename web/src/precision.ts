// The precision panel: the task-space table (importance, mean precision, and buttons that *say* the
// instruction of each level, so a click is the spoken sentence), the instruction list (every selection
// the grammar can say, once, with the task spaces it sets marked while pointed at), and the precision
// plot of the position-related task spaces (eq. 4.1's p(t)).
import uPlot from "uplot";
import { $, plotWidth } from "./common";
import { exportButtons } from "./export";
import type { InstructionGroup, Precision } from "./messages";

export interface PrecisionPanelDeps {
  say(sentence: string): void;  // a button's sentence, as if typed
  skillChanged(): void;         // a new skill or new labels arrived
}
let deps: PrecisionPanelDeps = { say: () => {}, skillChanged: () => {} };
export function initPrecisionPanel(d: PrecisionPanelDeps) {
  deps = d;
  // The two tables' buttons as a grid for the keyboard: the arrows go to the next button in the row
  // (left, right) or to the same level in the row above or below.
  for (const id of ["task-spaces", "instructions"])
    $(id).addEventListener("keydown", (e) => {
      const b = (e.target as HTMLElement).closest("button");
      const steps: Record<string, [number, number]> = { ArrowLeft: [0, -1], ArrowRight: [0, 1], ArrowUp: [-1, 0], ArrowDown: [1, 0] };
      if (!b || !(e.key in steps) || e.ctrlKey || e.altKey || e.metaKey) return;
      const rows = Array.from($(id).querySelectorAll<HTMLTableRowElement>("tbody tr"), (tr) => Array.from(tr.querySelectorAll<HTMLButtonElement>("button")))
        .filter((r) => r.length);
      const r = rows.findIndex((row) => row.includes(b as HTMLButtonElement));
      if (r < 0) return;
      const [dr, dc] = steps[e.key];
      const row = rows[Math.max(0, Math.min(rows.length - 1, r + dr))];
      const c = Math.max(0, Math.min(row.length - 1, rows[r].indexOf(b as HTMLButtonElement) + dc));
      e.preventDefault();
      row[c].focus();
    });
}

let precisionPlot: uPlot | null = null;
const PLOTTED = ["right_hand.position", "right_hand.relative_position.blue_block", "right_hand.relative_position.green_block"];
const LEVELS: [string, string][] = [["important", "imp."], ["very_important", "very imp."], ["unimportant", "unimp."]];
const short = (name: string) => name.replace("right_hand", "r").replace("left_hand", "l").replace("relative_position", "rel").replace("position", "pos").replace("_block", "");

// The task-space rows an instruction sets, marked while the pointer (or the keyboard's focus) is on it.
let addressed: string[] | null = null;  // kept when the table is drawn again meanwhile
function markAddressed(spaces: string[] | null) {
  addressed = spaces;
  $("task-spaces").querySelectorAll<HTMLTableRowElement>("tbody tr").forEach((tr) => tr.classList.toggle("addressed", !!spaces && spaces.includes(tr.dataset.space ?? "")));
}
function hoverMarks(el: HTMLElement, spaces: string[]) {
  el.addEventListener("mouseenter", () => markAddressed(spaces));
  el.addEventListener("mouseleave", () => markAddressed(null));
  el.addEventListener("focusin", () => markAddressed(spaces));
  el.addEventListener("focusout", () => markAddressed(null));
}
// marks: the button marks its task spaces itself (in the task-space table; an instruction row marks them
// for its buttons, and a button's leaving must not unmark its row).
function levelButton(level: string, label: string, sentence: string, spaces: string[], current: boolean, marks: boolean): HTMLButtonElement {
  const b = document.createElement("button");
  b.textContent = label;
  b.className = `level ${level}` + (current ? " current" : "");
  b.dataset.level = level;
  b.setAttribute("aria-label", `say "${sentence}"`);
  b.title = `says "${sentence}" (sets ${spaces.length === 1 ? spaces[0] : `${spaces.length} task spaces: ${spaces.join(", ")}`})`;
  b.addEventListener("click", () => deps.say(sentence));
  if (marks) hoverMarks(b, spaces);
  return b;
}
// Every selection the grammar can say (the thesis's "the blue block is very important" among them),
// once, with the number of task spaces it sets; pointing at a row marks them in the task-space table.
let shownGroups = "";
function showInstructionGroups(groups: InstructionGroup[]) {
  const key = JSON.stringify(groups);
  if (key === shownGroups) return;
  shownGroups = key;
  const body = $("instructions").querySelector("tbody")!;
  body.replaceChildren(...groups.map((g) => {
    const tr = document.createElement("tr");
    const subject = document.createElement("td");
    subject.textContent = g.subject;
    const sets = document.createElement("td");
    sets.textContent = g.task_spaces.length === 1 ? g.task_spaces[0] : `${g.task_spaces.length} task spaces`;
    sets.title = g.task_spaces.join(", ");
    const td = document.createElement("td");
    for (const [level, label] of LEVELS) if (g.sentences[level]) td.appendChild(levelButton(level, label, g.sentences[level], g.task_spaces, false, false));
    tr.append(subject, sets, td);
    hoverMarks(tr, g.task_spaces);
    return tr;
  }));
}

export function showPrecision(p: Precision) {
  deps.skillChanged();  // a new skill, new labels: another plan
  if (Array.isArray(p.instruction_groups)) showInstructionGroups(p.instruction_groups);
  const body = $("task-spaces").querySelector("tbody")!;
  body.replaceChildren();
  if (!p.learned) {
    body.innerHTML = `<tr><td colspan="4">nothing learned yet</td></tr>`;
    if (precisionPlot) { precisionPlot.destroy(); precisionPlot = null; }
    return;
  }
  for (const [name, ts] of Object.entries(p.task_spaces)) {
    const tr = document.createElement("tr");
    tr.dataset.space = name;
    const mean = ts.precision.reduce((a, b) => a + b, 0) / Math.max(1, ts.precision.length);
    const nameCell = document.createElement("td");  // long names break after a dot (<wbr>), the text stays the name
    name.split(".").forEach((part, i) => { if (i) nameCell.append(".", document.createElement("wbr")); nameCell.append(part); });
    tr.appendChild(nameCell);
    for (const c of [ts.importance.replace("_", " "), mean.toFixed(1)]) { const td = document.createElement("td"); td.textContent = c; tr.appendChild(td); }
    const td = document.createElement("td");
    for (const [level, label] of LEVELS) {
      const ins = ts.instructions?.[level];
      if (!ins) continue;
      td.appendChild(levelButton(level, label, ins.sentence, ins.task_spaces, ts.importance === level, true));
    }
    tr.appendChild(td);
    body.appendChild(tr);
  }
  markAddressed(addressed);
  const shown = PLOTTED.filter((n) => p.task_spaces[n]);
  const data: uPlot.AlignedData = [p.times, ...shown.map((n) => p.task_spaces[n].precision)];
  const series: uPlot.Series[] = [{ label: "t [s]" }, ...shown.map((n, i) => ({
    label: `${short(n)} (${p.task_spaces[n].importance.replace("_", " ")})`, stroke: ["#d32f2f", "#1976d2", "#388e3c"][i], width: 2 }))];
  if (precisionPlot) precisionPlot.destroy();
  // Precision is eq. 4.1's p(t), from 0 (free) to p_max (the configured maximum, 100): no unit.
  exportButtons($("precision"), "precision", () => precisionPlot);
  precisionPlot = new uPlot({ width: plotWidth($("precision")), height: 240, series, scales: { x: { time: false } },
    axes: [{ label: "t [s] (the skill's time)" }, { label: "precision p(t), 0 … p_max" }] }, data, $("precision"));
}

