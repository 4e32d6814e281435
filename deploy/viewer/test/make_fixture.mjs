// Writes a small foothold-like MCAP recording for developing and testing the viewer without
// the C++ side: the HRP-2-class robot of sim/robots/hrp2 walking a synthetic gait over a few
// seconds, with the schemas, channels, metadata and attachments of the viewer's contract.
//
//   node test/make_fixture.mjs OUT.mcap [--csv WALK.csv] [--duration 6] [--period 0.005]
//        [--compression zstd|none] [--urdf PATH] [--no-extras] [--omit TOPIC,TOPIC]
//
// Messages are CDR encoded by @foxglove/omgidl-serialization's MessageWriter from the real IDL
// text (idl/*.idl, preprocessed as the recorder does). --csv also writes the walk recorder's CSV
// (components/walk_recorder/src/walk_log.cpp, WalkLog::write_csv) of the same walk, so that
// decode_test.mjs --csv can be tried. --omit leaves topics out (e.g. walking_status), or the
// viewer metadata and attachments ("viewer"), to try the page on partial recordings. Unless --no-extras, the URDF gets two extra visuals: an
// STL mesh stored as an attachment (drawn) and a mesh that is not attached (skipped, warned).
import fs from "node:fs";
import path from "node:path";
import { spawnSync } from "node:child_process";
import { McapWriter } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageWriter } from "@foxglove/omgidl-serialization";
import { REPO_ROOT, TYPES, parseArgs, schemaText } from "./idl.mjs";

const args = parseArgs(process.argv.slice(2), ["no-extras"]);
const out = args._[0];
if (!out) {
  console.error("usage: node test/make_fixture.mjs OUT.mcap [--csv WALK.csv] [--duration S] [--period S] [--compression zstd|none] [--urdf PATH] [--no-extras]");
  process.exit(2);
}
const omit = new Set((args.omit ?? "").split(",").filter(Boolean));
const duration = Number(args.duration ?? 6);
const period = Number(args.period ?? 0.005);
const urdfPath = args.urdf ?? path.join(REPO_ROOT, "sim/robots/hrp2/hrp2.urdf");
let compression = args.compression ?? "zstd";
if (compression === "zstd" && spawnSync("zstd", ["--version"]).status !== 0) {
  console.warn("make_fixture: no zstd command: chunks are written uncompressed");
  compression = "none";
}

// ---------------------------------------------------------------------------------------------
// The robot: joint order = depth-first pre-order of the URDF tree from the root link, siblings
// by joint name (robot_model's order), which differs from the URDF's document order: the page
// must map joint_position through the joint_names metadata, not through the file order.
let urdf = fs.readFileSync(urdfPath, "utf8");
const joints = [...urdf.matchAll(/<joint\s+name="([^"]+)"\s+type="([^"]+)"[\s\S]*?<\/joint>/g)].map((m) => ({
  name: m[1],
  type: m[2],
  parent: /<parent\s+link="([^"]+)"/.exec(m[0])[1],
  child: /<child\s+link="([^"]+)"/.exec(m[0])[1],
}));
const links = [...urdf.matchAll(/<link\s+name="([^"]+)"/g)].map((m) => m[1]);
const root = links.find((l) => !joints.some((j) => j.child === l));
const jointNames = [];
(function visit(link) {
  for (const j of joints.filter((j) => j.parent === link).sort((a, b) => (a.name < b.name ? -1 : 1))) {
    if (j.type !== "fixed") jointNames.push(j.name);
    visit(j.child);
  }
})(root);
const posture = new Map();
const postureFile = path.join(path.dirname(urdfPath), "half_sitting.txt");
if (fs.existsSync(postureFile))
  for (const line of fs.readFileSync(postureFile, "utf8").split("\n")) {
    const m = /^\s*([A-Za-z0-9_]+)\s+(-?[\d.]+)/.exec(line);
    if (m) posture.set(m[1], Number(m[2]));
  }
const feet = ["RLEG_LINK5", "LLEG_LINK5"].filter((l) => links.includes(l));

