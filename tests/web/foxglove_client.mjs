#!/usr/bin/env node
// Checks one topic of ecoflight-foxglove-bridge with the official Foxglove WebSocket client.
//
//   node foxglove_client.mjs --url ws://127.0.0.1:8765 --topic ecoflight/plant/state --count 50
//        --timeout 60 [--vehicle 1] [--step-ns 10000000] [--json-out FILE] [--unsubscribe-check]
//
// It waits for the channel whose topic ends with --topic (any prefix), checks that it is JSON with
// a JSON Schema, subscribes, and checks every one of --count samples against the schema (required
// properties, JSON types, array sizes, enums, ...), the vehicle id (--vehicle), that `step` rises
// strictly per vehicle, and for PlantState x[16] finite and sim_time_ns == step * --step-ns. It
// measures the delivery latency (receive wall time minus the frame's timestamp) and the rate.
//
// Exit status: 0 all checks passed (one JSON summary line on stdout, also written to --json-out);
// 1 a check failed (reason on stderr); 2 timeout (no connection, no channel or too few messages
// within --timeout seconds; stderr says which).
import fs from "node:fs";
import { performance } from "node:perf_hooks";
import WebSocket from "ws";
import foxglove from "@foxglove/ws-protocol";
import { makeCli } from "./cli.mjs";

const { FoxgloveClient } = foxglove;

const USAGE = `usage: node foxglove_client.mjs --topic SUFFIX [--url ws://127.0.0.1:8765] [--count 50]
       [--timeout 60] [--vehicle N] [--step-ns NS] [--json-out FILE] [--unsubscribe-check]
       [--unsubscribe-grace-ms 250]`;

// ---------------------------------------------------------------- arguments
const cli = makeCli("foxglove_client", USAGE);
function parseArgs(argv) {
  const opts = {
    url: "ws://127.0.0.1:8765",
    topic: null,
    count: 50,
    timeout: 60,
    vehicle: null,
    stepNs: null,
    jsonOut: null,
    unsubscribeCheck: false,
    unsubscribeGraceMs: 250,
  };
  const valued = {
    "--url": (v) => (opts.url = v),
    "--topic": (v) => (opts.topic = v),
    "--count": (v) => (opts.count = positiveInt(v, "--count")),
    "--timeout": (v) => (opts.timeout = positiveNumber(v, "--timeout")),
    "--vehicle": (v) => (opts.vehicle = nonNegativeInt(v, "--vehicle")),
    "--step-ns": (v) => (opts.stepNs = positiveInt(v, "--step-ns")),
    "--json-out": (v) => (opts.jsonOut = v),
    "--unsubscribe-grace-ms": (v) => (opts.unsubscribeGraceMs = nonNegativeInt(v, "--unsubscribe-grace-ms")),
  };
  cli.parse(argv, valued, { "--unsubscribe-check": () => (opts.unsubscribeCheck = true) });
  if (!opts.topic) usageError("--topic is required");
  return opts;
}
const { usageError, positiveInt, nonNegativeInt, positiveNumber } = cli;

