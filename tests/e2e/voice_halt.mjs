// Browser end-to-end test of the voice halt: a skill taught over REST, the dashboard listening hands-free
// while the robot reproduces it, and Chromium's fake microphone plays quiet and a real person's
// word that is no command, over and over ("bed", Speech Commands v0.02, tests/data/speech-commands-dev): the robot
// halts on the voice, before its words are recognised, and the transcript and the mode say so.
// Usage: node voice_halt.mjs <lfd-server> <web/dist> <make-speech-wav> <clip.wav> <screenshot.png>
import { execFileSync } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, launchBrowser, run, startServer } from "./harness.mjs";

const [serverBin, webRoot, makeWav, clip, shot] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-e2e-voice-halt-"));
const wav = join(dir, "word.wav");
// 2.5 s of quiet, the word, 0.5 s of quiet: Chromium loops the file, so the word comes every 4 s, at
// least once during the reproduction (6 s) whenever it starts.
execFileSync(makeWav, [wav, "--rate", "44100", "pause:2.5", `file:${clip}`, "pause:0.5"]);
const server = startServer(serverBin, ["--port", "0", "--data-dir", join(dir, "data"), "--web-root", webRoot]);
const url = await server.url;
const token = new URL(url).searchParams.get("token");
const call = async (method, path, body) => {
  const r = await fetch(new URL(`/api/v1${path}`, url), { method, headers: { authorization: `Bearer ${token}`, "content-type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await r.text();
  if (r.status !== 200) throw new Error(`${method} ${path}: ${r.status} ${text}`);
  return JSON.parse(text);
};
// One demonstration by the simulated teacher is a skill to reproduce.
await call("POST", "/commands", { text: "pay attention" });
await call("POST", "/sim/teacher/demonstrate", {});
await call("POST", "/commands", { text: "that's all" });
const { browser, page } = await launchBrowser(["--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream",
  `--use-file-for-fake-audio-capture=${wav}`, "--autoplay-policy=no-user-gesture-required"]);
await run(async () => {
  await page.goto(url);
  await page.waitForSelector("#connection.on", { timeout: 20000 });
  await page.check("#mute");  // the replies are not played (no echo in this test either way)
  await page.check("#hands-free");
  // "listening" once the server's recogniser has its model ({"type": "audio_ready"}).
  await page.waitForFunction(() => document.querySelector("#voice-status").textContent.startsWith("starting"), null, { timeout: 5000 });
  await page.waitForFunction(() => document.querySelector("#voice-status").textContent === "listening", null, { timeout: 30000 });
  check(true, "the dictation's status says when the recogniser is ready");
  const imitated = await call("POST", "/commands", { text: "imitate" });
  check(imitated.mode === "reproducing", `the robot reproduces the skill (${imitated.mode})`);
  // (The page may never show "reproducing": a word under way halts the robot within its first frames.)
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("heard your voice while the robot moved: stopped"), null, { timeout: 20000 });
  check(true, "the transcript says the voice stopped the robot");
  await page.waitForFunction(() => document.querySelector("#mode").textContent === "correcting", null, { timeout: 5000 });
  const state = await call("GET", "/state");
  check(state.mode === "correcting", `the robot is stopped for a correction (${state.mode})`);
  await page.uncheck("#hands-free");
  await page.screenshot({ path: shot, fullPage: true });
}, { browser, page, shot, cleanup: async () => { server.proc.kill("SIGTERM"); rmSync(dir, { recursive: true, force: true }); } });
