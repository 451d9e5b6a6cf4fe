// The experiment runner of the dashboard: the form that starts a run of the thesis's §6 (POST
// /experiments), its progress, table of d_min / d_max / l per condition and N beside the thesis's, and
// the d_min-against-N plot.
import uPlot from "uplot";
import { $, get, plotWidth, post } from "./common";
import { exportButtons } from "./export";

let experimentId = "";
let dminPlot: uPlot | null = null;
$("experiment-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const f = e.target as HTMLFormElement;
  const conditions = ["auto", "spoken", "correction", "auto+", "correction+", "spoken+"].filter((c) => (f.elements.namedItem(c) as HTMLInputElement).checked);
  const value = (n: string) => (f.elements.namedItem(n) as HTMLInputElement).value;
  const { status, json } = await post("/experiments", { conditions, demos: Number(value("demos")), trials: Number(value("trials")), test_cells: value("cells") });
  if (status !== 202) { $("experiment-status").textContent = `${json.error}${json.detail ? ` (${typeof json.detail === "string" ? json.detail : JSON.stringify(json.detail)})` : ""}`; return; }
  experimentId = json.id;
  $("experiment-status").textContent = `${json.id} running`;
  $<HTMLButtonElement>("experiment-cancel").disabled = false;
});
$("experiment-cancel").addEventListener("click", () => { if (experimentId) void post(`/experiments/${experimentId}`, undefined, "DELETE"); });
// Every trial of the shown experiment as CSV (GET /experiments/{id}.csv, with the page's token).
$("experiment-csv").addEventListener("click", async () => {
  const r = await get(`/experiments/${experimentId}.csv`);
  if (r.status !== 200) { $("experiment-status").textContent = `no CSV: ${(await r.json()).error ?? r.status}`; return; }
  const a = document.createElement("a");
  a.href = URL.createObjectURL(await r.blob());
  a.download = `${experimentId}.csv`;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
});

export async function refreshExperiment(id: string) {
  const r = await get(`/experiments/${id}`);
  if (r.status !== 200) return;
  const e = await r.json();
  experimentId = id;
  const bar = $<HTMLProgressElement>("experiment-progress");
  bar.max = Math.max(1, e.total);
  bar.value = e.done;
  $("experiment-status").textContent = `${e.id} ${e.status}: ${e.done}/${e.total} reproductions, ${e.elapsed_s.toFixed(1)} s` + (e.error ? ` (${e.error})` : "");
  $<HTMLButtonElement>("experiment-cancel").disabled = e.status !== "running";
  $<HTMLButtonElement>("experiment-csv").disabled = e.status !== "done";
  if (e.status === "done") showExperiment(e.result);
}

