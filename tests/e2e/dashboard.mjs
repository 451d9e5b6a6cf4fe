// Browser end-to-end test: Debian's Chromium (playwright-core) drives the dashboard served by a real
// lfd-server on loopback: commands typed, the mode changes, the simulated teacher demonstrates, a
// block is dragged to a new cell, "imitate" draws, the precision plot and the drawn line appear.
// Usage: node dashboard.mjs <lfd-server> <web/dist> <screenshot.png>
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, describedBy, launchBrowser, requireWeb, run, startServer } from "./harness.mjs";

const [serverBin, webRoot, shot] = process.argv.slice(2);
// axe-core (npm, locked): the WCAG 2 A and AA rules on the page as it is.
const axeSource = readFileSync(requireWeb.resolve("axe-core/axe.min.js"), "utf8");
async function accessibility(when) {
  if (!(await page.evaluate(() => typeof window.axe === "object"))) await page.addScriptTag({ content: axeSource });
  const r = await page.evaluate(async () => (await window.axe.run(document, { runOnly: ["wcag2a", "wcag2aa"] })).violations
    .map((v) => `${v.impact} ${v.id} (${v.nodes.length}: ${v.nodes.slice(0, 3).map((n) => n.target.join(" ")).join(", ")})`));
  check(r.length === 0, `axe finds no WCAG 2 A/AA violation ${when}${r.length ? `: ${r.join("; ")}` : ""}`);
}
const dataDir = mkdtempSync(join(tmpdir(), "lfd-e2e-"));
const start = (port) => startServer(serverBin, ["--port", `${port}`, "--sim-speed", "0", "--data-dir", dataDir, "--web-root", webRoot]);
let server = start(0);
const url = await server.url;
server = server.proc;
const { browser, page } = await launchBrowser();
// Requests that find nothing: none in normal use (the last reproduction is asked for only once the state
// says there is one, it used to answer 404 after every command; the page names its icon).
const failedRequests = [];
page.on("response", (r) => { if (r.status() === 404) failedRequests.push(r.url()); });
// Console errors of a normal session (up to the server's restart below, which makes some on purpose).
const consoleErrors = [];
page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
const restAnswers = { checked: 0, wrong: [] };  // the page's REST answers checked against the description
let scenePuts = 0;  // PUT /sim/scene requests the page sent
page.on("request", (r) => { if (r.method() === "PUT" && r.url().includes("/sim/scene")) scenePuts++; });
// A picture of the 3D view kept in the page under `key` (the canvas drawn into a 2D one), with where the
// robot's links are on it; and the pixels that differ between two such pictures, as a count and how
// many of them lie near the given screen points.
const ARM_LINKS = ["shoulder_pan_link", "upper_arm_link", "elbow_flex_link", "forearm_link", "wrist_flex_link", "wrist_roll_link",
  "gripper_palm_link", "gripper_tool_frame"].flatMap((l) => [`r_${l}`, `l_${l}`]);
// (the view is brought on screen first: it draws nothing off screen, and a click elsewhere may scroll it away)
const picture3d = (page, key) => page.evaluate(async ([key, links]) => {
  const v = window.lfd3d, c = v.renderer.domElement, img = document.createElement("canvas");
  c.scrollIntoView({ block: "nearest" });
  const frame = () => new Promise((r) => requestAnimationFrame(r));
  await frame();
  for (let i = 0; i < 120 && !v.upToDate; ++i) await frame();
  img.width = c.width; img.height = c.height;
  const x = img.getContext("2d"); x.drawImage(c, 0, 0);
  const at = Object.fromEntries([...links, "base_link", "paper"].map((l) => [l, v.screenPoint(l)]));
  window[key] = { data: x.getImageData(0, 0, c.width, c.height).data, w: c.width, h: c.height };
  return { w: c.width, h: c.height, at, renders: v.renders };
}, [key, ARM_LINKS]);
const changed3d = (page, a, b, near, radius) => page.evaluate(([a, b, near, radius]) => {
  const p = window[a], q = window[b];
  let n = 0, close = 0;
  for (let y = 0; y < p.h; ++y)
    for (let x = 0; x < p.w; ++x) {
      const i = 4 * (y * p.w + x);
      if (Math.max(Math.abs(p.data[i] - q.data[i]), Math.abs(p.data[i + 1] - q.data[i + 1]), Math.abs(p.data[i + 2] - q.data[i + 2])) <= 40) continue;
      ++n;
      if (near.some(([u, v]) => Math.hypot(x - u, y - v) <= radius)) ++close;
    }
  return { changed: n, near: close };
}, [a, b, near, radius]);

