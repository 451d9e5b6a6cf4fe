// The lfd dashboard: command bar with completion, transcript, mode, the scene (paper, blocks, target,
// pencil, drawn lines; drag a block to move it), the simulated teacher, results, the precision plot and
// a teleoperation pad. State arrives over the WebSocket stream; commands go to the REST API. Every
// message from the server is checked before it is used; the view reconnects by itself.
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import "./style.css";

const token = new URLSearchParams(location.search).get("token") ?? "";
const api = (path: string) => `/api/v1${path}`;
const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

type Cell = [number, number];
interface State { mode: string; scene: Record<string, Cell>; demonstrations: number; skill_learned: boolean; pencil_cm?: [number, number]; }
interface Reproduction { strokes_cm: [number, number][][]; target_cm?: [number, number]; drawn?: boolean; d_min_cm?: number; d_max_cm?: number; length_cm?: number; }

function isState(x: unknown): x is State {
  const s = x as State;
  return typeof s === "object" && s !== null && typeof s.mode === "string" && typeof s.scene === "object" && typeof s.demonstrations === "number";
}

// ---- transcript and commands -------------------------------------------------------------------
function note(text: string, cls = "") {
  const li = document.createElement("li");
  li.textContent = text;
  if (cls) li.className = cls;
  $("transcript").appendChild(li);
  li.scrollIntoView({ block: "nearest" });
}

async function post(path: string, body: unknown, method = "POST"): Promise<{ status: number; json: any }> {
  const r = await fetch(api(path), { method, headers: { "Content-Type": "application/json", Authorization: `Bearer ${token}` }, body: JSON.stringify(body) });
  let json: any = null;
  try { json = await r.json(); } catch { json = { error: "no JSON in the answer" }; }
  return { status: r.status, json };
}

async function say(text: string) {
  note(`you: ${text}`);
  const { status, json } = await post("/commands", { text });
  if (status === 200 && typeof json.reply === "string") note(`robot: ${json.reply}`, "robot");
  else if (status === 422) note(`not understood; did you mean: ${(json.suggestions ?? []).join(" | ")}`, "error");
  else note(`error ${status}: ${json.error ?? ""}`, "error");
  refreshSlow();
}

$("command-form").addEventListener("submit", (e) => {
  e.preventDefault();
  const input = $<HTMLInputElement>("command");
  const text = input.value.trim();
  if (text) void say(text);
  input.value = "";
});
document.querySelectorAll<HTMLButtonElement>("button[data-say]").forEach((b) => b.addEventListener("click", () => void say(b.dataset.say!)));
$("teacher").addEventListener("click", async () => {
  note("teacher: demonstrating in the current scene ...");
  const { status, json } = await post("/sim/teacher/demonstrate", {});
  note(status === 200 ? `robot: ${json.reply}` : `error ${status}: ${json.error ?? ""}`, status === 200 ? "robot" : "error");
  refreshSlow();
});

fetch(api("/grammar")).then((r) => r.json()).then((g) => {
  const list = $("sentences");
  for (const s of g.sentences as string[]) {
    const o = document.createElement("option");
    o.value = s;
    list.appendChild(o);
  }
}).catch(() => note("could not load the command list", "error"));

// ---- scene ------------------------------------------------------------------------------------
const canvas = $<HTMLCanvasElement>("scene");
const ctx = canvas.getContext("2d")!;
const COLS = 5, ROWS = 6, CELL_CM = 5, PX = 10, M = 25;  // 10 px per cm
let state: State | null = null;
let last: Reproduction | null = null;
let drag: { block: string; x: number; y: number } | null = null;

function cellAt(x: number, y: number): Cell | null {
  const col = Math.floor((x - M) / (CELL_CM * PX)) + 1, row = Math.floor((y - M) / (CELL_CM * PX)) + 1;
  return col >= 1 && col <= COLS && row >= 1 && row <= ROWS ? [col, row] : null;
}
const toPx = (p: [number, number]): [number, number] => [M + p[1] * PX, M + p[0] * PX];  // paper (x down rows, y along columns)

