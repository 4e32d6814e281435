// The recording: base64 text -> MCAP records (@mcap/core's streaming reader, zstd by fzstd) ->
// messages decoded from their IDL schema (@foxglove/omgidl-*) -> compact per-topic arrays.
import { McapStreamReader, hasMcapPrefix } from "@mcap/core";
import { decompress as zstdDecompress } from "fzstd";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

export const SCHEMAS = {
  robotState: "foothold::msg::RobotState",
  walkingStatus: "foothold::msg::WalkingStatus",
  walkingReference: "foothold::msg::WalkingReference",
  contactSet: "foothold::msg::ContactSet",
};
// Topic names of the walking deployments: preferred when several channels have the same type.
const USUAL_TOPICS = {
  robotState: "robot_state",
  walkingStatus: "walking_status",
  walkingReference: "walking_reference",
  contactSet: "detected_contacts",
};

/** Base64 (whitespace ignored) to bytes. Throws on any other character. */
export function base64ToBytes(text) {
  const clean = text.replace(/[\s]+/g, "");
  if (typeof Uint8Array.fromBase64 === "function") {
    try {
      return Uint8Array.fromBase64(clean);
    } catch {
      throw new Error("the embedded recording is not valid base64");
    }
  }
  const table = new Int16Array(128).fill(-1);
  const alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (let i = 0; i < 64; i++) table[alphabet.charCodeAt(i)] = i;
  let end = clean.length;
  while (end > 0 && clean[end - 1] === "=") end--;
  if (clean.length % 4 === 1) throw new Error("the embedded recording is not valid base64 (length)");
  const out = new Uint8Array(Math.floor((end * 3) / 4));
  let o = 0, acc = 0, bits = 0;
  for (let i = 0; i < end; i++) {
    const c = clean.charCodeAt(i);
    const v = c < 128 ? table[c] : -1;
    if (v < 0) throw new Error(`the embedded recording is not valid base64 (character ${JSON.stringify(clean[i])} at ${i})`);
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out[o++] = (acc >> bits) & 0xff;
    }
  }
  return out.subarray(0, o);
}

/**
 * Reads every record. A recording cut short (no summary, no footer: a run that crashed) is
 * read up to where it ends, with a warning.
 */
export function readMcap(bytes, warn) {
  if (bytes.byteLength < 8 || !hasMcapPrefix(new DataView(bytes.buffer, bytes.byteOffset, 8))) throw new Error("the embedded data is not an MCAP file (no MCAP magic)");
  const reader = new McapStreamReader({
    decompressHandlers: {
      zstd: (buffer, size) => zstdDecompress(buffer, new Uint8Array(Number(size))),
    },
  });
  const schemas = new Map(), channels = new Map(), metadata = new Map(), attachments = new Map();
  const wantedSchemas = new Set(Object.values(SCHEMAS));
  reader.append(bytes);
  let messages = 0;
  try {
    for (let r; (r = reader.nextRecord()); ) {
      switch (r.type) {
        case "Schema":
          schemas.set(r.id, r);
          break;
        case "Channel":
          if (!channels.has(r.id)) {
            // Only the messages of the types the page shows are kept (each keeps its chunk alive).
            const wanted = wantedSchemas.has(schemas.get(r.schemaId)?.name);
            channels.set(r.id, { ...r, wanted, count: 0, messages: [] });
          }
          break;
        case "Message": {
          const c = channels.get(r.channelId);
          if (!c) throw new Error(`message on unknown channel ${r.channelId}`);
          c.count++;
          if (c.wanted) c.messages.push(r);
          messages++;
          break;
        }
        case "Metadata":
          metadata.set(r.name, r.metadata);
          break;
        case "Attachment":
          attachments.set(r.name, r);
          break;
        default:
          break;
      }
    }
  } catch (e) {
    if (messages === 0) throw new Error(`the MCAP file cannot be read: ${e.message}`);
    warn(`the recording is damaged after ${messages} messages (${e.message}): showing what was read`);
  }
  if (!reader.done() && messages > 0) warn("the recording ends without its summary and footer (cut short): showing what was read");
  return { schemas, channels, metadata, attachments };
}

