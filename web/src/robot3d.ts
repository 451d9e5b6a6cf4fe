// The PR2 in 3D (three.js): the robot from the URDF the server uses (GET /robot/urdf, urdf-loader), its
// joints from the stream's state (50 Hz), the table, the paper with its cell numbers, the blocks where
// the robot perceives them, the pencil tip, the target, the lines drawn, and the skill's hand paths
// (the demonstrations, their mean and the last reproduction). What the server reports in the robot's base
// frame (z up) is drawn in that frame, and the base frame stands at the base's pose (the state's
// base_pose: odometry, x, y, yaw) on the floor: teleoperation moves the robot over the floor grid, the
// table and paper stay where they are in the room, as in RViz with the odometry frame fixed.
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import URDFLoader, { type URDFRobot } from "urdf-loader";
import { api, get, token } from "./common";

type Pose = number[];  // [x, y, z, qw, qx, qy, qz]
export interface Geometry { paper: Pose; cols: number; rows: number; cell_m: number; table: { center_paper: number[]; size_m: number[] }; block_m: number; }
export interface View3dState { joint_names?: string[]; q?: number[]; base_pose?: number[]; objects?: Record<string, Pose>; geometry?: Geometry | null; pencil_cm?: number[] | null; target_cm?: number[] | null;
  true_objects?: Record<string, Pose> | null; }  // sim: where the blocks really are

// Any other block (the simulator's third, a new marker or an object named at run time) is red, as the sim draws it.
const BLOCK_COLOURS: Record<string, number> = { blue_block: 0x1e88e5, green_block: 0x43a047 };

function toMatrix(p: Pose): THREE.Matrix4 {
  return new THREE.Matrix4().compose(new THREE.Vector3(p[0], p[1], p[2]), new THREE.Quaternion(p[4], p[5], p[6], p[3]), new THREE.Vector3(1, 1, 1));
}

export class RobotView {
  readonly scene = new THREE.Scene();
  readonly camera: THREE.PerspectiveCamera;
  readonly renderer: THREE.WebGLRenderer;
  readonly controls: OrbitControls;
  robot: URDFRobot | null = null;
  frames = 0;  // states applied (the browser test reads it, and lastState)
  renders = 0;  // pictures drawn (an idle robot draws none: the browser test counts them)
  lastState: View3dState | null = null;
  private base = new THREE.Group();         // the robot's base frame, at its pose on the floor (odometry)
  private paper = new THREE.Group();        // in the paper's frame
  private blocks = new Map<string, THREE.Mesh>();
  private truth = new Map<string, THREE.LineSegments>();  // the simulator's true block poses, as wireframes
  showTruth = false;
  // A demonstration replayed (its recorded joints over its own time; live joints wait meanwhile).
  replaying: { id: string; frames: number; lastQ: number[] } | null = null;
  /// The last replay that ran to its end: frames drawn, distinct samples shown (in order), its wall time.
  lastReplay: { id: string; frames: number; shown: number; inOrder: boolean; seconds: number; lastQ: number[] } | null = null;
  private geometryKey = "";
  private tip: THREE.Mesh;
  private target: THREE.Mesh;
  private strokes = new THREE.Group();
  private paths = new THREE.Group();
  private plan = new THREE.Group();  // the hands' planned path: what "imitate" would follow (dashed)
  private pending = false;
  private shown = true;     // on screen (software WebGL costs a core: nothing is drawn off screen)
  private dirty = false;    // a change came while off screen
  private lastKey = "";     // what the last state changed (an idle robot is not drawn again)

