// Checks a foothold MCAP recording against its contract with decoders written by nobody here:
// @mcap/core's indexed reader and streaming reader, @foxglove/omgidl-parser and
// @foxglove/omgidl-serialization.
//
//   node test/decode_test.mjs --mcap FILE.mcap [--csv WALK.csv] [--max-unmatched N]
//        [--no-roundtrip] [--quiet]
//
// What it checks (any failure: exit code 1):
//  * header, summary (statistics, chunk indexes), every schema "omgidl" and parsed by the IDL
//    parser, every channel "cdr";
//  * every message of every channel (indexed read): CDR little-endian encapsulation 00 01 00 00,
//    decoded by a MessageReader of its schema, encoded again by a MessageWriter to the same bytes
//    (so the decoder consumed exactly the layout Fast DDS wrote; --no-roundtrip skips this),
//    log times strictly increasing per channel, log_time = sim_time (1 us) and, when the
//    foothold.deployment metadata gives the period, log_time = tick * period;
//  * the statistics record: message counts per channel and in all, start/end times, schema,
//    channel, chunk, attachment and metadata counts;
//  * the streaming read yields the same messages (count, bytes, log times per channel);
//  * the foothold.viewer / foothold.deployment metadata when present (joint_names against the
//    robot_state joint_position size, terrain boxes, the URDF attachment);
//  * with --csv: every row of the walk recorder's CSV (WalkLog::write_csv) against the
//    WalkingStatus message of the same sim_time: CoM measured/reference, feet measured/reference
//    (x, y, z), foot modes, contact point counts, steps, walking, landing counters; a relative
//    tolerance of 1e-8 (the CSV prints 9 significant digits). --max-unmatched N lets N rows have
//    no message of their time (default 0).
import fs from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";
import { decompress as zstdDecompress } from "fzstd";
import { parseArgs } from "./idl.mjs";

const args = parseArgs(process.argv.slice(2), ["no-roundtrip", "quiet"]);
if (!args.mcap) {
  console.error("usage: node test/decode_test.mjs --mcap FILE.mcap [--csv WALK.csv] [--max-unmatched N] [--no-roundtrip]");
  process.exit(2);
}
const maxUnmatched = Number(args["max-unmatched"] ?? 0);

let failures = 0, passes = 0;
const fail = (what) => {
  failures++;
  console.log(`FAIL ${what}`);
};
const ok = (what) => {
  passes++;
  console.log(`ok   ${what}`);
};
const check = (cond, what) => (cond ? ok(what) : fail(what));
/** At most `limit` lines per kind of problem, then a count. */
const problems = new Map();
function problem(kind, text) {
  const n = (problems.get(kind) ?? 0) + 1;
  problems.set(kind, n);
  if (n <= 5) console.log(`     ${kind}: ${text}`);
}

const decompressHandlers = {
  zstd: (buffer, size) => {
    const out = zstdDecompress(buffer, new Uint8Array(Number(size)));
    if (out.byteLength !== Number(size)) throw new Error(`zstd chunk: ${out.byteLength} bytes, expected ${size}`);
    return out;
  },
};
const bytes = fs.readFileSync(args.mcap);
const file = new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
console.log(`${args.mcap}: ${file.byteLength} bytes`);

// ---------------------------------------------------------------------------------------------
// Indexed read
let reader;
try {
  reader = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(file.byteLength),
      read: async (offset, size) => file.subarray(Number(offset), Number(offset + size)),
    },
    decompressHandlers,
  });
  ok(`indexed reader: header profile "${reader.header.profile}", library "${reader.header.library}"`);
} catch (e) {
  fail(`indexed reader: ${e.message}`);
  console.log(`${passes} passed, ${failures} failed`);
  process.exit(1);
}
const stats = reader.statistics;
check(stats !== undefined, "summary has a statistics record");
check(reader.chunkIndexes.length > 0, `summary has chunk indexes (${reader.chunkIndexes.length})`);
const compressions = [...new Set(reader.chunkIndexes.map((c) => c.compression))];
check(compressions.every((c) => c === "zstd" || c === ""), `chunk compression ${JSON.stringify(compressions)} is "zstd" or ""`);