const stripPreprocessor = (text) =>
  text
    .split("\n")
    .filter((l) => !/^\s*#/.test(l))
    .join("\n");

/** The channel of each known type (several of one type: the usual topic, else the longest). */
function pickChannels(mcap, warn) {
  const picked = {};
  for (const [key, schemaName] of Object.entries(SCHEMAS)) {
    const candidates = [...mcap.channels.values()].filter((c) => mcap.schemas.get(c.schemaId)?.name === schemaName);
    if (!candidates.length) continue;
    candidates.sort((a, b) => (b.topic === USUAL_TOPICS[key]) - (a.topic === USUAL_TOPICS[key]) || b.messages.length - a.messages.length);
    if (candidates.length > 1) warn(`${candidates.length} channels of ${schemaName}: showing "${candidates[0].topic}"`);
    picked[key] = candidates[0];
  }
  return picked;
}

function decodeChannel(mcap, channel) {
  const schema = mcap.schemas.get(channel.schemaId);
  if (schema.encoding !== "omgidl") throw new Error(`channel "${channel.topic}": schema encoding "${schema.encoding}", expected "omgidl"`);
  if (channel.messageEncoding !== "cdr") throw new Error(`channel "${channel.topic}": message encoding "${channel.messageEncoding}", expected "cdr"`);
  let reader;
  try {
    const defs = parseIDL(stripPreprocessor(new TextDecoder().decode(schema.data)));
    reader = new MessageReader(schema.name, defs);
  } catch (e) {
    throw new Error(`the IDL schema of ${schema.name} cannot be parsed: ${e.message}`);
  }
  const messages = channel.messages.slice();
  // Log time order (the recorder writes in order; a stable sort keeps it cheap when it does).
  for (let i = 1; i < messages.length; i++)
    if (messages[i].logTime < messages[i - 1].logTime) {
      messages.sort((a, b) => (a.logTime < b.logTime ? -1 : a.logTime > b.logTime ? 1 : 0));
      break;
    }
  const out = [];
  const times = new Float64Array(messages.length);
  messages.forEach((m, i) => {
    try {
      out.push(reader.readMessage(m.data));
    } catch (e) {
      throw new Error(`message ${i} of "${channel.topic}" (${schema.name}) cannot be decoded: ${e.message}`);
    }
    times[i] = Number(m.logTime) * 1e-9;
  });
  return { topic: channel.topic, times, messages: out };
}

const vec = (n, k) => new Float64Array(n * k);
const put = (dst, i, src, k) => {
  for (let j = 0; j < k; j++) dst[i * k + j] = src[j];
};

function robotStateArrays({ topic, times, messages }, warn) {
  const n = messages.length;
  const nj = messages.reduce((m, s) => Math.min(m, s.joint_position.length), Infinity);
  if (messages.some((s) => s.joint_position.length !== nj)) warn(`robot_state: joint_position size varies: using the first ${nj}`);
  const frames = messages[0].contact_wrenches.map((w) => w.frame);
  const nf = frames.length;
  const out = { topic, times, n, nj, frames, basePosition: vec(n, 3), baseQuaternion: vec(n, 4), q: vec(n, nj), force: vec(n, nf * 3), inContact: new Uint8Array(n * nf) };
  messages.forEach((s, i) => {
    put(out.basePosition, i, s.base_pose.position, 3);
    put(out.baseQuaternion, i, s.base_pose.orientation, 4);
    put(out.q, i, s.joint_position, nj);
    s.contact_wrenches.forEach((w, f) => {
      const k = frames.indexOf(w.frame);
      if (k < 0) return;
      put(out.force, i * nf + k, w.measured.force, 3);
      out.inContact[i * nf + k] = w.in_contact ? 1 : 0;
    });
  });
  return out;
}

function walkingStatusArrays({ topic, times, messages }) {
  const n = messages.length;
  const out = { topic, times, n, comMeasured: vec(n, 3), comReference: vec(n, 3), walking: new Uint8Array(n), steps: new Float64Array(n), feet: {} };
  for (const side of ["left", "right"]) out.feet[side] = { measured: vec(n, 3), reference: vec(n, 3), mode: new Uint8Array(n), contactPoints: new Uint16Array(n) };
  messages.forEach((s, i) => {
    put(out.comMeasured, i, s.com_measured, 3);
    put(out.comReference, i, s.com_reference, 3);
    out.walking[i] = s.walking ? 1 : 0;
    out.steps[i] = Number(s.steps);
    for (const side of ["left", "right"]) {
      const f = out.feet[side];
      put(f.measured, i, s[side].measured.position, 3);
      put(f.reference, i, s[side].reference.position, 3);
      f.mode[i] = s[side].mode;
      f.contactPoints[i] = s[side].contact_points;
    }
  });
  return out;
}

function walkingReferenceArrays({ topic, times, messages }) {
  const n = messages.length;
  const out = { topic, times, n, com: vec(n, 3), phase: new Uint8Array(n), zmp: vec(n, 2), feet: { left: vec(n, 3), right: vec(n, 3) }, steps: new Array(n) };
  messages.forEach((s, i) => {
    put(out.com, i, s.com_position, 3);
    put(out.zmp, i, s.zmp, 2);
    out.phase[i] = s.phase;
    put(out.feet.left, i, s.left_foot.position, 3);
    put(out.feet.right, i, s.right_foot.position, 3);
    out.steps[i] = s.next_steps.map((st) => {
      const [w, x, y, z] = st.sole_pose.orientation;
      return {
        foot: st.foot, // 0 left, 1 right
        position: Array.from(st.sole_pose.position),
        yaw: Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)),
        landingTime: st.landing_time,
      };
    });
  });
  return out;
}

