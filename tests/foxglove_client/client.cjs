// A third-party client of skintrace's foxglove_bridge: Foxglove's own
// @foxglove/ws-protocol client (what Lichtblick and the Foxglove app build on),
// on the `ws` WebSocket, decoding CDR with @foxglove/rosmsg (the ros2msg parser)
// and @foxglove/rosmsg2-serialization (the CDR reader/writer those apps use).
//
// Usage: node client.cjs '<json options>'
//   {url, subprotocol, setpoint_c, external_setpoint_c, first_setpoint_c, timeout_s, tolerance_c}
// Prints one JSON object per line on stdout: {"event": ...}. The test reads them:
//   "open"                   negotiated subprotocol
//   "ready_for_external_set" the test now sets setpoint_c through ROS (not the viewer)
//   "report"                 everything observed (the test asserts on it)
//   "closed"                 close code / reason / wasClean when the server goes away
//   "error"                  what failed (then exit 1)
// Every wait has a deadline; nothing here decides pass or fail except a timeout.
"use strict";

const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader, MessageWriter } = require("@foxglove/rosmsg2-serialization");
const WebSocket = require("ws");

const opts = JSON.parse(process.argv[2] || "{}");
const url = opts.url;
const subprotocol = opts.subprotocol;
const setpoint = opts.setpoint_c;
const externalSetpoint = opts.external_setpoint_c;
const tolerance = opts.tolerance_c ?? 3.0;
const timeoutMs = (opts.timeout_s ?? 300) * 1000;
const SETPOINT = "/ladrc_controller.setpoint_c";
const WANTED = ["/pipe/temperature", "/ladrc_controller/state", "/heating/power",
                "/heating/frequency", "/clock"];

function emit(obj) {
  process.stdout.write(JSON.stringify(obj, (k, v) => (typeof v === "bigint" ? v.toString() : v)) + "\n");
}
const report = { event: "report", requested: subprotocol };
function fail(what) {
  emit({ event: "error", error: String(what && what.stack ? what.stack : what), partial: report,
         statuses: state.statuses });
  process.exit(1);
}
setTimeout(() => fail(`overall deadline of ${timeoutMs / 1000} s passed`), timeoutMs).unref();

const state = {
  negotiated: undefined,
  serverInfo: undefined,
  channels: new Map(),   // id -> {channel, reader}
  byTopic: new Map(),
  subscriptions: new Map(),
  latest: new Map(),     // topic -> {message, timestamp}
  counts: {},
  stampMismatches: 0,
  stampChecks: 0,
  schemaErrors: [],
  times: [],             // [sim ns (Number), wall ms]
  statuses: [],
  paramReplies: new Map(),
  pushes: [],
  services: new Map(),
  serviceResponses: new Map(),
  closed: undefined,
};

const ws = new WebSocket(url, [subprotocol]);
const client = new FoxgloveClient({ ws });

