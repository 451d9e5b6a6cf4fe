// The lfd dashboard: command bar with history and completion, transcript, mode, the scene (paper,
// blocks, target, pencil, the lines drawn live; drag a block to move it), the simulated teacher,
// results, precision curves, trajectories (aligned demonstrations, mean ± 2σ, last reproduction), the
// task-space table whose buttons say the instruction, the experiment runner and a teleoperation pad.
// Everything live arrives over the WebSocket stream (stream.ts; every message checked by messages.ts);
// commands go to the REST API. Every message is checked before it is used; the view reconnects.
import "uplot/dist/uPlot.min.css";
import "./style.css";
import { $, api, get, note, post, setText, UNREACHABLE } from "./common";
import { startEnrolment } from "./enrolment";
import { refreshExperiment } from "./experiments";
import type { RobotView } from "./robot3d";
import { isEvent, isReproduction, type Point, type Reproduction, type ServerEvent, type State, type StreamMessage } from "./messages";
import { Stream } from "./stream";
import { initPrecisionPanel, showPrecision } from "./precision";
import { initTrajectoriesPanel, showHandPaths, showTrajectories } from "./trajectories";
import { initLibrary, refreshDemonstrations, refreshSkills } from "./library";
import { drawScene } from "./scene2d";
import { store } from "./store";
import { connectionLost, initVoice, playReply, recogniserReady, restartListening } from "./voice";


// ---- transcript and commands -------------------------------------------------------------------


const history: string[] = [];
let historyAt = 0;
async function say(text: string) {
  note(`you: ${text}`);
  history.push(text);
  historyAt = history.length;
  const { status, json } = await post("/commands", { text });
  if (status === 200 && typeof json.reply === "string") note(`robot: ${json.reply}`, json.accepted ? "robot" : "refused");
  else if (json?.error === UNREACHABLE) note(`not sent: ${UNREACHABLE}`, "error");
  else if (status === 422) {
    const meant: string[] = Array.isArray(json.suggestions) ? json.suggestions.filter((x: unknown) => typeof x === "string") : [];
    note("not understood; did you mean:", "error", meant.map((m) => ({ label: m, onclick: () => void say(m) })));
  }
  else note(`error ${status}: ${json.error ?? ""}`, "error");
}

// The robot's question ("Did you say ...?", "forget everything?", "Which hand?") with a button per
// answer: each says its sentence, as typing it would. Redrawn only when the question changes.
let shownQuestion = "";
function showQuestion(q: { text: string; answers: string[] } | null) {
  const key = q && typeof q.text === "string" && Array.isArray(q.answers) ? JSON.stringify(q) : "";
  if (key === shownQuestion) return;
  shownQuestion = key;
  const box = $("question");
  box.hidden = key === "";
  const answers = $("question-answers");
  answers.replaceChildren();
  if (!key) return;
  $("question-text").textContent = q!.text;
  for (const a of q!.answers) {
    const b = document.createElement("button");
    b.textContent = a;
    b.dataset.answer = a;
    b.addEventListener("click", () => { void say(a); });
    answers.appendChild(b);
  }
}