// Metadata first: the deployment period is used for the log time check.
const metadata = new Map();
for await (const m of reader.readMetadata()) metadata.set(m.name, m.metadata);
const attachments = new Map();
for await (const a of reader.readAttachments()) attachments.set(a.name, a);
const deployment = metadata.get("foothold.deployment");
const period = deployment ? Number(deployment.get("period")) : NaN;

// Schemas and channels
const decoders = new Map(); // channel id -> state
for (const [id, schema] of reader.schemasById) {
  const text = new TextDecoder().decode(schema.data);
  if (schema.encoding !== "omgidl") {
    fail(`schema ${id} "${schema.name}": encoding "${schema.encoding}", expected "omgidl"`);
    continue;
  }
  try {
    const defs = parseIDL(text);
    const reader_ = new MessageReader(schema.name, defs);
    const writer = new MessageWriter(schema.name, defs, { kind: 1 });
    const root = defs.find((d) => d.name === schema.name);
    schema.decoder = { reader: reader_, writer, fields: new Set(root.definitions.map((d) => d.name)) };
    ok(`schema ${id} "${schema.name}": omgidl, ${text.length} chars, parsed (${defs.length} definitions)`);
  } catch (e) {
    fail(`schema ${id} "${schema.name}": ${e.message}`);
  }
  if (/^\s*#/m.test(text)) fail(`schema ${id} "${schema.name}": has preprocessor lines`);
}
for (const [id, channel] of reader.channelsById) {
  const schema = reader.schemasById.get(channel.schemaId);
  check(channel.messageEncoding === "cdr", `channel ${id} "${channel.topic}" (${schema?.name}): message encoding "${channel.messageEncoding}"`);
  decoders.set(id, {
    channel,
    schema,
    decoder: schema?.decoder,
    count: 0,
    bytes: 0,
    lastLogTime: -1n,
    firstLogTime: undefined,
    logTimeHash: 0,
  });
}

const walkingStatusChannel = [...decoders.values()].find((d) => d.schema?.name === "foothold::msg::WalkingStatus");
const robotStateChannel = [...decoders.values()].find((d) => d.schema?.name === "foothold::msg::RobotState");
const walkingStatusByTime = new Map();
const jointPositionSizes = new Set();

/** Order-sensitive hash of the log times (to compare the two reads). */
const hashLogTime = (h, t) => (Math.imul(h ^ Number(t & 0xffffffffn), 16777619) + Number(t >> 32n)) | 0;

let total = 0, roundtripped = 0, trailingPadding = 0;
const t0 = Date.now();
for await (const message of reader.readMessages()) {
  total++;
  const d = decoders.get(message.channelId);
  if (!d) {
    problem("unknown channel", `message on channel ${message.channelId}`);
    continue;
  }
  d.count++;
  d.bytes += message.data.byteLength;
  d.logTimeHash = hashLogTime(d.logTimeHash, message.logTime);
  if (d.firstLogTime === undefined) d.firstLogTime = message.logTime;
  if (message.logTime <= d.lastLogTime)
    problem("log time not increasing", `"${d.channel.topic}" message ${d.count}: ${message.logTime} after ${d.lastLogTime}`);
  d.lastLogTime = message.logTime;
  const data = message.data;
  if (data.byteLength < 4 || data[0] !== 0 || data[1] !== 1 || data[2] !== 0 || data[3] !== 0)
    problem("encapsulation", `"${d.channel.topic}" message ${d.count}: header ${Buffer.from(data.subarray(0, 4)).toString("hex")}, expected 00010000 (CDR little endian)`);
  if (!d.decoder) continue;
  let decoded;
  try {
    decoded = d.decoder.reader.readMessage(data);
  } catch (e) {
    problem("decode", `"${d.channel.topic}" message ${d.count}: ${e.message}`);
    continue;
  }
  if (!args["no-roundtrip"]) {
    let again;
    try {
      again = d.decoder.writer.writeMessage(decoded);
    } catch (e) {
      problem("re-encode", `"${d.channel.topic}" message ${d.count}: ${e.message}`);
    }
    if (again) {
      const n = again.byteLength;
      const extra = data.subarray(n);
      const same = data.byteLength >= n && Buffer.compare(Buffer.from(data.subarray(4, n)), Buffer.from(again.subarray(4))) === 0;
      if (same && extra.byteLength === 0) roundtripped++;
      else if (same && extra.byteLength < 4 && extra.every((b) => b === 0)) {
        roundtripped++;
        trailingPadding++;
      } else {
        let at = 4;
        while (at < Math.min(n, data.byteLength) && data[at] === again[at]) at++;
        problem("round trip", `"${d.channel.topic}" message ${d.count}: ${data.byteLength} bytes, re-encoded ${n} bytes, first difference at byte ${at}`);
      }
    }
  }
  if (d.decoder.fields.has("sim_time")) {
    const simTime = decoded.sim_time;
    if (!(Math.abs(Number(message.logTime) * 1e-9 - simTime) <= 1e-6))
      problem("log time vs sim_time", `"${d.channel.topic}" message ${d.count}: log_time ${message.logTime} ns, sim_time ${simTime} s`);
  }
  if (d.decoder.fields.has("tick") && Number.isFinite(period) && period > 0) {
    const expected = Number(decoded.tick) * period * 1e9;
    if (!(Math.abs(Number(message.logTime) - expected) <= Math.max(1000, expected * 1e-12)))
      problem("log time vs tick * period", `"${d.channel.topic}" message ${d.count}: log_time ${message.logTime} ns, tick ${decoded.tick} * ${period} s`);
  }
  if (d === robotStateChannel) jointPositionSizes.add(decoded.joint_position.length);
  if (d === walkingStatusChannel && args.csv) {
    const key = decoded.sim_time.toFixed(6);
    const foot = (f) => ({ mode: f.mode, contact_points: f.contact_points, measured: Array.from(f.measured.position), reference: Array.from(f.reference.position) });
    walkingStatusByTime.set(key, {
      sim_time: decoded.sim_time,
      walking: decoded.walking,
      com_measured: Array.from(decoded.com_measured),
      com_reference: Array.from(decoded.com_reference),
      left: foot(decoded.left),
      right: foot(decoded.right),
      counters: [decoded.steps, decoded.one_point_landings, decoded.two_point_landings, decoded.patch_landings, decoded.rejected_contacts, decoded.stale_references].map(Number),
    });
  }
}
const seconds = (Date.now() - t0) / 1000;
for (const d of decoders.values())
  console.log(`     channel "${d.channel.topic}" (${d.schema?.name}): ${d.count} messages, ${d.bytes} bytes, log time ${d.firstLogTime ?? "-"} .. ${d.count ? d.lastLogTime : "-"} ns`);
for (const kind of ["unknown channel", "log time not increasing", "encapsulation", "decode", "re-encode", "round trip", "log time vs sim_time", "log time vs tick * period"]) {
  const n = problems.get(kind) ?? 0;
  const what = {
    "unknown channel": "every message is on a known channel",
    "log time not increasing": "log times strictly increase on every channel",
    encapsulation: "every message starts with the CDR little-endian encapsulation 00 01 00 00",
    decode: `every message decodes (${total} messages in ${seconds.toFixed(1)} s)`,
    "re-encode": "every decoded message encodes again",
    "round trip": `every message re-encodes to its own bytes (${roundtripped} of ${total}${trailingPadding ? `, ${trailingPadding} with trailing zero padding` : ""})`,
    "log time vs sim_time": "log_time = sim_time (1 us) on every message with a sim_time",
    "log time vs tick * period": Number.isFinite(period) ? `log_time = tick * ${period} s on every message with a tick` : "log_time = tick * period (not checked: no foothold.deployment period)",
  }[kind];
  if (kind === "round trip" && args["no-roundtrip"]) continue;
  if (kind === "re-encode" && args["no-roundtrip"]) continue;
  if (n) fail(`${what}: ${n} problem(s)`);
  else ok(what);
}

// ---------------------------------------------------------------------------------------------
// Statistics
if (stats) {
  check(stats.messageCount === BigInt(total), `statistics message count ${stats.messageCount} = messages read ${total}`);
  for (const d of decoders.values()) {
    const expected = stats.channelMessageCounts.get(d.channel.id) ?? 0n;
    check(expected === BigInt(d.count), `statistics count of "${d.channel.topic}" ${expected} = read ${d.count}`);
  }
  const starts = [...decoders.values()].filter((d) => d.count).map((d) => d.firstLogTime);
  const ends = [...decoders.values()].filter((d) => d.count).map((d) => d.lastLogTime);
  if (starts.length) {
    const min = starts.reduce((a, b) => (b < a ? b : a));
    const max = ends.reduce((a, b) => (b > a ? b : a));
    check(stats.messageStartTime === min && stats.messageEndTime === max, `statistics time range ${stats.messageStartTime} .. ${stats.messageEndTime} ns = read ${min} .. ${max}`);
  }
  check(stats.schemaCount === reader.schemasById.size, `statistics schema count ${stats.schemaCount} = ${reader.schemasById.size}`);
  check(stats.channelCount === reader.channelsById.size, `statistics channel count ${stats.channelCount} = ${reader.channelsById.size}`);
  check(stats.chunkCount === reader.chunkIndexes.length, `statistics chunk count ${stats.chunkCount} = chunk indexes ${reader.chunkIndexes.length}`);
  check(stats.attachmentCount === attachments.size, `statistics attachment count ${stats.attachmentCount} = attachments ${attachments.size}`);
  check(stats.metadataCount === metadata.size, `statistics metadata count ${stats.metadataCount} = metadata records ${metadata.size}`);
}

// ---------------------------------------------------------------------------------------------
// Streaming read
{
  const stream = new McapStreamReader({ decompressHandlers });
  const counts = new Map();
  let records = 0, streamMetadata = 0, streamAttachments = 0, error;
  try {
    for (let at = 0; at < file.byteLength; at += 1 << 20) {
      stream.append(file.subarray(at, Math.min(file.byteLength, at + (1 << 20))));
      for (let r; (r = stream.nextRecord()); ) {
        records++;
        if (r.type === "Message") {
          const c = counts.get(r.channelId) ?? { count: 0, bytes: 0, hash: 0 };
          c.count++;
          c.bytes += r.data.byteLength;
          c.hash = hashLogTime(c.hash, r.logTime);
          counts.set(r.channelId, c);
        } else if (r.type === "Metadata") streamMetadata++;
        else if (r.type === "Attachment") streamAttachments++;
      }
    }
  } catch (e) {
    error = e;
  }
  if (error) fail(`streaming read: ${error.message}`);
  else check(stream.done(), `streaming read: ${records} records, ends with the footer`);
  let same = true;
  for (const d of decoders.values()) {
    const c = counts.get(d.channel.id) ?? { count: 0, bytes: 0, hash: 0 };
    if (c.count !== d.count || c.bytes !== d.bytes || c.hash !== d.logTimeHash) {
      same = false;
      console.log(`     "${d.channel.topic}": streamed ${c.count} messages / ${c.bytes} bytes, indexed ${d.count} / ${d.bytes}`);
    }
  }
  check(same && [...counts.keys()].every((id) => decoders.has(id)), "streaming read: same messages as the indexed read (count, bytes, log times per channel)");
  check(streamMetadata === metadata.size && streamAttachments === attachments.size, `streaming read: ${streamMetadata} metadata, ${streamAttachments} attachments (indexed: ${metadata.size}, ${attachments.size})`);
}

// ---------------------------------------------------------------------------------------------
// Viewer metadata (written by `foothold view`; a plain recording may have none)
const viewer = metadata.get("foothold.viewer");
if (!robotStateChannel) fail("a channel of schema foothold::msg::RobotState");
else ok(`robot state channel "${robotStateChannel.channel.topic}" (${robotStateChannel.count} messages)`);
if (deployment) {
  const keys = ["name", "period", "mode", "duration"];
  check(keys.every((k) => deployment.has(k)), `foothold.deployment has ${keys.join(", ")}: ${JSON.stringify(Object.fromEntries(deployment))}`);
  check(Number(deployment.get("period")) > 0, `foothold.deployment period ${deployment.get("period")} s is a positive number`);
} else console.log("     no foothold.deployment metadata");
if (viewer) {
  const parse = (key) => {
    try {
      return JSON.parse(viewer.get(key));
    } catch (e) {
      fail(`foothold.viewer ${key}: not JSON (${e.message})`);
      return undefined;
    }
  };
  const names = parse("joint_names");
  if (names !== undefined) {
    check(Array.isArray(names) && names.every((n) => typeof n === "string"), `foothold.viewer joint_names: array of ${names?.length} strings`);
    if (robotStateChannel)
      check(jointPositionSizes.size === 1 && jointPositionSizes.has(names.length), `joint_position size ${[...jointPositionSizes].join("/")} = ${names.length} joint names`);
  }
  const terrain = parse("terrain");
  if (terrain !== undefined) {
    const num = (a, n) => Array.isArray(a) && a.length === n && a.every(Number.isFinite);
    check(Array.isArray(terrain) && terrain.every((b) => num(b.center, 3) && num(b.size, 3) && num(b.quaternion, 4)), `foothold.viewer terrain: ${terrain?.length} boxes {center[3], size[3], quaternion[4]}`);
  }
  const urdfName = viewer.get("urdf");
  const urdf = attachments.get(urdfName);
  check(urdf !== undefined, `foothold.viewer urdf "${urdfName}" names an attachment`);
  if (urdf) {
    const text = new TextDecoder().decode(urdf.data);
    check(urdf.mediaType === "application/xml" && /<robot[\s>]/.test(text), `attachment "${urdfName}": ${urdf.mediaType}, ${text.length} chars of URDF`);
    const meshes = [...text.matchAll(/<mesh\s[^>]*filename\s*=\s*"([^"]*)"/g)].map((m) => m[1]);
    if (meshes.length) {
      const have = meshes.filter((m) => attachments.has(m));
      console.log(`     URDF meshes: ${meshes.length}, ${have.length} attached${have.length < meshes.length ? ` (missing, not drawn: ${[...new Set(meshes.filter((m) => !attachments.has(m)))].slice(0, 5).join(", ")}${meshes.length - have.length > 5 ? ", ..." : ""})` : ""}`);
    }
    if (names) {
      const declared = new Set([...text.matchAll(/<joint\s[^>]*name\s*=\s*"([^"]*)"/g)].map((m) => m[1]));
      const missing = names.filter((n) => !declared.has(n));
      check(missing.length === 0, `every joint name is a URDF joint${missing.length ? ` (not found: ${missing.join(", ")})` : ""}`);
    }
  }
  check(viewer.has("title"), `foothold.viewer title "${viewer.get("title") ?? ""}"`);
} else console.log("     no foothold.viewer metadata (`foothold view` adds it)");

// ---------------------------------------------------------------------------------------------
// Walk recorder CSV
if (args.csv) {
  const lines = fs.readFileSync(args.csv, "utf8").split("\n").filter((l) => l.trim());
  const header = lines.shift().split(",");
  const col = (name) => {
    const i = header.indexOf(name);
    if (i < 0) throw new Error(`CSV ${args.csv}: no column ${name}`);
    return i;
  };
  const vec = (prefix) => ["x", "y", "z"].map((a) => col(`${prefix}_${a}_m`));
  const columns = {
    com_measured: vec("com"), com_reference: vec("com_ref"),
    left_measured: vec("left"), left_reference: vec("left_ref"),
    right_measured: vec("right"), right_reference: vec("right_ref"),
  };
  const modeNames = ["support", "swing", "landing"];
  const counterColumns = ["steps", "one_point_landings", "two_point_landings", "patch_landings", "rejected_contacts", "stale_references"].map(col);
  const maxErr = Object.fromEntries(Object.keys(columns).map((k) => [k, { abs: 0, rel: 0 }]));
  let matched = 0, unmatched = 0, values = 0, mismatches = 0;
  const samples = [];
  const pick = new Set([0, Math.floor(lines.length / 2), lines.length - 1]);
  const tolerance = (v) => 1e-8 * Math.abs(v) + 1e-300;
  lines.forEach((line, row) => {
    const cells = line.split(",");
    const t = Number(cells[col("t_s")]);
    const m = walkingStatusByTime.get(t.toFixed(6));
    if (!m) {
      unmatched++;
      if (unmatched <= 3) console.log(`     CSV row ${row + 2} (t = ${cells[0]} s): no WalkingStatus message of that sim_time`);
      return;
    }
    matched++;
    const mine = {
      com_measured: m.com_measured, com_reference: m.com_reference,
      left_measured: m.left.measured, left_reference: m.left.reference,
      right_measured: m.right.measured, right_reference: m.right.reference,
    };
    const bad = [];
    if (Math.abs(m.sim_time - t) > 5e-7) bad.push(`t ${cells[0]} vs sim_time ${m.sim_time}`);
    for (const [key, cols] of Object.entries(columns))
      cols.forEach((c, k) => {
        values++;
        const csv = Number(cells[c]), v = mine[key][k];
        const abs = Math.abs(csv - v);
        maxErr[key].abs = Math.max(maxErr[key].abs, abs);
        if (v !== 0) maxErr[key].rel = Math.max(maxErr[key].rel, abs / Math.abs(v));
        if (!(abs <= tolerance(v))) bad.push(`${header[c]} CSV ${cells[c]} vs MCAP ${v}`);
      });
    const discrete = [
      ["left_mode", modeNames[m.left.mode]], ["right_mode", modeNames[m.right.mode]],
      ["left_contact_points", String(m.left.contact_points)], ["right_contact_points", String(m.right.contact_points)],
      ["walking", m.walking ? "1" : "0"],
    ];
    for (const [name, v] of discrete) {
      values++;
      if (cells[col(name)] !== v) bad.push(`${name} CSV ${cells[col(name)]} vs MCAP ${v}`);
    }
    counterColumns.forEach((c, k) => {
      values++;
      if (Number(cells[c]) !== m.counters[k]) bad.push(`${header[c]} CSV ${cells[c]} vs MCAP ${m.counters[k]}`);
    });
    if (bad.length) {
      mismatches++;
      if (mismatches <= 5) console.log(`     CSV row ${row + 2} (t = ${cells[0]} s): ${bad.slice(0, 4).join("; ")}`);
    }
    if (pick.has(row))
      samples.push(`t = ${cells[0]} s: CoM measured CSV (${columns.com_measured.map((c) => cells[c]).join(", ")}) MCAP (${m.com_measured.map((v) => v.toPrecision(9)).join(", ")}); right foot x CSV ${cells[columns.right_measured[0]]} MCAP ${m.right.measured[0].toPrecision(9)}; modes ${cells[col("left_mode")]}/${cells[col("right_mode")]}`);
  });
  for (const s of samples) console.log(`     ${s}`);
  for (const [key, e] of Object.entries(maxErr)) console.log(`     ${key}: max |CSV - MCAP| ${e.abs.toExponential(2)} m, max relative ${e.rel.toExponential(2)}`);
  check(lines.length > 0 && matched > 0, `CSV ${args.csv}: ${lines.length} rows, ${matched} matched a WalkingStatus message by sim_time`);
  check(unmatched <= maxUnmatched, `CSV rows without a WalkingStatus message of their time: ${unmatched} (at most ${maxUnmatched})`);
  check(mismatches === 0, `CSV against MCAP: ${values} values of ${matched} rows (CoM, feet x/y/z measured and reference, modes, contact points, walking, counters) within a relative 1e-8${mismatches ? `: ${mismatches} rows differ` : ""}`);
}

console.log(`${passes} passed, ${failures} failed`);
process.exit(failures ? 1 : 0);
