// The REST API against its own description: lfd-server (the simulated PR2, as fast as it runs) serves
// GET /api/v1/openapi.json; it must be valid OpenAPI 3 (swagger-parser), and a session over REST that
// calls every route (a teaching session, skills, calibration, experiments, speech, speakers, the scene)
// has every answer checked against it with ajv: a 2xx against the route's schema for that status and
// media type, a refusal against Error, every request body sent against the route's request schema.
// Every route must have answered at least once with a 2xx that passed.
// Usage: node openapi.mjs <lfd-server> <make-speech-wav>
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, describedBy, failures, meshPackage, requireWeb, startServer } from "./harness.mjs";

const [serverBin, makeWav] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-openapi-"));
process.env.ROS_PACKAGE_PATH = meshPackage(dir);  // a package for GET /robot/meshes/...
const server = startServer(serverBin, ["--port", "0", "--data-dir", join(dir, "data"), "--sim-speed", "0", "--web-root", dir]);
const fail = (what) => check(false, what);

try {
  const url = new URL(await server.url);
  const auth = { Authorization: `Bearer ${url.searchParams.get("token")}` };
  const doc = await (await fetch(new URL("/api/v1/openapi.json", url), { headers: auth })).json();
  await requireWeb("@apidevtools/swagger-parser").validate(structuredClone(doc));
  const operations = Object.entries(doc.paths).flatMap(([p, ops]) => Object.keys(ops).map((m) => `${m.toUpperCase()} ${p}`));
  const routes = await (await fetch(new URL("/api/v1/routes", url), { headers: auth })).json();
  check(operations.length === routes.length, `GET /api/v1/openapi.json is valid OpenAPI ${doc.openapi} with all ${operations.length} routes`);

  const api = describedBy(doc);
  // The checks bite: a state without its fields, or in a mode that does not exist, does not pass.
  const state = await (await fetch(new URL("/api/v1/state", url), { headers: auth })).json();
  check(!api.answer("GET", "/state", 200, "application/json", state) && api.answer("GET", "/state", 200, "application/json", {}) &&
    api.answer("GET", "/state", 200, "application/json", { ...state, mode: "flying" }) && api.answer("GET", "/state", 200, "application/json", { ...state, q: ["x"] }),
    "the State schema takes the server's state and refuses a changed one");
  const passed = new Set();
  const answered = new Map();  // operation -> statuses seen

  // invalid: a body the description refuses (and so must the server, with a 4xx).
  async function call(method, target, body, { media = "application/json", expect, invalid = false } = {}) {
    const path = target.split("?")[0];
    const key = api.operation(method, path)?.key;
    if (!key) { fail(`${method} ${path}: no operation in the description`); return {}; }
    const headers = { ...auth };
    let payload;
    if (body !== undefined) {
      headers["Content-Type"] = media;
      payload = media === "application/json" ? JSON.stringify(body) : body;
      const why = api.request(method, path, media, media === "application/json" ? body : undefined);
      if (invalid ? !why : why) fail(`${key}: the request ${JSON.stringify(body).slice(0, 80)} ${invalid ? "matches its schema" : why}`);
    }
    const r = await fetch(new URL(`/api/v1${target}`, url), { method, headers, body: payload });
    const type = (r.headers.get("content-type") ?? "").split(";")[0];
    const text = await r.text();
    const json = type === "application/json" ? JSON.parse(text) : undefined;
    answered.set(key, [...(answered.get(key) ?? []), r.status]);
    const why = api.answer(method, path, r.status, type, json);
    if (why) fail(`${why} (${text.slice(0, 200)})`);
    else if (r.status >= 200 && r.status < 300) passed.add(key);
    if (invalid && (r.status < 400 || r.status >= 500)) fail(`${method} ${target}: a body the description refuses got ${r.status}`);
    if (expect !== undefined && r.status !== expect) fail(`${method} ${target}: ${r.status}, expected ${expect}: ${text.slice(0, 200)}`);
    return { status: r.status, json, text };
  }
  const until = async (what, f, seconds = 120) => {
    const end = Date.now() + seconds * 1000;
    for (;;) {
      const v = await f();
      if (v) return v;
      if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
      await new Promise((r) => setTimeout(r, 100));
    }
  };

  // What an idle server answers, and its refusals.
  for (const p of ["/health", "/state", "/events?since=0", "/diagnostics", "/robot/urdf", "/grammar", "/routes", "/skill", "/skill/precision",
                   "/demonstrations", "/skills", "/calibration", "/speakers", "/experiments", "/sim/scene"]) await call("GET", p, undefined, { expect: 200 });
  await call("GET", "/reproductions/last", undefined, { expect: 404 });
  // The URDF's package:// files: a mesh of a package on ROS_PACKAGE_PATH, an unknown one, a way out.
  for (const f of ["palm.stl", "palm.dae", "grey.png"]) await call("GET", `/robot/meshes/lfd_test_meshes/meshes/${f}`, undefined, { expect: 200 });
  await call("GET", "/robot/meshes/lfd_missing/meshes/palm.stl", undefined, { expect: 404 });
  await call("GET", "/robot/meshes/lfd_test_meshes/..%2F..%2Fpackage.xml", undefined, { expect: 400 });
  await call("GET", "/reproductions/plan", undefined, { expect: 409 });
  await call("GET", "/skill/trajectories?task_space=no_such", undefined, { expect: 404 });
  await call("GET", "/demonstrations/demo-9", undefined, { expect: 404 });
  await call("GET", "/events?since=x", undefined, { expect: 400 });
  const unknown = await call("POST", "/commands", { text: "pay attenshun" }, { expect: 422 });
  check(Array.isArray(unknown.json?.suggestions), "a command not understood is refused with the sentences meant");
  await call("PUT", "/sim/scene", { blue_block: [9, 9] });
  // A teaching session: calibration (the simulated teacher's and one by hand), two demonstrations.
  await call("POST", "/commands", { text: "pay attention" }, { expect: 200 });
  await call("POST", "/sim/teacher/calibrate", { motions: 2 }, { expect: 200 });
  const started = (await call("POST", "/calibration/start", undefined, { expect: 200 })).json && (await call("GET", "/state")).json.time;
  await until("a second of the motion", async () => (await call("GET", "/state")).json?.time > started + 1);  // a motion of samples
  await call("POST", "/calibration/stop", undefined, { expect: 200 });
  await call("DELETE", "/calibration", undefined, { expect: 200 });
  await call("POST", "/sim/teacher/demonstrate", undefined, { expect: 200 });
  await call("POST", "/sim/teacher/demonstrate", undefined, { expect: 200 });
  await call("POST", "/commands", { text: "that's all" }, { expect: 200 });
  const demos = (await call("GET", "/demonstrations", undefined, { expect: 200 })).json;
  await call("GET", `/demonstrations/${demos[0].id}?rate=5`, undefined, { expect: 200 });
  await call("PUT", `/demonstrations/${demos[1].id}`, { excluded: true }, { expect: 200 });
  await call("PUT", `/demonstrations/${demos[1].id}`, { excluded: false }, { expect: 200 });
  await call("PUT", `/demonstrations/${demos[1].id}`, { excluded: "yes" }, { invalid: true, expect: 400 });
  await call("PUT", "/speakers/active", { speaker: "x" }, { invalid: true, expect: 400 });
  await call("POST", "/experiments", { demos: 0 }, { invalid: true, expect: 400 });
  await call("POST", "/sim/teacher/calibrate", { motions: 1 }, { invalid: true, expect: 400 });
  await call("GET", "/skill", undefined, { expect: 200 });
  await call("GET", "/skill/precision", undefined, { expect: 200 });
  await call("GET", "/skill/trajectories?task_space=right_hand.position&points=20", undefined, { expect: 200 });
  await call("GET", "/reproductions/plan", undefined, { expect: 200 });
  await call("PUT", "/sim/scene", { blue_block: [3, 3], target_of: "blue_block" }, { expect: 200 });
  // A reproduction, its plan while it runs, and its result.
  const before = (await call("GET", "/state")).json.reproductions;
  await call("POST", "/commands", { text: "imitate" }, { expect: 200 });
  await call("GET", "/reproductions/plan", undefined, { expect: 200 });
  await until("the reproduction", async () => (await call("GET", "/state")).json?.reproductions > before);
  await call("GET", "/reproductions/last", undefined, { expect: 200 });
  await call("GET", "/events?since=0", undefined, { expect: 200 });
  // Skills: saved, downloaded, uploaded under another name, loaded, forgotten.
  await call("POST", "/skills/drawing/save", undefined, { expect: 200 });
  const stored = (await call("GET", "/skills/drawing", undefined, { expect: 200 })).json;
  await call("PUT", "/skills/copy", stored, { expect: 200 });
  await call("PUT", "/skills/bare", (await call("GET", "/skill")).json, { expect: 200 });
  await call("POST", "/skills/copy/load", { discard: true }, { expect: 200 });
  await call("DELETE", "/skills/copy", undefined, { expect: 200 });
  await call("DELETE", "/skills/copy", undefined, { expect: 404 });
  await call("GET", "/skills", undefined, { expect: 200 });
  const kept = (await call("GET", "/demonstrations")).json;
  await call("DELETE", `/demonstrations/${kept[0].id}`, undefined, { expect: 200 });
  // An experiment started, looked at while it runs, cancelled; its CSV refused (not done).
  const exp = (await call("POST", "/experiments", { demos: 1, trials: 1, test_cells: "2,3", conditions: ["spoken"] }, { expect: 202 })).json;
  await call("GET", "/experiments", undefined, { expect: 200 });
  await call("GET", `/experiments/${exp.id}`, undefined, { expect: 200 });
  const cancelled = await call("DELETE", `/experiments/${exp.id}`);
  check(cancelled.status === 202 || cancelled.status === 409, `an experiment is cancelled (${cancelled.status})`);
  const ended = await until("the experiment's end", async () => {
    const st = (await call("GET", `/experiments/${exp.id}`)).json?.status;
    return st !== "running" && st;
  });
  // A cancelled run has no CSV (409); one that ended before the cancel came has its trials as CSV.
  await call("GET", `/experiments/${exp.id}.csv`, undefined, { expect: ended === "done" ? 200 : 409 });
  // Speech: a WAV transcribed; a speaker reads five prompts, is adapted to, chosen and forgotten.
  const prompts = (await call("GET", "/speakers")).json.prompts;
  const wav = (text, k) => { const f = join(dir, `say-${k}.wav`); execFileSync(makeWav, [f, "pause:0.4", text, "pause:0.6"]); return readFileSync(f); };
  const heard = await call("POST", "/speech/recognize", wav("stop", "s"), { media: "audio/wav", expect: 200 });
  check(heard.json?.stop_spotted === true, `a WAV of "stop" is transcribed (${heard.text?.slice(0, 120)})`);
  await call("POST", "/speech/recognize", Buffer.from("RIFF...."), { media: "audio/wav", expect: 400 });
  for (let k = 0; k < 5; ++k) await call("POST", `/speakers/tester/recordings/${k}`, wav(prompts[k], k), { media: "audio/wav", expect: 200 });
  await call("POST", "/speakers/tester/adapt", undefined, { expect: 200 });
  await call("PUT", "/speakers/active", { name: null }, { expect: 200 });
  await call("PUT", "/speakers/active", { name: "tester" }, { expect: 200 });
  await call("DELETE", "/speakers/tester", undefined, { expect: 200 });
  await call("DELETE", "/speakers/tester", undefined, { expect: 404 });
  await call("GET", "/diagnostics", undefined, { expect: 200 });
  await call("GET", "/openapi.json", undefined, { expect: 200 });

  const missing = operations.filter((o) => !passed.has(o));
  check(missing.length === 0, `every route answered a 2xx that matches its description (${passed.size} of ${operations.length}` +
    `${missing.length ? `; not: ${missing.map((m) => `${m} ${JSON.stringify(answered.get(m) ?? [])}`).join(", ")}` : ""})`);
  const calls = [...answered.values()].reduce((n, s) => n + s.length, 0);
  check(failures() === 0, `${calls} answers checked against the description, ${failures()} checks failed`);
} catch (e) {
  check(false, `${e.stack ?? e}`);
} finally {
  server.proc.kill("SIGTERM");
  rmSync(dir, { recursive: true, force: true });
}
console.log(failures() ? `${failures()} failed` : "all passed");
process.exit(failures() ? 1 : 0);