const STL_NAME = "meshes/fixture_antenna.stl";
if (!args["no-extras"] && links.includes("HEAD_LINK1")) {
  const extra = `
  <link name="FIXTURE_ANTENNA">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="${STL_NAME}" scale="1 1 1"/></geometry></visual>
  </link>
  <joint name="FIXTURE_ANTENNA_JOINT" type="fixed">
    <parent link="HEAD_LINK1"/><child link="FIXTURE_ANTENNA"/><origin xyz="0 0 0.29" rpy="0 0 0"/>
  </joint>
  <link name="FIXTURE_MISSING_MESH">
    <visual><geometry><mesh filename="package://not_attached/meshes/hand.dae"/></geometry></visual>
  </link>
  <joint name="FIXTURE_MISSING_MESH_JOINT" type="fixed">
    <parent link="HEAD_LINK1"/><child link="FIXTURE_MISSING_MESH"/>
  </joint>
`;
  urdf = urdf.replace(/<\/robot>\s*$/, `${extra}</robot>\n`);
}

/** An ASCII STL pyramid (square base 6 cm, 10 cm high) pointing up +z. */
function pyramidStl() {
  const a = 0.03, h = 0.1;
  const base = [[-a, -a, 0], [a, -a, 0], [a, a, 0], [-a, a, 0]];
  const apex = [0, 0, h];
  const tris = [[base[0], base[2], base[1]], [base[0], base[3], base[2]]];
  for (let i = 0; i < 4; i++) tris.push([base[i], base[(i + 1) % 4], apex]);
  let s = "solid fixture_antenna\n";
  for (const t of tris) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (const v of t) s += `      vertex ${v.join(" ")}\n`;
    s += "    endloop\n  endfacet\n";
  }
  return `${s}endsolid fixture_antenna\n`;
}

// ---------------------------------------------------------------------------------------------
// A synthetic walk: stand until T0, walk at VX with steps of STEP s, stop at T1.
const T0 = 1.0, T1 = duration - 0.8, STEP = 0.6, VX = 0.25, WAIST_Z = 0.749, ANKLE_Z = 0.105;
const FEET_Y = [-0.095, 0.095]; // right, left
const walkEnd = T0 + Math.max(0, Math.floor((T1 - T0) / STEP)) * STEP;
const clamp01 = (x) => Math.min(1, Math.max(0, x));

/** State of the gait at time t: which foot swings (0 right, 1 left, -1 none) and its progress. */
function gait(t) {
  if (t < T0 || t >= walkEnd) return { swing: -1, s: 0, k: t < T0 ? -1 : Math.round((walkEnd - T0) / STEP) };
  const k = Math.floor((t - T0) / STEP);
  return { swing: k % 2, s: (t - T0 - k * STEP) / STEP, k };
}
const STEPS = Math.round((walkEnd - T0) / STEP);
/** x where step k (foot k % 2) lands: half a step ahead of the CoM, the last two side by side. */
const landingX = (k) => Math.min(VX * STEP * (k + 1.5), VX * STEP * STEPS);
/** x of foot f (0 right, 1 left) at time t. */
function footX(f, t) {
  const g = gait(t);
  let x = 0;
  const completed = g.swing >= 0 ? g.k : t < T0 ? 0 : STEPS;
  for (let k = f; k < completed; k += 2) x = landingX(k);
  if (g.swing === f) x += (landingX(g.k) - x) * (0.5 - 0.5 * Math.cos(Math.PI * g.s));
  return x;
}
function footZ(f, t) {
  const g = gait(t);
  return g.swing === f ? 0.05 * Math.sin(Math.PI * g.s) : 0;
}
function footMode(f, t) {
  const g = gait(t);
  if (g.swing !== f) return 0; // FOOT_SUPPORT
  return g.s > 0.85 ? 2 : 1; // FOOT_LANDING / FOOT_SWING
}
function comX(t) {
  return VX * Math.min(Math.max(t - T0, 0), walkEnd - T0);
}
function comY(t) {
  const g = gait(t);
  return g.swing < 0 ? 0 : 0.04 * Math.sin(Math.PI * (t - T0) / STEP) * -1;
}

// ---------------------------------------------------------------------------------------------
const defsByType = new Map();
const writers = new Map();
for (const [type, file] of Object.entries(TYPES)) {
  const text = schemaText(file);
  const defs = parseIDL(text);
  defsByType.set(type, text);
  writers.set(type, new MessageWriter(type, defs, { kind: 1 /* CDR_LE */ }));
}

