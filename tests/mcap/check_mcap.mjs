#!/usr/bin/env node
// Independent check of a walkerd MCAP recording (issue 23; the contract: docs/telemetry.md,
// "MCAP recordings"). Reads the file with the MCAP project's own TypeScript reader (@mcap/core):
// McapStreamReader always (front to back, the path for a file cut by SIGKILL), McapIndexedReader
// when the file is complete (summary, chunk index, seeking). zstd chunks through fzstd, every
// message validated against its channel's JSON Schema with ajv (draft-07), then against the
// contract's own field lists, the CSV export, the IMU sequence and the metadata records.
//
// Usage: check_mcap.mjs FILE.mcap [--csv FILE.csv] [--expect-imu N] [--expect-cycles N]
//                      [--allow-truncated] [--json]
// Exit 0: all good; 1: problems, one line each on stderr; 2: bad usage or unreadable file.

import fs from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress as zstdDecompress } from "fzstd";
import Ajv from "ajv";

const USAGE =
  "usage: check_mcap.mjs FILE.mcap [--csv FILE.csv] [--expect-imu N] [--expect-cycles N] " +
  "[--allow-truncated] [--json]";

// ---- the contract (docs/telemetry.md, "MCAP recordings (issue 23)") ----------------------------
const CHANNELS = {
  "/walker/cycle": { schema: "walker.CycleRecord", required: true },
  "/walker/imu": {
    schema: "walker.ImuSample",
    required: true,
    fields: ["seq", "t_s", "ax", "ay", "az", "gx", "gy", "gz", "roll", "pitch", "yaw"],
  },
  "/walker/events": {
    schema: "walker.Event",
    fields: ["t_s", "kind", "text"],
    optional: ["from", "to", "cause", "command", "result", "refused_by", "tier", "p_fall", "sources"],
  },
  "/walker/commands": {
    schema: "walker.Command",
    fields: ["t_s", "seq", "command", "result", "refused_by"],
  },
  "/walker/reloads": {
    schema: "walker.Reload",
    fields: ["t_s", "result"],
    optional: ["applied", "needs_restart", "error"],
  },
  "/walker/marks": { schema: "walker.Mark", fields: ["t_s", "at_s", "label", "patient_id"] },
};
const EVENT_KINDS = ["transition", "refused", "fall_onset", "learned", "risk_tier"];
const TIERS = ["none", "CAUTION", "FALL_GUARD"];
const MARK_LABELS = ["fall", "near-fall", "no-fall"];
const METADATA = {
  walkerd: ["version", "started_utc", "source", "config_path", "loop_rate_hz", "imu_rate_hz",
    "walker_id", "patient_id", "clock"],
  config: ["toml"],
  fall_model: ["file", "crc32", "format_version", "model_rate_hz", "guard_threshold",
    "caution_threshold", "enabled"],
  imu_mounting: ["axis_map", "mount_rpy_rad"],
};
const OPCODES = {
  0x01: "Header", 0x02: "Footer", 0x03: "Schema", 0x04: "Channel", 0x05: "Message", 0x06: "Chunk",
  0x07: "MessageIndex", 0x08: "ChunkIndex", 0x09: "Attachment", 0x0a: "AttachmentIndex",
  0x0b: "Statistics", 0x0c: "Metadata", 0x0d: "MetadataIndex", 0x0e: "SummaryOffset",
  0x0f: "DataEnd",
};
const MAGIC = [0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a];
const MAX_LINES_PER_KIND = 20;

// ---- arguments ---------------------------------------------------------------------------------
function usage(msg, showUsage = true) {
  process.stderr.write(`check_mcap: ${msg}\n${showUsage ? USAGE + "\n" : ""}`);
  process.exit(2);
}
function parseArgs(argv) {
  const o = { file: null, csv: null, expectImu: null, expectCycles: null, allowTruncated: false, json: false };
  const count = (name, v) => {
    if (v === undefined || !/^\d+$/.test(v)) usage(`${name} needs a count (a non-negative integer)`);
    return Number(v);
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--csv") {
      o.csv = argv[++i];
      if (!o.csv) usage("--csv needs a file");
    } else if (a === "--expect-imu") o.expectImu = count(a, argv[++i]);
    else if (a === "--expect-cycles") o.expectCycles = count(a, argv[++i]);
    else if (a === "--allow-truncated") o.allowTruncated = true;
    else if (a === "--json") o.json = true;
    else if (a === "-h" || a === "--help") {
      process.stdout.write(USAGE + "\n");
      process.exit(0);
    } else if (a.startsWith("-")) usage(`unknown option ${a}`);
    else if (o.file === null) o.file = a;
    else usage(`unexpected argument ${a}`);
  }
  if (o.file === null) usage("no MCAP file given");
  return o;
}

// ---- helpers -----------------------------------------------------------------------------------
const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; n++) {
    let c = n;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[n] = c >>> 0;
  }
  return t;
})();
function crc32(bytes) {
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}
const nsToS = (ns) => Number(ns) / 1e9;
const fmtS = (ns) => `${nsToS(ns).toFixed(9)} s`;
const utf8 = new TextDecoder("utf-8", { fatal: true });
const isNum = (v) => typeof v === "number" && Number.isFinite(v);
const isStr = (v) => typeof v === "string";
const isStrList = (v) => Array.isArray(v) && v.every(isStr);
const typeName = (v) => (v === null ? "null" : Array.isArray(v) ? "array" : typeof v);

