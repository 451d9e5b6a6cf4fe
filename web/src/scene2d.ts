// The scene in 2D: the paper's cells with their (column,row) labels, the blocks where the robot sees them,
// the target, the pencil and the lines as they are drawn. A block is moved by dragging it to another cell
// or from the keyboard (B, G or N picks one up, the arrows move it, Enter puts it down, Escape puts it
// back): PUT /sim/scene. Offline nothing moves.
import { $, note, post } from "./common";
import type { Cell, Point } from "./messages";
import { store } from "./store";

const canvas = $<HTMLCanvasElement>("scene");
const ctx = canvas.getContext("2d")!;
const COLS = 5, ROWS = 6, CELL_CM = 5, PX = 10, M = 25;  // 10 px per cm
let drag: { block: string; x: number; y: number } | null = null;

function cellAt(x: number, y: number): Cell | null {
  const col = Math.floor((x - M) / (CELL_CM * PX)) + 1, row = Math.floor((y - M) / (CELL_CM * PX)) + 1;
  return col >= 1 && col <= COLS && row >= 1 && row <= ROWS ? [col, row] : null;
}
const toPx = (p: Point): Point => [M + p[1] * PX, M + p[0] * PX];  // paper (x down rows, y along columns)

export function drawScene() {
  describeScene();
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.strokeStyle = "#bbb";
  for (let r = 0; r <= ROWS; ++r) { ctx.beginPath(); ctx.moveTo(M, M + r * CELL_CM * PX); ctx.lineTo(M + COLS * CELL_CM * PX, M + r * CELL_CM * PX); ctx.stroke(); }
  for (let c = 0; c <= COLS; ++c) { ctx.beginPath(); ctx.moveTo(M + c * CELL_CM * PX, M); ctx.lineTo(M + c * CELL_CM * PX, M + ROWS * CELL_CM * PX); ctx.stroke(); }
  // Column numbers above, row numbers at the left: cells are named (column,row), as the robot says them.
  ctx.fillStyle = "#555";
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  for (let c = 1; c <= COLS; ++c) ctx.fillText(`${c}`, M + (c - 0.5) * CELL_CM * PX, M / 2);
  for (let r = 1; r <= ROWS; ++r) ctx.fillText(`${r}`, M / 2, M + (r - 0.5) * CELL_CM * PX);
  if (!store.state) return;
  for (const [name, cell] of Object.entries(store.state.scene)) {
    ctx.fillStyle = name === "blue_block" ? "#64b5f6" : name === "green_block" ? "#81c784" : "#e57373";
    const [c, r] = drag && drag.block === name ? (cellAt(drag.x, drag.y) ?? cell) : cell;
    ctx.fillRect(M + (c - 1) * CELL_CM * PX + 5, M + (r - 1) * CELL_CM * PX + 5, CELL_CM * PX - 10, CELL_CM * PX - 10);
    if (name !== "blue_block" && name !== "green_block") {  // a new marker ("?") or an object named at run time
      ctx.fillStyle = "#000";
      ctx.fillText(/^marker_\d+$/.test(name) ? "?" : name.split("_").map((w) => w[0]).join(""), M + (c - 0.5) * CELL_CM * PX, M + (r - 0.5) * CELL_CM * PX);
    }
  }
  if (store.state.target_cm) {  // the target, as the server's rule puts it
    const [tx, ty] = toPx(store.state.target_cm);
    ctx.strokeStyle = "#000";
    ctx.beginPath(); ctx.moveTo(tx - 6, ty); ctx.lineTo(tx + 6, ty); ctx.moveTo(tx, ty - 6); ctx.lineTo(tx, ty + 6); ctx.stroke();
  }
  ctx.strokeStyle = "#d32f2f";
  ctx.fillStyle = "#d32f2f";
  ctx.lineWidth = 2;
  for (const s of store.strokes) {
    if (s.length === 1) { const [x, y] = toPx(s[0]); ctx.beginPath(); ctx.arc(x, y, 2.5, 0, 2 * Math.PI); ctx.fill(); continue; }
    ctx.beginPath();
    s.forEach((p, i) => { const [x, y] = toPx(p); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
    ctx.stroke();
  }
  ctx.lineWidth = 1;
  if (store.state.pencil_cm) {
    const [x, y] = toPx(store.state.pencil_cm);
    ctx.strokeStyle = "#6a1b9a";
    ctx.beginPath(); ctx.arc(x, y, 5, 0, 2 * Math.PI); ctx.stroke();
  }
}

canvas.addEventListener("mousedown", (e) => {
  if (!store.state || !store.online) return;  // offline the blocks stay where the server last had them
  const cell = cellAt(e.offsetX, e.offsetY);
  for (const [name, c] of Object.entries(store.state.scene)) if (cell && c[0] === cell[0] && c[1] === cell[1]) drag = { block: name, x: e.offsetX, y: e.offsetY };
});
canvas.addEventListener("mousemove", (e) => { if (drag) { drag.x = e.offsetX; drag.y = e.offsetY; drawScene(); } });
async function placeBlock(block: string, cell: Cell) {
  const { status, json } = await post("/sim/scene", { [block]: cell }, "PUT");
  if (status !== 200) note(`cannot move the ${blockName(block)}: ${json.error}`, "error");
  else note(`${blockName(block)} moved to (${cell[0]},${cell[1]})`);
}
canvas.addEventListener("mouseup", async (e) => {
  if (!drag) return;
  const cell = cellAt(e.offsetX, e.offsetY), block = drag.block;
  drag = null;
  if (!cell) return drawScene();
  await placeBlock(block, cell);
});
// Without a mouse: the scene takes the focus (Tab); B or G picks up the blue or green block, N the next
// other one (the third block), the arrow keys move it a cell, Enter puts it there, Escape puts it back.
const pixelOf = (c: Cell) => ({ x: M + (c[0] - 0.5) * CELL_CM * PX, y: M + (c[1] - 0.5) * CELL_CM * PX });
// "blue block", "red cup"; a marker nobody named yet is "new object (marker 3)".
const blockName = (n: string) => (/^marker_\d+$/.test(n) ? `new object (marker ${n.slice(7)})` : n.replace(/_/g, " "));
function describeScene() {
  const where = store.state ? Object.entries(store.state.scene).map(([n, c]) => `${blockName(n)} at (${c[0]},${c[1]})`).join(", ") : "not known yet";
  canvas.setAttribute("aria-label", `Scene: ${where}. Keys: B or G picks up the blue or green block, N another block, arrows move it, Enter puts it down, Escape cancels.`);
}
canvas.addEventListener("keydown", (e) => {
  if (!store.state || !store.online) return;
  const others = Object.keys(store.state.scene).filter((n) => n !== "blue_block" && n !== "green_block");
  const pick: Record<string, string | undefined> = { b: "blue_block", g: "green_block",
    n: others[(others.indexOf(drag?.block ?? "") + 1) % Math.max(1, others.length)] };
  const key = e.key.toLowerCase();
  const picked = pick[key];
  if (picked && store.state.scene[picked]) {
    drag = { block: picked, ...pixelOf(store.state.scene[picked]) };
  } else if (drag && e.key.startsWith("Arrow")) {
    const c = cellAt(drag.x, drag.y) ?? store.state.scene[drag.block];
    const d: Record<string, Cell> = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
    const next: Cell = [Math.min(COLS, Math.max(1, c[0] + d[e.key][0])), Math.min(ROWS, Math.max(1, c[1] + d[e.key][1]))];
    drag = { block: drag.block, ...pixelOf(next) };
  } else if (drag && e.key === "Enter") {
    const block = drag.block, cell = cellAt(drag.x, drag.y);
    drag = null;
    if (cell) void placeBlock(block, cell);
  } else if (drag && e.key === "Escape") {
    drag = null;
  } else {
    return;
  }
  e.preventDefault();
  drawScene();
});