const chunks = [];
let position = 0n;
const writable = {
  position: () => position,
  write: async (buffer) => {
    chunks.push(Buffer.from(buffer));
    position += BigInt(buffer.byteLength);
  },
};
const writer = new McapWriter({
  writable,
  chunkSize: 256 * 1024,
  compressChunk:
    compression === "zstd"
      ? (data) => {
          const r = spawnSync("zstd", ["-q", "-c", "-3"], { input: Buffer.from(data), maxBuffer: 1 << 28 });
          if (r.status !== 0) throw new Error(`zstd failed: ${r.stderr}`);
          return { compression: "zstd", compressedData: new Uint8Array(r.stdout) };
        }
      : undefined,
});
await writer.start({ profile: "", library: "foothold viewer fixture" });

const channelIds = new Map();
async function channel(topic, type) {
  if (omit.has(topic)) return;
  const schemaId = await writer.registerSchema({ name: type, encoding: "omgidl", data: new TextEncoder().encode(defsByType.get(type)) });
  const id = await writer.registerChannel({ topic, schemaId, messageEncoding: "cdr", metadata: new Map() });
  channelIds.set(topic, { id, type, seq: 0 });
}
await channel("robot_state", "foothold::msg::RobotState");
await channel("joint_command", "foothold::msg::JointCommand");
await channel("walking_reference", "foothold::msg::WalkingReference");
await channel("walking_status", "foothold::msg::WalkingStatus");
await channel("detected_contacts", "foothold::msg::ContactSet");
await channel("component_status", "foothold::msg::ComponentStatus");

async function publish(topic, tick, message) {
  const c = channelIds.get(topic);
  if (!c) return;
  const logTime = BigInt(Math.round(tick * period * 1e9));
  await writer.addMessage({ channelId: c.id, sequence: c.seq++, logTime, publishTime: logTime, data: writers.get(c.type).writeMessage(message) });
}

