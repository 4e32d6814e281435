// The 3D view: robot, terrain, contacts and forces, CoM and its reference, planned footsteps.
import {
  AmbientLight,
  BoxGeometry,
  BufferGeometry,
  Color,
  ConeGeometry,
  CylinderGeometry,
  DirectionalLight,
  DoubleSide,
  EdgesGeometry,
  Float32BufferAttribute,
  GridHelper,
  Group,
  HemisphereLight,
  InstancedMesh,
  Line,
  LineBasicMaterial,
  LineDashedMaterial,
  LineLoop,
  LineSegments,
  Matrix4,
  Mesh,
  MeshBasicMaterial,
  MeshLambertMaterial,
  Object3D,
  PerspectiveCamera,
  PlaneGeometry,
  Scene,
  SphereGeometry,
  Vector3,
  WebGLRenderer,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { STLLoader } from "three/examples/jsm/loaders/STLLoader.js";
import { buildRobot, parseUrdf } from "./urdf.js";
import { sampleAt } from "./recording.js";

/** The flat colour of every robot link (sRGB, 0-255): the browser test looks for it. */
export const ROBOT_COLOR = [255, 128, 0];
export const COLORS = {
  comMeasured: 0x1f5fbf,
  comReference: 0xd62728,
  contact: 0xffe14d,
  force: 0x1b9e3a,
  stepLeft: 0x00a6c8,
  stepRight: 0x8a4fd0,
  terrain: 0x8f99a3,
  background: 0xe9edf2,
};
const FORCE_SCALE = 0.001; // m per N
const MAX_CONTACTS = 256;

Object3D.DEFAULT_UP.set(0, 0, 1);

const Z = new Vector3(0, 0, 1);

/** A solid arrow along +z from its origin (shaft and head), drawn over everything. */
function forceArrow() {
  const material = new MeshBasicMaterial({ color: COLORS.force, depthTest: false, transparent: true, opacity: 0.9 });
  const shaft = new Mesh(new CylinderGeometry(0.007, 0.007, 1, 10).translate(0, 0.5, 0).rotateX(Math.PI / 2), material);
  const head = new Mesh(new ConeGeometry(0.022, 1, 14).translate(0, 0.5, 0).rotateX(Math.PI / 2), material);
  shaft.renderOrder = head.renderOrder = 12;
  const arrow = new Group();
  arrow.add(shaft, head);
  arrow.visible = false;
  arrow.setLength = (length) => {
    const h = Math.min(0.06, 0.35 * length);
    shaft.scale.set(1, 1, length - h);
    head.scale.set(1, 1, h);
    head.position.z = length - h;
  };
  return arrow;
}

export class SceneView {
  constructor(container, rec, warn) {
    this.rec = rec;
    this.container = container;
    this.follow = true;
    const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.setClearColor(COLORS.background);
    container.appendChild(renderer.domElement);
    this.renderer = renderer;

    const scene = new Scene();
    this.scene = scene;
    scene.add(new HemisphereLight(0xffffff, 0x667080, 1.6));
    scene.add(new AmbientLight(0xffffff, 0.4));
    const sun = new DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, -2, 6);
    scene.add(sun);

    const grid = new GridHelper(20, 40, 0x7d8793, 0xb9c1ca);
    grid.rotation.x = Math.PI / 2; // into the xy plane
    grid.position.z = rec.groundHeight + 0.0015;
    scene.add(grid);

    this.addTerrain(rec.terrain, warn);
    this.addRobot(rec, warn);
    this.addMarkers(rec);

    const camera = new PerspectiveCamera(45, 1, 0.02, 200);
    camera.up.set(0, 0, 1);
    this.camera = camera;
    const rs = rec.robotState;
    const base0 = new Vector3(rs.basePosition[0], rs.basePosition[1], 0);
    const height = Math.max(0.5, rs.basePosition[2]);
    this.anchor = base0.clone();
    const controls = new OrbitControls(camera, renderer.domElement);
    controls.target.set(base0.x, base0.y, height * 0.75);
    camera.position.set(base0.x + 3.1 * height, base0.y - 3.7 * height, height * 1.7);
    controls.enableDamping = false;
    controls.addEventListener("change", () => this.render());
    controls.update();
    this.controls = controls;

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  addTerrain(boxes, warn) {
    const material = new MeshLambertMaterial({ color: COLORS.terrain });
    const edgeMaterial = new LineBasicMaterial({ color: 0x5d6670 });
    let skipped = 0;
    for (const b of boxes) {
      const ok = (a, n) => Array.isArray(a) && a.length === n && a.every(Number.isFinite);
      if (!ok(b?.center, 3) || !ok(b?.size, 3) || (b.quaternion !== undefined && !ok(b.quaternion, 4))) {
        skipped++;
        continue;
      }
      const geometry = new BoxGeometry(...b.size);
      const mesh = new Mesh(geometry, material);
      mesh.position.set(...b.center);
      const [w, x, y, z] = b.quaternion ?? [1, 0, 0, 0];
      mesh.quaternion.set(x, y, z, w).normalize();
      mesh.add(new LineSegments(new EdgesGeometry(geometry), edgeMaterial));
      this.scene.add(mesh);
    }
    if (skipped) warn(`${skipped} terrain box(es) without numeric center[3], size[3], quaternion[4]: not drawn`);
  }

  addRobot(rec, warn) {
    this.robot = null;
    if (!rec.urdfText) return;
    let model;
    try {
      model = parseUrdf(rec.urdfText);
    } catch (e) {
      warn(`${e.message}: the robot is not drawn`);
      return;
    }
    const material = new MeshBasicMaterial({ color: new Color().setRGB(...ROBOT_COLOR.map((c) => c / 255), "srgb"), toneMapped: false, fog: false, side: DoubleSide, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
    const edgeMaterial = new LineBasicMaterial({ color: 0x5a2a00, toneMapped: false });
    const missing = new Set(), unreadable = new Set();
    const stl = new STLLoader();
    const cache = new Map();
    const meshGeometry = (filename) => {
      if (cache.has(filename)) return cache.get(filename);
      const a = rec.attachments.get(filename);
      let g = null;
      if (!a) missing.add(filename);
      else {
        try {
          const buffer = a.data.buffer.slice(a.data.byteOffset, a.data.byteOffset + a.data.byteLength);
          g = stl.parse(buffer);
          if (!g.getAttribute("position")?.count) throw new Error("no triangle");
          g.computeVertexNormals();
        } catch {
          unreadable.add(filename);
          g = null;
        }
      }
      cache.set(filename, g);
      return g;
    };
    const jointNames = rec.jointNames;
    const robot = buildRobot(model, { material, edgeMaterial, meshGeometry, jointOrder: jointNames });
    if (missing.size) warn(`${missing.size} URDF mesh file(s) not attached to the recording, not drawn: ${[...missing].slice(0, 6).join(", ")}${missing.size > 6 ? ", ..." : ""}`);
    if (unreadable.size) warn(`${unreadable.size} attached mesh file(s) are not STL, not drawn: ${[...unreadable].slice(0, 6).join(", ")}`);
    const unknown = (jointNames ?? []).filter((n, k) => !robot.jointOrder[k]);
    if (unknown.length) warn(`joint names not in the URDF (ignored): ${unknown.slice(0, 6).join(", ")}`);
    if (!jointNames) warn("no joint_names metadata: joint positions are taken in the URDF's depth-first order");
    this.scene.add(robot.root);
    this.robot = robot;
    this.model = model;
  }

  addMarkers(rec) {
    const group = new Group();
    this.scene.add(group);
    const sphere = new SphereGeometry(1, 20, 12);
    // CoM, contacts and forces are drawn over the robot (no depth test): the CoM is inside the
    // body, the contact points under the soles and the ankle forces go up through the legs.
    const mk = (color, radius, opts = {}) => {
      const m = new Mesh(sphere, new MeshLambertMaterial({ color, depthTest: false, ...opts }));
      m.renderOrder = 10;
      m.scale.setScalar(radius);
      m.visible = false;
      group.add(m);
      return m;
    };
    // CoM: measured (solid) and reference (translucent), each with a ground shadow.
    this.comMeasured = mk(COLORS.comMeasured, 0.035);
    this.comReference = mk(COLORS.comReference, 0.03, { transparent: true, opacity: 0.65 });
    const disc = (color) => {
      const m = new Mesh(new PlaneGeometry(1, 1), new MeshBasicMaterial({ color, transparent: true, opacity: 0.8, depthWrite: false }));
      m.scale.setScalar(0.05);
      m.visible = false;
      m.rotation.z = Math.PI / 4;
      group.add(m);
      return m;
    };
    this.comMeasuredShadow = disc(COLORS.comMeasured);
    this.comReferenceShadow = disc(COLORS.comReference);
    // Ground traces of the whole run.
    const trace = (times, xyz, color, dashed) => {
      const pts = [];
      const step = Math.max(1, Math.floor(times.length / 4000));
      for (let i = 0; i < times.length; i += step) pts.push(xyz[3 * i], xyz[3 * i + 1], 0.003);
      const g = new BufferGeometry();
      g.setAttribute("position", new Float32BufferAttribute(pts, 3));
      const line = new Line(g, dashed ? new LineDashedMaterial({ color, dashSize: 0.02, gapSize: 0.015 }) : new LineBasicMaterial({ color }));
      if (dashed) line.computeLineDistances();
      group.add(line);
    };
    const ws = rec.walkingStatus, wr = rec.walkingReference;
    if (ws) {
      trace(ws.times, ws.comMeasured, COLORS.comMeasured, false);
      trace(ws.times, ws.comReference, COLORS.comReference, true);
    } else if (wr) trace(wr.times, wr.com, COLORS.comReference, true);

    // Contact points.
    this.contacts = new InstancedMesh(sphere, new MeshLambertMaterial({ color: COLORS.contact, depthTest: false }), MAX_CONTACTS);
    this.contacts.renderOrder = 11;
    this.contacts.count = 0;
    this.contacts.frustumCulled = false;
    group.add(this.contacts);
    // Force arrows, one per wrench frame.
    this.arrows = rec.robotState.frames.map(() => {
      const a = forceArrow();
      group.add(a);
      return a;
    });
    // Planned footsteps: sole outlines, the foot's shape from the URDF collision box when known.
    this.stepPools = [[], []];
    this.stepGroup = new Group();
    group.add(this.stepGroup);
    this.soles = this.soleOutlines();
  }

  /** Sole rectangle of the left (0) and right (1) foot in the foot frame, [xmin, xmax, ymin, ymax]. */
  soleOutlines() {
    const fallback = [[-0.09, 0.13, -0.06, 0.06], [-0.09, 0.13, -0.06, 0.06]];
    const rs = this.rec.robotState;
    if (!this.robot || !rs.frames.length) return fallback;
    this.setRobotPose(0);
    this.robot.root.updateMatrixWorld(true);
    const baseInv = new Matrix4().copy(this.robot.root.matrixWorld).invert();
    const out = fallback.slice();
    const model = this.model;
    for (const frame of rs.frames) {
      const link = this.robot.links.get(frame);
      const box = model.links.get(frame)?.collisions.find((c) => c.geometry.type === "box");
      if (!link || !box) continue;
      const y = link.getWorldPosition(new Vector3()).applyMatrix4(baseInv).y;
      const [sx, sy] = box.geometry.size, [ox, oy] = box.origin.xyz;
      out[y > 0 ? 0 : 1] = [ox - sx / 2, ox + sx / 2, oy - sy / 2, oy + sy / 2];
    }
    return out;
  }

  footstepMesh(foot) {
    const [x0, x1, y0, y1] = this.soles[foot === 0 ? 0 : 1];
    const color = foot === 0 ? COLORS.stepLeft : COLORS.stepRight;
    const g = new BufferGeometry();
    g.setAttribute("position", new Float32BufferAttribute([x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0], 3));
    const outline = new LineLoop(g, new LineBasicMaterial({ color }));
    const fill = new Mesh(new PlaneGeometry(x1 - x0, y1 - y0), new MeshBasicMaterial({ color, transparent: true, opacity: 0.25, depthWrite: false, side: DoubleSide }));
    fill.position.set((x0 + x1) / 2, (y0 + y1) / 2, 0);
    const toe = new BufferGeometry();
    toe.setAttribute("position", new Float32BufferAttribute([(x0 + x1) / 2, (y0 + y1) / 2, 0, x1, (y0 + y1) / 2, 0], 3));
    const holder = new Group();
    holder.add(outline, fill, new Line(toe, new LineBasicMaterial({ color })));
    return holder;
  }

  setRobotPose(i) {
    const rs = this.rec.robotState;
    if (!this.robot) return;
    const p = rs.basePosition, q = rs.baseQuaternion;
    this.robot.root.position.set(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    this.robot.root.quaternion.set(q[4 * i + 1], q[4 * i + 2], q[4 * i + 3], q[4 * i]).normalize();
    this.robot.setJoints(rs.q.subarray(i * rs.nj, (i + 1) * rs.nj));
  }

  /** Poses everything for simulated time t. */
  setTime(t) {
    const rec = this.rec;
    const rs = rec.robotState;
    const i = sampleAt(rs.times, t);
    this.setRobotPose(i);
    if (this.robot) this.robot.root.updateMatrixWorld(true);

    // Forces at the wrench frames (the frame origin, from the kinematics).
    const nf = rs.frames.length;
    const origin = new Vector3(), dir = new Vector3();
    rs.frames.forEach((frame, k) => {
      const arrow = this.arrows[k];
      const link = this.robot?.links.get(frame);
      const f = rs.force.subarray((i * nf + k) * 3, (i * nf + k) * 3 + 3);
      const magnitude = Math.hypot(f[0], f[1], f[2]);
      arrow.visible = !!link && magnitude > 1;
      if (!arrow.visible) return;
      link.getWorldPosition(origin);
      dir.set(f[0], f[1], f[2]).divideScalar(magnitude);
      arrow.position.copy(origin);
      arrow.quaternion.setFromUnitVectors(Z, dir);
      arrow.setLength(Math.max(0.08, magnitude * FORCE_SCALE));
    });

    // Contact points.
    const cs = rec.contactSet;
    let count = 0;
    if (cs && t >= cs.times[0] - 1e-9) {
      const j = sampleAt(cs.times, t);
      const m = new Matrix4();
      for (let k = cs.offsets[j]; k < cs.offsets[j + 1] && count < MAX_CONTACTS; k++, count++) {
        m.makeScale(0.014, 0.014, 0.014).setPosition(cs.position[3 * k], cs.position[3 * k + 1], cs.position[3 * k + 2]);
        this.contacts.setMatrixAt(count, m);
      }
    }
    this.contacts.count = count;
    this.contacts.instanceMatrix.needsUpdate = true;

    // CoM.
    const place = (sphere, shadow, arr, j) => {
      sphere.visible = shadow.visible = j >= 0;
      if (j < 0) return;
      sphere.position.set(arr[3 * j], arr[3 * j + 1], arr[3 * j + 2]);
      shadow.position.set(arr[3 * j], arr[3 * j + 1], 0.004);
    };
    const ws = rec.walkingStatus, wr = rec.walkingReference;
    if (ws) {
      const j = sampleAt(ws.times, t);
      place(this.comMeasured, this.comMeasuredShadow, ws.comMeasured, j);
      place(this.comReference, this.comReferenceShadow, ws.comReference, j);
    } else if (wr) place(this.comReference, this.comReferenceShadow, wr.com, sampleAt(wr.times, t));

    // Planned footsteps.
    const steps = wr ? wr.steps[sampleAt(wr.times, t)] : [];
    const used = [0, 0];
    for (const pool of this.stepPools) for (const h of pool) h.visible = false;
    steps.forEach((s, k) => {
      const f = s.foot === 0 ? 0 : 1;
      const pool = this.stepPools[f];
      if (used[f] >= pool.length) {
        const h = this.footstepMesh(f);
        pool.push(h);
        this.stepGroup.add(h);
      }
      const holder = pool[used[f]++];
      holder.visible = true;
      holder.position.set(s.position[0], s.position[1], s.position[2] + 0.004 + 0.001 * k);
      holder.rotation.set(0, 0, s.yaw);
    });

    // Camera follows the base (in the ground plane).
    if (this.follow) {
      const bx = rs.basePosition[3 * i], by = rs.basePosition[3 * i + 1];
      const dx = bx - this.anchor.x, dy = by - this.anchor.y;
      if (dx || dy) {
        this.camera.position.x += dx;
        this.camera.position.y += dy;
        this.controls.target.x += dx;
        this.controls.target.y += dy;
        this.controls.update();
      }
      this.anchor.set(bx, by, 0);
    } else {
      this.anchor.set(rs.basePosition[3 * i], rs.basePosition[3 * i + 1], 0);
    }
    return i;
  }

  setFollow(on) {
    this.follow = !!on;
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, true);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}
