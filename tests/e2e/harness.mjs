// What the browser tests share: lfd-server as a child process (its URL line parsed), Debian's Chromium
// through playwright-core with the flags of the env notes, a check() that counts failures, and the
// ending (a screenshot on failure, the browser closed, the server stopped, the exit code).
import { spawn } from "node:child_process";
import { createRequire } from "node:module";

const require = createRequire(new URL("../../web/package.json", import.meta.url));
export const requireWeb = require;  // web/'s npm packages (package-lock.json), for the tests
const { chromium } = require("playwright-core");

export function startServer(serverBin, args) {
  const proc = spawn(serverBin, args, { stdio: ["ignore", "pipe", "inherit"] });
  const url = new Promise((resolve, reject) => {
    let out = "";
    proc.stdout.on("data", (d) => { out += d; const m = out.match(/listening on (http:\S+)/); if (m) resolve(m[1]); });
    proc.on("exit", (c) => reject(new Error(`lfd-server exited (${c})`)));
    setTimeout(() => reject(new Error("lfd-server did not start")), 30000);
  });
  return { proc, url };
}

let failed = 0;
export const check = (ok, what) => { console.log(`${ok ? "ok" : "FAILED"}: ${what}`); if (!ok) failed++; };

export async function launchBrowser(extraArgs = []) {
  const browser = await chromium.launch({
    executablePath: "/usr/bin/chromium", headless: true,
    // WebGL (the dashboard's 3D view) without a GPU: Chromium's software renderer, SwiftShader.
    args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
      "--use-angle=swiftshader", "--enable-unsafe-swiftshader", ...extraArgs],
  });
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  page.on("pageerror", (e) => check(false, `page error: ${e}`));
  return { browser, page };
}

// Run the test body; whatever happens, end cleanly and exit with the verdict.
export async function run(body, { browser, page, shot, cleanup }) {
  try {
    await body();
  } catch (e) {
    check(false, `${e.stack ?? e}`);
    try { await page.screenshot({ path: shot, fullPage: true }); } catch {}
  } finally {
    await browser.close();
    await cleanup();
  }
  console.log(failed ? `${failed} failed` : "all passed");
  process.exit(failed ? 1 : 0);
}