const yawQuat = (yaw) => [Math.cos(yaw / 2), 0, 0, Math.sin(yaw / 2)];
const pose = (p, yaw = 0) => ({ position: p, orientation: yawQuat(yaw) });
const csvRows = [];
const ticks = Math.round(duration / period);
let steps = 0, oneLandings = 0;
let prevModes = [0, 0];
for (let tick = 0; tick <= ticks; tick++) {
  const t = tick * period;
  const g = gait(t);
  const phi = g.swing < 0 ? 0 : Math.PI * g.s;
  const q = jointNames.map((name) => posture.get(name) ?? 0);
  const setJ = (name, dq) => {
    const i = jointNames.indexOf(name);
    if (i >= 0) q[i] += dq;
  };
  for (const [f, side] of [[0, "R"], [1, "L"]]) {
    const swinging = g.swing === f;
    const lift = swinging ? Math.sin(phi) : 0;
    const fwd = g.swing < 0 ? 0 : (swinging ? -Math.cos(phi) : Math.cos(phi)) * 0.25;
    setJ(`${side}LEG_JOINT2`, -fwd - 0.35 * lift);
    setJ(`${side}LEG_JOINT3`, 0.7 * lift);
    setJ(`${side}LEG_JOINT4`, fwd - 0.35 * lift);
    setJ(`${side}ARM_JOINT0`, 0.35 * fwd);
  }
  setJ("HEAD_JOINT0", 0.3 * Math.sin(2 * Math.PI * t / duration));
  const base = [comX(t) - 0.01, comY(t) * 0.8, WAIST_Z + 0.01 * Math.cos(2 * phi)];
  const inContact = [footMode(0, t) !== 1, footMode(1, t) !== 1];
  const nContact = inContact.filter(Boolean).length || 1;
  const weight = 58 * 9.81;
  const wrenches = feet.map((frame, f) => ({
    frame,
    measured: { force: inContact[f] ? [5 * Math.sin(t), -3, weight / nContact] : [0, 0, 0], moment: [0, 0, 0] },
    in_contact: inContact[f],
  }));
  await publish("robot_state", tick, {
    tick: BigInt(tick), sim_time: t,
    base_pose: pose(base, 0), base_linear_velocity: [g.swing < 0 ? 0 : VX, 0, 0], base_angular_velocity: [0, 0, 0],
    joint_position: q, joint_velocity: q.map(() => 0), joint_effort: q.map((v, i) => 10 * Math.sin(t + i)),
    contact_wrenches: wrenches,
  });
  await publish("joint_command", tick, {
    tick: BigInt(tick), sim_time: t, mode: 0, effort: q.map(() => 1), position: [], velocity: [], acceleration: q.map(() => 0),
  });

  const feetNow = [0, 1].map((f) => [footX(f, t), FEET_Y[f], footZ(f, t) + ANKLE_Z]);
  const feetMeasured = feetNow.map((p, f) => [p[0] + 0.002 * Math.sin(7 * t + f), p[1] + 0.001, p[2] - 0.001 * (footMode(f, t) === 1)]);
  const comRef = [comX(t), comY(t), 0.8085];
  const comMeasured = [comRef[0] - 0.004 + 0.002 * Math.sin(3 * t), comRef[1] * 0.9, 0.8085 + 0.001 * Math.cos(5 * t)];
  // right foot swinging: left support (SUPPORT_LEFT = 1); left swinging: SUPPORT_RIGHT = 2
  const supportPhase = g.swing < 0 ? 0 : g.swing === 0 ? 1 : 2;
  const nextSteps = [];
  if (g.swing >= 0 || t < T0)
    for (let j = 0; j < 3; j++) {
      const k = (g.k < 0 ? 0 : g.k) + j;
      if (k >= STEPS) break;
      const f = k % 2;
      nextSteps.push({ foot: f === 0 ? 1 /* FOOT_RIGHT */ : 0 /* FOOT_LEFT */, sole_pose: pose([landingX(k), FEET_Y[f], 0]), landing_time: T0 + (k + 1) * STEP });
    }
  const zmp = [comRef[0] + 0.01, comRef[1] * 1.5];
  await publish("walking_reference", tick, {
    tick: BigInt(tick), sim_time: t,
    com_position: comRef, com_velocity: [g.swing < 0 ? 0 : VX, 0, 0], com_acceleration: [0, 0, 0], zmp,
    phase: supportPhase, phase_time_left: g.swing < 0 ? (t < T0 ? T0 - t : Infinity) : (1 - g.s) * STEP,
    left_foot: pose([feetNow[1][0], FEET_Y[1], feetNow[1][2] - ANKLE_Z]),
    right_foot: pose([feetNow[0][0], FEET_Y[0], feetNow[0][2] - ANKLE_Z]),
    next_steps: nextSteps,
  });

  const modes = [footMode(0, t), footMode(1, t)];
  for (let f = 0; f < 2; f++) {
    if (prevModes[f] === 2 && modes[f] === 0) steps++;
    if (prevModes[f] === 1 && modes[f] === 2) oneLandings++;
  }
  prevModes = modes;
  const points = [];
  for (let f = 0; f < 2; f++) {
    if (modes[f] === 1) continue;
    const corners = modes[f] === 2 ? [[0.11, -0.045]] : [[0.11, -0.045], [0.11, 0.07], [-0.08, -0.045], [-0.08, 0.07]];
    for (const [cx, cy] of corners) {
      const ly = f === 0 ? cy : -cy;
      points.push({
        body: feet[f] ?? "foot", position_local: [cx, ly, -ANKLE_Z],
        position_world: [feetMeasured[f][0] + cx, feetMeasured[f][1] + ly, 0], normal_world: [0, 0, 1], distance: -0.0005,
      });
    }
  }
  await publish("detected_contacts", tick, { tick: BigInt(tick), sim_time: t, points });

  const footStatus = (f) => ({
    mode: modes[f], contact_points: points.filter((p) => p.body === feet[f]).length, first_case: modes[f] === 2 ? 1 : 0,
    measured: pose(feetMeasured[f]), reference: pose(feetNow[f]), target: [0, 0, 0],
  });
  const walking = t >= T0 && t < walkEnd;
  const status = {
    tick: BigInt(tick), sim_time: t, walking, com_measured: comMeasured, com_reference: comRef,
    left: footStatus(1), right: footStatus(0),
    steps: BigInt(steps), one_point_landings: BigInt(oneLandings), two_point_landings: 0n, patch_landings: 0n,
    rejected_contacts: 0n, stale_references: 0n,
  };
  await publish("walking_status", tick, status);
  csvRows.push({ t, status, zmp });

  if (tick % Math.max(1, Math.round(0.5 / period)) === 0)
    await publish("component_status", tick, {
      tick: BigInt(tick), sim_time: t, process: "control", component_name: "stack", plugin: "dynamic_task_stack",
      state: 2, divisor: 1, period, updates: BigInt(tick), update_p50: 8e-5, update_p99: 2e-4, update_max: 4e-4,
      overruns: 0n, errors: 0n, message: "",
    });
}

