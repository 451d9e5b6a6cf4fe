// An object named at run time, taught and drawn under in the browser (issue 14, item 4): the sim's
// third block carries a marker no configured object has; typed "the new object is the red cup" names
// it; the simulated teacher draws below it on ten cells (the cup moved from the keyboard between them);
// the typed instructions make the red cup the frame that matters; with the cup on a cell not
// demonstrated, "imitate" draws below it (the result panel's d_min within 1 cm). The teacher's target
// (below the red cup instead of the blue block) is set over REST, as a script would: the dashboard has
// no control for what the simulated teacher draws.
// Usage: node named_object.mjs <lfd-server> <web/dist> <screenshot.png>
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, launchBrowser, run, startServer } from "./harness.mjs";

const [serverBin, webRoot, shot, config] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-e2e-named-"));
const server = startServer(serverBin, ["--port", "0", "--sim-speed", "0", "--data-dir", join(dir, "data"), "--web-root", webRoot, "--config", config]);
const url = await server.url;
const token = new URL(url).searchParams.get("token");
const rest = (method, path, body) => fetch(new URL(`/api/v1${path}`, url), {
  method, headers: { Authorization: `Bearer ${token}`, "Content-Type": "application/json" }, body: body === undefined ? undefined : JSON.stringify(body),
}).then(async (r) => ({ status: r.status, body: await r.json() }));
const { browser, page } = await launchBrowser();
const consoleErrors = [];
page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });

await run(async () => {
  await page.goto(url);
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  const transcriptHas = (text, timeout = 60000) =>
    page.waitForFunction((t) => document.querySelector("#transcript").textContent.includes(t), text, { timeout });
  const count = (text) => page.evaluate((t) => document.querySelector("#transcript").textContent.split(t).length - 1, text);
  const say = async (text) => {
    await page.fill("#command", text);
    await page.press("#command", "Enter");
  };
  // Where the scene's description says a block is: "... red cup at (5,1) ...".
  const cellOf = async (name) => {
    const label = await page.getAttribute("#scene", "aria-label");
    const m = label.match(new RegExp(`${name} at \\((\\d),(\\d)\\)`));
    if (!m) throw new Error(`the scene does not say where the ${name} is: ${label}`);
    return [Number(m[1]), Number(m[2])];
  };
  // Where the robot perceives an object (the stream's state the page's 3D view last drew: the camera's
  // pose, m), and a wait until that has followed a move (the camera looks every 0.2 s of simulated time;
  // a demonstration or a reproduction started before it would use the old pose).
  const seenAt = async (object) => (await page.waitForFunction((o) => window.lfd3d?.lastState?.objects?.[o]?.slice(0, 3), object, { timeout: 20000 })).jsonValue();
  const seenMoved = (object, before) => page.waitForFunction(([o, b]) => {
    const p = window.lfd3d?.lastState?.objects?.[o];
    return p && b && Math.hypot(p[0] - b[0], p[1] - b[1]) > 0.03;
  }, [object, before], { timeout: 10000 });
  // Move a block from the keyboard: its letter picks it up, the arrows move it, Enter puts it down.
  const moveBlock = async (key, name, to, object) => {
    const from = await cellOf(name);
    if (from[0] === to[0] && from[1] === to[1]) return;
    const before = await seenAt(object);
    await page.focus("#scene");
    await page.keyboard.press(key);
    for (let dx = to[0] - from[0]; dx !== 0; dx -= Math.sign(dx)) await page.keyboard.press(dx > 0 ? "ArrowRight" : "ArrowLeft");
    for (let dy = to[1] - from[1]; dy !== 0; dy -= Math.sign(dy)) await page.keyboard.press(dy > 0 ? "ArrowDown" : "ArrowUp");
    await page.keyboard.press("Enter");
    await page.waitForFunction(([n, c]) => document.querySelector("#scene").getAttribute("aria-label").includes(`${n} at (${c[0]},${c[1]})`), [name, to], { timeout: 10000 });
    await seenMoved(object, before);
  };

  await page.waitForFunction(() => document.querySelector("#scene").getAttribute("aria-label").includes("new object (marker 3) at (5,1)"), null, { timeout: 10000 });
  await say("the new object is the red cup");
  await transcriptHas("The new object is the red cup.", 10000);
  await page.waitForFunction(() => document.querySelector("#scene").getAttribute("aria-label").includes("red cup at (5,1)"), null, { timeout: 10000 });
  check(true, "typed \"the new object is the red cup\" names the third block in the scene");
  const target = await rest("PUT", "/sim/scene", { target_of: "red_cup" });
  check(target.status === 200, `the simulated teacher draws below the red cup (PUT /sim/scene target_of: ${target.status})`);

  await say("pay attention");
  await page.waitForFunction(() => document.querySelector("#mode").textContent === "learning", null, { timeout: 10000 });
  // The blue block to the near right corner, where its higher board hides none of the cup's cells.
  await moveBlock("b", "blue block", [5, 6], "blue_block");
  const cells = [[4, 1], [2, 3], [5, 3], [1, 2], [3, 3], [2, 4], [3, 1], [5, 2], [1, 3], [4, 2]];
  for (let k = 0; k < cells.length; ++k) {
    await moveBlock("n", "red cup", cells[k], "red_cup");
    await page.waitForFunction(() => !document.querySelector("#teacher").disabled, null, { timeout: 20000 });
    await page.click("#teacher");
    await transcriptHas(`recorded demonstration ${k + 1}`, 90000);
  }
  await page.waitForFunction(() => document.querySelector("#counts").textContent.includes("10 demonstration(s), skill learned"), null, { timeout: 20000 });
  check(true, "the simulated teacher drew below the red cup on ten cells, the cup moved from the keyboard between them");
  await page.waitForSelector('#task-spaces tr[data-space="right_hand.relative_position.red_cup"]', { timeout: 20000 });
  check(true, "the task-space table has the red cup's task spaces");

  for (const [sentence, reply] of [["the position of the right hand is unimportant", "unimportant."], ["the green block is unimportant", "the green block is unimportant."],
    ["the blue block is unimportant", "the blue block is unimportant."], ["the red cup is very important", "the red cup is very important."]]) {
    const before = await count(reply);
    await say(sentence);
    await page.waitForFunction(([t, n]) => document.querySelector("#transcript").textContent.split(t).length - 1 > n, [reply, before], { timeout: 10000 });
  }
  await page.waitForFunction(() => document.querySelector('#task-spaces tr[data-space="right_hand.relative_position.red_cup"] td:nth-child(2)')?.textContent === "very important", null, { timeout: 10000 });
  check(true, "typed instructions: the red cup very important, the rest unimportant (the table shows it)");

  // A cell the teacher never drew under.
  await moveBlock("n", "red cup", [3, 4], "red_cup");
  const finished = await count("reproduction finished");
  await say("imitate");
  await page.waitForFunction((n) => document.querySelector("#transcript").textContent.split("reproduction finished").length - 1 > n, finished, { timeout: 90000 });
  await page.waitForFunction(() => /d_min [0-9.]+ cm/.test(document.querySelector("#result").textContent), null, { timeout: 20000 });
  const shown = await page.textContent("#result");
  const dmin = parseFloat(shown.match(/d_min ([0-9.]+) cm/)[1]);
  const last = await rest("GET", "/reproductions/last");
  check(last.status === 200 && last.body.drawn === true && JSON.stringify(last.body.target_cm) === JSON.stringify([22.5, 12.5]),
    `the reproduction drew, its target the centre of (3,5), below the red cup (${JSON.stringify(last.body.target_cm)})`);
  check(dmin <= 1.0 && Math.abs(dmin - last.body.d_min_cm) < 0.006,
    `with the red cup on (3,4), a cell not demonstrated, the robot draws below it: the result panel says "${shown.trim()}" (d_min ≤ 1 cm)`);
  check(consoleErrors.length === 0, `no console errors (${consoleErrors.join(" | ")})`);
}, { browser, page, shot, cleanup: async () => { server.proc.kill("SIGTERM"); rmSync(dir, { recursive: true, force: true }); } });