const input = $<HTMLInputElement>("command");
$("command-form").addEventListener("submit", (e) => {
  e.preventDefault();
  const text = input.value.trim();
  if (text) void say(text);
  input.value = "";
});
input.addEventListener("keydown", (e) => {
  if (e.key !== "ArrowUp" && e.key !== "ArrowDown") return;
  if (!history.length || (input.list && input.value && !history.includes(input.value))) return;
  e.preventDefault();
  historyAt = Math.max(0, Math.min(history.length, historyAt + (e.key === "ArrowUp" ? -1 : 1)));
  input.value = history[historyAt] ?? "";
});
document.querySelectorAll<HTMLButtonElement>("button[data-say]").forEach((b) => b.addEventListener("click", () => void say(b.dataset.say!)));
// Escape anywhere says "stop" (a robot is dangerous: the quickest way to stop it is the one key every
// keyboard has), unless the scene used it to put a block back.
document.addEventListener("keydown", (e) => {
  if (e.key !== "Escape" || e.defaultPrevented || e.repeat) return;
  void say("stop");
});
// "/" anywhere but a text field goes to the command bar; a skip link moves the focus to its target (a
// table: its first button), so a keyboard needs a few Tabs, not hundreds.
document.addEventListener("keydown", (e) => {
  const t = e.target as HTMLElement | null;
  if (e.key !== "/" || e.defaultPrevented || e.ctrlKey || e.altKey || e.metaKey || t?.closest("input, textarea, select, [contenteditable]")) return;
  e.preventDefault();
  $<HTMLInputElement>("command").focus();
});
document.querySelectorAll<HTMLAnchorElement>("#skip a").forEach((a) => a.addEventListener("click", (e) => {
  e.preventDefault();
  const target = document.querySelector<HTMLElement>(a.getAttribute("href")!);
  const first = target?.matches("table") ? target.querySelector<HTMLElement>("button:not(:disabled)") : target;
  (first ?? target)?.focus();
  (first ?? target)?.scrollIntoView({ block: "center" });
}));
// A button whose request takes a while (the teacher's demonstration, a calibration) is disabled until
// its answer: a second click could only be refused (409). A refusal says the robot's reason.
async function whileBusy(b: HTMLButtonElement, work: () => Promise<void>) {
  b.disabled = true;
  b.setAttribute("aria-busy", "true");
  try {
    await work();
  } finally {
    b.removeAttribute("aria-busy");
    if (store.online) b.disabled = false;
    else b.dataset.offline = "1";  // enabled again with the others when the stream is back
  }
}
function noteAnswer(status: number, json: any) {
  if (status === 200) note(`robot: ${json.reply}`, "robot");
  else if (json?.error === UNREACHABLE) note(`not sent: ${UNREACHABLE}`, "error");
  else if (status === 409) note(`robot: ${json.error ?? json.reply ?? "not now"}`, "refused");
  else note(`error ${status}: ${json.error ?? json.reply ?? ""}`, "error");
}
$("teacher").addEventListener("click", () => void whileBusy($("teacher"), async () => {
  note("teacher: demonstrating in the current scene ...");
  const { status, json } = await post("/sim/teacher/demonstrate", {});
  noteAnswer(status, json);
}));

// The sigma_max calibration of §6.1: by the simulated teacher, or motion by motion by a person.
$("calibrate").addEventListener("click", () => void whileBusy($("calibrate"), async () => {
  note("teacher: moving the arm and hand at random six times (calibration) ...");
  const { status, json } = await post("/sim/teacher/calibrate", {});
  noteAnswer(status, json);
}));
for (const [id, route] of [["calib-start", "/calibration/start"], ["calib-stop", "/calibration/stop"]] as const)
  $(id).addEventListener("click", () => void whileBusy($(id), async () => {
    const { status, json } = await post(route, {});
    noteAnswer(status, json);
  }));

get("/grammar").then((r) => r.json()).then((g) => {
  const list = $("sentences");
  for (const s of g.sentences as string[]) {
    const o = document.createElement("option");
    o.value = s;
    list.appendChild(o);
  }
}).catch(() => note("could not load the command list", "error"));

// ---- scene: web/src/scene2d.ts ------------------------------------------------------------------
let last: Reproduction | null = null;  // the last reproduction's result

function applyDrawing(reset: boolean, changed: { index: number; points: Point[] }[]) {
  if (reset) store.strokes = [];
  for (const s of changed) {
    while (store.strokes.length <= s.index) store.strokes.push([]);
    store.strokes[s.index].push(...s.points);
  }
  view3d?.setStrokes(store.strokes);
  drawScene();
}

// ---- results ----------------------------------------------------------------------------------
async function refreshResult() {
  try {
    const r = await get("/reproductions/last");
    if (r.status !== 200) return;
    const j = await r.json();
    if (!isReproduction(j)) { note("the last reproduction's answer is not one (no strokes_cm)", "error"); return; }
    last = j;
    $("result").textContent = last.drawn
      ? `d_min ${last.d_min_cm!.toFixed(2)} cm   d_max ${last.d_max_cm!.toFixed(2)} cm   l ${last.length_cm!.toFixed(2)} cm`
      : "the last reproduction drew nothing";
  } catch (e) {
    note(`could not load the result: ${e}`, "error");
  }
}

// ---- the stream and the panels ------------------------------------------------------------------
const stream = new Stream({ opened: streamOpened, closed: streamClosed, message: streamMessage });
initPrecisionPanel({ say: (sentence) => void say(sentence), skillChanged: refreshPlan });
initTrajectoriesPanel((demos, mean, rep) => view3d?.setPaths(demos, mean, rep));
initLibrary({ view: () => view3d, online: () => store.online });
initVoice((frame) => stream.send(frame));

