// A plot's picture and numbers for a report: PNG (the plot as drawn, on white, with its legend's labels in
// their colours) and CSV (a column per series, as the plot has them), from two buttons beside the plot.
import type uPlot from "uplot";

function download(name: string, blob: Blob) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

const label = (s: uPlot.Series, i: number) => (typeof s.label === "string" && s.label ? s.label : `series ${i}`);

/// The plot's data as CSV: a header of the series' labels, a row per x (empty where a series has none).
export function plotCsv(u: uPlot): string {
  const cell = (v: unknown) => (v === null || v === undefined || (typeof v === "number" && !Number.isFinite(v)) ? "" : String(v));
  const quote = (s: string) => (/[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s);
  const lines = [u.series.map((s, i) => quote(label(s, i))).join(",")];
  const n = u.data[0]?.length ?? 0;
  for (let r = 0; r < n; ++r) lines.push(u.data.map((col) => cell((col as ArrayLike<unknown>)[r])).join(","));
  return lines.join("\n") + "\n";
}

export function plotPng(u: uPlot, title: string): Promise<Blob> {
  const plot = u.ctx.canvas, scale = plot.width / Math.max(1, u.width), line = 18 * scale;
  const labels = u.series.slice(1).filter((s) => s.show !== false);
  const c = document.createElement("canvas");
  c.width = plot.width;
  c.height = plot.height + line * (labels.length + 2);
  const x = c.getContext("2d")!;
  x.fillStyle = "#fff";
  x.fillRect(0, 0, c.width, c.height);
  x.font = `${13 * scale}px sans-serif`;
  x.fillStyle = "#000";
  x.fillText(title, 8 * scale, line * 0.8);
  x.drawImage(plot, 0, line);
  labels.forEach((s, i) => {
    x.fillStyle = typeof s.stroke === "string" ? s.stroke : "#000";
    x.fillText(label(s, i + 1), 8 * scale, plot.height + line * (i + 1.8));
  });
  return new Promise((resolve, reject) => c.toBlob((b) => (b ? resolve(b) : reject(new Error("no PNG"))), "image/png"));
}

/// "PNG" and "CSV" buttons at the top of the plot's box (once), exporting whatever plot `current` gives at
/// the click.
export function exportButtons(box: HTMLElement, name: string, current: () => uPlot | null) {
  if (box.querySelector(":scope > .export")) return;
  const bar = document.createElement("div");
  bar.className = "export row";
  for (const kind of ["PNG", "CSV"] as const) {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = kind;
    b.dataset.export = kind.toLowerCase();
    b.setAttribute("aria-label", `download the ${name} plot as ${kind}`);
    b.addEventListener("click", async () => {
      const u = current();
      if (!u) return;
      if (kind === "CSV") download(`${name}.csv`, new Blob([plotCsv(u)], { type: "text/csv" }));
      else download(`${name}.png`, await plotPng(u, name.replace(/-/g, " ")));
    });
    bar.appendChild(b);
  }
  box.prepend(bar);
}
