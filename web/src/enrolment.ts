// Voice enrolment: the speaker reads the server's prompts once (each recorded from when they start to
// speak until they stop, with the level meter and what the recogniser heard), then the server adapts the
// recogniser to the voice (POST /speakers/{name}/adapt) and dictation uses it from then on. A speaker
// can come back later: the page starts at the first prompt they have not recorded.
import { $, api, authorized, get, note, post, setText } from "./common";
import { levelDb, onMic, openMic, wavFile } from "./mic";

interface Speaker { name: string; recorded: number[]; adapted: boolean; utterances?: number }
let prompts: string[] = [];
let speakers: Speaker[] = [];
let active: string | null = null;
let k = 0;  // the prompt shown
const MIN_PROMPTS = 5;  // the server's least for an adaptation
const status = (t: string) => setText("enrol-status", t);
const name = () => $<HTMLInputElement>("enrol-name").value.trim().toLowerCase();
const recorded = () => new Set(speakers.find((s) => s.name === name())?.recorded ?? []);

function show() {
  const done = recorded();
  if (done.has(k)) { const next = prompts.findIndex((_p, i) => !done.has(i)); if (next >= 0) k = next; }
  setText("enrol-k", `${k + 1}`);
  setText("enrol-n", `${prompts.length}`);
  setText("enrol-prompt", prompts[k] ?? "");
  setText("enrol-count", `${done.size} of ${prompts.length} recorded${done.size < MIN_PROMPTS ? ` (at least ${MIN_PROMPTS} to adapt)` : ""}`);
  $<HTMLButtonElement>("enrol-adapt").disabled = done.size < MIN_PROMPTS || !/^[a-z0-9_-]{1,32}$/.test(name());
  const sel = $<HTMLSelectElement>("enrol-speaker");
  const options = [["", "none (the bare model)"], ...speakers.filter((s) => s.adapted).map((s) => [s.name, s.name])];
  if (sel.options.length !== options.length || Array.from(sel.options).some((o, i) => o.value !== options[i][0])) {
    sel.replaceChildren(...options.map(([v, t]) => { const o = document.createElement("option"); o.value = v; o.textContent = t; return o; }));
  }
  sel.value = active ?? "";
  setText("speaker", active ? `voice: ${active}` : "voice: not enrolled");
}

async function load() {
  const r = await get("/speakers");
  if (!r.ok) return;
  const j = await r.json();
  prompts = j.prompts;
  speakers = j.speakers;
  active = j.active;
  show();
}

// One take: from the voice's onset (with 0.3 s before it) until 0.6 s of quiet, or the button again.
// The noise floor follows the quiet before the onset (down at once, up by 1 % a chunk; digital silence
// and the first 0.3 s, while the browser's gain control settles, left out) and is held during the take:
// onset at 14 dB above it, quiet below 10 dB above it.
let take: { chunks: ArrayBuffer[]; started: boolean; quiet: number; floor: number; armed: number; done: (stop: boolean) => void } | null = null;
onMic((pcm, rms) => {
  $<HTMLMeterElement>("enrol-level").value = levelDb(rms);
  const t = take;
  if (!t) return;
  t.chunks.push(pcm);
  if (!t.started) {
    if (rms > 1e-5) {
      ++t.armed;
      t.floor = Math.min(rms, t.floor * 1.01);
    }
    if (t.armed > 15 && rms > Math.max(5 * t.floor, 0.002)) { t.started = true; status("recording… (it stops when you stop)"); }
    else if (t.chunks.length > 15) t.chunks.shift();  // 0.3 s before the onset
    return;
  }
  t.quiet = rms < Math.max(3 * t.floor, 0.001) ? t.quiet + 1 : 0;
  if (t.quiet >= 30 || t.chunks.length > 600) t.done(false);
});

async function record() {
  if (take) { take.done(true); return; }  // the button again: this take ends now
  if (!/^[a-z0-9_-]{1,32}$/.test(name())) { status("first your name: 1-32 of a-z, 0-9, - and _"); return; }
  try { await openMic(); } catch (e) { status(`no microphone: ${e}`); return; }
  const who = name(), which = k;
  $("enrol-record").textContent = "■ Stop";
  status(`listening: read prompt ${which + 1} aloud`);
  const chunks = await new Promise<ArrayBuffer[] | null>((resolve) => {
    take = { chunks: [], started: false, quiet: 0, floor: 1, armed: 0, done: (stopped) => { const t = take!; take = null; resolve(t.started ? t.chunks : (stopped ? null : t.chunks)); } };
  });
  $("enrol-record").textContent = "● Record";
  if (!chunks) { status("nothing heard: press Record and read the prompt"); return; }
  status("sending…");
  const r = await fetch(api(`/speakers/${who}/recordings/${which}`), { method: "POST", headers: { "Content-Type": "audio/wav", ...authorized }, body: wavFile(chunks) })
    .catch(() => null);
  const j = r ? await r.json().catch(() => ({})) : { error: "the server does not answer" };
  if (!r || r.status !== 200) { status(`not kept: ${j.error ?? r?.status}`); return; }
  const heard = j.recognized ? `"${j.recognized}"` : j.heard ? `"${j.heard}" (not sure)` : "nothing";
  const li = document.createElement("li");
  li.textContent = `${which + 1}. "${j.text}": heard ${heard}`;
  $("enrol-list").appendChild(li);
  status(`prompt ${which + 1} kept (${j.seconds.toFixed(1)} s); heard ${heard}`);
  await load();
}

async function adapt() {
  const who = name();
  $<HTMLButtonElement>("enrol-adapt").disabled = true;
  status(`adapting to ${who}'s voice… (a few seconds)`);
  const { status: code, json } = await post(`/speakers/${who}/adapt`, undefined);
  if (code !== 200) { status(`not adapted: ${json.error}${json.detail ? ` (${json.detail})` : ""}`); show(); return; }
  await load();  // the header and the list name the voice before the status says it is done
  status(`adapted to ${who} from ${json.utterances} recordings: dictation uses it from now on`);
  note(`dictation adapted to ${who}'s voice`);
}

export function startEnrolment() {
  $("enrol-record").addEventListener("click", () => void record());
  $("enrol-next").addEventListener("click", () => { k = (k + 1) % Math.max(1, prompts.length); show(); });
  $("enrol-adapt").addEventListener("click", () => void adapt());
  $("enrol-name").addEventListener("input", () => { k = 0; show(); });
  $<HTMLSelectElement>("enrol-speaker").addEventListener("change", async (e) => {
    const v = (e.target as HTMLSelectElement).value;
    const { status: code, json } = await post("/speakers/active", { name: v || null }, "PUT");
    if (code !== 200) status(`not changed: ${json.error}`);
    await load();
  });
  void load();
}