function contactSetArrays({ topic, times, messages }) {
  const n = messages.length;
  const offsets = new Uint32Array(n + 1);
  messages.forEach((s, i) => (offsets[i + 1] = offsets[i] + s.points.length));
  const position = new Float32Array(offsets[n] * 3), normal = new Float32Array(offsets[n] * 3);
  messages.forEach((s, i) =>
    s.points.forEach((p, k) => {
      position.set(p.position_world, (offsets[i] + k) * 3);
      normal.set(p.normal_world, (offsets[i] + k) * 3);
    }),
  );
  return { topic, times, n, offsets, position, normal };
}

function parseJson(metadata, key, what) {
  const text = metadata?.get(key);
  if (text === undefined) return undefined;
  try {
    return JSON.parse(text);
  } catch (e) {
    throw new Error(`metadata foothold.viewer "${key}" (${what}) is not JSON: ${e.message}`);
  }
}

/** Everything the page draws, from the MCAP bytes. Throws an Error that says what is wrong. */
export function loadRecording(bytes, warn) {
  const mcap = readMcap(bytes, warn);
  const picked = pickChannels(mcap, warn);
  if (!picked.robotState) {
    const types = [...new Set([...mcap.channels.values()].map((c) => mcap.schemas.get(c.schemaId)?.name))];
    throw new Error(`the recording has no channel of type ${SCHEMAS.robotState} (its channels: ${types.length ? types.join(", ") : "none"})`);
  }
  if (!picked.robotState.messages.length) throw new Error(`the robot state channel "${picked.robotState.topic}" has no message`);
  const viewer = mcap.metadata.get("foothold.viewer");
  const deployment = mcap.metadata.get("foothold.deployment");
  if (!viewer) warn("no foothold.viewer metadata: no robot model, no terrain");
  const jointNames = parseJson(viewer, "joint_names", "array of joint names");
  if (jointNames !== undefined && !(Array.isArray(jointNames) && jointNames.every((n) => typeof n === "string")))
    throw new Error('metadata foothold.viewer "joint_names" is not an array of strings');
  const terrain = parseJson(viewer, "terrain", "array of boxes") ?? [];
  if (!Array.isArray(terrain)) throw new Error('metadata foothold.viewer "terrain" is not an array');
  let urdfText;
  const urdfName = viewer?.get("urdf");
  if (urdfName) {
    const a = mcap.attachments.get(urdfName);
    if (!a) warn(`the URDF attachment "${urdfName}" is not in the recording: the robot is not drawn`);
    else urdfText = new TextDecoder().decode(a.data);
  } else if (viewer) warn("no URDF named in foothold.viewer: the robot is not drawn");

  const data = { robotState: robotStateArrays(decodeChannel(mcap, picked.robotState), warn) };
  if (jointNames && jointNames.length !== data.robotState.nj)
    warn(`${jointNames.length} joint names for ${data.robotState.nj} joint positions: the extra ones are ignored`);
  // The other topics are optional: one that cannot be decoded is left out, with a warning.
  const optional = [
    ["walkingStatus", walkingStatusArrays],
    ["walkingReference", walkingReferenceArrays],
    ["contactSet", contactSetArrays],
  ];
  for (const [key, arrays] of optional) {
    if (!picked[key]?.messages.length) continue;
    try {
      data[key] = arrays(decodeChannel(mcap, picked[key]));
    } catch (e) {
      warn(`${e.message}: "${picked[key].topic}" is not shown`);
    }
  }
  return {
    ...data,
    title: viewer?.get("title") ?? deployment?.get("name") ?? "foothold recording",
    deployment: deployment ? Object.fromEntries(deployment) : {},
    jointNames,
    terrain,
    groundHeight: Number.isFinite(Number(viewer?.get("ground_height"))) ? Number(viewer.get("ground_height")) : 0, // optional key
    urdfText,
    attachments: mcap.attachments,
    channelCount: mcap.channels.size,
  };
}

/** Index of the last sample at or before t (0 before the first; -1 if there is none). */
export function sampleAt(times, t) {
  const n = times.length;
  if (!n) return -1;
  if (t < times[0]) return 0;
  let lo = 0, hi = n - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (times[mid] <= t + 1e-9) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}
