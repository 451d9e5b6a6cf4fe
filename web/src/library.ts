// The things a teacher manages: the demonstrations kept (replay in 3D, leave out / take in, delete) and the
// named skills (save, load, download, upload, delete). Each list is reloaded after a change of its own
// and when the state says it changed.
import { $, api, get, note, post, token } from "./common";
import { isDemonstrationList, isSkillList } from "./messages";
import type { RobotView } from "./robot3d";

export interface LibraryDeps {
  view(): RobotView | null;  // the 3D view to replay in, once loaded
  online(): boolean;
}
let deps: LibraryDeps = { view: () => null, online: () => false };
export function initLibrary(d: LibraryDeps) { deps = d; }

// The demonstrations kept, each with a button that replays it in the 3D view (GET /demonstrations/ID),
// one that leaves it out of the skill or takes it in again (PUT /demonstrations/ID {"excluded"}: kept,
// the skill relearns from the others) and one that deletes it (DELETE /demonstrations/ID). Reloaded
// whenever the state's counts change.
export async function refreshDemonstrations() {
  const r = await get("/demonstrations");
  if (r.status !== 200) return;
  const list: unknown = await r.json().catch(() => null);
  if (!isDemonstrationList(list)) return note("the demonstrations' list is not one", "error");
  const body = $("demonstrations").querySelector("tbody")!;
  body.replaceChildren(...list.map((d) => {
    const tr = document.createElement("tr");
    tr.dataset.id = d.id;
    if (d.excluded) tr.className = "excluded";
    const id = document.createElement("td");
    id.textContent = d.excluded ? `${d.id} (left out)` : d.id;
    const dur = document.createElement("td");
    dur.textContent = d.duration.toFixed(2);
    const cell = document.createElement("td");
    const del = document.createElement("button");
    del.textContent = "delete";
    del.setAttribute("aria-label", `delete ${d.id}`);
    del.onclick = async () => {
      del.disabled = true;
      const { status, json } = await post(`/demonstrations/${encodeURIComponent(d.id)}`, undefined, "DELETE");
      // The reply comes on the stream as what the robot said (every client sees it); a refusal only here.
      if (status !== 200) note(`could not delete ${d.id}: ${json.error ?? status}`, "error");
      void refreshDemonstrations();
    };
    // Replay it in the 3D view: the arm as it was moved, at the demonstration's own pace.
    const play = document.createElement("button");
    play.textContent = "replay";
    play.setAttribute("aria-label", `replay ${d.id} in the 3D view`);
    play.onclick = async () => {
      const view3d = deps.view();
      if (!view3d) return note("no 3D view to replay in", "error");
      play.disabled = true;
      try {
        const r = await get(`/demonstrations/${encodeURIComponent(d.id)}?rate=50`);
        const rec = await r.json();
        if (r.status !== 200) return note(`cannot replay ${d.id}: ${rec.error ?? r.status}`, "error");
        $("view3d").scrollIntoView({ block: "nearest" });
        await view3d.replay(d.id, rec.joint_names, rec.samples, (t) => { play.textContent = `${t.toFixed(1)} s`; });
      } finally {
        play.textContent = "replay";
        play.disabled = !deps.online();
      }
    };
    const leave = document.createElement("button");
    leave.textContent = d.excluded ? "take in" : "leave out";
    leave.setAttribute("aria-label", d.excluded ? `learn from ${d.id} again` : `leave ${d.id} out of the skill`);
    leave.onclick = async () => {
      leave.disabled = true;
      const { status, json } = await post(`/demonstrations/${encodeURIComponent(d.id)}`, { excluded: !d.excluded }, "PUT");
      if (status !== 200) note(`could not change ${d.id}: ${json.error ?? status}`, "error");
      void refreshDemonstrations();
    };
    cell.append(play, " ", leave, " ", del);
    tr.append(id, dur, cell);
    return tr;
  }));
}

// Named skills (GET /skills): a row per skill with Load (POST /skills/NAME/load; a skill not saved is
// forgotten only when asked again), Download (its JSON) and Delete; Save keeps the current one, a file
// input uploads a skill JSON under its file's name. Reloaded after each change and when the state's name changes.
export async function refreshSkills() {
  const r = await get("/skills");
  if (r.status !== 200) return;
  const j: unknown = await r.json().catch(() => null);
  if (!isSkillList(j)) return note("the skills' list is not one", "error");
  const { skills } = j;
  $("skills").querySelector("tbody")!.replaceChildren(...skills.map((sk) => {
    const tr = document.createElement("tr");
    tr.dataset.name = sk.name;
    const name = document.createElement("td");
    name.textContent = sk.name;
    const n = document.createElement("td");
    n.textContent = sk.error ? `unusable: ${sk.error}` : `${sk.demonstrations}`;
    const cell = document.createElement("td");
    const load = document.createElement("button");
    load.textContent = "load";
    load.setAttribute("aria-label", `load the skill ${sk.name}`);
    const loadIt = async (discard: boolean) => {
      const { status, json } = await post(`/skills/${encodeURIComponent(sk.name)}/load`, discard ? { discard: true } : {});
      if (status === 409 && json.detail?.unsaved)
        note(`${json.error}`, "refused", [{ label: `load ${sk.name}, forget the current skill`, onclick: () => void loadIt(true) }]);
      else if (status !== 200) note(`could not load ${sk.name}: ${json.error ?? status}`, "error");
      void refreshSkills();
    };
    load.onclick = () => void loadIt(false);
    const down = document.createElement("a");
    down.textContent = "download";
    down.href = `${api(`/skills/${encodeURIComponent(sk.name)}`)}?token=${encodeURIComponent(token)}`;
    down.download = `${sk.name}.json`;
    const del = document.createElement("button");
    del.textContent = "delete";
    del.setAttribute("aria-label", `delete the skill ${sk.name}`);
    del.onclick = async () => {
      const { status, json } = await post(`/skills/${encodeURIComponent(sk.name)}`, undefined, "DELETE");
      if (status !== 200) note(`could not delete ${sk.name}: ${json.error ?? status}`, "error");
      void refreshSkills();
    };
    cell.append(load, " ", down, " ", del);
    tr.append(name, n, cell);
    return tr;
  }));
}
$("skill-save").addEventListener("submit", async (e) => {
  e.preventDefault();
  const name = $<HTMLInputElement>("skill-name").value.trim();
  const { status, json } = await post(`/skills/${encodeURIComponent(name)}/save`, {});
  if (status !== 200) note(`could not save the skill as ${name}: ${json.error ?? status}`, "error");
  void refreshSkills();
});
$<HTMLInputElement>("skill-upload").addEventListener("change", async (e) => {
  const input = e.target as HTMLInputElement;
  const file = input.files?.[0];
  if (!file) return;
  const name = file.name.replace(/\.json$/i, "").toLowerCase().replace(/[^a-z0-9_-]/g, "-").slice(0, 64);
  let body: unknown;
  try { body = JSON.parse(await file.text()); } catch { note(`${file.name} is not JSON`, "error"); return; }
  const { status, json } = await post(`/skills/${encodeURIComponent(name)}`, body, "PUT");
  note(status === 200 ? `uploaded the skill ${name}` : `could not upload ${file.name}: ${json.error ?? status}`, status === 200 ? "" : "error");
  input.value = "";
  void refreshSkills();
});