// ---- online and offline -------------------------------------------------------------------------
// Offline (the stream closed), every control of the page is disabled, the scene greyed, and the banner
// says why and what to do; online again, the controls the page disabled come back.
function setOnline(on: boolean, why = "") {
  store.online = on;
  document.body.classList.toggle("offline", !on);
  $("connection").textContent = on ? "online" : "offline";
  $("connection").className = `badge ${on ? "on" : "off"}`;
  $("offline").hidden = on;
  if (!on) {
    setText("offline-text", why);
    $("robot").textContent = "robot ?";  // not known until the server answers again
    $("robot").className = "badge unknown";
  }
  document.querySelectorAll<HTMLButtonElement | HTMLInputElement | HTMLSelectElement>("main button, main input, main select").forEach((el) => {
    if (!on && !el.disabled) { el.disabled = true; el.dataset.offline = "1"; }
    if (on && el.dataset.offline) { el.disabled = false; delete el.dataset.offline; }
  });
  drawScene();
}
// A server started on another port (or another machine, or with another data directory) cannot tell this
// page: its address, as printed (and written to <data-dir>/url), is pasted into the banner and opened.
function serverAddressProblem(text: string): string | null {
  let u: URL;
  try { u = new URL(text); } catch { return `"${text.slice(0, 80)}" is not an address: paste the whole line the server printed, http://HOST:PORT/?token=…`; }
  if (u.protocol !== "http:" && u.protocol !== "https:") return `${u.protocol} is not the server's: its address starts with http:// (or https:// with TLS)`;
  if (!u.searchParams.get("token")) return "that address has no ?token=…: the server prints it whole, and writes it to <data-dir>/url";
  return null;
}
$("reconnect").addEventListener("submit", (e) => {
  e.preventDefault();
  const text = $<HTMLInputElement>("server-url").value.trim();
  const problem = serverAddressProblem(text);
  setText("reconnect-error", problem ?? "opening…");
  if (!problem) location.assign(new URL(text).href);
});
// Why the stream is closed: the server is down (or elsewhere), or it no longer takes this page's token.
async function whyOffline(): Promise<string> {
  const where = location.host;
  const up = await fetch(api("/health")).then((r) => r.ok).catch(() => false);
  if (!up) return `Offline: the server at ${where} does not answer. Retrying every few seconds; if it was started on another port, paste the address it printed below.`;
  const s = await get("/state");
  if (s.status === 401) return `Offline: the server at ${where} does not accept this page's token (it was started with another data directory?). Paste the address it printed (…?token=…) below.`;
  if (s.status === 403) return `Offline: the server at ${where} refuses this page's address (${location.hostname}); start it with --allow-host ${location.hostname} or open it by the address it printed.`;
  return `Offline: the stream from ${where} closed; reconnecting.`;
}

// ---- the transcript of what happened before the page was (re)loaded ------------------------------
// At the first connection the server's recent events (GET /events, the last 500) fill the transcript:
// commands with their replies and what the robot said. Stream events arriving meanwhile wait for them.
let backfilled = false;
let heldEvents: ServerEvent[] | null = null;
function showEvent(e: ServerEvent) {
  if (e.type === "said" && typeof e.text === "string") note(`robot: ${e.text}`, "robot");
  if (e.type === "reproduction") note("robot: reproduction finished", "robot");
  if (e.type === "experiment" && typeof e.id === "string") void refreshExperiment(e.id);
}
// A dictating voice halted the moving robot before its words were known (the server's halt_on_voice).
const VOICE_HALTED = "heard your voice while the robot moved: stopped";
async function backfill() {
  let upTo = -1;
  const r = await get("/events?since=0");
  const list: unknown = r.status === 200 ? await r.json().catch(() => []) : [];
  const past: string[] = [];
  for (const e of Array.isArray(list) ? list.filter(isEvent) : []) {
    if (typeof e.seq === "number") upTo = Math.max(upTo, e.seq);
    if (e.type === "command" && typeof e.text === "string") {
      past.push(e.result?.onset === true ? VOICE_HALTED : `${e.spoken ? "heard" : "you"}: ${e.text}`);
      if (typeof e.result?.reply === "string") past.push(`robot: ${e.result.reply}`);
    } else if (e.type === "said" && typeof e.text === "string") past.push(`robot: ${e.text}`);
    else if (e.type === "reproduction") past.push("robot: reproduction finished");
  }
  if (past.length) {
    note("— earlier in this session —", "past");
    for (const line of past) note(line, "past");
    note("— now —", "past");
  }
  const held = heldEvents ?? [];
  heldEvents = null;
  for (const e of held) if (!(typeof e?.seq === "number" && e.seq <= upTo)) showEvent(e);
}