// ---------------------------------------------------------------- JSON Schema subset
// Enough of JSON Schema for the bridge's schemas: type (also a list), enum, const, properties,
// required, items (schema or tuple), prefixItems, minItems/maxItems, minLength/maxLength,
// minimum/maximum/exclusive*, local $ref (#/$defs/..., #/definitions/...).
function jsonType(v) {
  if (v === null) return "null";
  if (Array.isArray(v)) return "array";
  return typeof v; // number, string, boolean, object
}
function typeMatches(v, t) {
  switch (t) {
    case "integer":
      return typeof v === "number" && Number.isInteger(v);
    case "number":
      return typeof v === "number" && Number.isFinite(v);
    case "string":
    case "boolean":
    case "object":
    case "array":
    case "null":
      return jsonType(v) === t;
    default:
      return true; // unknown type keyword: not checked
  }
}
function resolveRef(root, ref) {
  if (!ref.startsWith("#")) throw new Error(`non-local $ref ${ref} is not supported`);
  let node = root;
  for (const part of ref.slice(1).split("/").filter(Boolean)) {
    const key = decodeURIComponent(part).replace(/~1/g, "/").replace(/~0/g, "~");
    if (node === null || typeof node !== "object" || !(key in node)) throw new Error(`$ref ${ref} does not resolve`);
    node = node[key];
  }
  return node;
}
function validate(value, schema, root, path, errors, depth = 0) {
  if (errors.length >= 10) return;
  if (schema === true || schema === undefined || schema === null) return;
  if (schema === false) {
    errors.push(`${path}: not allowed by the schema`);
    return;
  }
  if (depth > 64) {
    errors.push(`${path}: schema nests too deep`);
    return;
  }
  if (typeof schema.$ref === "string") {
    validate(value, resolveRef(root, schema.$ref), root, path, errors, depth + 1);
  }
  if (schema.type !== undefined) {
    const types = Array.isArray(schema.type) ? schema.type : [schema.type];
    if (!types.some((t) => typeMatches(value, t))) {
      const shown = typeof value === "number" && !Number.isFinite(value) ? String(value) : JSON.stringify(value);
      errors.push(`${path}: expected ${types.join("|")}, got ${jsonType(value)} ${clip(shown)}`);
      return;
    }
  }
  if (Array.isArray(schema.enum) && !schema.enum.some((e) => e === value)) {
    errors.push(`${path}: ${clip(JSON.stringify(value))} is not one of the enum ${clip(JSON.stringify(schema.enum))}`);
  }
  if ("const" in schema && schema.const !== value) {
    errors.push(`${path}: ${clip(JSON.stringify(value))} is not the const ${JSON.stringify(schema.const)}`);
  }
  if (typeof value === "number") {
    if (typeof schema.minimum === "number" && value < schema.minimum) errors.push(`${path}: ${value} < minimum ${schema.minimum}`);
    if (typeof schema.maximum === "number" && value > schema.maximum) errors.push(`${path}: ${value} > maximum ${schema.maximum}`);
    if (typeof schema.exclusiveMinimum === "number" && value <= schema.exclusiveMinimum)
      errors.push(`${path}: ${value} <= exclusiveMinimum ${schema.exclusiveMinimum}`);
    if (typeof schema.exclusiveMaximum === "number" && value >= schema.exclusiveMaximum)
      errors.push(`${path}: ${value} >= exclusiveMaximum ${schema.exclusiveMaximum}`);
  }
  if (typeof value === "string") {
    const len = [...value].length;
    if (typeof schema.maxLength === "number" && len > schema.maxLength) errors.push(`${path}: length ${len} > maxLength ${schema.maxLength}`);
    if (typeof schema.minLength === "number" && len < schema.minLength) errors.push(`${path}: length ${len} < minLength ${schema.minLength}`);
  }
  if (Array.isArray(value)) {
    if (typeof schema.minItems === "number" && value.length < schema.minItems)
      errors.push(`${path}: ${value.length} items < minItems ${schema.minItems}`);
    if (typeof schema.maxItems === "number" && value.length > schema.maxItems)
      errors.push(`${path}: ${value.length} items > maxItems ${schema.maxItems}`);
    const tuple = Array.isArray(schema.prefixItems) ? schema.prefixItems : Array.isArray(schema.items) ? schema.items : null;
    if (tuple) {
      tuple.forEach((s, i) => i < value.length && validate(value[i], s, root, `${path}[${i}]`, errors, depth + 1));
      if (!Array.isArray(schema.items) && schema.items && typeof schema.items === "object") {
        for (let i = tuple.length; i < value.length; i++) validate(value[i], schema.items, root, `${path}[${i}]`, errors, depth + 1);
      }
    } else if (schema.items !== undefined) {
      for (let i = 0; i < value.length; i++) validate(value[i], schema.items, root, `${path}[${i}]`, errors, depth + 1);
    }
  }
  if (jsonType(value) === "object") {
    if (Array.isArray(schema.required)) {
      for (const key of schema.required) if (!(key in value)) errors.push(`${path}: required property '${key}' is missing`);
    }
    if (schema.properties && typeof schema.properties === "object") {
      for (const [key, sub] of Object.entries(schema.properties)) {
        if (key in value) validate(value[key], sub, root, `${path}.${key}`, errors, depth + 1);
      }
    }
  }
}
function clip(s, n = 120) {
  s = String(s);
  return s.length > n ? s.slice(0, n) + "..." : s;
}

// ---------------------------------------------------------------- helpers
const wallMs = () => performance.timeOrigin + performance.now();
function percentile(sorted, p) {
  if (!sorted.length) return null;
  const idx = Math.min(sorted.length - 1, Math.max(0, Math.ceil((p / 100) * sorted.length) - 1));
  return sorted[idx];
}
const round = (v, d = 3) => (v === null || !Number.isFinite(v) ? null : Math.round(v * 10 ** d) / 10 ** d);

// ---------------------------------------------------------------- main
const opts = parseArgs(process.argv.slice(2));
const startMs = wallMs();
const decoder = new TextDecoder("utf-8", { fatal: true });