  constructor(private readonly container: HTMLElement) {
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.02, 20);
    this.camera.up.set(0, 0, 1);
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    container.appendChild(this.renderer.domElement);
    this.renderer.domElement.setAttribute("role", "img");
    this.renderer.domElement.setAttribute("aria-label", "the PR2 in 3D: drag to orbit, right-drag to pan, wheel to zoom");
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener("change", () => this.render());
    this.scene.background = new THREE.Color(0xf4f6f8);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(2, -1, 3);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(4, 20, 0xb0b8c0, 0xd8dde2);
    grid.rotation.x = Math.PI / 2;  // the floor, z up
    this.scene.add(grid, this.base);
    this.paper.matrixAutoUpdate = false;
    this.base.add(this.paper, this.strokes, this.paths, this.plan);
    this.tip = new THREE.Mesh(new THREE.SphereGeometry(0.006), new THREE.MeshStandardMaterial({ color: 0x6a1b9a }));
    this.target = new THREE.Mesh(new THREE.RingGeometry(0.006, 0.01, 24), new THREE.MeshBasicMaterial({ color: 0xd32f2f, side: THREE.DoubleSide }));
    this.target.visible = this.tip.visible = false;
    this.paper.add(this.tip, this.target);
    this.strokes.matrixAutoUpdate = false;
    this.topView(false);
    this.sideView();
    new ResizeObserver(() => this.resize()).observe(container);
    new IntersectionObserver((e) => {
      this.shown = e.some((x) => x.isIntersecting);
      if (this.shown && this.dirty) this.render();
    }).observe(container);
    this.resize();
  }

  /// The meshes the URDF references as package://: how many were asked for, loaded, and those that failed
  /// (the server had no such package or file: the link is drawn without it).
  meshes = { asked: 0, loaded: 0, failed: [] as string[] };
  /// Called when a mesh could not be had (the page says so once).
  onMeshFailed: ((path: string) => void) | null = null;

  /// The robot from the server's URDF: its primitives, and the meshes (STL, Collada) and textures it
  /// references as package://PACKAGE/PATH, from GET /robot/meshes/PACKAGE/PATH (the server finds the
  /// package as ROS does). A mesh is in its link's frame as the URDF says (a Collada file's Z_UP is not
  /// turned into three.js's Y up: the robot's frames are z up already). Other URLs are not fetched.
  async load(): Promise<void> {
    const r = await get("/robot/urdf");
    if (r.status !== 200) throw new Error(`GET /robot/urdf: ${r.status}`);
    const prefix = api("/robot/meshes/");
    const manager = new THREE.LoadingManager();
    // (the loaders fetch meshes and textures without headers: the token goes in the query, as the server accepts)
    manager.setURLModifier((u) => (u.startsWith(prefix) && !/[?&]token=/.test(u) ? `${u}${u.includes("?") ? "&" : "?"}token=${encodeURIComponent(token)}` : u));
    const loader = new URDFLoader(manager);
    loader.packages = (pkg) => api(`/robot/meshes/${encodeURIComponent(pkg)}`);
    this.meshes = { asked: 0, loaded: 0, failed: [] };
    loader.loadMeshCb = (url, mgr, material, done) => {
      if (!url.startsWith(prefix)) { done(new THREE.Object3D()); return; }
      ++this.meshes.asked;
      loader.defaultMeshLoader(url, mgr, material, (mesh, err) => {
        if (mesh && !err) {
          if (/\.dae$/i.test(url)) mesh.rotation.set(0, 0, 0);
          ++this.meshes.loaded;
          done(mesh);
        } else {
          const path = url.slice(prefix.length);
          this.meshes.failed.push(path);
          this.onMeshFailed?.(path);
          done(new THREE.Object3D());
        }
        this.render();
      });
    };
    const robot = loader.parse(await r.text());
    robot.traverse((o) => {  // the primitives (meshes come later, with their own materials)
      const m = o as THREE.Mesh;
      if (m.isMesh) m.material = new THREE.MeshStandardMaterial({ color: 0x9aa4ae, roughness: 0.7 });
    });
    if (this.robot) this.base.remove(this.robot);
    this.robot = robot;
    this.base.add(robot);
    this.render();
  }

  /// Joint names the URDF moves (revolute, continuous, prismatic).
  jointNames(): string[] {
    return this.robot ? Object.values(this.robot.joints).filter((j) => j.jointType !== "fixed").map((j) => j.name) : [];
  }
  jointValue(name: string): number | undefined {
    const j = this.robot?.joints[name];
    return j ? Number(j.jointValue[0]) : undefined;
  }

  /// Replay a recorded demonstration's joints (samples of t, q in joint_names' order) at their own pace;
  /// resolves when it has ended (or another replay took over).
  replay(id: string, jointNames: string[], samples: { t: number; q: number[] }[], onTime?: (t: number) => void): Promise<void> {
    if (!this.robot || !samples.length) return Promise.resolve();
    const run = { id, frames: 0, shown: 0, inOrder: true, seconds: 0, lastQ: samples[0].q };
    let last = -1;
    this.replaying = run;
    const t0 = performance.now();
    return new Promise((done) => {
      const step = () => {
        if (this.replaying !== run) return done();
        const t = (performance.now() - t0) / 1000 + samples[0].t;
        let k = 0;
        while (k + 1 < samples.length && samples[k + 1].t <= t) ++k;
        if (k !== last) { ++run.shown; run.inOrder &&= k > last; last = k; }
        run.lastQ = samples[k].q;
        jointNames.forEach((n, i) => { if (this.robot!.joints[n] && Number.isFinite(samples[k].q[i])) this.robot!.setJointValue(n, samples[k].q[i]); });
        ++run.frames;
        onTime?.(samples[k].t - samples[0].t);
        this.renderer.render(this.scene, this.camera);
        if (k + 1 < samples.length) { requestAnimationFrame(step); return; }
        run.seconds = (performance.now() - t0) / 1000;
        this.lastReplay = run;
        this.replaying = null;
        this.lastKey = "";  // the live state again
        if (this.lastState) this.update(this.lastState);
        done();
      };
      requestAnimationFrame(step);
    });
  }

  /// The simulator's true block poses beside the perceived ones (wireframes), on or off.
  setShowTruth(on: boolean): void {
    this.showTruth = on;
    if (this.lastState) { this.lastKey = ""; this.update(this.lastState); }
  }
  /// Where the true pose's wireframe is drawn (base frame, m), or null when hidden.
  truePosition(name: string): number[] | null {
    const t = this.truth.get(name);
    if (!t || !t.visible) return null;
    const p = new THREE.Vector3().setFromMatrixPosition(t.matrix);
    return [p.x, p.y, p.z];
  }

  /// Where a link of the robot (or "paper": the paper's corner) is in the room (the odometry frame, m), or null.
  worldPosition(name: string): number[] | null {
    const o = name === "paper" ? this.paper : this.robot?.links[name];
    if (!o) return null;
    this.scene.updateMatrixWorld();
    const p = new THREE.Vector3().setFromMatrixPosition(o.matrixWorld);
    return [p.x, p.y, p.z];
  }
  /// Where that point is on the picture (pixels of the drawing buffer from its top left), or null.
  screenPoint(name: string): number[] | null {
    const w = this.worldPosition(name);
    if (!w) return null;
    const p = new THREE.Vector3(w[0], w[1], w[2]).project(this.camera), c = this.renderer.domElement;
    return [(p.x + 1) / 2 * c.width, (1 - p.y) / 2 * c.height];
  }

  /// Where a block is drawn (base frame, m), or null.
  blockPosition(name: string): number[] | null {
    const b = this.blocks.get(name);
    if (!b || !b.visible) return null;
    const p = new THREE.Vector3().setFromMatrixPosition(b.matrix);
    return [p.x, p.y, p.z];
  }

  update(s: View3dState): void {
    ++this.frames;
    this.lastState = s;
    // Rounded to what a screen can show (0.5 mrad, 0.5 mm): an idle arm's servo jitter is not drawn again.
    const key = JSON.stringify([s.q, s.base_pose, s.objects, s.pencil_cm, s.target_cm, s.geometry, !!this.robot, this.showTruth && s.true_objects],
      (_k, v) => (typeof v === "number" ? Math.round(v * 2000) : v));
    if (this.robot && s.joint_names && s.q && !this.replaying)
      s.joint_names.forEach((n, i) => { if (this.robot!.joints[n] && Number.isFinite(s.q![i])) this.robot!.setJointValue(n, s.q![i]); });
    if (s.geometry) this.setGeometry(s.geometry);
    const b = s.base_pose;
    if (b && b.length === 3 && b.every(Number.isFinite)) {
      this.base.position.set(b[0], b[1], 0);
      this.base.rotation.set(0, 0, b[2]);
    }
    for (const [name, pose] of Object.entries(s.objects ?? {})) {
      let b = this.blocks.get(name);
      if (!b) {
        const size = s.geometry?.block_m ?? 0.04;
        b = new THREE.Mesh(new THREE.BoxGeometry(size, size, size), new THREE.MeshStandardMaterial({ color: BLOCK_COLOURS[name] ?? 0xe53935 }));
        b.matrixAutoUpdate = false;
        b.name = name;
        this.blocks.set(name, b);
        this.base.add(b);
      }
      b.matrix.copy(toMatrix(pose));
      b.visible = true;
    }
    for (const [name, b] of this.blocks) if (!s.objects?.[name]) b.visible = false;  // not seen now
    for (const [name, pose] of Object.entries(s.true_objects ?? {})) {
      let t = this.truth.get(name);
      if (!t) {
        const size = (s.geometry?.block_m ?? 0.04) * 1.02;
        t = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(size, size, size)), new THREE.LineBasicMaterial({ color: 0x212121 }));
        t.matrixAutoUpdate = false;
        this.truth.set(name, t);
        this.base.add(t);
      }
      t.matrix.copy(toMatrix(pose));
    }
    for (const [name, t] of this.truth) t.visible = this.showTruth && !!s.true_objects?.[name];
    const cm = (p: number[]) => new THREE.Vector3(p[0] / 100, p[1] / 100, 0.0015);
    this.tip.visible = !!s.pencil_cm;
    if (s.pencil_cm) this.tip.position.copy(cm(s.pencil_cm));
    this.target.visible = !!s.target_cm;
    if (s.target_cm) this.target.position.copy(cm(s.target_cm));
    if (key === this.lastKey) return;  // nothing moved that a picture would show
    this.lastKey = key;
    this.render();
  }

  /// The lines drawn (paper coordinates, cm).
  setStrokes(strokes: number[][][]): void {
    this.strokes.clear();
    const material = new THREE.LineBasicMaterial({ color: 0xd32f2f });
    for (const s of strokes) {
      if (!s.length) continue;
      const pts = s.map((p) => new THREE.Vector3(p[0] / 100, p[1] / 100, 0.001));
      if (pts.length === 1) {
        const dot = new THREE.Mesh(new THREE.CircleGeometry(0.002, 12), new THREE.MeshBasicMaterial({ color: 0xd32f2f }));
        dot.position.copy(pts[0]);
        this.strokes.add(dot);
      } else {
        this.strokes.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), material));
      }
    }
    this.render();
  }

  /// The right hand's paths in the base frame (m): demonstrations thin, their mean and the reproduction thick.
  setPaths(demos: number[][][], mean: number[][] | null, reproduction: number[][] | null): void {
    this.paths.clear();
    const line = (pts: number[][], color: number, opacity = 1) => {
      const m = new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity });
      this.paths.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts.map((p) => new THREE.Vector3(p[0], p[1], p[2]))), m));
    };
    for (const d of demos) if (d.length > 1) line(d, 0x607d8b, 0.45);
    if (mean && mean.length > 1) line(mean, 0x1565c0);
    if (reproduction && reproduction.length > 1) line(reproduction, 0xef6c00);
    this.render();
  }

  /// The hands' planned paths in the base frame (m), dashed purple: what "imitate" would follow now, or
  /// the running reproduction's (GET /reproductions/plan). null: none.
  setPlan(hands: (number[][] | null)[]): void {
    this.plan.clear();
    for (const pts of hands) {
      if (!pts || pts.length < 2) continue;
      const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts.map((p) => new THREE.Vector3(p[0], p[1], p[2]))),
        new THREE.LineDashedMaterial({ color: 0x8e24aa, dashSize: 0.015, gapSize: 0.01 }));
      line.computeLineDistances();
      this.plan.add(line);
    }
    this.render();
  }
  get planLines(): number { return this.plan.children.length; }

  /// The presets look at the robot's workspace from where the base stands now.
  topView(render = true): void { this.look([0.6, -0.1, 0.55], [0.62, -0.1, 2.2], render); }
  sideView(): void { this.look([0.45, -0.1, 0.6], [1.9, -1.5, 1.4]); }
  private look(target: number[], from: number[], render = true): void {
    this.base.updateMatrixWorld();
    this.controls.target.copy(this.base.localToWorld(new THREE.Vector3(target[0], target[1], target[2])));
    this.camera.position.copy(this.base.localToWorld(new THREE.Vector3(from[0], from[1], from[2])));
    this.controls.update();
    if (render) this.render();
  }

  private setGeometry(g: Geometry): void {
    const key = JSON.stringify(g);
    if (key === this.geometryKey) return;
    this.geometryKey = key;
    this.paper.matrix.copy(toMatrix(g.paper));
    this.strokes.matrix.copy(this.paper.matrix);
    for (const o of [...this.paper.children]) if (o !== this.tip && o !== this.target) this.paper.remove(o);
    const [tx, ty, tz] = g.table.size_m, c = g.table.center_paper;
    const table = new THREE.Mesh(new THREE.BoxGeometry(tx, ty, tz), new THREE.MeshStandardMaterial({ color: 0xa1887f }));
    table.position.set(c[0], c[1], c[2]);
    const w = g.rows * g.cell_m, h = g.cols * g.cell_m;  // paper x down the rows, y along the columns
    const sheet = new THREE.Mesh(new THREE.PlaneGeometry(w, h), new THREE.MeshStandardMaterial({ map: this.paperTexture(g), side: THREE.DoubleSide }));
    sheet.position.set(w / 2, h / 2, 0.0005);
    this.paper.add(table, sheet);
  }

  // Graph paper with its column and row numbers, as the robot names cells (column,row).
  private paperTexture(g: Geometry): THREE.CanvasTexture {
    const px = 64, c = document.createElement("canvas");
    c.width = g.rows * px;   // the texture's u runs along the paper's x (down the rows)
    c.height = g.cols * px;  // v along y (the columns)
    const x = c.getContext("2d")!;
    x.fillStyle = "#fffef8";
    x.fillRect(0, 0, c.width, c.height);
    x.strokeStyle = "#90a4ae";
    x.lineWidth = 2;
    for (let r = 0; r <= g.rows; ++r) { x.beginPath(); x.moveTo(r * px, 0); x.lineTo(r * px, c.height); x.stroke(); }
    for (let k = 0; k <= g.cols; ++k) { x.beginPath(); x.moveTo(0, k * px); x.lineTo(c.width, k * px); x.stroke(); }
    x.fillStyle = "#78909c";
    x.font = "16px system-ui, sans-serif";
    x.textAlign = "center";
    x.textBaseline = "middle";
    for (let r = 1; r <= g.rows; ++r)
      for (let k = 1; k <= g.cols; ++k) x.fillText(`${k},${r}`, (r - 0.5) * px, c.height - (k - 0.5) * px);
    const t = new THREE.CanvasTexture(c);
    t.colorSpace = THREE.SRGBColorSpace;
    return t;
  }

  private resize(): void {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = "100%";
    this.renderer.domElement.style.height = "100%";
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  /// Whether the picture shows everything applied so far (nothing waits for the screen or the next frame).
  get upToDate(): boolean { return !this.dirty && !this.pending; }

  private render(): void {  // at most once per animation frame, and only on screen
    if (!this.shown) { this.dirty = true; return; }
    this.dirty = false;
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      ++this.renders;
      this.renderer.render(this.scene, this.camera);
    });
  }
}