// Terrain: a ground slab (top at z = 0) and a few obstacles, one of them rotated about z.
const terrain = [
  { center: [1.2, 0, -0.05], size: [4, 2, 0.1], quaternion: [1, 0, 0, 0] },
  { center: [0.6, 0.35, 0.01], size: [0.08, 0.3, 0.02], quaternion: [1, 0, 0, 0] },
  { center: [1.1, -0.4, 0.02], size: [0.1, 0.2, 0.04], quaternion: yawQuat(0.5) },
  { center: [1.5, 0.45, 0.015], size: [0.3, 0.08, 0.03], quaternion: yawQuat(-0.3) },
];
if (!omit.has("viewer")) await writer.addAttachment({ name: "robot.urdf", logTime: 0n, createTime: 0n, mediaType: "application/xml", data: new TextEncoder().encode(urdf) });
if (!args["no-extras"] && !omit.has("viewer"))
  await writer.addAttachment({ name: STL_NAME, logTime: 0n, createTime: 0n, mediaType: "model/stl", data: new TextEncoder().encode(pyramidStl()) });
if (!omit.has("viewer"))
  await writer.addMetadata({
  name: "foothold.viewer",
  metadata: new Map([
    ["joint_names", JSON.stringify(jointNames)],
    ["terrain", JSON.stringify(terrain)],
    ["urdf", "robot.urdf"],
    ["title", "viewer fixture: synthetic walk of the HRP-2-class robot"],
  ]),
});
await writer.addMetadata({
  name: "foothold.deployment",
  metadata: new Map([
    ["name", "viewer_fixture"],
    ["period", String(period)],
    ["mode", "lockstep"],
    ["duration", String(duration)],
  ]),
});
await writer.end();
fs.mkdirSync(path.dirname(path.resolve(out)), { recursive: true });
fs.writeFileSync(out, Buffer.concat(chunks));
console.log(`wrote ${out}: ${ticks + 1} ticks of ${period} s, ${jointNames.length} joints, compression ${compression}, ${position} bytes`);

if (args.csv) {
  // WalkLog::write_csv: "%.6f" for the time, "%.9g" for the positions.
  const g9 = (v) => {
    if (!Number.isFinite(v)) return Number.isNaN(v) ? "nan" : v > 0 ? "inf" : "-inf";
    if (v === 0) return Object.is(v, -0) ? "-0" : "0";
    const [mantissa, e] = v.toExponential(8).split("e");
    const exp = Number(e);
    const strip = (x) => (x.includes(".") ? x.replace(/0+$/, "").replace(/\.$/, "") : x);
    if (exp < -4 || exp >= 9) return `${strip(mantissa)}e${exp < 0 ? "-" : "+"}${String(Math.abs(exp)).padStart(2, "0")}`;
    return strip(v.toFixed(8 - exp));
  };
  const modeName = ["support", "swing", "landing"];
  let text =
    "t_s,com_x_m,com_y_m,com_z_m,com_ref_x_m,com_ref_y_m,com_ref_z_m," +
    "left_x_m,left_y_m,left_z_m,left_ref_x_m,left_ref_y_m,left_ref_z_m," +
    "right_x_m,right_y_m,right_z_m,right_ref_x_m,right_ref_y_m,right_ref_z_m," +
    "left_mode,right_mode,left_contact_points,right_contact_points,steps,walking," +
    "one_point_landings,two_point_landings,patch_landings,rejected_contacts,stale_references," +
    "zmp_ref_x_m,zmp_ref_y_m\n";
  for (const { t, status: s, zmp } of csvRows) {
    const v = [s.com_measured, s.com_reference, s.left.measured.position, s.left.reference.position, s.right.measured.position, s.right.reference.position];
    text += [t.toFixed(6), ...v.flat().map(g9), modeName[s.left.mode], modeName[s.right.mode], s.left.contact_points, s.right.contact_points,
      s.steps, s.walking ? 1 : 0, s.one_point_landings, s.two_point_landings, s.patch_landings, s.rejected_contacts, s.stale_references,
      g9(zmp[0]), g9(zmp[1])].join(",") + "\n";
  }
  fs.writeFileSync(args.csv, text);
  console.log(`wrote ${args.csv}: ${csvRows.length} rows`);
}
