// The trajectories panel: for the chosen task space and dimension, the aligned demonstrations (grey),
// the skill's mean ± 2σ (blue) and the last reproduction (red) over the skill's time, with units.
import uPlot from "uplot";
import { $, plotWidth } from "./common";
import { exportButtons } from "./export";
import type { Trajectory } from "./messages";

/// The right hand's paths (base frame) for the 3D view: demonstrations, their mean, the reproduction.
export type HandPaths = (demos: number[][][], mean: number[][] | null, reproduction: number[][] | null) => void;
let onHandPaths: HandPaths = () => {};
export function initTrajectoriesPanel(handPaths: HandPaths) { onHandPaths = handPaths; }
export function showHandPaths() {
  const hand = trajectories["right_hand.position"];
  if (hand) onHandPaths(hand.demonstrations, hand.mean, hand.reproduction?.values ?? null);
}

let trajectories: Record<string, Trajectory> = {};
let trajPlot: uPlot | null = null;
const spaceSelect = $<HTMLSelectElement>("traj-space"), dimSelect = $<HTMLSelectElement>("traj-dim");
// Units of each kind's values: positions in metres (relative: in the object's frame), the orientation a
// unit quaternion, alignment dot products of the gripper's and the object's axes, the gripper's gap.
const UNITS: Record<string, string> = { position: " [m]", relative_position: " [m]", orientation: " (quaternion)", alignment: " (cos)", gripper: " [m]" };
const DIM_NAMES: Record<string, string[]> = { position: ["x", "y", "z"], relative_position: ["x", "y", "z"], orientation: ["w", "x", "y", "z"], alignment: ["x·x", "y·y", "z·z"], gripper: ["opening"] };

export function showTrajectories(all: Record<string, Trajectory>) {
  trajectories = all;
  const hand = all["right_hand.position"];  // the 3D view's hand paths (base frame)
  onHandPaths(hand?.demonstrations ?? [], hand?.mean ?? null, hand?.reproduction?.values ?? null);
  const names = Object.keys(all);
  const chosen = spaceSelect.value && all[spaceSelect.value] ? spaceSelect.value : (all["right_hand.relative_position.blue_block"] ? "right_hand.relative_position.blue_block" : names[0]);
  spaceSelect.replaceChildren(...names.map((n) => new Option(n, n, false, n === chosen)));
  fillDims();
  plotTrajectory();
}
function fillDims() {
  const t = trajectories[spaceSelect.value];
  if (!t) return;
  const keep = Math.min(Number(dimSelect.value || 0), t.dim - 1);
  const labels = DIM_NAMES[t.kind] ?? [];
  dimSelect.replaceChildren(...Array.from({ length: t.dim }, (_, d) => new Option(labels[d] ?? `${d}`, `${d}`, false, d === keep)));
}
spaceSelect.addEventListener("change", () => { fillDims(); plotTrajectory(); });
dimSelect.addEventListener("change", plotTrajectory);

function plotTrajectory() {
  const t = trajectories[spaceSelect.value];
  if (!t || !t.times.length) {  // nothing learned (e.g. after "forget everything"): no old skill's plot
    if (trajPlot) { trajPlot.destroy(); trajPlot = null; }
    if (!Object.keys(trajectories).length) { spaceSelect.replaceChildren(); dimSelect.replaceChildren(); }
    return;
  }
  const d = Number(dimSelect.value || 0);
  const xs = t.times;
  const col = (rows: number[][]) => rows.map((r) => r[d]);
  const mean = col(t.mean), sd = col(t.std);
  // The reproduction on the skill's time axis (linear interpolation; nothing beyond its end).
  const rep: (number | null)[] = xs.map((x) => {
    const r = t.reproduction;
    if (!r || !r.times.length || x > r.times[r.times.length - 1]) return null;
    let k = r.times.findIndex((rt) => rt >= x);
    if (k <= 0) return r.values[0][d];
    const a = (x - r.times[k - 1]) / (r.times[k] - r.times[k - 1]);
    return r.values[k - 1][d] * (1 - a) + r.values[k][d] * a;
  });
  const data: (number | null)[][] = [xs, ...t.demonstrations.map(col), mean, mean.map((m, i) => m + 2 * sd[i]), mean.map((m, i) => m - 2 * sd[i]), rep];
  const series: uPlot.Series[] = [
    { label: "t [s]" },
    ...t.demonstrations.map((_, k) => ({ label: `demo ${k + 1}`, stroke: "#9e9e9e", width: 1 })),
    { label: "mean", stroke: "#1565c0", width: 2 },
    { label: "+2σ", stroke: "#64b5f6", width: 1, dash: [4, 4] },
    { label: "−2σ", stroke: "#64b5f6", width: 1, dash: [4, 4] },
    { label: "reproduction", stroke: "#d32f2f", width: 2 },
  ];
  if (trajPlot) trajPlot.destroy();
  const unit = UNITS[t.kind] ?? "";
  exportButtons($("trajectories"), "trajectories", () => trajPlot);
  trajPlot = new uPlot({ width: plotWidth($("trajectories")), height: 240, series, scales: { x: { time: false } }, legend: { show: false },
    axes: [{ label: "t [s] (the skill's time)" }, { label: `${DIM_NAMES[t.kind]?.[d] ?? d}${unit}` }] }, data as uPlot.AlignedData, $("trajectories"));
}