class Problems {
  constructor() {
    this.lines = [];
    this.perKind = new Map();
  }
  add(kind, line) {
    const n = (this.perKind.get(kind) ?? 0) + 1;
    this.perKind.set(kind, n);
    if (n <= MAX_LINES_PER_KIND) this.lines.push(line);
  }
  get count() {
    let n = 0;
    for (const v of this.perKind.values()) n += v;
    return n;
  }
  finish() {
    for (const [kind, n] of this.perKind) {
      if (n > MAX_LINES_PER_KIND) this.lines.push(`${n - MAX_LINES_PER_KIND} more problem(s) of the kind "${kind}" not listed`);
    }
    return this.lines;
  }
}

// CSV of the telemetry export: a header of field names, then numbers only (no quoting).
function readCsv(path, problems) {
  let text;
  try {
    text = fs.readFileSync(path, "utf8");
  } catch (e) {
    usage(`cannot read ${path}: ${e.message}`, false);
  }
  const lines = text.split("\n");
  if (lines.length && lines[lines.length - 1] === "") lines.pop();
  const strip = (l) => (l.endsWith("\r") ? l.slice(0, -1) : l);
  if (!lines.length) {
    problems.add("csv", `${path}: empty CSV (no header)`);
    return { header: [], rows: [] };
  }
  const header = strip(lines[0]).split(",");
  const rows = [];
  for (let i = 1; i < lines.length; i++) {
    const cells = strip(lines[i]).split(",");
    if (cells.length !== header.length) {
      problems.add("csv", `${path}: row ${i - 1} (line ${i + 1}) has ${cells.length} cells, the header ${header.length}`);
    }
    rows.push(cells);
  }
  return { header, rows };
}
const NONFINITE = new Set(["nan", "-nan", "+nan", "inf", "-inf", "+inf", "infinity", "-infinity", "+infinity"]);

// Top-level framing of the file, independent of @mcap/core: [start, end) of each record, so a
// problem names the offset of the record it is in, and a truncated tail is measured exactly.
function frame(u8) {
  const size = u8.length;
  const dv = new DataView(u8.buffer, u8.byteOffset, u8.byteLength);
  const pieces = [{ start: 0, end: Math.min(8, size), kind: "magic" }];
  let pos = 8;
  let partial = null;
  let zeroTail = null;
  while (pos < size) {
    if (size - pos < 9) {
      partial = { start: pos, end: size, opcode: size - pos >= 1 ? u8[pos] : null, declared: null };
      break;
    }
    const opcode = u8[pos];
    const len = dv.getBigUint64(pos + 1, true);
    // A power cut can leave the file's last blocks zero-filled: a truncation, not 9-byte records.
    if (opcode === 0 && u8.subarray(pos).every((b) => b === 0)) {
      zeroTail = { start: pos, bytes: size - pos };
      break;
    }
    const end = BigInt(pos) + 9n + len;
    if (end > BigInt(size)) {
      partial = { start: pos, end: size, opcode, declared: 9n + len };
      break;
    }
    pieces.push({ start: pos, end: Number(end), kind: "record", opcode });
    pos = Number(end);
    if (opcode === 0x02) {
      if (pos < size) pieces.push({ start: pos, end: size, kind: "trailer" });
      pos = size;
    }
  }
  return { pieces, partial, zeroTail };
}
const opName = (op) => (op == null ? "?" : `${OPCODES[op] ?? "unknown"} (opcode 0x${op.toString(16).padStart(2, "0")})`);

