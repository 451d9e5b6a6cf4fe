// Browser end-to-end test of dictation: Chromium's fake microphone plays a WAV (made with espeak-ng by
// make-speech-wav) that says "start demonstration" and later "stop demonstration"; the dashboard
// streams it (AudioWorklet, 16 kHz, binary WebSocket frames) in hands-free mode, and shows what was
// heard, the mode change and the recorded demonstration.
// Usage: node speech.mjs <lfd-server> <web/dist> <make-speech-wav> <screenshot.png>
import { spawn, execFileSync } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { join } from "node:path";

const require = createRequire(new URL("../../web/package.json", import.meta.url));
const { chromium } = require("playwright-core");
const [serverBin, webRoot, makeWav, shot] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-e2e-speech-"));
const wav = join(dir, "commands.wav");
execFileSync(makeWav, [wav, "--rate", "44100", "pause:1.5", "start demonstration", "pause:3", "stop demonstration", "pause:20"]);
const server = spawn(serverBin, ["--port", "0", "--data-dir", join(dir, "data"), "--web-root", webRoot], { stdio: ["ignore", "pipe", "inherit"] });
const url = await new Promise((resolve, reject) => {
  let out = "";
  server.stdout.on("data", (d) => { out += d; const m = out.match(/listening on (http:\S+)/); if (m) resolve(m[1]); });
  server.on("exit", (c) => reject(new Error(`lfd-server exited (${c})`)));
  setTimeout(() => reject(new Error("lfd-server did not start")), 30000);
});
let failed = 0;
const check = (ok, what) => { console.log(`${ok ? "ok" : "FAILED"}: ${what}`); if (!ok) failed++; };
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
         "--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream", `--use-file-for-fake-audio-capture=${wav}`,
         "--autoplay-policy=no-user-gesture-required"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  page.on("pageerror", (e) => check(false, `page error: ${e}`));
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
} catch (e) {
  check(false, `${e.stack ?? e}`);
  try { await browser.contexts()[0]?.pages()[0]?.screenshot({ path: shot, fullPage: true }); } catch {}
} finally {
  await browser.close();
  server.kill("SIGTERM");
  rmSync(dir, { recursive: true, force: true });
}
console.log(failed ? `${failed} failed` : "all passed");
process.exit(failed ? 1 : 0);