let client = null;
let socket = null;
let connected = false;
let everConnected = false;
let lastConnectError = null;
let serverInfo = null;
let firstOp = null; // op of the first server message
const advertisedTopics = new Map(); // id -> topic
let channel = null;
let schema = null;
let isPlant = false;
let subscriptionId = null;
let finished = false;

const latencies = [];
const lastStepByVehicle = new Map(); // vehicle -> { step, text } of its last sample
let resends = 0; // samples that repeat the previous one (lockstep re-sends)
const vehiclesSeen = new Set();
let received = 0;
let firstSample = null;
let lastSample = null;
let firstRecvMs = null;
let lastRecvMs = null;
let unsubscribed = false;
let unsubscribeAtMs = null;
let inFlightAfterUnsubscribe = 0;
let lateAfterUnsubscribe = 0;

function summary(extra) {
  const sorted = latencies.slice().sort((a, b) => a - b);
  const span = lastRecvMs !== null && firstRecvMs !== null ? (lastRecvMs - firstRecvMs) / 1000 : 0;
  const simFirst = firstSample && typeof firstSample.sim_time_ns === "number" ? firstSample.sim_time_ns * 1e-9 : null;
  const simLast = lastSample && typeof lastSample.sim_time_ns === "number" ? lastSample.sim_time_ns * 1e-9 : null;
  return Object.assign(
    {
      ok: true,
      topic: channel ? channel.topic : null,
      channel_id: channel ? channel.id : null,
      schema_name: channel ? channel.schemaName : null,
      server: serverInfo ? serverInfo.name : null,
      messages: received,
      resends,
      rate_hz: received > 1 && span > 0 ? round((received - 1) / span, 2) : null,
      wall_span_s: round(span, 3),
      sim_span_s: simFirst !== null && simLast !== null ? round(simLast - simFirst, 3) : null,
      sim_rate_x: simFirst !== null && simLast !== null && span > 0 ? round((simLast - simFirst) / span, 2) : null,
      latency_ms: {
        p50: round(percentile(sorted, 50)),
        p95: round(percentile(sorted, 95)),
        max: round(sorted.length ? sorted[sorted.length - 1] : null),
        min: round(sorted.length ? sorted[0] : null),
      },
      vehicles: [...vehiclesSeen].sort((a, b) => a - b),
    },
    extra,
    { first: firstSample, last: lastSample }
  );
}

function finish(code, reason, extra = {}) {
  if (finished) return;
  finished = true;
  const result = code === 0 ? summary(extra) : summary(Object.assign({ ok: false, exit_code: code, reason }, extra));
  const line = JSON.stringify(result);
  if (code === 0) {
    process.stdout.write(line + "\n");
  } else {
    console.error(`foxglove_client: ${code === 2 ? "TIMEOUT" : "FAIL"}: ${reason}`);
    process.stdout.write(line + "\n");
  }
  if (opts.jsonOut) {
    try {
      fs.writeFileSync(opts.jsonOut, line + "\n");
    } catch (err) {
      console.error(`foxglove_client: cannot write ${opts.jsonOut}: ${err.message}`);
      if (code === 0) code = 1;
    }
  }
  try {
    if (client) client.close();
  } catch {
    // closing a socket that never opened
  }
  process.exit(code);
}
const fail = (reason) => finish(1, reason);

const timeoutTimer = setTimeout(() => {
  const t = opts.timeout;
  if (!everConnected) {
    finish(2, `no connection to ${opts.url} within ${t} s${lastConnectError ? ` (last error: ${lastConnectError})` : ""}`);
  } else if (!channel) {
    const topics = [...advertisedTopics.values()];
    finish(2, `no channel with a topic ending in '${opts.topic}' within ${t} s (advertised: ${topics.length ? topics.join(", ") : "none"})`);
  } else {
    finish(2, `only ${received} of ${opts.count} messages on ${channel.topic} within ${t} s`);
  }
}, opts.timeout * 1000);
timeoutTimer.unref?.();