function drawScene() {
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.strokeStyle = "#bbb";
  for (let r = 0; r <= ROWS; ++r) { ctx.beginPath(); ctx.moveTo(M, M + r * CELL_CM * PX); ctx.lineTo(M + COLS * CELL_CM * PX, M + r * CELL_CM * PX); ctx.stroke(); }
  for (let c = 0; c <= COLS; ++c) { ctx.beginPath(); ctx.moveTo(M + c * CELL_CM * PX, M); ctx.lineTo(M + c * CELL_CM * PX, M + ROWS * CELL_CM * PX); ctx.stroke(); }
  if (!state) return;
  for (const [name, cell] of Object.entries(state.scene)) {
    ctx.fillStyle = name === "blue_block" ? "#64b5f6" : "#81c784";
    const [c, r] = drag && drag.block === name ? (cellAt(drag.x, drag.y) ?? cell) : cell;
    ctx.fillRect(M + (c - 1) * CELL_CM * PX + 5, M + (r - 1) * CELL_CM * PX + 5, CELL_CM * PX - 10, CELL_CM * PX - 10);
  }
  const blue = state.scene["blue_block"];
  if (blue && blue[1] < ROWS) {  // the target: the middle of the cell below the blue block
    const [tx, ty] = toPx([(blue[1] + 0.5) * CELL_CM, (blue[0] - 0.5) * CELL_CM]);
    ctx.strokeStyle = "#000";
    ctx.beginPath(); ctx.moveTo(tx - 6, ty); ctx.lineTo(tx + 6, ty); ctx.moveTo(tx, ty - 6); ctx.lineTo(tx, ty + 6); ctx.stroke();
  }
  if (last) {
    ctx.strokeStyle = "#d32f2f";
    ctx.fillStyle = "#d32f2f";
    ctx.lineWidth = 2;
    for (const s of last.strokes_cm) {
      if (s.length === 1) { const [x, y] = toPx(s[0]); ctx.beginPath(); ctx.arc(x, y, 2.5, 0, 2 * Math.PI); ctx.fill(); continue; }
      ctx.beginPath();
      s.forEach((p, i) => { const [x, y] = toPx(p); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
      ctx.stroke();
    }
    ctx.lineWidth = 1;
  }
  if (state.pencil_cm) {
    const [x, y] = toPx(state.pencil_cm);
    ctx.strokeStyle = "#6a1b9a";
    ctx.beginPath(); ctx.arc(x, y, 5, 0, 2 * Math.PI); ctx.stroke();
  }
}

canvas.addEventListener("mousedown", (e) => {
  if (!state) return;
  const cell = cellAt(e.offsetX, e.offsetY);
  for (const [name, c] of Object.entries(state.scene)) if (cell && c[0] === cell[0] && c[1] === cell[1]) drag = { block: name, x: e.offsetX, y: e.offsetY };
});
canvas.addEventListener("mousemove", (e) => { if (drag) { drag.x = e.offsetX; drag.y = e.offsetY; drawScene(); } });
canvas.addEventListener("mouseup", async (e) => {
  if (!drag) return;
  const cell = cellAt(e.offsetX, e.offsetY), block = drag.block;
  drag = null;
  if (!cell) return drawScene();
  const { status, json } = await post("/sim/scene", { [block]: cell }, "PUT");
  if (status !== 200) note(`cannot move the ${block.replace("_", " ")}: ${json.error}`, "error");
  else note(`${block.replace("_", " ")} moved to (${cell[0]},${cell[1]})`);
});

// ---- results and precision ---------------------------------------------------------------------
let plot: uPlot | null = null;
const PLOTTED = ["right_hand.position", "right_hand.relative_position.blue_block", "right_hand.relative_position.green_block"];
async function refreshSlow() {
  try {
    const r = await fetch(api("/reproductions/last"));
    if (r.status === 200) {
      last = (await r.json()) as Reproduction;
      $("result").textContent = last.drawn
        ? `d_min ${last.d_min_cm!.toFixed(2)} cm   d_max ${last.d_max_cm!.toFixed(2)} cm   l ${last.length_cm!.toFixed(2)} cm`
        : "the last reproduction drew nothing";
    }
    const p = await (await fetch(api("/skill/precision"))).json();
    if (!p.learned) return;
    const data: uPlot.AlignedData = [p.times, ...PLOTTED.map((n) => p.task_spaces[n].precision)];
    const series: uPlot.Series[] = [{ label: "t [s]" }, ...PLOTTED.map((n, i) => ({
      label: `${n} (${p.task_spaces[n].importance})`, stroke: ["#d32f2f", "#1976d2", "#388e3c"][i], width: 2 }))];
    if (plot) plot.destroy();
    plot = new uPlot({ width: 460, height: 260, series, scales: { x: { time: false } } }, data, $("precision"));
  } catch (e) {
    note(`could not refresh: ${e}`, "error");
  }
  drawScene();
}

// ---- the state stream, reconnecting by itself ---------------------------------------------------
let lastMode = "", lastDemos = -1, retry = 500;
function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}${api("/stream")}?token=${token}`);
  ws.onopen = () => { $("connection").textContent = "online"; $("connection").className = "badge on"; retry = 500; refreshSlow(); };
  ws.onclose = () => {
    $("connection").textContent = "offline";
    $("connection").className = "badge off";
    setTimeout(connect, retry);
    retry = Math.min(retry * 2, 5000);
  };
  ws.onmessage = (ev) => {
    let msg: any;
    try { msg = JSON.parse(ev.data); } catch { return; }
    if (msg?.type === "event" && typeof msg.event?.type === "string") {
      const e = msg.event;
      if (e.type === "said" && typeof e.text === "string") note(`robot: ${e.text}`, "robot");
      if (e.type === "reproduction") note("robot: reproduction finished", "robot");
      if (e.type === "skill" || e.type === "reproduction") refreshSlow();
      return;
    }
    if (msg?.type !== "state" || !isState(msg.state)) return;
    state = msg.state;
    $("mode").textContent = state!.mode;
    $("counts").textContent = `${state!.demonstrations} demonstration(s), skill ${state!.skill_learned ? "learned" : "not learned"}`;
    if (state!.mode !== lastMode || state!.demonstrations !== lastDemos) {
      lastMode = state!.mode;
      lastDemos = state!.demonstrations;
      refreshSlow();
    }
    drawScene();
  };
}
connect();
drawScene();