function showExperiment(result: any) {
  const table = $<HTMLTableElement>("experiment-table");
  const fmt = (row: any, m: string) => row[`${m}_mean_cm`] === undefined ? "—" : `${row[`${m}_mean_cm`].toFixed(2)} ± ${(row[`${m}_sigma_cm`] ?? 0).toFixed(2)}`;
  // The thesis's d_min over the same cells (Appendix A, Table 6.3): the mean of its per-cell values.
  const thesis = (cond: string, n: number, k: number): number | undefined => {
    const v = ((result.per_cell ?? []) as any[]).filter((e) => e.condition === cond && e.n === n && e.corrections === k && e.d_min_thesis_cm !== undefined)
      .map((e) => e.d_min_thesis_cm as number);
    return v.length ? v.reduce((a, b) => a + b, 0) / v.length : undefined;
  };
  let html = "<thead><tr><th>condition</th><th>N</th><th>corrections</th><th>d_min [cm]</th><th>thesis d_min [cm]</th><th>d_max [cm]</th><th>l [cm]</th><th title='the fastest joint’s peak speed during the reproduction, % of its velocity limit'>peak joint speed [% of limit]</th><th>not drawn</th></tr></thead><tbody>";
  const curves: Record<string, Map<number, number>> = {};
  for (const [cond, rows] of Object.entries(result.summary as Record<string, any[]>)) {
    for (const row of rows) {
      const th = thesis(cond, row.n, row.corrections);
      html += `<tr><td>${cond}</td><td>${row.n}</td><td>${row.corrections}</td><td>${fmt(row, "d_min")}</td><td>${th === undefined ? "—" : th.toFixed(2)}</td><td>${fmt(row, "d_max")}</td><td>${fmt(row, "l")}</td><td>${row.peak_speed_mean_pct === undefined ? "—" : row.peak_speed_mean_pct.toFixed(0)}</td><td>${row.d_min_trials_not_drawn}</td></tr>`;
      const corrections = cond.startsWith("correction");  // one N only: no curve over N
      if (!corrections && row.d_min_mean_cm !== undefined) (curves[cond] ??= new Map()).set(row.n, row.d_min_mean_cm);
      if (!corrections && th !== undefined) (curves[`thesis ${cond}`] ??= new Map()).set(row.n, th);
    }
  }
  if (result.sigma_max?.position !== undefined)
    html += `<caption>teacher ${result.options?.teacher ?? "?"}, σ_max positions ${(100 * result.sigma_max.position).toFixed(1)} cm (${result.calibrated ? "calibrated" : "the config's"}); thesis: the same cells' values of Appendix A / Table 6.3</caption>`;
  table.innerHTML = html + "</tbody>";
  const ns = [...new Set(Object.values(curves).flatMap((m) => [...m.keys()]))].sort((a, b) => a - b);
  if (dminPlot) { dminPlot.destroy(); dminPlot = null; }
  if (!ns.length) return;
  const conds = Object.keys(curves);
  const data = [ns, ...conds.map((c) => ns.map((n) => curves[c].get(n) ?? null))] as uPlot.AlignedData;
  const colour = (c: string) => (c.endsWith("auto") ? "#d32f2f" : c.endsWith("auto+") ? "#f57c00" : c.endsWith("spoken+") ? "#7b1fa2" : "#1976d2");
  const series: uPlot.Series[] = [{ label: "N" }, ...conds.map((c) => ({ label: `${c} d_min [cm]`, stroke: colour(c), width: c.startsWith("thesis") ? 1 : 2,
    dash: c.startsWith("thesis") ? [5, 4] : undefined, points: { show: true } }))];
  exportButtons($("experiment-plot"), "d_min-against-N", () => dminPlot);
  dminPlot = new uPlot({ width: plotWidth($("experiment-plot")), height: 220, series, scales: { x: { time: false }, y: { range: (_u, _min, max) => [0, Math.max(1, max * 1.1)] } },
    axes: [{ label: "N (demonstrations)", incrs: [1, 2, 5] }, { label: "d_min [cm]" }] }, data, $("experiment-plot"));
}


// A merged study (lfd-study's DIR/merged.json, opened from disk): its table of the metric's mean ± σ over
// the replicate per condition, N and the other axes, and its plot against the study's x axis at each
// condition's largest N (or against N), the thesis's value dashed — the figure lfd-study draws.
let studyPlot: uPlot | null = null;
$("study-file").addEventListener("change", async (e) => {
  const file = (e.target as HTMLInputElement).files?.[0];
  if (!file) return;
  let merged: any;
  try { merged = JSON.parse(await file.text()); } catch (err) { $("study-status").textContent = `${file.name} is not JSON: ${(err as Error).message}`; return; }
  if (!merged || !Array.isArray(merged.runs) || !Array.isArray(merged.tables) || typeof merged.metric !== "string") {
    $("study-status").textContent = `${file.name} is not a merged study (lfd-study's merged.json has runs, tables and metric)`;
    $("study-output").hidden = true;
    return;
  }
  showStudy(merged, file.name);
});

