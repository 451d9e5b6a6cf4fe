// The URDF's meshes in the 3D view, as a real robot_description has them: lfd-server runs the simulated
// PR2 with a URDF (--urdf) whose palms are drawn by meshes of a ROS package found on ROS_PACKAGE_PATH
// (package://lfd_test_meshes/meshes/palm.stl and palm.dae, a texture palm.png) and one mesh of a package
// the server does not have. The page must fetch the meshes and the texture through
// GET /api/v1/robot/meshes/... (with its token), draw each in its link's frame at its size (the Collada
// file's Z_UP kept: the robot's frames are z up), draw the robot without the missing one and say so
// once, with nothing thrown.
// Usage: node meshes.mjs <lfd-server> <web/dist> <screenshot.png>
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { check, launchBrowser, meshPackage, run, startServer } from "./harness.mjs";

const [serverBin, webRoot, shot] = process.argv.slice(2);
const dir = mkdtempSync(join(tmpdir(), "lfd-meshes-"));
const size = [0.16, 0.06, 0.04];
process.env.ROS_PACKAGE_PATH = meshPackage(dir, size);
// The project's URDF with the palms' visuals replaced by the package's meshes, and a texture on the
// right one; the head's drawn by a mesh nobody has.
const urdf = readFileSync(new URL("../../core/urdf/pr2.urdf", import.meta.url), "utf8");
const visual = (link, geometry, material = "") => {
  const at = urdf.indexOf(`<link name="${link}">`);
  const from = urdf.indexOf("<visual>", at), to = urdf.indexOf("</visual>", from) + "</visual>".length;
  if (at < 0 || from < 0 || to > urdf.indexOf("</link>", at)) throw new Error(`no visual in ${link}`);
  return [from, to, `<visual>\n      <origin xyz="0.07 0 0" rpy="0 0 0"/>\n      <geometry>${geometry}</geometry>${material}\n    </visual>`];
};
const edits = [
  visual("r_gripper_palm_link", '<mesh filename="package://lfd_test_meshes/meshes/palm.stl"/>',
    '<material name="textured"><texture filename="package://lfd_test_meshes/meshes/grey.png"/></material>'),
  visual("l_gripper_palm_link", '<mesh filename="package://lfd_test_meshes/meshes/palm.dae"/>'),
  visual("head_tilt_link", '<mesh filename="package://lfd_missing_meshes/meshes/head.dae"/>'),
].sort((a, b) => b[0] - a[0]);
let edited = urdf;
for (const [from, to, text] of edits) edited = edited.slice(0, from) + text + edited.slice(to);
writeFileSync(join(dir, "pr2-meshes.urdf"), edited);

const server = startServer(serverBin, ["--port", "0", "--sim-speed", "0", "--data-dir", join(dir, "data"), "--web-root", webRoot, "--urdf", join(dir, "pr2-meshes.urdf")]);
const url = await server.url;
const { browser, page } = await launchBrowser();
const answers = [];  // the mesh route's answers the page got
page.on("response", (r) => { const u = new URL(r.url()); if (u.pathname.startsWith("/api/v1/robot/meshes/")) answers.push([u.pathname.slice(21), r.status(), r.headers()["content-type"]]); });

await run(async () => {
  await page.goto(url);
  await page.waitForFunction(() => window.lfd3d?.robot && window.lfd3d.meshes.asked === 3 && window.lfd3d.meshes.loaded + window.lfd3d.meshes.failed.length === 3,
    null, { timeout: 30000 });
  const meshes = await page.evaluate(() => window.lfd3d.meshes);
  check(meshes.loaded === 2 && meshes.failed.length === 1 && meshes.failed[0].startsWith("lfd_missing_meshes/meshes/head.dae"),
    `the URDF's three package:// meshes were asked for: 2 drawn, 1 missing (${meshes.failed.join(", ")})`);
  const got = Object.fromEntries(answers.map(([p, s, t]) => [p, `${s} ${t}`]));
  check(got["lfd_test_meshes/meshes/palm.stl"] === "200 model/stl" && got["lfd_test_meshes/meshes/palm.dae"] === "200 model/vnd.collada+xml" &&
    got["lfd_test_meshes/meshes/grey.png"] === "200 image/png" && got["lfd_missing_meshes/meshes/head.dae"]?.startsWith("404"),
    `GET /robot/meshes/... answered the page with its token: ${JSON.stringify(got)}`);
  // Each mesh in its link's frame at its size: the box's extent in its link's axes, its centre at the
  // visual's origin (0.07 m along x), whatever the arm's posture.
  const placed = await page.evaluate(() => {
    const v = window.lfd3d, out = {};
    for (const link of ["r_gripper_palm_link", "l_gripper_palm_link"]) {
      const l = v.robot.links[link];
      l.updateMatrixWorld(true);
      const inv = l.matrixWorld.clone().invert();
      const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
      let triangles = 0;
      l.traverse((o) => {
        if (!o.isMesh || o.parent?.isURDFLink && o.parent !== l) return;
        let p = o;
        while (p && p !== l && !p.isURDFLink) p = p.parent;
        if (p !== l) return;  // a mesh of a child link
        const pos = o.geometry.attributes.position, m = inv.clone().multiply(o.matrixWorld), e = m.elements;
        triangles += pos.count / 3;
        for (let i = 0; i < pos.count; ++i) {
          const x = pos.getX(i), y = pos.getY(i), z = pos.getZ(i);
          const q = [e[0] * x + e[4] * y + e[8] * z + e[12], e[1] * x + e[5] * y + e[9] * z + e[13], e[2] * x + e[6] * y + e[10] * z + e[14]];
          q.forEach((c, k) => { lo[k] = Math.min(lo[k], c); hi[k] = Math.max(hi[k], c); });
        }
      });
      out[link] = { triangles, extent: hi.map((h, k) => h - lo[k]), centre: hi.map((h, k) => (h + lo[k]) / 2) };
    }
    return out;
  });
  for (const [link, kind] of [["r_gripper_palm_link", "STL"], ["l_gripper_palm_link", "Collada (Z_UP)"]]) {
    const p = placed[link];
    const off = Math.max(...p.extent.map((e, k) => Math.abs(e - size[k])), Math.abs(p.centre[0] - 0.07), Math.abs(p.centre[1]), Math.abs(p.centre[2]));
    check(p.triangles >= 12 && off < 1e-6,
      `${link}'s ${kind} mesh is drawn in its frame: ${p.triangles} triangles, ${p.extent.map((e) => (100 * e).toFixed(1)).join(" x ")} cm ` +
      `centred at (${p.centre.map((c) => (100 * c).toFixed(1)).join(", ")}) cm (off by ${off.toExponential(1)} m)`);
  }
  await page.waitForFunction(() => document.querySelector("#transcript").textContent.includes("without some of its meshes"), null, { timeout: 10000 });
  const said = (await page.textContent("#transcript")).match(/[^\n]*without some of its meshes[^\n]*/)?.[0] ?? "";
  check(said.includes("lfd_missing_meshes/meshes/head.dae") && (await page.textContent("#transcript")).split("without some of its meshes").length === 2,
    `the page says once that a mesh is missing: "${said.trim().slice(0, 160)}"`);
  await page.locator("#view3d").screenshot({ path: shot });
  check(true, `screenshot ${shot}`);
}, { browser, page, shot, cleanup: async () => { server.proc.kill("SIGTERM"); rmSync(dir, { recursive: true, force: true }); } });