// ---- main --------------------------------------------------------------------------------------
async function main() {
  const opt = parseArgs(process.argv.slice(2));
  let buf;
  try {
    buf = fs.readFileSync(opt.file);
  } catch (e) {
    usage(`cannot read ${opt.file}: ${e.message}`, false);
  }
  const u8 = new Uint8Array(buf.buffer, buf.byteOffset, buf.byteLength);
  const size = u8.length;
  const P = new Problems();
  const F = opt.file;

  const decompressHandlers = {
    zstd: (data, uncompressedSize) => {
      const out = zstdDecompress(data);
      if (BigInt(out.length) !== uncompressedSize) {
        throw new Error(`zstd data decompressed to ${out.length} bytes, the chunk says ${uncompressedSize}`);
      }
      return out;
    },
  };

  const csv = opt.csv ? readCsv(opt.csv, P) : null;
  const ajv = new Ajv({ strict: false, allErrors: false, validateFormats: false });

  // Complete files: the indexed reader first, so the seek test's window is known while streaming.
  const looksComplete =
    size >= 16 && MAGIC.every((b, i) => u8[size - 8 + i] === b) && MAGIC.every((b, i) => u8[i] === b);
  let indexed = null;
  let seek = null;
  if (looksComplete) {
    const readable = {
      size: async () => BigInt(size),
      read: async (offset, length) => {
        const a = Number(offset);
        const b = a + Number(length);
        if (offset < 0n || b > size) throw new Error(`read of ${length} bytes at offset ${offset} is past the end (${size} bytes)`);
        return u8.subarray(a, b);
      },
    };
    try {
      indexed = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    } catch (e) {
      P.add("indexed", `${F}: McapIndexedReader: ${e.message}`);
    }
    if (indexed && indexed.chunkIndexes.length) {
      let t0 = null;
      let t1 = null;
      for (const c of indexed.chunkIndexes) {
        if (t0 === null || c.messageStartTime < t0) t0 = c.messageStartTime;
        if (t1 === null || c.messageEndTime > t1) t1 = c.messageEndTime;
      }
      const third = (t1 - t0) / 3n;
      seek = { startTime: t0 + third, endTime: t1 - third, streamKeys: [], imuTopicKeys: [] };
    }
  }

  // ---- the stream reader, record by record -----------------------------------------------------
  const { pieces, partial, zeroTail } = frame(u8);
  const reader = new McapStreamReader({ includeChunks: true, decompressHandlers, validateCrcs: true });
  const schemas = new Map(); // id -> Schema
  const channels = new Map(); // id -> Channel
  const validators = new Map(); // schema id -> validate fn | null
  const counts = Object.create(null);
  const metadata = new Map(); // name -> Map
  const chunks = []; // {offset, length, compression, compressed, uncompressed, start, end, msgMin, msgMax, messages}
  const compression = Object.create(null);
  const lastLogTime = new Map(); // channel id -> bigint
  let header = null;
  let dataEnd = null;
  let footer = null;
  let total = 0;
  let firstLog = null;
  let lastLog = null;
  let expectedImuSeq = 0;
  let imuFirstSeq = null;
  let imuLastSeq = null;
  let imuGaps = 0;
  let cycleIndex = 0;
  let csvHeaderChecked = false;
  let stoppedAt = null; // offset of the record the reader failed in
  let readEnd = 8; // end of the last record read completely

  const checkMessage = (msg, where) => {
    const ch = channels.get(msg.channelId);
    const topic = ch.topic;
    const n = counts[topic] ?? 0;
    counts[topic] = n + 1;
    total++;
    const loc = `${topic} message #${n} (log_time ${fmtS(msg.logTime)}, ${where})`;
    if (firstLog === null || msg.logTime < firstLog) firstLog = msg.logTime;
    if (lastLog === null || msg.logTime > lastLog) lastLog = msg.logTime;
    const prev = lastLogTime.get(msg.channelId);
    if (prev !== undefined && msg.logTime < prev) {
      P.add("order", `${F}: ${loc}: log_time goes back from ${fmtS(prev)}`);
    }
    lastLogTime.set(msg.channelId, msg.logTime);
    if (msg.publishTime !== msg.logTime) {
      P.add("time", `${F}: ${loc}: publish_time ${msg.publishTime} differs from log_time ${msg.logTime}`);
    }
    let text;
    let obj;
    try {
      text = utf8.decode(msg.data);
      obj = JSON.parse(text);
    } catch (e) {
      P.add("json", `${F}: ${loc}: not JSON: ${e.message}`);
      return;
    }
    if (seek && msg.logTime >= seek.startTime && msg.logTime <= seek.endTime) {
      const key = `${topic}|${msg.logTime}|${crc32(msg.data)}|${msg.data.length}`;
      seek.streamKeys.push(key);
      if (topic === "/walker/imu") seek.imuTopicKeys.push(key);
    }
    const validate = validators.get(ch.schemaId);
    if (validate && !validate(obj)) {
      const e = validate.errors[0];
      P.add("schema", `${F}: ${loc}: fails its schema ${schemas.get(ch.schemaId).name}: ${e.instancePath || "/"} ${e.message}`);
    }
    if (obj === null || typeof obj !== "object" || Array.isArray(obj)) {
      P.add("contract", `${F}: ${loc}: not a JSON object`);
      return;
    }
    // The contract's own field lists (a lax schema would pass anything).
    const c = CHANNELS[topic];
    if (c && c.fields) {
      const allowed = new Set([...c.fields, ...(c.optional ?? [])]);
      const missing = c.fields.filter((k) => !(k in obj));
      const extra = Object.keys(obj).filter((k) => !allowed.has(k));
      if (missing.length) P.add("contract", `${F}: ${loc}: missing field(s) ${missing.join(", ")}`);
      if (extra.length) P.add("contract", `${F}: ${loc}: field(s) not in the contract: ${extra.join(", ")}`);
    }
    if (!isNum(obj.t_s)) {
      P.add("contract", `${F}: ${loc}: t_s is ${typeName(obj.t_s)}, not a finite number`);
    } else {
      const diff = Number(msg.logTime) - obj.t_s * 1e9;
      if (Math.abs(diff) > 1 + Math.abs(obj.t_s) * 1e9 * 2 ** -52) {
        P.add("time", `${F}: ${loc}: log_time ${msg.logTime} ns is not t_s ${obj.t_s} s in nanoseconds`);
      }
    }
    if (topic === "/walker/imu") {
      const seq = obj.seq;
      if (!Number.isInteger(seq)) {
        P.add("imu", `${F}: ${loc}: seq is ${JSON.stringify(seq)}, not an integer`);
      } else {
        if (imuFirstSeq === null) imuFirstSeq = seq;
        imuLastSeq = seq;
        if (seq !== expectedImuSeq) {
          imuGaps++;
          P.add("imu", `${F}: ${loc}: seq ${seq}, expected ${expectedImuSeq}` +
            (seq > expectedImuSeq ? ` (${seq - expectedImuSeq} sample(s) missing)` : " (repeated or out of order)"));
        }
        expectedImuSeq = seq + 1;
      }
      for (const k of ["ax", "ay", "az", "gx", "gy", "gz", "roll", "pitch", "yaw"]) {
        if (k in obj && !isNum(obj[k])) P.add("contract", `${F}: ${loc}: ${k} is ${JSON.stringify(obj[k])}, not a finite number`);
      }
    } else if (topic === "/walker/cycle") {
      for (const [k, v] of Object.entries(obj)) {
        if (v !== null && typeof v !== "number") P.add("contract", `${F}: ${loc}: ${k} is ${typeName(v)}, not a number or null`);
      }
      if (csv) compareCycle(obj, cycleIndex, loc);
      cycleIndex++;
    } else if (topic === "/walker/events") {
      if (!EVENT_KINDS.includes(obj.kind)) P.add("contract", `${F}: ${loc}: kind ${JSON.stringify(obj.kind)} is not one of ${EVENT_KINDS.join(", ")}`);
      if ("text" in obj && !isStr(obj.text)) P.add("contract", `${F}: ${loc}: text is not a string`);
      const need = obj.kind === "transition" ? ["from", "to", "cause"]
        : obj.kind === "refused" ? ["command", "result", "refused_by"]
          : obj.kind === "risk_tier" ? ["tier", "p_fall", "sources"] : [];
      if (obj.kind === "transition" && obj.to === "FALL_GUARD") need.push("tier", "p_fall", "sources");
      const missing = need.filter((k) => !(k in obj));
      if (missing.length) P.add("contract", `${F}: ${loc}: a ${obj.kind} event without ${missing.join(", ")}`);
      if ("tier" in obj && !TIERS.includes(obj.tier)) P.add("contract", `${F}: ${loc}: tier ${JSON.stringify(obj.tier)} is not one of ${TIERS.join(", ")}`);
      if ("p_fall" in obj && !(isNum(obj.p_fall) && obj.p_fall >= 0 && obj.p_fall <= 1)) P.add("contract", `${F}: ${loc}: p_fall ${JSON.stringify(obj.p_fall)} is not a probability`);
      if ("sources" in obj && !isStrList(obj.sources)) P.add("contract", `${F}: ${loc}: sources is not a list of names`);
    } else if (topic === "/walker/commands") {
      if (!Number.isInteger(obj.seq)) P.add("contract", `${F}: ${loc}: seq ${JSON.stringify(obj.seq)} is not an integer`);
    } else if (topic === "/walker/reloads") {
      if (!["applied", "failed"].includes(obj.result)) P.add("contract", `${F}: ${loc}: result ${JSON.stringify(obj.result)} is not applied or failed`);
      for (const k of ["applied", "needs_restart"]) {
        if (k in obj && !isStrList(obj[k])) P.add("contract", `${F}: ${loc}: ${k} is not a list of keys`);
      }
    } else if (topic === "/walker/marks") {
      if (!MARK_LABELS.includes(obj.label)) P.add("contract", `${F}: ${loc}: label ${JSON.stringify(obj.label)} is not one of ${MARK_LABELS.join(", ")}`);
      if ("at_s" in obj && !isNum(obj.at_s)) P.add("contract", `${F}: ${loc}: at_s is ${typeName(obj.at_s)}, not a finite number`);
    }
  };

  const compareCycle = (obj, i, loc) => {
    if (!csvHeaderChecked) {
      csvHeaderChecked = true;
      const cols = new Set(csv.header);
      const missing = csv.header.filter((k) => !(k in obj));
      const extra = Object.keys(obj).filter((k) => !cols.has(k));
      if (missing.length) P.add("csv", `${F}: ${loc}: CSV column(s) missing from the message: ${missing.join(", ")}`);
      if (extra.length) P.add("csv", `${F}: ${loc}: field(s) that are no CSV column: ${extra.join(", ")}`);
    }
    const row = csv.rows[i];
    if (!row) return; // counted at the end
    for (let j = 0; j < csv.header.length; j++) {
      const col = csv.header[j];
      const cell = row[j] ?? "";
      const v = obj[col];
      if (v === undefined) continue; // reported once above
      let want;
      if (NONFINITE.has(cell.trim().toLowerCase())) want = null;
      else {
        want = cell.trim() === "" ? NaN : Number(cell);
        if (Number.isNaN(want)) {
          P.add("csv", `${opt.csv}: row ${i} column ${col}: ${JSON.stringify(cell)} is not a number`);
          continue;
        }
      }
      if (v !== want) {
        P.add("csv", `${F}: ${loc}: ${col} = ${JSON.stringify(v)}, the CSV row ${i} has ${cell}`);
      }
    }
  };

  const registerSchema = (s, where) => {
    const old = schemas.get(s.id);
    if (old) {
      if (old.name !== s.name || old.encoding !== s.encoding || Buffer.compare(Buffer.from(old.data), Buffer.from(s.data)) !== 0) {
        P.add("schema-record", `${F}: Schema record id ${s.id} (${where}) differs from the earlier one of the same id`);
      }
      return;
    }
    schemas.set(s.id, s);
    if (s.encoding !== "jsonschema") {
      P.add("schema-record", `${F}: schema ${s.id} ${s.name} (${where}): encoding ${JSON.stringify(s.encoding)}, the contract says jsonschema`);
      validators.set(s.id, null);
      return;
    }
    let doc;
    try {
      doc = JSON.parse(utf8.decode(s.data));
    } catch (e) {
      P.add("schema-record", `${F}: schema ${s.id} ${s.name} (${where}): not JSON: ${e.message}`);
      validators.set(s.id, null);
      return;
    }
    if (doc && typeof doc === "object") {
      if (doc.$schema !== undefined && !/^https?:\/\/json-schema\.org\/draft-07\/schema#?$/.test(doc.$schema)) {
        P.add("schema-record", `${F}: schema ${s.id} ${s.name} (${where}): $schema ${doc.$schema}, the contract says draft-07`);
      }
      if (doc.additionalProperties !== false) {
        P.add("schema-record", `${F}: schema ${s.id} ${s.name} (${where}): no additionalProperties: false at the top`);
      }
    }
    try {
      validators.set(s.id, ajv.compile(doc));
    } catch (e) {
      P.add("schema-record", `${F}: schema ${s.id} ${s.name} (${where}): ajv cannot compile it: ${e.message}`);
      validators.set(s.id, null);
    }
  };

  const registerChannel = (c, where) => {
    if (channels.has(c.id)) return; // the reader checks that a repeated record is equal
    channels.set(c.id, c);
    const want = CHANNELS[c.topic];
    if (!want) {
      P.add("channel", `${F}: channel ${c.id} (${where}): topic ${c.topic} is not in the contract`);
    }
    if (c.messageEncoding !== "json") {
      P.add("channel", `${F}: channel ${c.topic} (${where}): message_encoding ${JSON.stringify(c.messageEncoding)}, the contract says json`);
    }
    const s = schemas.get(c.schemaId);
    if (c.schemaId === 0 || !s) {
      P.add("channel", `${F}: channel ${c.topic} (${where}): schema id ${c.schemaId} has no Schema record before it`);
    } else if (want && s.name !== want.schema) {
      P.add("channel", `${F}: channel ${c.topic} (${where}): schema ${JSON.stringify(s.name)}, the contract says ${want.schema}`);
    }
  };

  let chunk = null;
  const finishChunk = () => {
    if (!chunk) return;
    if (chunk.messages > 0 && (chunk.msgMin !== chunk.start || chunk.msgMax !== chunk.end)) {
      P.add("chunk", `${F}: chunk at offset ${chunk.offset}: message_start/end_time ${chunk.start}..${chunk.end}, its messages span ${chunk.msgMin}..${chunk.msgMax}`);
    }
    chunk = null;
  };

  outer: for (const piece of [...pieces, ...(partial ? [{ ...partial, kind: "partial" }] : [])]) {
    if (reader.done()) {
      P.add("trailer", `${F}: ${piece.end - piece.start} byte(s) after the closing magic, at offset ${piece.start}`);
      break;
    }
    finishChunk();
    reader.append(u8.subarray(piece.start, piece.end));
    const where = `record at offset ${piece.start}`;
    for (;;) {
      let rec;
      try {
        rec = reader.nextRecord();
      } catch (e) {
        const inChunk = chunk ? `chunk at offset ${chunk.offset}` : `${opName(piece.opcode)} at offset ${piece.start}`;
        P.add("read", `${F}: McapStreamReader: ${inChunk}: ${e.message}`);
        stoppedAt = piece.start;
        break outer;
      }
      if (!rec) break;
      const inner = chunk !== null;
      const w = inner ? `chunk at offset ${chunk.offset}` : where;
      switch (rec.type) {
        case "Header":
          header = rec;
          break;
        case "Schema":
          registerSchema(rec, w);
          break;
        case "Channel":
          registerChannel(rec, w);
          break;
        case "Chunk": {
          compression[rec.compression || "none"] = (compression[rec.compression || "none"] ?? 0) + 1;
          if (rec.compression !== "zstd") {
            P.add("chunk", `${F}: chunk at offset ${piece.start}: compression ${JSON.stringify(rec.compression)}, expected zstd`);
          }
          chunk = {
            offset: piece.start, length: piece.end - piece.start, compression: rec.compression,
            compressed: rec.records.byteLength, uncompressed: rec.uncompressedSize,
            start: rec.messageStartTime, end: rec.messageEndTime, msgMin: null, msgMax: null, messages: 0,
          };
          chunks.push(chunk);
          break;
        }
        case "Message":
          if (chunk) {
            chunk.messages++;
            if (chunk.msgMin === null || rec.logTime < chunk.msgMin) chunk.msgMin = rec.logTime;
            if (chunk.msgMax === null || rec.logTime > chunk.msgMax) chunk.msgMax = rec.logTime;
          }
          checkMessage(rec, inner ? `chunk at offset ${chunk.offset}` : where);
          break;
        case "Metadata":
          if (metadata.has(rec.name)) P.add("metadata", `${F}: metadata ${rec.name} (${w}) appears twice`);
          metadata.set(rec.name, rec.metadata);
          break;
        case "DataEnd":
          dataEnd = { offset: piece.start, crc: rec.dataSectionCrc };
          break;
        case "Footer":
          footer = rec;
          break;
        case "Unknown":
          P.add("unknown", `${F}: ${w}: unknown record opcode 0x${rec.opcode.toString(16).padStart(2, "0")} (${rec.data.byteLength} bytes)`);
          break;
        default:
          break; // MessageIndex, ChunkIndex, Statistics, ...: the indexed reader's part
      }
    }
    if (piece.kind !== "partial") readEnd = piece.end;
  }
  finishChunk();

  // A writer cut off mid-record leaves a known opcode; anything else there is damage.
  if (stoppedAt === null && !reader.done() && partial && partial.declared !== null && !(partial.opcode in OPCODES)) {
    P.add("read", `${F}: record at offset ${partial.start}: opcode 0x${partial.opcode.toString(16).padStart(2, "0")} is no MCAP record ` +
      `and declares ${partial.declared} bytes, past the end of the file (${size} bytes): corrupt, not truncated`);
    stoppedAt = partial.start;
  }
  const complete = reader.done() && stoppedAt === null;
  const truncated = stoppedAt === null && !reader.done();
  let truncation = null;
  if (truncated) {
    const lost = size - readEnd;
    let why;
    if (zeroTail && zeroTail.start === readEnd) why = `${zeroTail.bytes} zero byte(s) from offset ${zeroTail.start}`;
    else if (partial && partial.declared !== null) why = `the ${opName(partial.opcode)} at offset ${partial.start} declares ${partial.declared} bytes, ${partial.end - partial.start} are there`;
    else if (partial) why = `${partial.end - partial.start} byte(s) at offset ${partial.start}, less than a record header`;
    else why = "the file ends after a complete record, with no Footer";
    truncation = { read_up_to_offset: readEnd, unread_bytes: lost, why };
    if (!opt.allowTruncated) {
      P.add("truncated", `${F}: truncated: no footer; read up to offset ${readEnd} of ${size} (${why}); --allow-truncated accepts it`);
    }
  }
  if (!header && stoppedAt === null) P.add("header", `${F}: no Header record`);

  // ---- channels, counts and expectations ------------------------------------------------------
  const topics = new Set([...channels.values()].map((c) => c.topic));
  for (const [topic, c] of Object.entries(CHANNELS)) {
    if (c.required && !topics.has(topic) && stoppedAt === null) P.add("channel", `${F}: no ${topic} channel`);
  }
  const imuCount = counts["/walker/imu"] ?? 0;
  const cycleCount = counts["/walker/cycle"] ?? 0;
  if (opt.expectImu !== null && imuCount !== opt.expectImu) {
    P.add("count", `${F}: /walker/imu: ${imuCount} message(s), expected ${opt.expectImu}`);
  }
  if (opt.expectCycles !== null && cycleCount !== opt.expectCycles) {
    P.add("count", `${F}: /walker/cycle: ${cycleCount} message(s), expected ${opt.expectCycles}`);
  }
  if (csv) {
    const rows = csv.rows.length;
    if (cycleCount > rows) P.add("csv", `${F}: /walker/cycle has ${cycleCount} message(s), ${opt.csv} only ${rows} row(s)`);
    else if (cycleCount < rows && !(truncated && opt.allowTruncated)) {
      P.add("csv", `${F}: /walker/cycle has ${cycleCount} message(s), ${opt.csv} ${rows} row(s)`);
    }
  }

  // ---- metadata ---------------------------------------------------------------------------------
  if (stoppedAt === null) {
    for (const [name, keys] of Object.entries(METADATA)) {
      const m = metadata.get(name);
      if (!m) {
        P.add("metadata", `${F}: no metadata record ${name}` + (truncated ? " before the cut" : ""));
        continue;
      }
      const missing = keys.filter((k) => !m.has(k));
      if (missing.length) P.add("metadata", `${F}: metadata ${name}: missing key(s) ${missing.join(", ")}`);
    }
    const md = (n, k) => metadata.get(n)?.get(k);
    const bad = (n, k, why) => P.add("metadata", `${F}: metadata ${n}.${k} = ${JSON.stringify(md(n, k))}: ${why}`);
    if (md("walkerd", "started_utc") !== undefined &&
      !/^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d+)?(Z|[+-]\d{2}:?\d{2})$/.test(md("walkerd", "started_utc"))) bad("walkerd", "started_utc", "not ISO 8601");
    if (md("walkerd", "source") !== undefined && !["devices", "sim"].includes(md("walkerd", "source"))) bad("walkerd", "source", "not devices or sim");
    for (const k of ["loop_rate_hz", "imu_rate_hz"]) {
      if (md("walkerd", k) !== undefined && !(Number(md("walkerd", k)) > 0)) bad("walkerd", k, "not a positive number");
    }
    if (md("fall_model", "crc32") !== undefined && !/^[0-9a-fA-F]{8}$/.test(md("fall_model", "crc32"))) bad("fall_model", "crc32", "not 8 hex digits");
    const axis = md("imu_mounting", "axis_map");
    if (axis !== undefined) {
      const t = axis.trim().split(/\s+/);
      if (t.length !== 3 || !t.every((x) => /^[+-]?[xyz]$/.test(x)) || new Set(t.map((x) => x.slice(-1))).size !== 3) {
        bad("imu_mounting", "axis_map", "not three signed axes x, y, z (e.g. \"z -x -y\")");
      }
    }
    const rpy = md("imu_mounting", "mount_rpy_rad");
    if (rpy !== undefined) {
      let v = null;
      try {
        v = JSON.parse(rpy);
      } catch {
        /* reported below */
      }
      if (!Array.isArray(v) || v.length !== 3 || !v.every(isNum)) bad("imu_mounting", "mount_rpy_rad", "not [r, p, y] (three numbers)");
    }
  }

  // ---- the indexed reader: summary, chunk index, seeking ---------------------------------------
  const idx = { used: false };
  if (complete && indexed) {
    idx.used = true;
    idx.chunk_indexes = indexed.chunkIndexes.length;
    idx.statistics = indexed.statistics !== undefined;
    idx.metadata_indexes = indexed.metadataIndexes.length;
    const byOffset = new Map(chunks.map((c) => [BigInt(c.offset), c]));
    if (indexed.chunkIndexes.length !== chunks.length) {
      P.add("indexed", `${F}: summary: ${indexed.chunkIndexes.length} ChunkIndex record(s), the file has ${chunks.length} chunk(s)`);
    }
    for (const ci of indexed.chunkIndexes) {
      const c = byOffset.get(ci.chunkStartOffset);
      const at = `ChunkIndex of the chunk at offset ${ci.chunkStartOffset}`;
      if (!c) {
        P.add("indexed", `${F}: ${at}: no chunk starts there`);
        continue;
      }
      const diffs = [];
      if (ci.chunkLength !== BigInt(c.length)) diffs.push(`chunk_length ${ci.chunkLength} (record: ${c.length})`);
      if (ci.compression !== c.compression) diffs.push(`compression ${ci.compression} (chunk: ${c.compression})`);
      if (ci.compressedSize !== BigInt(c.compressed)) diffs.push(`compressed_size ${ci.compressedSize} (chunk: ${c.compressed})`);
      if (ci.uncompressedSize !== c.uncompressed) diffs.push(`uncompressed_size ${ci.uncompressedSize} (chunk: ${c.uncompressed})`);
      if (c.messages && (ci.messageStartTime !== c.msgMin || ci.messageEndTime !== c.msgMax)) {
        diffs.push(`message times ${ci.messageStartTime}..${ci.messageEndTime} (messages: ${c.msgMin}..${c.msgMax})`);
      }
      if (c.messages && ci.messageIndexOffsets.size === 0) diffs.push("no MessageIndex offsets (a viewer cannot seek in it)");
      if (diffs.length) P.add("indexed", `${F}: ${at}: ${diffs.join("; ")}`);
    }
    for (const [id, ch] of channels) {
      const s = indexed.channelsById.get(id);
      if (!s) P.add("indexed", `${F}: summary: no Channel record for ${ch.topic} (id ${id}): a reader that seeks cannot decode it`);
      else if (s.topic !== ch.topic || s.schemaId !== ch.schemaId || s.messageEncoding !== ch.messageEncoding) {
        P.add("indexed", `${F}: summary: Channel ${id} is ${s.topic}/${s.schemaId}/${s.messageEncoding}, the data section says ${ch.topic}/${ch.schemaId}/${ch.messageEncoding}`);
      }
      if (ch.schemaId !== 0 && !indexed.schemasById.get(ch.schemaId)) {
        P.add("indexed", `${F}: summary: no Schema record ${ch.schemaId} (of ${ch.topic})`);
      }
    }
    const st = indexed.statistics;
    if (st) {
      const d = [];
      if (st.messageCount !== BigInt(total)) d.push(`message_count ${st.messageCount} (read: ${total})`);
      if (st.chunkCount !== chunks.length) d.push(`chunk_count ${st.chunkCount} (read: ${chunks.length})`);
      if (st.channelCount !== channels.size) d.push(`channel_count ${st.channelCount} (read: ${channels.size})`);
      if (st.schemaCount !== schemas.size) d.push(`schema_count ${st.schemaCount} (read: ${schemas.size})`);
      if (st.metadataCount !== metadata.size) d.push(`metadata_count ${st.metadataCount} (read: ${metadata.size})`);
      if (total && (st.messageStartTime !== firstLog || st.messageEndTime !== lastLog)) {
        d.push(`message times ${st.messageStartTime}..${st.messageEndTime} (read: ${firstLog}..${lastLog})`);
      }
      for (const [id, ch] of channels) {
        const n = st.channelMessageCounts.get(id) ?? 0n;
        if (n !== BigInt(counts[ch.topic] ?? 0)) d.push(`${ch.topic} count ${n} (read: ${counts[ch.topic] ?? 0})`);
      }
      if (d.length) P.add("indexed", `${F}: Statistics: ${d.join("; ")}`);
    }
    // Metadata through its index equals what the data section holds.
    try {
      const names = [];
      for await (const m of indexed.readMetadata()) {
        names.push(m.name);
        const s = metadata.get(m.name);
        if (!s || s.size !== m.metadata.size || [...m.metadata].some(([k, v]) => s.get(k) !== v)) {
          P.add("indexed", `${F}: metadata ${m.name} through the MetadataIndex differs from the data section's`);
        }
      }
      for (const n of metadata.keys()) if (!names.includes(n)) P.add("indexed", `${F}: summary: no MetadataIndex for metadata ${n}`);
    } catch (e) {
      P.add("indexed", `${F}: McapIndexedReader.readMetadata: ${e.message}`);
    }
    // Every message through the index, then a window in the middle third (and one topic of it).
    try {
      const perTopic = Object.create(null);
      let n = 0;
      for await (const m of indexed.readMessages()) {
        const t = indexed.channelsById.get(m.channelId)?.topic ?? `#${m.channelId}`;
        perTopic[t] = (perTopic[t] ?? 0) + 1;
        n++;
      }
      idx.messages = n;
      const ts = new Set([...Object.keys(perTopic), ...Object.keys(counts)]);
      for (const t of ts) {
        if ((perTopic[t] ?? 0) !== (counts[t] ?? 0)) {
          P.add("indexed", `${F}: readMessages() through the index: ${perTopic[t] ?? 0} ${t} message(s), reading front to back ${counts[t] ?? 0}`);
        }
      }
      if (seek) {
        const keyOf = (m) => `${indexed.channelsById.get(m.channelId)?.topic}|${m.logTime}|${crc32(m.data)}|${m.data.length}`;
        const cmp = async (label, args, want) => {
          const got = [];
          let prev = null;
          for await (const m of indexed.readMessages(args)) {
            if (prev !== null && m.logTime < prev) P.add("indexed", `${F}: readMessages(${label}): log_time ${m.logTime} after ${prev}`);
            prev = m.logTime;
            got.push(keyOf(m));
          }
          const a = [...got].sort();
          const b = [...want].sort();
          if (a.length !== b.length || a.some((k, i) => k !== b[i])) {
            const gotSet = new Set(got);
            const missing = b.filter((k) => !gotSet.has(k)).length;
            P.add("indexed", `${F}: readMessages(${label}) returned ${a.length} message(s), the file holds ${b.length} in that window (${missing} not returned)`);
          }
          return got.length;
        };
        const win = `${fmtS(seek.startTime)} .. ${fmtS(seek.endTime)}`;
        idx.seek_window_s = [nsToS(seek.startTime), nsToS(seek.endTime)];
        idx.seek_messages = await cmp(win, { startTime: seek.startTime, endTime: seek.endTime }, seek.streamKeys);
        if (counts["/walker/imu"]) {
          idx.seek_imu_messages = await cmp(`/walker/imu, ${win}`, { topics: ["/walker/imu"], startTime: seek.startTime, endTime: seek.endTime }, seek.imuTopicKeys);
        }
      }
    } catch (e) {
      P.add("indexed", `${F}: McapIndexedReader.readMessages: ${e.message}`);
    }
  }
  if (complete && dataEnd && dataEnd.crc !== 0) {
    const c = crc32(u8.subarray(0, dataEnd.offset));
    if (c !== dataEnd.crc) P.add("crc", `${F}: DataEnd at offset ${dataEnd.offset}: data_section_crc ${dataEnd.crc}, the bytes before it give ${c}`);
  }
  if (complete && !dataEnd) P.add("read", `${F}: no DataEnd record`);
  if (complete && footer && footer.summaryStart === 0n) P.add("indexed", `${F}: Footer: summary_start 0 (no summary, not indexed)`);

  // ---- report -----------------------------------------------------------------------------------
  const compressedBytes = chunks.reduce((a, c) => a + c.compressed, 0);
  const uncompressedBytes = chunks.reduce((a, c) => a + Number(c.uncompressed), 0);
  const summary = {
    file: F,
    bytes: size,
    ok: P.count === 0,
    problems: 0,
    complete,
    truncated,
    ...(truncation ?? {}),
    library: header?.library ?? null,
    profile: header?.profile ?? null,
    messages: total,
    counts,
    channels: [...channels.values()].map((c) => ({ id: c.id, topic: c.topic, schema: schemas.get(c.schemaId)?.name ?? null, message_encoding: c.messageEncoding })),
    chunks: chunks.length,
    compression,
    chunk_compressed_bytes: compressedBytes,
    chunk_uncompressed_bytes: uncompressedBytes,
    compression_ratio: compressedBytes ? uncompressedBytes / compressedBytes : null,
    first_log_time_s: firstLog === null ? null : nsToS(firstLog),
    last_log_time_s: lastLog === null ? null : nsToS(lastLog),
    first_log_time_ns: firstLog === null ? null : firstLog.toString(),
    last_log_time_ns: lastLog === null ? null : lastLog.toString(),
    imu: { count: imuCount, first_seq: imuFirstSeq, last_seq: imuLastSeq, gaps: imuGaps },
    cycles: cycleCount,
    csv: csv ? { file: opt.csv, rows: csv.rows.length, compared: Math.min(cycleCount, csv.rows.length) } : null,
    metadata: Object.fromEntries([...metadata].map(([n, m]) => [n, Object.fromEntries(m)])),
    indexed: idx,
    read_stopped_at_offset: stoppedAt,
  };
  const lines = P.finish();
  summary.problems = P.count;
  summary.problem_lines = lines;
  for (const l of lines) process.stderr.write(`check_mcap: ${l}\n`);
  if (opt.json) {
    process.stdout.write(JSON.stringify(summary, null, 2) + "\n");
  } else if (P.count === 0) {
    const tr = truncated ? `, truncated: read up to offset ${truncation.read_up_to_offset} of ${size}` : "";
    process.stdout.write(`check_mcap: ${F}: ok: ${total} messages (${Object.entries(counts).map(([t, n]) => `${t} ${n}`).join(", ")}), ${chunks.length} chunks, ` +
      `log time ${summary.first_log_time_s} .. ${summary.last_log_time_s} s${tr}\n`);
  }
  process.exitCode = P.count === 0 ? 0 : 1;
}

main().catch((e) => {
  process.stderr.write(`check_mcap: internal error: ${e.stack ?? e}\n`);
  process.exit(1);
});