// ---- the stream, reconnecting by itself ---------------------------------------------------------
let lastMode = "", lastDemos = -1, lastLeftOut = 0, lastSkillName = "-", lastReproductions = -1, drawnScene = "";
function streamOpened() {
  setOnline(true);
  lastReproductions = -1;
  if (!backfilled) { backfilled = true; heldEvents = []; void backfill(); }
}
function streamClosed() {
  connectionLost();
  setOnline(false, "Offline: the stream closed; finding out why…");
  void whyOffline().then((why) => { if (!store.online) setOnline(false, why); });
}
function streamMessage(msg: StreamMessage) {
  switch (msg.type) {
    case "event":
      if (heldEvents) heldEvents.push(msg.event);  // after the earlier ones
      else showEvent(msg.event);
      // An object was named: a stream listening hands-free starts again, so its recogniser has the name.
      if (msg.event.type === "object_named") restartListening();
      return;
    case "precision": showPrecision(msg.precision); return;
    case "trajectories": showTrajectories(msg.task_spaces); return;
    case "drawing": applyDrawing(msg.reset, msg.strokes); return;
    case "recognized":
      if (msg.onset) note(`${VOICE_HALTED} (say "continue" to go on)`, "heard");
      else if (msg.rejected) note(`heard (not a command): ${msg.heard || "…"}`, "error");
      else note(`heard: ${msg.text}${msg.keyword ? " (spotted)" : ""}`, "heard");
      return;
    case "reply":
      if (msg.spoken) note(`robot: ${msg.reply}`, msg.accepted ? "robot" : "refused");
      return;
    case "speech": playReply(msg.wav_base64); return;
    case "audio_ready": recogniserReady(); return;
    case "state": showState(msg.state); return;
  }
}
function showState(next: State) {
    store.state = next;
    setText("mode", store.state!.mode);
    // The robot's health: a lost ROS robot (or no master yet) says why.
    const healthy = store.state!.healthy !== false;
    setText("robot", `${store.state!.backend ?? "robot"}${healthy ? "" : `: ${store.state!.status ?? "not healthy"}`}`);
    const badge = `badge ${healthy ? "on" : "off"}`;
    if ($("robot").className !== badge) $("robot").className = badge;
    const leftOut = store.state!.left_out ?? 0;
    setText("counts", `${store.state!.demonstrations} demonstration(s)${leftOut ? `, ${leftOut} left out` : ""}, skill ${store.state!.skill_learned ? "learned" : "not learned"}`);
    if (leftOut !== lastLeftOut) { lastLeftOut = leftOut; void refreshDemonstrations(); }
    showActivity(store.state!);
    setText("skill-badge", store.state!.skill_name ? `skill: ${store.state!.skill_name}${store.state!.skill_saved ? "" : " (changed)"}` : "");
    if ((store.state!.skill_name ?? "") !== lastSkillName) { lastSkillName = store.state!.skill_name ?? ""; void refreshSkills(); }
    const cal = store.state!.calibration;
    if (cal) {
      const cm = (v: number | undefined) => (v === undefined ? "?" : (100 * v).toFixed(1));
      setText("calibration", `σ_max positions ${cm(cal.sigma_max.position)} cm (${cal.calibrated ? `calibrated from ${cal.motions} motions` : `the config's${cal.motions ? `; ${cal.motions} motion recorded` : ""}`})${cal.recording ? ", recording a motion" : ""}`);
    }
    showQuestion(store.state!.question ?? null);
    if (store.state!.demonstrations !== lastDemos) void refreshDemonstrations();
    if ((store.state!.has_reproduction || (store.state!.reproductions ?? 0) > 0) && store.state!.reproductions !== lastReproductions) void refreshResult();
    lastReproductions = store.state!.reproductions ?? 0;
    if (store.state!.mode !== lastMode || store.state!.demonstrations !== lastDemos) {
      lastMode = store.state!.mode;
      lastDemos = store.state!.demonstrations;
    }
    view3d?.update(store.state!);
    // The planned path again when what it depends on changed: the blocks, the mode, the demonstrations.
    const planKey = JSON.stringify([store.state!.scene, store.state!.mode, store.state!.skill_learned, store.state!.demonstrations, store.state!.left_out ?? 0]);
    if (planKey !== lastPlanKey) { lastPlanKey = planKey; refreshPlan(); }
    // The 2D scene again only when what it shows moved (blocks, target, pencil to 0.1 mm).
    const sceneKey = JSON.stringify([store.state!.scene, store.state!.target_cm, store.state!.pencil_cm], (_k, v) => (typeof v === "number" ? Math.round(v * 100) : v));
    if (sceneKey !== drawnScene) { drawnScene = sceneKey; drawScene(); }
}

// What runs now: a recording light with the demonstration's length, the reproduction's progress. Written
// at a tenth of a second (the stream's 50 Hz would lay the header out again every frame).
function showActivity(s: State) {
  const rec = typeof s.recording_s === "number" ? s.recording_s : null;
  const rep = s.reproduction && typeof s.reproduction.t === "number" && typeof s.reproduction.duration === "number" ? s.reproduction : null;
  const box = $("activity");
  const cls = rec !== null ? "recording" : rep ? (s.mode === "correcting" ? "correcting" : "reproducing") : "";
  if (box.className !== cls) box.className = cls;
  box.hidden = cls === "";
  setText("activity-text", rec !== null ? `REC ${rec.toFixed(1)} s` : rep ? `${s.mode === "correcting" ? "stopped at" : "reproducing"} ${rep.t.toFixed(1)} / ${rep.duration.toFixed(1)} s` : "");
  const bar = $<HTMLProgressElement>("activity-progress");
  bar.hidden = !rep;
  if (rep) {
    const max = String(Math.max(0.1, Math.round(rep.duration * 10) / 10)), value = String(Math.round(rep.t * 10) / 10);
    if (bar.getAttribute("max") !== max) bar.setAttribute("max", max);
    if (bar.getAttribute("value") !== value) bar.setAttribute("value", value);
  }
}

// The hands' planned path in 3D (GET /reproductions/plan: what "imitate" would follow now, or the running
// reproduction's), asked for again when the skill, the blocks or the mode changed; one request at a time,
// and the latest change is the one shown.
let lastPlanKey = "", planWanted = false, planBusy = false;
let shownPlan: (number[][] | null)[] = [];
function refreshPlan() {
  planWanted = true;
  if (planBusy) return;
  planBusy = true;
  planWanted = false;
  void (async () => {
    if (store.state?.skill_learned) {
      const r = await get("/reproductions/plan");
      const j = r.status === 200 ? await r.json().catch(() => null) : null;
      shownPlan = j ? [j.right_hand?.points ?? null, j.left_hand?.points ?? null] : [];
    } else {
      shownPlan = [];
    }
    view3d?.setPlan(shownPlan);
    planBusy = false;
    if (planWanted) refreshPlan();
  })();
}

// ---- the PR2 in 3D ------------------------------------------------------------------------------
let view3d: RobotView | null = null;
// three.js is a chunk of its own: the rest of the dashboard does not wait for it.
import("./robot3d").then(async ({ RobotView }) => {
  try {
    view3d = new RobotView($("view3d"));
  } catch (e) {  // no WebGL: the 2D scene still works
    $("view3d").textContent = `no 3D view: ${e}`;
    return;
  }
  (window as any).lfd3d = view3d;  // for the browser test
  $("view-top").addEventListener("click", () => view3d?.topView());
  $("view-side").addEventListener("click", () => view3d?.sideView());
  $<HTMLInputElement>("view-truth").addEventListener("change", (e) => view3d?.setShowTruth((e.target as HTMLInputElement).checked));
  if (store.strokes.length) view3d.setStrokes(store.strokes);
  showHandPaths();
  if (shownPlan.length) view3d.setPlan(shownPlan);
  let meshNoted = false;  // one line for all the meshes the server does not have
  view3d.onMeshFailed = (path) => {
    if (meshNoted) return;
    meshNoted = true;
    note(`the 3D view draws the robot without some of its meshes: the server has no ${path} (a ROS package on its ROS_PACKAGE_PATH)`, "refused");
  };
  try {
    await view3d.load();
    if (store.state) view3d.update(store.state);
  } catch (e) {
    note(`could not load the robot's URDF: ${e}`, "error");
  }
}).catch((e) => note(`could not load the 3D view: ${e}`, "error"));
setOnline(false, "Connecting to the server…");
stream.connect();
get("/experiments").then((r) => r.json()).then((list) => { if (Array.isArray(list) && list.length) void refreshExperiment(list[list.length - 1].id); }).catch(() => {});
startEnrolment();
