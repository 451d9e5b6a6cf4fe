// Browser end-to-end test of voice enrolment: for each of the first five prompts, Chromium's fake
// microphone plays a WAV (make-speech-wav, espeak-ng) of that prompt; the dashboard's enrolment panel
// records it from the voice's onset to its end, the server keeps it and says what it heard; a new page
// for the same speaker starts at the next prompt not recorded. Then "Adapt to my voice": the server
// adapts the recogniser (MLLR), the header names the voice, and dictation uses it.
// Usage: node enrolment.mjs <lfd-server> <web/dist> <make-speech-wav> <screenshot.png>
import { execFileSync } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, launchBrowser, run, startServer } from "./harness.mjs";

const [serverBin, webRoot, makeWav, shot] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-e2e-enrol-"));
const server = startServer(serverBin, ["--port", "0", "--data-dir", join(dir, "data"), "--web-root", webRoot]);
const url = await server.url;
const token = new URL(url).searchParams.get("token");
const api = async (path, init = {}) => (await fetch(new URL(`/api/v1${path}`, url), { ...init, headers: { Authorization: `Bearer ${token}`, ...(init.headers ?? {}) } })).json();
const { prompts } = await api("/speakers");
const fakeMic = (k) => {
  const wav = join(dir, `prompt-${k}.wav`);
  execFileSync(makeWav, [wav, "--rate", "44100", "pause:1.5", prompts[k], "pause:6"]);
  return ["--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream", `--use-file-for-fake-audio-capture=${wav}`];
};
let current = await launchBrowser(fakeMic(0));
await run(async () => {
  for (let k = 0; k < 5; ++k) {
    if (k > 0) { await current.browser.close(); current = await launchBrowser(fakeMic(k)); }
    const { page } = current;
    await page.goto(url);
    await page.waitForSelector("#connection.on", { timeout: 20000 });
    await page.click("#enrolment summary");
    await page.fill("#enrol-name", "tester");
    // A new page for the same speaker shows the first prompt not yet recorded.
    await page.waitForFunction((p) => document.querySelector("#enrol-prompt").textContent === p, prompts[k], { timeout: 10000 });
    check((await page.textContent("#enrol-k")) === `${k + 1}`, `prompt ${k + 1} of ${prompts.length} is shown: "${prompts[k]}"`);
    await page.click("#enrol-record");
    await page.waitForFunction(() => /kept|not kept|nothing heard/.test(document.querySelector("#enrol-status").textContent), null, { timeout: 30000 });
    const said = await page.textContent("#enrol-status");
    check(said.includes(`prompt ${k + 1} kept`) && said.includes(`heard "${prompts[k]}"`), `the recording is kept and what was heard is shown: ${said}`);
    // One take from the voice's onset to its end (the fake microphone loops the file: 1.5 s, the prompt, 6 s).
    const seconds = Number(said.match(/kept \(([\d.]+) s\)/)?.[1]);
    check(seconds > 0.5 && seconds < 4, `the take holds the prompt once (${seconds} s)`);
    const level = await page.evaluate(() => document.querySelector("#enrol-level").value);
    check(level > -60, `the level meter moves (${level.toFixed(1)} dB)`);
  }
  const { page } = current;
  const stored = (await api("/speakers")).speakers.find((s) => s.name === "tester");
  check(JSON.stringify(stored?.recorded) === "[0,1,2,3,4]", `the server has the five recordings (${JSON.stringify(stored?.recorded)})`);
  check(await page.isEnabled("#enrol-adapt"), "with five recordings the voice can be adapted to");
  await page.click("#enrol-adapt");
  await page.waitForFunction(() => /adapted to|not adapted/.test(document.querySelector("#enrol-status").textContent), null, { timeout: 60000 });
  const adapted = await page.textContent("#enrol-status");
  check(adapted.includes("adapted to tester from 5 recordings"), `the recogniser adapts to the voice: ${adapted}`);
  check((await page.textContent("#speaker")) === "voice: tester", "the header names the voice dictation is adapted to");
  check((await page.inputValue("#enrol-speaker")) === "tester", "and the speaker list has it chosen");
  check((await api("/speakers")).active === "tester", "the server's active speaker is the one enrolled");
  await page.screenshot({ path: shot, fullPage: true });
  // Back to the bare model from the list.
  await page.selectOption("#enrol-speaker", "");
  await page.waitForFunction(() => document.querySelector("#speaker").textContent === "voice: not enrolled", null, { timeout: 10000 });
  check((await api("/speakers")).active === null, "choosing none in the list makes dictation use the bare model again");
}, { browser: { close: () => current.browser.close() }, page: { screenshot: (o) => current.page.screenshot(o) }, shot,
  cleanup: async () => { server.proc.kill("SIGTERM"); rmSync(dir, { recursive: true, force: true }); } });