client.on("open", () => {
  state.negotiated = ws.protocol;
  emit({ event: "open", subprotocol: ws.protocol });
});
client.on("error", (err) => emit({ event: "client_error", error: String(err) }));
client.on("close", (ev) => {
  state.closed = { code: ev.code, reason: String(ev.reason || ""), wasClean: ev.wasClean,
                   wall_ms: Date.now() };
  emit({ event: "closed", ...state.closed });
  process.exit(0);
});
client.on("serverInfo", (info) => { state.serverInfo = info; });
client.on("status", (st) => { state.statuses.push(st); });
client.on("advertise", (channels) => {
  for (const ch of channels) {
    let reader;
    try {
      if (ch.encoding !== "cdr") throw new Error(`encoding ${ch.encoding}`);
      reader = new MessageReader(parse(ch.schema, { ros2: true }));
    } catch (err) {
      state.schemaErrors.push(`${ch.topic}: ${err}`);
    }
    state.channels.set(ch.id, { channel: ch, reader });
    state.byTopic.set(ch.topic, ch.id);
    if (reader && WANTED.includes(ch.topic) && !state.subscriptions.has(ch.id)) {
      const sub = client.subscribe(ch.id);
      state.subscriptions.set(ch.id, sub);
      state.subscriptions.set(`sub${sub}`, ch.id);
    }
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const cid = state.subscriptions.get(`sub${subscriptionId}`);
  const entry = state.channels.get(cid);
  if (!entry) return;
  const message = entry.reader.readMessage(data);
  const topic = entry.channel.topic;
  state.latest.set(topic, { message, timestamp });
  state.counts[topic] = (state.counts[topic] ?? 0) + 1;
  const stamp = message.header ? message.header.stamp : message.clock;
  if (stamp) {
    state.stampChecks++;
    if (BigInt(stamp.sec) * 1000000000n + BigInt(stamp.nanosec) !== timestamp) state.stampMismatches++;
  }
  if (topic === "/ladrc_controller/state" || topic === "/pipe/temperature") {
    (state.trace ??= []).push({ topic, t_s: Number(timestamp) / 1e9,
                                value: topic === "/pipe/temperature" ? message.temperature : message.setpoint_c });
    if (state.trace.length > 4000) state.trace.shift();
  }
});
client.on("time", ({ timestamp }) => {
  state.times.push([Number(timestamp), performance.now()]);
});
client.on("parameterValues", ({ parameters, id }) => {
  if (id !== undefined) state.paramReplies.set(id, parameters);
  else state.pushes.push(...parameters);
});
client.on("advertiseServices", (services) => {
  for (const s of services) state.services.set(s.name, s);
});
client.on("serviceCallResponse", (r) => state.serviceResponses.set(r.callId, r));
client.on("serviceCallFailure", (r) => state.serviceResponses.set(r.callId, { failure: r.message }));

function waitFor(predicate, ms, what) {
  return new Promise((resolve, reject) => {
    const t0 = Date.now();
    const tick = () => {
      let v;
      try { v = predicate(); } catch (err) { reject(err); return; }
      if (v) { resolve(v); return; }
      if (Date.now() - t0 > ms) { reject(new Error(`timed out after ${ms} ms waiting for ${what}`)); return; }
      setTimeout(tick, 20);
    };
    tick();
  });
}

function request(kind, id, arg) {
  if (kind === "get") client.getParameters(arg, id);
  else client.setParameters(arg, id);
  return waitFor(() => state.paramReplies.get(id), 15000, `parameterValues ${id}`);
}
function valueOf(params, name) {
  const p = (params || []).find((q) => q.name === name);
  return p === undefined ? undefined : p.value;
}
function settled(target, ms) {
  // 5 consecutive temperature samples within the tolerance of target; their last stamp
  let within = 0, lastStamp = null;
  return waitFor(() => {
    const { message, timestamp } = state.latest.get("/pipe/temperature");
    if (timestamp !== lastStamp) {
      lastStamp = timestamp;
      within = Math.abs(message.temperature - target) <= tolerance ? within + 1 : 0;
    }
    return within >= 5 ? lastStamp : null;
  }, ms, `the plant within ${tolerance} C of ${target} C for 5 samples`);
}
function rate(samples) {
  // least-squares slope of sim time [s] over wall time [s]
  const n = samples.length;
  if (n < 3) return null;
  const xs = samples.map((s) => s[1] / 1000), ys = samples.map((s) => s[0] / 1e9);
  const mx = xs.reduce((a, b) => a + b) / n, my = ys.reduce((a, b) => a + b) / n;
  let sxy = 0, sxx = 0;
  for (let i = 0; i < n; i++) { sxy += (xs[i] - mx) * (ys[i] - my); sxx += (xs[i] - mx) ** 2; }
  return { samples: n, wall_s: xs[n - 1] - xs[0], sim_s: ys[n - 1] - ys[0], slope: sxy / sxx };
}

async function main() {
  await waitFor(() => state.serverInfo, 15000, "serverInfo");
  report.negotiated = state.negotiated;
  report.capabilities = state.serverInfo.capabilities;
  report.supportedEncodings = state.serverInfo.supportedEncodings;
  report.metadata = state.serverInfo.metadata;

  // typed messages on every wanted topic, decoded with the advertised ros2msg schema
  await waitFor(() => WANTED.every((t) => state.latest.has(t)), 120000,
                `a decoded message on each of ${WANTED.join(", ")}`);
  report.channels = Object.fromEntries([...state.channels.values()].map(({ channel }) =>
    [channel.topic, { encoding: channel.encoding, schemaName: channel.schemaName,
                      schemaEncoding: channel.schemaEncoding }]));
  report.schemaErrors = state.schemaErrors;
  report.decoded = Object.fromEntries(WANTED.map((t) => [t, state.latest.get(t).message]));

  // before any read: the setpoint as an integral JSON number without a type (JSON has one
  // number type: the bridge sets a double parameter as a double). Asked again until the
  // bridge has discovered the controller's parameter services.
  // (the statuses are those of the try that set it: an earlier try's "no such
  // node.parameter" is the bridge not knowing the node yet)
  let first = [];
  let nFirst = state.statuses.length;
  for (let i = 0; valueOf(first, SETPOINT) === undefined; i++) {
    if (i > 0) await new Promise((r) => setTimeout(r, 1000));
    if (i > 30) throw new Error(`no ${SETPOINT} in a setParameters reply after ${i} tries`);
    nFirst = state.statuses.length;
    first = await request("set", `first${i}`, [{ name: SETPOINT, value: Math.round(opts.first_setpoint_c) }]);
  }
  report.firstSet = { value: valueOf(first, SETPOINT),
                      statuses: state.statuses.slice(nFirst).map((s) => s.message)
                        .filter((m) => m.includes("setpoint_c")) };

  // parameters: all of them, then the setpoint alone
  // (a node whose parameter services are not discovered yet is left out: ask again, as the
  // Foxglove app and Lichtblick do periodically)
  let all = [];
  for (let i = 0; valueOf(all, SETPOINT) === undefined; i++) {
    if (i > 0) await new Promise((r) => setTimeout(r, 1000));
    if (i > 30) throw new Error(`no ${SETPOINT} in getParameters after ${i} tries`);
    all = await request("get", `all${i}`, []);
  }
  report.parameterNames = all.map((p) => p.name);
  report.setpointBefore = valueOf(all, SETPOINT);
  client.subscribeParameterUpdates([SETPOINT]);

  // start from a plant settled at the setpoint in force
  await settled(report.setpointBefore, 90000);

  // reset-trip through the services capability (CDR request written from the advertised schema)
  await waitFor(() => state.services.get("/ladrc_controller/reset_trip"), 15000, "advertiseServices reset_trip");
  const svc = state.services.get("/ladrc_controller/reset_trip");
  const writer = new MessageWriter(parse(svc.request.schema, { ros2: true }));
  const responseReader = new MessageReader(parse(svc.response.schema, { ros2: true }));
  client.sendServiceCallRequest({ serviceId: svc.id, callId: 1, encoding: "cdr",
                                  data: writer.writeMessage({ reason: `foxglove client ${subprotocol}` }) });
  const resp = await waitFor(() => state.serviceResponses.get(1), 15000, "reset_trip response");
  report.resetTrip = resp.failure ? { failure: resp.failure } : responseReader.readMessage(resp.data);

  // a value the node rejects: the reason comes back, the value stays
  const nStatus = state.statuses.length;
  const rejected = await request("set", "reject", [{ name: SETPOINT, value: 500.0, type: "float64" }]);
  report.rejectedValueAfter = valueOf(rejected, SETPOINT);
  report.rejectStatus = state.statuses.slice(nStatus).map((s) => ({ level: s.level, message: s.message }));

  // the viewer sets the setpoint: the controller follows, then the plant's temperature
  // (an integral JSON number without a type, after the read: a double all the same)
  const accepted = await request("set", "accept", [{ name: SETPOINT, value: Math.round(setpoint) }]);
  report.acceptedValueAfter = valueOf(accepted, SETPOINT);
  report.temperatureAtSet = state.latest.get("/pipe/temperature").message.temperature;
  const setWall = Date.now();
  const simAtSet = Number(state.latest.get("/clock").timestamp) / 1e9;
  await waitFor(() => state.latest.get("/ladrc_controller/state").message.setpoint_c === setpoint,
                15000, `controller state setpoint_c = ${setpoint}`);
  report.controllerFollowed = { wall_s: (Date.now() - setWall) / 1000 };
  const lastStamp = await settled(setpoint, 90000);
  report.plantFollowed = { wall_s: (Date.now() - setWall) / 1000,
                           sim_s: Number(lastStamp) / 1e9 - simAtSet,
                           temperature_c: state.latest.get("/pipe/temperature").message.temperature };
  report.trace = (state.trace || []).filter((p) => p.t_s >= simAtSet - 50);

  // someone else (ROS side) changes the setpoint: pushed to this subscribed client
  const nPush = state.pushes.length;
  emit({ event: "ready_for_external_set", value: externalSetpoint });
  await waitFor(() => state.pushes.slice(nPush).find((p) => p.name === SETPOINT && p.value === externalSetpoint),
                20000, `a pushed update ${SETPOINT} = ${externalSetpoint}`);
  report.externalPush = state.pushes.slice(nPush).filter((p) => p.name === SETPOINT);

  // sim time through the time capability, against the wall clock
  report.time = rate(state.times);
  report.stampChecks = state.stampChecks;
  report.stampMismatches = state.stampMismatches;
  report.counts = state.counts;
  report.statuses = state.statuses.map((s) => ({ level: s.level, message: s.message }));
  emit(report);
  // stay connected: the test stops the graph and reads the close ("closed" event)
}

main().catch(fail);