await run(async () => {
  // Every REST answer the page gets in a whole session is checked against the API's description (the
  // route-by-route check with swagger-parser and every route is tests/e2e/openapi.mjs).
  {
    const u = new URL(url);
    const api = describedBy(await (await fetch(`${u.origin}/api/v1/openapi.json`, { headers: { Authorization: `Bearer ${u.searchParams.get("token")}` } })).json());
    page.on("response", async (r) => {
      const at = new URL(r.url());
      if (!at.pathname.startsWith("/api/v1/") || at.port !== u.port) return;
      const type = (r.headers()["content-type"] ?? "").split(";")[0];
      let json;
      try { json = type === "application/json" ? await r.json() : undefined; } catch { return; }  // the page went on (a reload)
      ++restAnswers.checked;
      const why = api.answer(r.request().method(), at.pathname.slice(7), r.status(), type, json);
      if (why) restAnswers.wrong.push(why);
    });
  }
  await page.goto(url);
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  check((await page.textContent("#mode")) === "idle", "the dashboard connects and shows the mode");
  await page.waitForSelector("#robot.on", { timeout: 5000 });
  check((await page.textContent("#robot")) === "sim", "the robot badge shows the backend, healthy");
  await page.click("#shortcuts summary");
  const shortcuts = await page.locator("#shortcuts dt").allTextContents();
  check(shortcuts.length >= 4 && shortcuts[0] === "Esc", `the keyboard shortcuts are listed (${shortcuts.join(", ")})`);
  await accessibility("on the first page");
  const say = async (text) => { await page.fill("#command", text); await page.press("#command", "Enter"); };
  // A command not understood: the sentences meant are buttons; clicking one says it.
  await say("pay atention please");
  const meant = '#transcript button.choice[aria-label=\'say "pay attention"\']';
  await page.waitForSelector(meant, { timeout: 10000 });
  await page.click(meant);
  await page.waitForFunction(() => document.querySelector("#mode").textContent === "learning", null, { timeout: 10000 });
  check(true, "a command not understood offers the sentences meant as buttons; clicking \"pay attention\" enters learning mode");
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("You have my attention."));
  // Escape anywhere says "stop" (here nothing moves: the robot says so).
  await page.focus("#command");
  await page.keyboard.press("Escape");
  await page.waitForFunction(() => [...document.querySelectorAll("#transcript li")].some((li) => li.textContent === "you: stop"), null, { timeout: 10000 });
  check(true, "Escape says \"stop\"");
  // The scene canvas is where blocks are dragged: it must not move while the dashboard fills in.
  await page.locator("#scene").scrollIntoViewIfNeeded();
  const box0 = await page.locator("#scene").boundingBox();
  let box = null;
  const at = (c, r) => [box.x + 25 + (c - 0.5) * 50, box.y + 25 + (r - 0.5) * 50];
  const dragBlock = async (from, to) => {
    await page.locator("#scene").scrollIntoViewIfNeeded();
    box = await page.locator("#scene").boundingBox();
    await page.mouse.move(...at(...from));
    await page.mouse.down();
    await page.mouse.move(...at(...to), { steps: 5 });
    await page.mouse.up();
    await page.waitForFunction((t) => { const s = document.querySelector("#transcript").textContent; return s.includes(t) || s.includes("cannot move"); },
      `moved to (${to[0]},${to[1]})`, { timeout: 10000 });
    const said = await page.textContent("#transcript");
    if (!said.includes(`moved to (${to[0]},${to[1]})`)) throw new Error(`the drag to (${to}) was refused: ${said.slice(said.lastIndexOf("cannot move"))}`);
  };
  // §6.1's calibration first: the simulated teacher's six random motions; the page shows sigma_max.
  await page.click("#calibrate");
  await page.waitForFunction(() => document.querySelector("#calibration").textContent.includes("calibrated from 6 motions"), null, { timeout: 90000 });
  const calibration = await page.textContent("#calibration");
  const smCm = parseFloat(calibration.match(/σ_max positions ([0-9.]+) cm/)[1]);
  check(smCm > 2 && smCm < 15, `sigma_max is calibrated and shown: ${calibration}`);
  // Two demonstrations, the blue block on (2,3) and then on (4,1), as a person would vary the scene.
  await page.click("#teacher");
  check(await page.isDisabled("#teacher"), "the teacher's button is disabled while it demonstrates (a second click would be refused)");
  // While it records, the header's light says so with the demonstration's length.
  await page.waitForFunction(() => document.querySelector("#activity").className === "recording" && !document.querySelector("#activity").hidden
    && /^REC [0-9]+\.[0-9] s$/.test(document.querySelector("#activity-text").textContent), null, { timeout: 30000 });
  check(true, `recording, the header shows a red light and the length (${await page.textContent("#activity-text")})`);
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("recorded demonstration 1"), null, { timeout: 60000 });
  await page.waitForFunction(() => !document.querySelector("#teacher").disabled, null, { timeout: 10000 });
  await dragBlock([2, 3], [4, 1]);
  await page.click("#teacher");
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("recorded demonstration 2"), null, { timeout: 60000 });
  check(true, "the simulated teacher's two demonstrations are recorded");
  await page.waitForSelector('#task-spaces tr[data-space="right_hand.position"]', { timeout: 20000 });
  await page.locator("#scene").scrollIntoViewIfNeeded();
  const box1 = await page.locator("#scene").boundingBox();
  check(box1.x === box0.x && box1.width === box0.width, `the scene stays put while the task-space table fills (x ${box0.x} -> ${box1.x})`);
  // The task-space table: its button says the instruction for the right hand's position.
  await page.waitForSelector('#task-spaces tr[data-space="right_hand.position"] button.unimportant', { timeout: 20000 });
  await page.click('#task-spaces tr[data-space="right_hand.position"] button.unimportant');
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("you: the right hand's position is unimportant"));
  await page.waitForFunction(() => document.querySelector('#task-spaces tr[data-space="right_hand.position"] td:nth-child(2)')?.textContent === "unimportant", null, { timeout: 10000 });
  check(true, "the task-space table's button says the instruction and the table shows the new importance");
  await say("the green block is unimportant");
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("the green block is unimportant."));
  // The thesis's selection from the instruction list: pointing at "the blue block" marks the four task
  // spaces it sets (both hands' relative position and alignment), and its button says the sentence.
  const blueRow = page.locator("#instructions tbody tr", { has: page.locator("td:first-child", { hasText: /^the blue block$/ }) });
  await blueRow.locator("td").nth(1).hover();  // then across its buttons and back: the row stays marked
  await blueRow.locator("button.important").hover();
  await blueRow.locator("td").nth(1).hover();
  const marked = await page.evaluate(() => [...document.querySelectorAll("#task-spaces tr.addressed")].map((tr) => tr.dataset.space).sort());
  check(marked.length === 4 && marked.includes("right_hand.relative_position.blue_block") && marked.includes("left_hand.alignment.blue_block"),
    `pointing at "the blue block" marks the task spaces it sets (${marked.join(", ")})`);
  await blueRow.locator("button.very_important").click();
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("the blue block is very important."));
  await page.waitForFunction(() => document.querySelector('#task-spaces tr[data-space="right_hand.relative_position.blue_block"] td:nth-child(2)')?.textContent === "very important", null, { timeout: 10000 });
  check(true, "the instruction list's button says \"the blue block is very important\" and the table shows it");
  // A cell not used in the demonstrations (cell centres at 25 + (c - 0.5) * 50 px on the canvas).
  await dragBlock([4, 1], [3, 2]);
  check(true, "dragging the blue block moves it to another cell");
  // Before "imitate", the 3D view shows the path it would take (GET /reproductions/plan, dashed).
  await page.waitForFunction(() => window.lfd3d && window.lfd3d.planLines >= 1, null, { timeout: 20000 });
  check(true, `the planned path is drawn in 3D before "imitate" (${await page.evaluate(() => window.lfd3d.planLines)} hand(s))`);
  // The 3D view during the reproduction: two pictures differ where the arms are (the hand moved on the
  // picture), not elsewhere. The first is the robot at rest before "imitate", where the reproduction starts
  // (and, this skill, ends: the hand goes out about 50 px on the picture and back, in a second or two at
  // --sim-speed 0, so a first picture taken once it runs may come too late to see it move 20 px more: CI, a
  // loaded machine, once saw that); the second once the hand is 20 px from there, while it reproduces.
  const early = await picture3d(page, "repA");
  await say("imitate");
  // While it reproduces: the time against the skill's duration, and a progress bar (watched from now on,
  // beside the 3D pictures below: the simulation runs as fast as it can here).
  const progress = page.waitForFunction(() => {
    const a = document.querySelector("#activity"), bar = document.querySelector("#activity-progress"), text = document.querySelector("#activity-text").textContent;
    return a.className === "reproducing" && !a.hidden && !bar.hidden && Number(bar.getAttribute("value")) > 0
      && /^reproducing [0-9]+\.[0-9] \/ [0-9]+\.[0-9] s$/.test(text) && text;
  }, null, { timeout: 30000 }).then((h) => h.jsonValue());
  // (or the reproduction over without it: then the check below says so instead of a timeout)
  await page.waitForFunction((p) => {
    const v = window.lfd3d, q = v.screenPoint("r_gripper_palm_link");
    return (v.lastState?.mode === "reproducing" && Math.hypot(q[0] - p[0], q[1] - p[1]) >= 20)
      || document.querySelector("#transcript").textContent.includes("reproduction finished");
  }, early.at.r_gripper_palm_link, { timeout: 60000 });
  const late = await picture3d(page, "repB");
  {
    const arms = ARM_LINKS.flatMap((l) => [early.at[l], late.at[l]]).filter(Boolean);
    const hand = [early.at.r_gripper_palm_link, late.at.r_gripper_palm_link];
    const moved = Math.hypot(hand[1][0] - hand[0][0], hand[1][1] - hand[0][1]);
    const d = await changed3d(page, "repA", "repB", arms, 0.12 * Math.max(late.w, late.h));
    check(late.renders > early.renders && moved > 5 && d.changed > 100 && d.near >= 0.95 * d.changed,
      `during the reproduction the 3D picture changes where the arms are: the right hand moved ${moved.toFixed(0)} px on it, ` +
      `${d.changed} pixels changed, ${(100 * d.near / Math.max(1, d.changed)).toFixed(1)} % of them near the arms (${late.renders - early.renders} pictures between)`);
  }
  check(true, `reproducing, the header shows its progress (${await progress})`);
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("reproduction finished"), null, { timeout: 60000 });
  await page.waitForFunction(() => document.querySelector("#activity").hidden, null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector("#result").textContent.includes("d_min"), null, { timeout: 10000 });
  const result = await page.textContent("#result");
  const dmin = parseFloat(result.match(/d_min ([0-9.]+)/)[1]);
  check(dmin <= 1.0, `the drawn point is ${dmin} cm from the target (<= 1.0, as the README measures spoken selection)`);
  check((await page.locator("#precision canvas").count()) > 0, "the precision plot is drawn");
  // A plot's numbers and picture for a report: CSV (a column per series) and PNG.
  {
    const [csv] = await Promise.all([page.waitForEvent("download", { timeout: 10000 }), page.click('#precision button[data-export="csv"]')]);
    const rows = readFileSync(await csv.path(), "utf8").trim().split("\n");
    const [png] = await Promise.all([page.waitForEvent("download", { timeout: 10000 }), page.click('#precision button[data-export="png"]')]);
    const picture = readFileSync(await png.path());
    check(rows.length > 100 && rows[0].split(",").length >= 3 && rows[1].split(",").every((v) => v === "" || Number.isFinite(Number(v)))
      && picture.subarray(1, 4).toString() === "PNG" && picture.length > 2000,
      `the precision plot downloads as CSV (${rows.length - 1} rows: ${rows[0]}) and as PNG (${picture.length} bytes)`);
  }
  // The drawn line is on the scene canvas: some red pixels.
  const red = await page.evaluate(() => {
    const c = document.querySelector("#scene"); const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0; for (let i = 0; i < d.length; i += 4) if (d[i] > 150 && d[i + 1] < 120 && d[i + 2] < 120) n++; return n;
  });
  check(red >= 3, `the drawn line is shown (${red} red pixels)`);
  // The PR2 in 3D: the robot of the server's URDF with the stream's joint values, the blocks where the
  // robot perceives them, the paper and the paths; the top-view preset looks down on the table.
  await page.waitForFunction(() => window.lfd3d?.robot && window.lfd3d.jointNames().length >= 14, null, { timeout: 20000 });
  const frames0 = await page.evaluate(() => window.lfd3d.frames);
  await page.waitForFunction((f) => window.lfd3d.frames > f + 10, frames0, { timeout: 10000 });
  const joints = await page.evaluate(() => {
    const v = window.lfd3d, s = v.lastState;
    let n = 0, worst = 0;
    s.joint_names.forEach((j, i) => { const x = v.jointValue(j); if (x !== undefined) { n++; worst = Math.max(worst, Math.abs(x - s.q[i])); } });
    return { n, worst, urdf: v.jointNames().length };
  });
  check(joints.n >= 14 && joints.worst < 1e-9, `the 3D robot (${joints.urdf} joints from the URDF) has the stream's ${joints.n} joint values (worst ${joints.worst})`);
  const blockOff = await page.evaluate(() => {
    const v = window.lfd3d, p = v.blockPosition("blue_block"), o = v.lastState.objects.blue_block;
    return p && o ? Math.hypot(p[0] - o[0], p[1] - o[1], p[2] - o[2]) : -1;
  });
  check(blockOff >= 0 && blockOff < 1e-6, `the 3D blue block is where the robot perceives it (${blockOff} m)`);
  // The simulator's truth on request: a wireframe where the block really is, a few mm from the camera's.
  await page.check("#view-truth");
  const truthOff = await page.evaluate(() => {
    const v = window.lfd3d, t = v.truePosition("blue_block"), p = v.blockPosition("blue_block");
    return t && p ? Math.hypot(t[0] - p[0], t[1] - p[1], t[2] - p[2]) : -1;
  });
  check(truthOff >= 0 && truthOff < 0.01, `"true poses" shows the simulator's blue block ${(1000 * truthOff).toFixed(1)} mm from the perceived one`);
  await page.uncheck("#view-truth");
  // A demonstration replayed in 3D: the recorded arm at its own pace, ending at its last recorded joints,
  // and the live joints back afterwards.
  const token = new URL(url).searchParams.get("token");
  const recorded = await (await fetch(new URL("/api/v1/demonstrations/demo-1?rate=50", url), { headers: { Authorization: `Bearer ${token}` } })).json();
  await page.click('#demonstrations button[aria-label="replay demo-1 in the 3D view"]');
  await page.waitForFunction(() => window.lfd3d.lastReplay?.id === "demo-1", null, { timeout: 30000 });
  const replay = await page.evaluate(() => window.lfd3d.lastReplay);
  const lastQ = recorded.samples[recorded.samples.length - 1].q;
  // How many frames a loaded host draws varies; what does not: the samples come in their order, more than
  // one is shown (an animation, not a jump), the last one only once the recording's length has passed.
  const span = recorded.samples[recorded.samples.length - 1].t - recorded.samples[0].t;
  check(replay.shown > 1 && replay.inOrder && replay.seconds >= span && recorded.samples.length > 100 &&
    replay.lastQ.every((x, i) => Math.abs(x - lastQ[i]) < 1e-12),
    `demo-1 replayed in 3D (${recorded.samples.length} samples at 50 Hz over ${span.toFixed(1)} s: ${replay.shown} shown in order ` +
    `in ${replay.frames} frames over ${replay.seconds.toFixed(1)} s, ending at its last recorded joints)`);
  await page.click("#view-top");
  await page.locator("#view3d").scrollIntoViewIfNeeded();
  const pixels = await page.evaluate(async () => {
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    const c = window.lfd3d.renderer.domElement, img = document.createElement("canvas");
    img.width = c.width; img.height = c.height;
    const x = img.getContext("2d"); x.drawImage(c, 0, 0);
    const d = x.getImageData(0, 0, c.width, c.height).data;
    let blue = 0, green = 0, paper = 0, plan = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - 142) < 30 && d[i + 1] < 80 && Math.abs(d[i + 2] - 170) < 30) plan++;
      if (d[i] < 90 && d[i + 1] > 100 && d[i + 2] > 180) blue++;
      if (d[i] < 120 && d[i + 1] > 130 && d[i + 2] < 120) green++;
      if (d[i] > 235 && d[i + 1] > 235 && d[i + 2] > 220 && d[i + 2] < 250) paper++;
    }
    return { blue, green, paper, plan };
  });
  // (the planned path's dashed 1-pixel line is counted, not asserted: how much of it a view shows varies)
  check(pixels.blue > 20 && pixels.green > 20 && pixels.paper > 500, `the top view shows both blocks on the paper (${JSON.stringify(pixels)} pixels)`);
  await page.click("#view-side");
  // The trajectories panel: demonstrations, band and the reproduction, for the blue block's task space.
  await page.waitForFunction(() => document.querySelector("#traj-space").value === "right_hand.relative_position.blue_block", null, { timeout: 10000 });
  check((await page.locator("#trajectories canvas").count()) > 0, "the trajectories plot is drawn");
  // Every button of both tables changes exactly the task spaces it marks when pointed at: once the
  // server has answered and the table shows the server's levels, the rows that changed are the marked
  // ones that were not at the button's level yet, and every marked row is at it.
  {
    const bearer = { Authorization: `Bearer ${new URL(url).searchParams.get("token")}` };
    const tableLevels = () => page.evaluate(() => Object.fromEntries([...document.querySelectorAll("#task-spaces tbody tr")].map((tr) => [tr.dataset.space, tr.children[1].textContent])));
    const serverLevels = async () => Object.fromEntries(Object.entries((await (await fetch(new URL("/api/v1/skill/precision", url), { headers: bearer })).json()).task_spaces)
      .map(([k, v]) => [k, v.importance.replace("_", " ")]));
    const buttons = await page.evaluate(() => ["#instructions", "#task-spaces"].flatMap((t) =>
      [...document.querySelectorAll(`${t} tbody button.level`)].map((b) => [t, b.getAttribute("aria-label"), b.dataset.level])));
    const began = Date.now(), wrong = [];
    let rowsChanged = 0;
    for (const [table, label, level] of buttons) {
      // (in one step in the page: the levels shown, the button focused, the rows it marks, then a click;
      // focus marks the rows as the pointer does)
      const { before, marked, lines } = await page.evaluate(([table, label]) => {
        const levels = Object.fromEntries([...document.querySelectorAll("#task-spaces tbody tr")].map((tr) => [tr.dataset.space, tr.children[1].textContent]));
        const b = [...document.querySelectorAll(`${table} tbody button.level`)].find((x) => x.getAttribute("aria-label") === label);
        b.focus();
        const marked = [...document.querySelectorAll("#task-spaces tr.addressed")].map((tr) => tr.dataset.space).sort();
        const lines = document.querySelectorAll("#transcript li").length;
        b.click();
        return { before: levels, marked, lines };
      }, [table, label]);
      await page.waitForFunction((n) => document.querySelectorAll("#transcript li").length >= n + 2, lines, { timeout: 10000 });  // the sentence and the reply
      const truth = await serverLevels();
      await page.waitForFunction((t) => [...document.querySelectorAll("#task-spaces tbody tr")].every((tr) => tr.children[1].textContent === t[tr.dataset.space]), truth, { timeout: 10000 });
      const after = await tableLevels(), shown = level.replace("_", " ");
      const changed = Object.keys(after).filter((k) => after[k] !== before[k]).sort();
      const expected = marked.filter((k) => before[k] !== shown);
      rowsChanged += changed.length;
      if (!marked.length || JSON.stringify(changed) !== JSON.stringify(expected) || marked.some((k) => after[k] !== shown))
        wrong.push(`${table} ${label}: marked ${marked.join(" ")}, changed ${changed.join(" ")}`);
    }
    await page.evaluate(() => document.activeElement?.blur());
    check(buttons.length >= 40 && wrong.length === 0,
      `each of the ${buttons.length} buttons of the two tables changes exactly the rows it marks (${rowsChanged} row changes, ${((Date.now() - began) / 1000).toFixed(0)} s)${wrong.length ? ": " + wrong.slice(0, 3).join(" | ") : ""}`);
  }
  // The robot's question is shown with a button per answer: "forget everything" asks, "no" is a click.
  await say("forget everything");
  await page.waitForSelector("#question:not([hidden])", { timeout: 10000 });
  check((await page.textContent("#question-text")) === "Do you really want me to forget everything?", "the robot's question is shown");
  const answers = await page.locator("#question-answers button").allTextContents();
  check(JSON.stringify(answers) === JSON.stringify(["yes", "no"]), `with a button per answer (${answers.join(", ")})`);
  await page.click('#question-answers button[data-answer="no"]');
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("Okay, I keep everything."), null, { timeout: 10000 });
  await page.waitForSelector("#question", { state: "hidden", timeout: 10000 });
  check((await page.textContent("#counts")).includes("2 demonstration(s)"), "clicking \"no\" answers it: the question goes, nothing is forgotten");
  // The demonstrations list: one row per demonstration, and a click deletes one (the skill relearns).
  await page.waitForFunction(() => document.querySelectorAll("#demonstrations tbody tr").length === 2, null, { timeout: 10000 });
  // Left out and taken in again: kept in the list, the skill relearned without it, then with it.
  await page.click('#demonstrations button[aria-label="leave demo-2 out of the skill"]');
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("2 demonstration(s), 1 left out, skill learned")
    && document.querySelector('#demonstrations tr[data-id="demo-2"]').className === "excluded", null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("I leave demonstration 2 out."), null, { timeout: 10000 });
  await page.click('#demonstrations button[aria-label="learn from demo-2 again"]');
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("2 demonstration(s), skill learned")
    && document.querySelector('#demonstrations tr[data-id="demo-2"]').className === "", null, { timeout: 10000 });
  check(true, "a demonstration is left out of the skill and taken in again from the list (kept all along)");
  await page.click('#demonstrations button[aria-label="delete demo-1"]');
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("1 demonstration(s), skill learned"), null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelectorAll("#demonstrations tbody tr").length === 1, null, { timeout: 10000 });
  // The reply comes once the skill is relearned from the others (off the control loop).
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("I have forgotten demonstration 1."), null, { timeout: 10000 });
  check(true, "a demonstration is deleted from the list with a click");
  // An idle robot costs the page nothing: 50 stream frames later, no picture drawn again and no layout
  // (each used to redraw the 3D view, the scene and four texts: more than a core of software GL here).
  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Performance.enable");
  const layouts = async () => (await cdp.send("Performance.getMetrics")).metrics.find((m) => m.name === "LayoutCount").value;
  // (after 25 frames for the relearned skill's plots, which come a few frames after the reply)
  const settle = await page.evaluate(() => window.lfd3d.frames);
  await page.waitForFunction((f) => window.lfd3d.frames >= f + 25, settle, { timeout: 20000 });
  const idle0 = await page.evaluate(() => ({ frames: window.lfd3d.frames, renders: window.lfd3d.renders }));
  const layouts0 = await layouts();
  await page.waitForFunction((f) => window.lfd3d.frames >= f + 50, idle0.frames, { timeout: 20000 });
  const idle1 = await page.evaluate(() => ({ frames: window.lfd3d.frames, renders: window.lfd3d.renders }));
  const idleLayouts = (await layouts()) - layouts0;
  check(idle1.renders - idle0.renders <= 1 && idleLayouts <= 1,
    `an idle robot is not drawn again (${idle1.frames - idle0.frames} stream frames: ${idle1.renders - idle0.renders} 3D pictures, ${idleLayouts} layouts)`);
  await cdp.detach();
  // The experiment runner: a small spoken experiment, its progress, table and the d_min-against-N plot.
  await page.fill('#experiment-form input[name="demos"]', "2");
  await page.fill('#experiment-form input[name="cells"]', "2,2");
  const experimentStart = Date.now();
  await page.click("#experiment-start");
  await page.waitForFunction(() => document.querySelector("#experiment-status").textContent.includes("done"), null, { timeout: 240000 });
  const rows = await page.locator("#experiment-table tbody tr").count();
  check(rows === 2, `the experiment's table has a row per N (${rows}; it ran ${((Date.now() - experimentStart) / 1000).toFixed(0)} s)`);
  // Beside this run's d_min, the thesis's for the same cell (Table A.2: spoken, (2,2), N = 1: 0.55 cm).
  const firstRow = await page.locator("#experiment-table tbody tr").first().locator("td").allTextContents();
  check(firstRow[4] === "0.55", `the thesis's d_min is beside this run's (${firstRow.join(" | ")})`);
  check((await page.textContent("#experiment-table caption")).includes("σ_max"), "the table says which teacher and sigma_max it used");
  check((await page.locator("#experiment-plot canvas").count()) > 0, "the d_min-against-N plot is drawn");
  check((await page.getAttribute("#experiment-progress", "value")) === "2", "the progress bar is full");
  // Its trials as CSV, downloaded with the page's token: a header and a row per reproduction.
  const [download] = await Promise.all([page.waitForEvent("download", { timeout: 10000 }), page.click("#experiment-csv")]);
  const csvLines = readFileSync(await download.path(), "utf8").trim().split("\n");
  check(csvLines[0].startsWith("condition,n,corrections,column,row,trial,drawn,d_min_cm") && csvLines.length === 3 && csvLines[1].startsWith("spoken,1,0,2,2,0,"),
    `the experiment's CSV downloads (${csvLines.length - 1} rows: ${csvLines[1]})`);
  // A merged study (lfd-study's merged.json, the README's example) opened from disk: its table and plot.
  await page.setInputFiles("#study-file", new URL("../../sim/studies/variability/merged.json", import.meta.url).pathname);
  await page.waitForSelector("#study-output:not([hidden])", { timeout: 10000 });
  const studyRows = await page.locator("#study-table tbody tr").count();
  const studySeries = await page.locator("#study-plot .u-legend .u-series").count();
  check(studyRows === 12 && studySeries >= 5 && (await page.locator("#study-plot canvas").count()) > 0,
    `a merged study opens: ${studyRows} rows (auto, spoken x N = 1, 2 x 3 variabilities), ${studySeries - 1} curves against teacher-variability (${await page.textContent("#study-status")})`);
  await page.setInputFiles("#study-file", { name: "other.json", mimeType: "application/json", buffer: Buffer.from('{"summary": {}}') });
  await page.waitForFunction(() => document.querySelector("#study-status").textContent.includes("is not a merged study"), null, { timeout: 10000 });
  check(true, "a JSON file that is not a merged study is refused with the reason");
  await page.setInputFiles("#study-file", new URL("../../sim/studies/variability/merged.json", import.meta.url).pathname);
  await page.waitForSelector("#study-output:not([hidden])", { timeout: 10000 });
  await page.screenshot({ path: shot, fullPage: true });
  check(true, `screenshot ${shot}`);
  await accessibility("with a skill, a reproduction, an experiment and a study shown");
  // The first screen at a desktop's, a laptop's and a phone's width (the README's pictures), each after the
  // 3D view drew itself at that size; at 390 px one column, nothing wider than the screen (tables and plots
  // scroll in their box).
  for (const [width, height] of [[1440, 900], [1024, 768], [390, 844]]) {
    const renders = await page.evaluate(() => window.lfd3d.renders);
    await page.setViewportSize({ width, height });
    await page.waitForFunction(() => window.scrollTo(0, 0) || true);
    await page.waitForFunction(([w, r]) => window.innerWidth === w && window.lfd3d.renders > r, [width, renders], { timeout: 10000 });
    const wide = await page.evaluate(() => document.documentElement.scrollWidth);
    check(wide <= width, `at ${width} px the page is ${wide} px wide`);
    await page.screenshot({ path: shot.replace(/\.png$/, `-${width}.png`) });
  }
  check(true, `screenshots at 1440, 1024 and 390 px: ${shot.replace(/\.png$/, "-{1440,1024,390}.png")}`);
  await page.setViewportSize({ width: 1200, height: 900 });
  // The scene without a mouse: focus, B picks up the blue block, two arrows, Enter puts it down.
  const blueAt = await page.evaluate(() => document.querySelector("#scene").getAttribute("aria-label").match(/blue block at \((\d),(\d)\)/).slice(1).map(Number));
  await page.focus("#scene");
  await page.keyboard.press("b");
  await page.keyboard.press(blueAt[0] < 5 ? "ArrowRight" : "ArrowLeft");
  await page.keyboard.press(blueAt[1] < 6 ? "ArrowDown" : "ArrowUp");
  await page.keyboard.press("Enter");
  const movedTo = [blueAt[0] + (blueAt[0] < 5 ? 1 : -1), blueAt[1] + (blueAt[1] < 6 ? 1 : -1)];
  await page.waitForFunction((t) => document.querySelector("#transcript").textContent.includes(t), `blue block moved to (${movedTo[0]},${movedTo[1]})`, { timeout: 10000 });
  await page.waitForFunction((t) => document.querySelector("#scene").getAttribute("aria-label").includes(t), `blue block at (${movedTo[0]},${movedTo[1]})`, { timeout: 10000 });
  check(true, `the keyboard moves the blue block from (${blueAt}) to (${movedTo}), and the scene's label says where it is`);
  check(failedRequests.length === 0, `no request answered 404 (${failedRequests.join(", ") || "none"})`);
  // (the browser logs every 4xx answer; the one expected is the 422 of the misspelt command typed on purpose above)
  const unexpected = consoleErrors.filter((e, i) => !(e.includes("status of 422") && consoleErrors.findIndex((x) => x.includes("status of 422")) === i));
  check(unexpected.length === 0, `no console error in a normal session but the misspelt command's 422 (${unexpected.slice(0, 5).join(" | ") || "none"})`);
  check(restAnswers.checked > 0 && restAnswers.wrong.length === 0,
    `the page's ${restAnswers.checked} REST answers match the API's description (${restAnswers.wrong.slice(0, 3).join(" | ") || "all"})`);
  check(await page.evaluate(async () => (await fetch(document.querySelector("link[rel=icon]").href)).status) === 200, "the page's icon is served");
  // A reload keeps the transcript: the server's events fill it (commands with their replies).
  await page.reload();
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  await page.waitForFunction(() => { const t = document.querySelector("#transcript").textContent; return t.includes("you: pay attention") && t.includes("You have my attention."); }, null, { timeout: 10000 });
  check(true, "after a reload the transcript shows the session's earlier commands and replies");
  // Restart the server on the same port and data dir: the view goes offline, reconnects by itself and
  // shows the stored demonstrations and skill.
  const stopped = new Promise((r) => server.on("exit", r));
  server.kill("SIGTERM");
  await stopped;
  await page.waitForSelector("#connection.off", { timeout: 10000 });
  // Offline: the banner says why, every control is disabled, the blocks cannot be dragged (nothing
  // would move them), and nothing throws (a page error fails this test).
  await page.waitForFunction(() => document.querySelector("#offline-text").textContent.includes("does not answer"), null, { timeout: 10000 });
  check(await page.isVisible("#offline"), `offline, the banner says why: ${await page.textContent("#offline-text")}`);
  const offlineControls = await page.evaluate(() => [...document.querySelectorAll("main button, main input, main select")].filter((e) => !e.disabled).map((e) => e.id || e.textContent));
  check(offlineControls.length === 0, `offline, every control is disabled (enabled: ${offlineControls.join(", ") || "none"})`);
  const putsBefore = scenePuts;
  box = await page.locator("#scene").boundingBox();
  await page.mouse.move(...at(4, 1));
  await page.mouse.down();
  await page.mouse.move(...at(2, 2), { steps: 5 });
  await page.mouse.up();
  check(scenePuts === putsBefore, "offline, a block cannot be dragged");
  const again = start(new URL(url).port);
  server = again.proc;
  await again.url;
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("1 demonstration(s), skill learned"), null, { timeout: 10000 });
  check((await page.textContent("#demonstrations")).includes("demo-2"), "after a server restart the view reconnects by itself and shows the stored skill, without the deleted demonstration");
  check(!(await page.isVisible("#offline")) && await page.isEnabled("#command") && await page.isEnabled("#teacher"), "online again, the banner goes and the controls are enabled");
  // Named skills: saved under a name (the header says it), then forgotten with everything, loaded back below.
  await page.fill("#skill-name", "drawing");
  await page.click("#skill-save-button");
  await page.waitForFunction(() => document.querySelector('#skills tr[data-name="drawing"]') !== null && document.querySelector("#skill-badge").textContent === "skill: drawing", null, { timeout: 10000 });
  check(true, "the skill is saved as \"drawing\": listed, and named in the header");
  // "forget everything": the skill's views go with it (no old trajectory plot, no task-space rows).
  await page.waitForFunction(() => document.querySelectorAll("#trajectories canvas").length > 0, null, { timeout: 10000 });
  await say("forget everything");
  await page.click('#question-answers button[data-answer="yes"]');
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("0 demonstration(s), skill not learned"), null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelectorAll("#trajectories canvas").length === 0 && document.querySelector("#task-spaces").textContent.includes("nothing learned yet"), null, { timeout: 10000 });
  check(true, "after \"forget everything\" the trajectory plot and the task-space table are empty");
  // An object named at run time: the sim's third block carries a marker no object has; named by a typed
  // sentence, the scene, the 3D view and the instruction list call it by its name, and the keyboard
  // moves it (N picks it up).
  await page.waitForFunction(() => document.querySelector("#scene").getAttribute("aria-label").includes("new object (marker 3) at (5,1)"), null, { timeout: 10000 });
  await say("the new object is the red cup");
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("The new object is the red cup."), null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector("#scene").getAttribute("aria-label").includes("red cup at (5,1)") && window.lfd3d.blockPosition("red_cup") !== null, null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector(`#instructions button[aria-label='say "the red cup is very important"']`) !== null, null, { timeout: 10000 });
  await page.focus("#scene");
  await page.keyboard.press("n");
  await page.keyboard.press("ArrowDown");
  await page.keyboard.press("Enter");
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("red cup moved to (5,2)"), null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector("#scene").getAttribute("aria-label").includes("red cup at (5,2)"), null, { timeout: 10000 });
  check(true, "\"the new object is the red cup\" names the third block: the scene, the 3D view and the instruction list say \"red cup\", and N and the arrows move it");
  // The saved skill loaded back and reproduced.
  await page.click('#skills button[aria-label="load the skill drawing"]');
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("1 demonstration(s), skill learned") && document.querySelector("#skill-badge").textContent === "skill: drawing", null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("I have loaded the skill and its demonstration."), null, { timeout: 10000 });
  const finishedBefore = await page.evaluate(() => (document.querySelector("#transcript").textContent.match(/reproduction finished/g) ?? []).length);
  await say("imitate");
  await page.waitForFunction((n) => (document.querySelector("#transcript").textContent.match(/reproduction finished/g) ?? []).length > n, finishedBefore, { timeout: 60000 });
  check(true, "the skill \"drawing\", forgotten and loaded from the list, is reproduced");
  // Teleoperation moves the robot in the 3D view: over the floor, to where the odometry says, while the
  // paper stays where it is in the room (the camera stays put too).
  await page.click("#view-side");
  const parked = await picture3d(page, "baseA");
  const paperAt = await page.evaluate(() => window.lfd3d.worldPosition("paper"));
  await page.click('#pad button[data-say="move backward"]');
  await page.waitForFunction(() => (window.lfd3d.lastState?.base_pose?.[0] ?? 0) < -0.15, null, { timeout: 20000 });
  await page.click('#pad button[data-say="stop"]');
  await page.waitForFunction(() => window.lfd3d.lastState?.mode === "idle", null, { timeout: 10000 });
  const driven = await picture3d(page, "baseB");
  {
    const v = await page.evaluate(() => ({ pose: window.lfd3d.lastState.base_pose, base: window.lfd3d.worldPosition("base_footprint"), paper: window.lfd3d.worldPosition("paper") }));
    const baseOff = Math.hypot(v.base[0] - v.pose[0], v.base[1] - v.pose[1]);
    const paperMoved = Math.hypot(...v.paper.map((x, i) => x - paperAt[i]));
    const onScreen = Math.hypot(driven.at.base_link[0] - parked.at.base_link[0], driven.at.base_link[1] - parked.at.base_link[1]);
    const paperOnScreen = Math.hypot(driven.at.paper[0] - parked.at.paper[0], driven.at.paper[1] - parked.at.paper[1]);
    const d = await changed3d(page, "baseA", "baseB", [parked.at.base_link, driven.at.base_link], 0.25 * Math.max(driven.w, driven.h));
    check(baseOff < 1e-6 && paperMoved < 1e-3 && onScreen > 10 && paperOnScreen < 1 && d.changed > 500,
      `"move backward" drives the 3D robot ${(-100 * v.pose[0]).toFixed(0)} cm back over the floor (at the odometry's pose within ${baseOff.toExponential(0)} m; ` +
      `its base moved ${onScreen.toFixed(0)} px on the picture, ${d.changed} pixels changed), the paper stays (${(1000 * paperMoved).toFixed(2)} mm, ${paperOnScreen.toFixed(1)} px)`);
  }
  // Restarted with another data directory (another token): the banner says the token is refused.
  const gone = new Promise((r) => server.on("exit", r));
  server.kill("SIGTERM");
  await gone;
  const otherDir = mkdtempSync(join(tmpdir(), "lfd-e2e-other-"));
  const other = startServer(serverBin, ["--port", new URL(url).port, "--sim-speed", "0", "--data-dir", otherDir, "--web-root", webRoot]);
  server = other.proc;
  await other.url;
  await page.waitForFunction(() => document.querySelector("#offline-text").textContent.includes("token"), null, { timeout: 20000 });
  check(true, `a server with another token: ${await page.textContent("#offline-text")}`);
  // Started again on another port (the data directory of the session): the page cannot know where, the
  // address the server printed is pasted into the banner (something else pasted is refused with why).
  const otherGone = new Promise((r) => server.on("exit", r));
  server.kill("SIGTERM");
  await otherGone;
  rmSync(otherDir, { recursive: true, force: true });
  const moved = startServer(serverBin, ["--port", "0", "--sim-speed", "0", "--data-dir", dataDir, "--web-root", webRoot]);
  server = moved.proc;
  const movedUrl = await moved.url;
  await page.waitForFunction(() => document.querySelector("#offline-text").textContent.includes("does not answer"), null, { timeout: 20000 });
  check(await page.isEnabled("#server-url") && await page.isEnabled("#reconnect-open"), "offline, the banner's address field and its button are enabled");
  await page.fill("#server-url", movedUrl.replace(/\?token=.*/, ""));
  await page.click("#reconnect-open");
  await page.waitForFunction(() => document.querySelector("#reconnect-error").textContent.includes("no ?token="), null, { timeout: 5000 });
  check(true, `an address without its token is refused: ${await page.textContent("#reconnect-error")}`);
  await page.fill("#server-url", movedUrl);
  await Promise.all([page.waitForNavigation({ timeout: 20000 }), page.click("#reconnect-open")]);
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("1 demonstration(s), skill learned")
    && document.querySelector("#skill-badge").textContent === "skill: drawing", null, { timeout: 20000 });
  check(new URL(page.url()).port === new URL(movedUrl).port && new URL(movedUrl).port !== new URL(url).port && await page.isEnabled("#command"),
    `the address pasted opens the server on its new port (${new URL(url).port} -> ${new URL(movedUrl).port}): online, the stored skill "drawing" shown`);
}, { browser, page, shot, cleanup: async () => { server.kill("SIGTERM"); rmSync(dataDir, { recursive: true, force: true }); } });