function showStudy(merged: any, name: string) {
  const unit = merged.metric === "peak_speed" ? "pct" : "cm", x: string = merged.x ?? "";
  const rows = merged.tables as any[];
  const axesText = (a: Record<string, unknown>, skip = "") => Object.entries(a ?? {}).filter(([k]) => k !== skip).map(([k, v]) => `${k}=${v}`).join(" ");
  const num = (v: unknown, d = 2) => (typeof v === "number" ? v.toFixed(d) : "—");
  let html = `<caption>${merged.metric} [${unit === "cm" ? "cm" : "% of the limit"}]: mean ± σ over ${merged.replicate || "runs"}, ${merged.runs.length} runs</caption>`;
  html += `<thead><tr><th>condition</th><th>N</th><th>corrections</th><th>axes</th><th>${merged.metric}</th><th>runs</th><th>thesis [cm]</th></tr></thead><tbody>`;
  for (const r of rows)
    html += `<tr><td>${r.condition}</td><td>${r.n}</td><td>${r.corrections}</td><td>${axesText(r.axes)}</td><td>${num(r[`mean_${unit}`])} ± ${num(r[`sigma_${unit}`])}</td><td>${r.runs}${r.runs_not_drawn ? ` (+${r.runs_not_drawn} not drawn)` : ""}</td><td>${num(r.thesis_mean_cm)}</td></tr>`;
  $<HTMLTableElement>("study-table").innerHTML = html + "</tbody>";
  // The plot: rows of each condition's largest N (and most corrections) against x, else against N.
  const last: Record<string, [number, number]> = {};
  for (const r of rows) {
    const l = last[r.condition];
    if (!l || r.n > l[0] || (r.n === l[0] && r.corrections > l[1])) last[r.condition] = [r.n, r.corrections];
  }
  const curves: Record<string, Map<number, number>> = {};
  for (const r of rows) {
    if (x ? (r.n !== last[r.condition][0] || r.corrections !== last[r.condition][1]) : r.corrections > 1) continue;
    const at = x ? Number(r.axes?.[x]) : r.n, label = `${r.condition} ${axesText(r.axes, x)}`.trim();
    if (typeof r[`mean_${unit}`] === "number") (curves[label] ??= new Map()).set(at, r[`mean_${unit}`]);
    if (typeof r.thesis_mean_cm === "number") (curves[`thesis ${label}`] ??= new Map()).set(at, r.thesis_mean_cm);
  }
  const xs = [...new Set(Object.values(curves).flatMap((m) => [...m.keys()]))].sort((a, b) => a - b);
  if (studyPlot) { studyPlot.destroy(); studyPlot = null; }
  $("study-output").hidden = false;
  $("study-status").textContent = `${name}: ${merged.runs.length} runs, ${rows.length} rows`;
  if (!xs.length) return;
  const labels = Object.keys(curves);
  const palette = ["#1976d2", "#d32f2f", "#388e3c", "#7b1fa2", "#f57c00", "#455a64"];
  const colourOf = (l: string) => palette[labels.filter((c) => !c.startsWith("thesis ")).indexOf(l.replace(/^thesis /, "")) % palette.length] ?? "#888";
  const series: uPlot.Series[] = [{ label: x || "N" }, ...labels.map((l) => ({ label: `${l} [${unit}]`, stroke: colourOf(l), width: l.startsWith("thesis ") ? 1 : 2,
    dash: l.startsWith("thesis ") ? [5, 4] : undefined, points: { show: true } }))];
  const data = [xs, ...labels.map((l) => xs.map((v) => curves[l].get(v) ?? null))] as uPlot.AlignedData;
  exportButtons($("study-plot"), "study", () => studyPlot);
  studyPlot = new uPlot({ width: plotWidth($("study-plot")), height: 220, series, scales: { x: { time: false }, y: { range: (_u, _min, max) => [0, Math.max(1, max * 1.1)] } },
    axes: [{ label: x ? `${x}${x === "teacher-variability" ? " (× the documented spreads)" : ""}` : "N (demonstrations)" }, { label: `${merged.metric} [${unit}]` }] }, data, $("study-plot"));
}
