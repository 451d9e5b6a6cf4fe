// What the browser tests share: lfd-server as a child process (its URL line parsed), Debian's Chromium
// through playwright-core with the flags of the env notes, a check() that counts failures, and the
// ending (a screenshot on failure, the browser closed, the server stopped, the exit code).
import { spawn } from "node:child_process";
import { existsSync, mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { createRequire } from "node:module";

const require = createRequire(new URL("../../web/package.json", import.meta.url));
export const requireWeb = require;  // web/'s npm packages (package-lock.json), for the tests
const { chromium } = require("playwright-core");

// Servers started here end with this process whatever ends it: an error thrown in an event handler (an
// uncaught exception or rejection ends node) once left a --sim-speed 0 server running a core for an hour.
const children = new Set();
process.on("exit", () => { for (const c of children) c.kill("SIGKILL"); });
for (const why of ["uncaughtException", "unhandledRejection"])
  process.on(why, (e) => { console.log(`FAILED: ${why}: ${e?.stack ?? e}`); process.exit(1); });
for (const sig of ["SIGINT", "SIGTERM"]) process.on(sig, () => process.exit(1));

// setpriv (util-linux) asks the kernel to kill the server when this process dies, also by SIGKILL (a
// ctest timeout), where no handler runs.
const deathSignal = existsSync("/usr/bin/setpriv") ? ["/usr/bin/setpriv", ["--pdeathsig", "KILL"]] : null;

export function startServer(serverBin, args) {
  const proc = deathSignal ? spawn(deathSignal[0], [...deathSignal[1], serverBin, ...args], { stdio: ["ignore", "pipe", "inherit"] })
                           : spawn(serverBin, args, { stdio: ["ignore", "pipe", "inherit"] });
  children.add(proc);
  proc.on("exit", () => children.delete(proc));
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
export const failures = () => failed;  // how many checks failed so far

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

// The REST API's description (GET /api/v1/openapi.json) as checks: operation(method, path) finds the
// route (the exact path, or a prefix route's /{rest}); answer(...) and request(...) say what does not
// match (null: it does). A 2xx must be a status the route describes, in a media type it describes, and
// match its schema; any other status must be a described refusal matching Error. OpenAPI 3.0 schemas
// are JSON Schema draft 4 with "nullable", which ajv knows; every $ref points into the components.
export function describedBy(doc) {
  const Ajv = require("ajv-draft-04");
  const ajv = new Ajv({ strict: false, allErrors: true });
  ajv.addSchema({ id: "api", components: doc.components });
  const compiled = new Map();
  const validate = (schema, value) => {
    const key = JSON.stringify(schema);
    if (!compiled.has(key)) compiled.set(key, ajv.compile(JSON.parse(key.replaceAll('"#/components/', '"api#/components/'))));
    const v = compiled.get(key);
    return v(value) ? null : ajv.errorsText(v.errors);
  };
  const operation = (method, path) => {
    const m = method.toLowerCase();
    if (doc.paths[path]?.[m]) return { key: `${method} ${path}`, op: doc.paths[path][m] };
    const prefix = Object.keys(doc.paths).filter((p) => p.endsWith("{rest}") && path.startsWith(p.slice(0, -6)) && doc.paths[p][m])
      .sort((a, b) => b.length - a.length)[0];
    return prefix ? { key: `${method} ${prefix}`, op: doc.paths[prefix][m] } : null;
  };
  const answer = (method, path, status, type, json) => {
    const o = operation(method, path);
    if (!o) return `${method} ${path}: no operation in the description`;
    const ok = status >= 200 && status < 300;
    const described = ok ? o.op.responses[String(status)] : (o.op.responses[String(status)] ?? o.op.responses.default);
    if (!described) return `${o.key} answered ${status}, which is not described (${Object.keys(o.op.responses)})`;
    const content = described.content?.[type];
    if (!content) return `${o.key} answered ${status} as ${type}, described as ${Object.keys(described.content ?? {})}`;
    if (type !== "application/json") return null;
    const schema = ok ? content.schema : { $ref: "#/components/schemas/Error" };
    if (!schema) return `${o.key}: its ${status} answer has no schema`;
    const why = validate(schema, json);
    return why ? `${o.key} ${status}: the answer does not match its schema: ${why}` : null;
  };
  const request = (method, path, media, json) => {
    const o = operation(method, path);
    const described = o?.op.requestBody?.content?.[media];
    if (!described) return `${method} ${path}: a ${media} body is not described`;
    return described.schema && json !== undefined ? validate(described.schema, json) : null;
  };
  return { operation, answer, request };
}

// A ROS package for the URDF's package:// meshes (GET /api/v1/robot/meshes/...), made under `root`:
// <root>/ws/src/lfd_test_meshes with package.xml, meshes/palm.stl (a binary STL box of `size` metres,
// centred), meshes/palm.dae (a Collada box, Z_UP, coloured) and meshes/grey.png (a texture). Returns
// the workspace to put on ROS_PACKAGE_PATH.
export function meshPackage(root, size = [0.16, 0.06, 0.04]) {
  const dir = join(root, "ws", "src", "lfd_test_meshes");
  mkdirSync(join(dir, "meshes"), { recursive: true });
  writeFileSync(join(dir, "package.xml"), '<?xml version="1.0"?>\n<package format="2">\n  <name>lfd_test_meshes</name>\n  <version>1.0.0</version>\n</package>\n');
  const [a, b, c] = size.map((s) => s / 2);
  const corners = [[-a, -b, -c], [a, -b, -c], [a, b, -c], [-a, b, -c], [-a, -b, c], [a, -b, c], [a, b, c], [-a, b, c]];
  const faces = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]];
  const stl = Buffer.alloc(84 + 50 * faces.length);
  stl.write("binary STL of a box (lfd tests)", 0);
  stl.writeUInt32LE(faces.length, 80);
  faces.forEach((f, k) => f.forEach((v, i) => corners[v].forEach((x, j) => stl.writeFloatLE(x, 84 + 50 * k + 12 + 12 * i + 4 * j))));
  writeFileSync(join(dir, "meshes", "palm.stl"), stl);
  const positions = corners.flat().join(" "), triangles = faces.flat().join(" ");
  writeFileSync(join(dir, "meshes", "palm.dae"), `<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_effects><effect id="orange-fx"><profile_COMMON><technique sid="common"><phong>
    <diffuse><color>1 0.45 0 1</color></diffuse></phong></technique></profile_COMMON></effect></library_effects>
  <library_materials><material id="orange" name="orange"><instance_effect url="#orange-fx"/></material></library_materials>
  <library_geometries><geometry id="box" name="box"><mesh>
    <source id="box-pos"><float_array id="box-pos-array" count="24">${positions}</float_array>
      <technique_common><accessor source="#box-pos-array" count="8" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>
    <triangles material="orange" count="12"><input semantic="VERTEX" source="#box-vtx" offset="0"/><p>${triangles}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene"><node id="box-node" name="box">
    <instance_geometry url="#box"><bind_material><technique_common><instance_material symbol="orange" target="#orange"/></technique_common></bind_material></instance_geometry>
  </node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
`);
  // A 1x1 grey PNG.
  writeFileSync(join(dir, "meshes", "grey.png"), Buffer.from("iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAAAAAA6fptVAAAACklEQVR4nGNoAAAAggCBd81ytgAAAABJRU5ErkJggg==", "base64"));
  return join(root, "ws");
}