function checkChannel(ch) {
  if (ch.encoding !== "json") return `channel ${ch.topic}: encoding '${ch.encoding}', expected 'json'`;
  if (ch.schemaEncoding !== "jsonschema") return `channel ${ch.topic}: schemaEncoding '${ch.schemaEncoding}', expected 'jsonschema'`;
  if (typeof ch.schemaName !== "string" || !ch.schemaName) return `channel ${ch.topic}: no schemaName`;
  if (typeof ch.schema !== "string") return `channel ${ch.topic}: schema is not a string`;
  let parsed;
  try {
    parsed = JSON.parse(ch.schema);
  } catch (err) {
    return `channel ${ch.topic}: schema is not JSON (${err.message})`;
  }
  if (!parsed || typeof parsed !== "object" || Array.isArray(parsed)) return `channel ${ch.topic}: schema is not a JSON object`;
  if (parsed.type !== undefined && parsed.type !== "object") return `channel ${ch.topic}: schema type '${parsed.type}', expected 'object'`;
  if (!parsed.properties || typeof parsed.properties !== "object") return `channel ${ch.topic}: schema has no properties`;
  if (!Array.isArray(parsed.required)) return `channel ${ch.topic}: schema has no required list`;
  for (const key of parsed.required) {
    if (!(key in parsed.properties)) return `channel ${ch.topic}: required '${key}' is not among the schema's properties`;
  }
  schema = parsed;
  return null;
}

function onMessage(ev) {
  if (finished || ev.subscriptionId !== subscriptionId) return;
  const recvMs = wallMs();
  if (unsubscribed) {
    if (recvMs - unsubscribeAtMs <= opts.unsubscribeGraceMs) inFlightAfterUnsubscribe++;
    else lateAfterUnsubscribe++;
    return;
  }
  if (received >= opts.count) return;
  const n = received + 1;
  const where = `message ${n} on ${channel.topic}`;

  let text;
  let sample;
  try {
    text = decoder.decode(ev.data);
  } catch (err) {
    fail(`${where}: payload is not UTF-8 (${err.message})`);
    return;
  }
  try {
    sample = JSON.parse(text);
  } catch (err) {
    fail(`${where}: payload is not JSON (${err.message}): ${clip(text, 200)}`);
    return;
  }
  if (jsonType(sample) !== "object") {
    fail(`${where}: payload is a JSON ${jsonType(sample)}, expected an object`);
    return;
  }
  const errors = [];
  try {
    validate(sample, schema, schema, "$", errors);
  } catch (err) {
    fail(`${where}: cannot apply the schema: ${err.message}`);
    return;
  }
  if (errors.length) {
    fail(`${where} does not match schema ${channel.schemaName}: ${errors.join("; ")}`);
    return;
  }
  const vid = sample.vehicle_id;
  if (opts.vehicle !== null && vid !== opts.vehicle) {
    fail(`${where}: vehicle_id ${JSON.stringify(vid)}, expected ${opts.vehicle}`);
    return;
  }
  if ("step" in sample) {
    if (typeof sample.step !== "number" || !Number.isInteger(sample.step)) {
      fail(`${where}: step ${JSON.stringify(sample.step)} is not an integer`);
      return;
    }
    const key = String(vid);
    const prev = lastStepByVehicle.get(key);
    // A lockstep plant that waits re-publishes its state (a re-send, docs/cosimulation.md): the
    // same step again is allowed when the sample is the same, byte for byte.
    const text = JSON.stringify(sample);
    if (prev !== undefined && sample.step === prev.step && text === prev.text) {
      resends++;
    } else if (prev !== undefined && !(sample.step > prev.step)) {
      fail(`${where}: step ${sample.step} of vehicle ${key} does not rise (previous ${prev.step}; a repeated step that is not a re-send)`);
      return;
    }
    lastStepByVehicle.set(key, { step: sample.step, text });
  }
  if (isPlant) {
    if (!Array.isArray(sample.x) || sample.x.length !== 16) {
      fail(`${where}: x has ${Array.isArray(sample.x) ? sample.x.length : "no"} entries, expected 16`);
      return;
    }
    const bad = sample.x.findIndex((v) => typeof v !== "number" || !Number.isFinite(v));
    if (bad >= 0) {
      fail(`${where}: x[${bad}] = ${JSON.stringify(sample.x[bad])} is not a finite number`);
      return;
    }
    if (opts.stepNs !== null) {
      const { step, sim_time_ns: simNs } = sample;
      if (typeof simNs !== "number" || !Number.isSafeInteger(simNs) || !Number.isSafeInteger(step)) {
        fail(`${where}: sim_time_ns ${JSON.stringify(simNs)} / step ${JSON.stringify(step)} are not exact integers`);
        return;
      }
      if (BigInt(simNs) !== BigInt(step) * BigInt(opts.stepNs)) {
        fail(`${where}: sim_time_ns ${simNs} != step ${step} * step_ns ${opts.stepNs}`);
        return;
      }
    }
  }
  if (typeof vid === "number") vehiclesSeen.add(vid);

  // latency: client wall clock now minus the bridge's receive timestamp (both Unix epoch)
  const tsMs = Number(ev.timestamp / 1000n) / 1000;
  latencies.push(recvMs - tsMs);
  received = n;
  if (firstSample === null) {
    firstSample = sample;
    firstRecvMs = recvMs;
  }
  lastSample = sample;
  lastRecvMs = recvMs;

  if (received >= opts.count) {
    if (!opts.unsubscribeCheck) {
      finish(0);
      return;
    }
    unsubscribed = true;
    unsubscribeAtMs = wallMs();
    client.unsubscribe(subscriptionId);
    setTimeout(() => {
      const check = {
        grace_ms: opts.unsubscribeGraceMs,
        window_ms: 1000,
        in_flight: inFlightAfterUnsubscribe,
        late: lateAfterUnsubscribe,
      };
      if (lateAfterUnsubscribe > 0) {
        finish(1, `${lateAfterUnsubscribe} message(s) for subscription ${subscriptionId} arrived more than ${opts.unsubscribeGraceMs} ms after the unsubscribe`, {
          unsubscribe_check: check,
        });
      } else {
        finish(0, null, { unsubscribe_check: Object.assign({ ok: true }, check) });
      }
    }, opts.unsubscribeGraceMs + 1000);
  }
}

