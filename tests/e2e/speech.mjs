// Browser end-to-end test of dictation: Chromium's fake microphone plays a WAV (made with espeak-ng by
// make-speech-wav) that says "start demonstration" and later "stop demonstration"; the dashboard
// streams it (AudioWorklet, 16 kHz, binary WebSocket frames) in hands-free mode, and shows what was
// heard, the mode change and the recorded demonstration.
// Usage: node speech.mjs <lfd-server> <web/dist> <make-speech-wav> <screenshot.png>
import { execFileSync } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, launchBrowser, run, startServer } from "./harness.mjs";

const [serverBin, webRoot, makeWav, shot] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-e2e-speech-"));
const wav = join(dir, "commands.wav");
execFileSync(makeWav, [wav, "--rate", "44100", "pause:1.5", "start demonstration", "pause:3", "stop demonstration", "pause:20"]);
const server = startServer(serverBin, ["--port", "0", "--data-dir", join(dir, "data"), "--web-root", webRoot]);
const url = await server.url;
const { browser, page } = await launchBrowser(["--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream",
  `--use-file-for-fake-audio-capture=${wav}`, "--autoplay-policy=no-user-gesture-required"]);
await run(async () => {
  await page.goto(url);
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  await page.fill("#command", "pay attention");
  await page.press("#command", "Enter");
  await page.waitForFunction(() => document.querySelector("#mode").textContent === "learning", null, { timeout: 10000 });
  const t0 = Date.now();
  await page.check("#hands-free");
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("heard: start demonstration"), null, { timeout: 20000 });
  check(true, `"start demonstration" heard from the microphone after ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  await page.waitForFunction(() => document.querySelector("#mode").textContent === "recording", null, { timeout: 5000 });
  check(true, "the mode changes to recording");
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("heard: stop demonstration"), null, { timeout: 20000 });
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("I have recorded demonstration 1."), null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelector("#counts").textContent.startsWith("1 demonstration"), null, { timeout: 10000 });
  check(true, "\"stop demonstration\" records the demonstration, and the dashboard shows it");
  const level = await page.evaluate(() => document.querySelector("#level").value);
  check(level > -60, `the level meter moves (${level.toFixed(1)} dB)`);
  await page.uncheck("#hands-free");
  await page.screenshot({ path: shot, fullPage: true });
}, { browser, page, shot, cleanup: async () => { server.proc.kill("SIGTERM"); rmSync(dir, { recursive: true, force: true }); } });
