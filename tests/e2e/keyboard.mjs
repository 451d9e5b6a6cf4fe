// A whole teaching session without a mouse: Tab, the skip links and a table's arrows move the focus ("/"
// to the command bar), Enter and Space press buttons, keys type commands and move a block. The simulated
// teacher demonstrates twice (the blue block moved by keyboard between them), the table's and the
// instruction list's buttons are pressed from the keyboard,
// "imitate" is typed, and the drawn point lands on the target. No mouse or pointer event reaches the page
// (counted from the page's start by capturing listeners).
// Usage: node keyboard.mjs <lfd-server> <web/dist> <screenshot.png>
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, launchBrowser, run, startServer } from "./harness.mjs";

const [serverBin, webRoot, shot] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-e2e-keyboard-"));
const server = startServer(serverBin, ["--port", "0", "--sim-speed", "0", "--data-dir", join(dir, "data"), "--web-root", webRoot]);
const url = await server.url;
const { browser, page } = await launchBrowser();
await page.addInitScript(() => {
  window.pointerEvents = 0;
  for (const t of ["mousedown", "mouseup", "mousemove", "pointerdown", "pointerup", "pointermove", "wheel", "contextmenu"])
    window.addEventListener(t, () => { ++window.pointerEvents; }, { capture: true });
});
await run(async () => {
  await page.goto(url);
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  // Tab until the focus is on what matches (as a keyboard user does; at most a page's worth of stops).
  let tabs = 0;
  const focused = (selector) => page.evaluate((s) => document.activeElement?.matches(s) ?? false, selector);
  const tabTo = async (selector, what) => {
    for (let k = 0; k < 400; ++k) {
      if (await focused(selector)) return;
      await page.keyboard.press("Tab");
      ++tabs;
    }
    throw new Error(`Tab never reaches ${what} (${selector})`);
  };
  const transcriptHas = (text, timeout = 60000) =>
    page.waitForFunction((t) => document.querySelector("#transcript").textContent.includes(t), text, { timeout });
  // "/" goes to the command bar; from there Shift+Tab walks back over the skip links (the page's first
  // stops), Enter on one moves the focus to its part of the page.
  const skip = async (href) => {
    await page.keyboard.press("/");
    for (let k = 0; k < 8 && !(await focused(`#skip a[href="${href}"]`)); ++k) { await page.keyboard.press("Shift+Tab"); ++tabs; }
    if (!(await focused(`#skip a[href="${href}"]`))) throw new Error(`no skip link to ${href}`);
    await page.keyboard.press("Enter");
  };
  const say = async (text) => {
    await page.keyboard.press("/");
    await page.keyboard.type(text);
    await page.keyboard.press("Enter");
  };
  // The first Tab reaches the first skip link; Enter on it puts the focus in the command box.
  await page.keyboard.press("Tab");
  ++tabs;
  const firstStop = await page.evaluate(() => document.activeElement?.textContent);
  await page.keyboard.press("Enter");
  check(firstStop === "Skip to the command box" && await focused("#command"), `the first Tab is a skip link ("${firstStop}"), Enter on it goes to the command box`);
  await page.keyboard.type("pay attention");
  await page.keyboard.press("Enter");
  await page.waitForFunction(() => document.querySelector("#mode").textContent === "learning", null, { timeout: 10000 });
  check(true, "typed from the keyboard, \"pay attention\" enters learning mode");
  await tabTo("#teacher", "the simulated teacher's button");
  await page.keyboard.press("Enter");
  await transcriptHas("recorded demonstration 1");
  check(true, "Enter on the teacher's button records a demonstration");
  // The scene: its skip link, B picks up the blue block, arrows move it, Enter puts it down.
  const blueAt = async () => (await page.getAttribute("#scene", "aria-label")).match(/blue block at \((\d),(\d)\)/).slice(1).map(Number);
  const from = await blueAt();
  await page.waitForFunction(() => !document.querySelector("#teacher").disabled, null, { timeout: 10000 });
  await skip("#scene");
  check(await focused("#scene"), "the skip link to the scene focuses it");
  await page.keyboard.press("b");
  const dc = from[0] < 4 ? 1 : -1, dr = from[1] < 5 ? 1 : -1;
  for (let k = 0; k < 2; ++k) await page.keyboard.press(dc > 0 ? "ArrowRight" : "ArrowLeft");
  await page.keyboard.press(dr > 0 ? "ArrowDown" : "ArrowUp");
  await page.keyboard.press("Enter");
  const to = [from[0] + 2 * dc, from[1] + dr];
  await transcriptHas(`blue block moved to (${to[0]},${to[1]})`, 10000);
  check(true, `the blue block moved by keyboard from (${from}) to (${to})`);
  await skip("#teacher");
  await page.keyboard.press(" ");
  await transcriptHas("recorded demonstration 2");
  check(true, "Space on the teacher's button records the second demonstration");
  // The thesis's selection from the keyboard: the table's button for the right hand's position, and
  // the instruction list's "very important" for the blue block.
  await page.waitForSelector('#task-spaces tr[data-space="right_hand.position"] button.unimportant', { timeout: 20000 });
  // In the table the arrows move between its buttons: down to the row, right to its "unimp.".
  await skip("#task-spaces");
  let arrows = 0;
  for (; arrows < 30 && !(await focused('#task-spaces tr[data-space="right_hand.position"] button')); ++arrows) await page.keyboard.press("ArrowDown");
  for (; arrows < 40 && !(await focused('#task-spaces tr[data-space="right_hand.position"] button.unimportant')); ++arrows) await page.keyboard.press("ArrowRight");
  check(await focused('#task-spaces tr[data-space="right_hand.position"] button.unimportant'),
    `the arrows reach the right hand's position's "unimp." in the task-space table (${arrows} presses)`);
  await page.keyboard.press("Enter");
  await transcriptHas("you: the right hand's position is unimportant", 10000);
  await skip("#instructions");
  await tabTo('#instructions button[aria-label=\'say "the blue block is very important"\']', "the blue block's \"very important\"");
  await page.keyboard.press("Enter");
  await page.waitForFunction(() => document.querySelector('#task-spaces tr[data-space="right_hand.relative_position.blue_block"] td:nth-child(2)')?.textContent === "very important",
    null, { timeout: 10000 });
  check(true, "the table's and the instruction list's buttons pressed from the keyboard set the importances");
  await say("the green block is unimportant");
  await transcriptHas("the green block is unimportant.", 10000);
  // Back to the middle of the paper, then the reproduction.
  await skip("#scene");
  await page.keyboard.press("b");
  await page.keyboard.press(dc > 0 ? "ArrowLeft" : "ArrowRight");
  await page.keyboard.press("Enter");
  await transcriptHas(`blue block moved to (${to[0] - dc},${to[1]})`, 10000);
  await say("imitate");
  await transcriptHas("reproduction finished");
  await page.waitForFunction(() => document.querySelector("#result").textContent.includes("d_min"), null, { timeout: 10000 });
  const dmin = parseFloat((await page.textContent("#result")).match(/d_min\s*=?\s*([0-9.]+)/)[1]);
  check(dmin <= 1.0, `typed "imitate": the drawn point is ${dmin} cm from the target (<= 1.0, as the README measures spoken selection)`);
  const pointer = await page.evaluate(() => window.pointerEvents);
  await page.mouse.move(10, 10);  // the counter counts: one mouse move afterwards is seen
  const after = await page.evaluate(() => window.pointerEvents);
  check(pointer === 0 && after > 0, `the whole session without a mouse: ${tabs} Tab or Shift+Tab presses, ${pointer} mouse or pointer events (a move afterwards: ${after})`);
  await page.screenshot({ path: shot, fullPage: true });
}, { browser, page, shot, cleanup: async () => { server.proc.kill("SIGTERM"); rmSync(dir, { recursive: true, force: true }); } });