function noteOp(op) {
  if (firstOp === null) {
    firstOp = op;
    if (op !== "serverInfo") fail(`the first message from the server is '${op}', expected 'serverInfo'`);
  }
}

function connect() {
  if (finished) return;
  const ws = new WebSocket(opts.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], { handshakeTimeout: 5000 });
  socket = ws;
  // The protocol's own errors come back as events; don't let ws throw them.
  ws.on("error", () => {});
  client = new FoxgloveClient({ ws });

  client.on("open", () => {
    connected = true;
    everConnected = true;
    if (ws.protocol !== FoxgloveClient.SUPPORTED_SUBPROTOCOL) {
      fail(`server chose subprotocol '${ws.protocol}', expected '${FoxgloveClient.SUPPORTED_SUBPROTOCOL}'`);
    }
  });
  client.on("error", (err) => {
    const msg = err && err.message ? err.message : String(err);
    if (!connected) {
      lastConnectError = msg;
    } else {
      fail(`protocol error from the client library: ${msg}`);
    }
  });
  client.on("close", (ev) => {
    if (finished) return;
    if (!everConnected) {
      // bridge not listening yet: try again until the timeout
      setTimeout(connect, 500);
      return;
    }
    const code = ev && ev.code !== undefined ? ev.code : "?";
    fail(`connection closed by the server (code ${code}) after ${received} of ${opts.count} messages`);
  });
  client.on("serverInfo", (info) => {
    noteOp("serverInfo");
    serverInfo = info;
    if (typeof info.name !== "string") fail("serverInfo has no name");
    if (!Array.isArray(info.capabilities)) fail("serverInfo has no capabilities array");
  });
  client.on("status", (st) => {
    noteOp("status");
    const line = `server status (level ${st.level}): ${st.message}`;
    if (st.level === 2) fail(line);
    else console.error(`foxglove_client: ${line}`);
  });
  client.on("advertise", (channels) => {
    noteOp("advertise");
    if (!Array.isArray(channels)) {
      fail("advertise without a channels array");
      return;
    }
    for (const ch of channels) {
      if (!ch || typeof ch.id !== "number" || typeof ch.topic !== "string") {
        fail(`advertise: malformed channel ${clip(JSON.stringify(ch))}`);
        return;
      }
      advertisedTopics.set(ch.id, ch.topic);
    }
    if (channel) return;
    const matches = channels.filter((ch) => ch.topic.endsWith(opts.topic));
    if (!matches.length) return;
    if (matches.length > 1) {
      console.error(`foxglove_client: ${matches.length} channels end in '${opts.topic}' (${matches.map((c) => c.topic).join(", ")}); using ${matches[0].topic}`);
    }
    const problem = checkChannel(matches[0]);
    if (problem) {
      fail(problem);
      return;
    }
    channel = matches[0];
    isPlant = channel.schemaName === "ecoflight::PlantState" || channel.topic.endsWith("ecoflight/plant/state");
    subscriptionId = client.subscribe(channel.id);
  });
  client.on("unadvertise", (ids) => {
    noteOp("unadvertise");
    for (const id of ids || []) advertisedTopics.delete(id);
    if (channel && (ids || []).includes(channel.id) && received < opts.count) {
      fail(`channel ${channel.topic} was unadvertised after ${received} of ${opts.count} messages`);
    }
  });
  client.on("message", (ev) => {
    noteOp("messageData");
    onMessage(ev);
  });
}

connect();
