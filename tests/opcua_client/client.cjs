// An independent OPC UA client (node-opcua) against skintrace's opcua_gateway.
// Usage: node client.cjs '<options JSON>'. One phase per run (options.phase); every
// result is one JSON line on stdout ({"event": ..., ...}); the test judges them.
//   untrusted : connect with this client's certificate (made on first use in
//               options.pki); expected to fail until the server trusts it
//   insecure  : security None, then SignAndEncrypt with anonymous login
//   badpw     : options.attempts logins with a wrong password
//   main      : browse, read, subscribe, events, writes, calls as operator and viewer
'use strict';
const opcua = require('node-opcua-client');
const { OPCUACertificateManager } = require('node-opcua-certificate-manager');
const types = require('node-opcua-types');
const {
    OPCUAClient, MessageSecurityMode, SecurityPolicy, AttributeIds,
    UserTokenType, ClientSubscription, ClientMonitoredItem, TimestampsToReturn, DataType,
    constructEventFilter, makeBrowsePath, StatusCodes,
} = opcua;

const opt = JSON.parse(process.argv[2]);
const out = (event, data) => process.stdout.write(JSON.stringify({ event, ...data }) + '\n');
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const NS = 'urn:skintrace';

function certificateManager() {
    // the DCS side trusts the gateway's certificate (the test's stand-in for the
    // engineer accepting it once, as UaExpert asks); the gateway decides on ours
    return new OPCUACertificateManager({ rootFolder: opt.pki, automaticallyAcceptUnknownCertificate: true });
}

function makeClient(mode, policy) {
    return OPCUAClient.create({
        applicationName: 'skintrace-test-dcs',
        applicationUri: 'urn:skintrace-test:dcs',
        securityMode: mode,
        securityPolicy: policy,
        endpointMustExist: false,
        connectionStrategy: { maxRetry: 0, initialDelay: 100, maxDelay: 500 },
        requestedSessionTimeout: 60000,
        // a session idle past its timeout is closed by the server (OPC UA Part 4 5.6.2;
        // asyncua closes its channel): a DCS keeps its sessions alive between uses, and
        // the viewer session here may wait minutes for a trip and its reset
        keepSessionAlive: true,
        clientCertificateManager: certificateManager(),
    });
}

async function open(user, policy) {
    const client = makeClient(MessageSecurityMode.SignAndEncrypt, policy || SecurityPolicy.Basic256Sha256);
    await client.connect(opt.url);
    try {
        const session = await client.createSession(user);
        return { client, session };
    } catch (err) {
        await client.disconnect();
        throw err;
    }
}

function errText(err) {
    return String((err && err.message) || err);
}

async function attempt(fn) {
    try {
        const r = await fn();
        return { ok: true, result: r };
    } catch (err) {
        return { ok: false, error: errText(err) };
    }
}

const operator = () => ({ type: UserTokenType.UserName, userName: opt.operator[0], password: opt.operator[1] });
const viewer = () => ({ type: UserTokenType.UserName, userName: opt.viewer[0], password: opt.viewer[1] });

async function phaseUntrusted() {
    const r = await attempt(async () => {
        const { client, session } = await open(operator());
        await session.close();
        await client.disconnect();
    });
    out('untrusted', r);
}

async function phaseInsecure() {
    const none = await attempt(async () => {
        const client = makeClient(MessageSecurityMode.None, SecurityPolicy.None);
        await client.connect(opt.url);
        try {
            const s = await client.createSession(operator());
            await s.close();
        } finally {
            await client.disconnect();
        }
    });
    const endpoints = await attempt(async () => {
        const client = makeClient(MessageSecurityMode.SignAndEncrypt, SecurityPolicy.Basic256Sha256);
        await client.connect(opt.url);
        const eps = await client.getEndpoints();
        await client.disconnect();
        return eps.map((e) => ({
            mode: MessageSecurityMode[e.securityMode], policy: e.securityPolicyUri,
            tokens: (e.userIdentityTokens || []).map((t) => UserTokenType[t.tokenType]),
        }));
    });
    const anonymous = await attempt(async () => {
        const { client, session } = await open({ type: UserTokenType.Anonymous });
        await session.close();
        await client.disconnect();
    });
    out('insecure', { none, anonymous, endpoints });
}

async function phaseBadPassword() {
    const results = [];
    for (let i = 0; i < opt.attempts; i++) {
        results.push(await attempt(async () => {
            const { client, session } = await open({ type: UserTokenType.UserName, userName: opt.operator[0], password: 'wrong-' + i });
            await session.close();
            await client.disconnect();
        }));
    }
    out('badpw', { results });
}

async function nodeIds(session) {
    const nsArray = await session.readNamespaceArray();
    const ns = nsArray.indexOf(NS);
    const circuit = opt.circuit || 'circuit';
    const names = ['Temperature', 'Setpoint', 'HeatingPower', 'Frequency', 'Mode', 'OperatingMode', 'Tripped',
        'Alarms', 'LastError', 'SimTime', 'ResetTrip'];
    const paths = [makeBrowsePath('RootFolder', `/Objects/${ns}:Circuits/${ns}:${circuit}`)]
        .concat(names.map((n) => makeBrowsePath('RootFolder', `/Objects/${ns}:Circuits/${ns}:${circuit}/${ns}:${n}`)))
        .concat(['Temperature', 'Setpoint'].map((n) => makeBrowsePath('RootFolder',
            `/Objects/${ns}:Circuits/${ns}:${circuit}/${ns}:${n}.EngineeringUnits`)))
        .concat(['Temperature'].map((n) => makeBrowsePath('RootFolder',
            `/Objects/${ns}:Circuits/${ns}:${circuit}/${ns}:${n}.EURange`)));
    const res = await session.translateBrowsePath(paths);
    const id = (r) => (r.statusCode.isGood() ? r.targets[0].targetId.toString() : null);
    const ids = { ns, circuit: id(res[0]) };
    names.forEach((n, i) => { ids[n] = id(res[i + 1]); });
    ids.TemperatureEU = id(res[names.length + 1]);
    ids.SetpointEU = id(res[names.length + 2]);
    ids.TemperatureRange = id(res[names.length + 3]);
    return ids;
}

async function read(session, nodeId) {
    const dv = await session.read({ nodeId, attributeId: AttributeIds.Value });
    return dv;
}

async function write(session, nodeId, value) {
    const dataType = typeof value === 'string' ? DataType.String : DataType.Double;
    const sc = await session.write({ nodeId, attributeId: AttributeIds.Value,
        value: { value: { dataType, value } } });
    return sc.name;
}

async function call(session, objectId, methodId) {
    const r = await attempt(() => session.call({ objectId, methodId, inputArguments: [] }));
    if (!r.ok) return { status: r.error };
    return { status: r.result.statusCode.name,
        output: (r.result.outputArguments || []).map((v) => v.value) };
}

async function waitFor(pred, timeoutS, stepMs = 100) {
    const end = Date.now() + timeoutS * 1000;
    while (Date.now() < end) {
        const v = await pred();
        if (v) return v;
        await sleep(stepMs);
    }
    return null;
}

async function phaseMain() {
    const op = await open(operator(), SecurityPolicy.Basic256Sha256);
    const vi = await open(viewer(), SecurityPolicy.Aes256_Sha256_RsaPss);
    const ids = await nodeIds(op.session);
    out('ids', { ids });
    // browse the circuit object
    const browsed = await op.session.browse(ids.circuit);
    const children = browsed.references.map((r) => r.browseName.name);
    // metadata
    const typeDef = (await op.session.browse({ nodeId: ids.Temperature, referenceTypeId: 'HasTypeDefinition',
        browseDirection: 0, includeSubtypes: true, resultMask: 63 })).references.map((r) => r.nodeId.toString());
    const eu = (await read(op.session, ids.TemperatureEU)).value.value;
    const range = (await read(op.session, ids.TemperatureRange)).value.value;
    const t0 = await read(op.session, ids.Temperature);
    out('metadata', { children, typeDef, eu: { unitId: eu.unitId, displayName: eu.displayName.text, namespaceUri: eu.namespaceUri },
        range: { low: range.low, high: range.high }, temperature: t0.value.value,
        sourceTimestamp: t0.sourceTimestamp && t0.sourceTimestamp.getTime() });

    // data changes at the sample rate, events from the Server object
    const sub = ClientSubscription.create(op.session, { requestedPublishingInterval: 50,
        requestedLifetimeCount: 1000, requestedMaxKeepAliveCount: 20, maxNotificationsPerPublish: 1000,
        publishingEnabled: true, priority: 10 });
    const notes = { Temperature: [], SimTime: [], Tripped: [] };
    for (const name of Object.keys(notes)) {
        const item = ClientMonitoredItem.create(sub, { nodeId: ids[name], attributeId: AttributeIds.Value },
            { samplingInterval: 0, discardOldest: true, queueSize: 100 }, TimestampsToReturn.Both);
        item.on('changed', (dv) => notes[name].push({ v: dv.value.value,
            src: dv.sourceTimestamp && dv.sourceTimestamp.getTime(), at: Date.now() }));
    }
    const fields = ['EventType', 'SourceName', 'Severity', 'Message', 'ConditionName', 'ActiveState.Id', 'Retain'];
    const events = [];
    const evItem = ClientMonitoredItem.create(sub, { nodeId: 'i=2253', attributeId: AttributeIds.EventNotifier },
        { samplingInterval: 0, discardOldest: true, queueSize: 1000, filter: constructEventFilter(fields) },
        TimestampsToReturn.Neither);
    evItem.on('changed', (values) => {
        const e = {};
        fields.forEach((f, i) => {
            const v = values[i] ? values[i].value : null;
            e[f] = v && v.text !== undefined ? v.text : (v && v.toString && typeof v === 'object' ? v.toString() : v);
        });
        e.at = Date.now();
        events.push(e);
    });
    const subStart = Date.now();
    await waitFor(() => notes.SimTime.length >= opt.min_notifications + 1, opt.notify_timeout_s);
    const sim = notes.SimTime.map((n) => n.v);
    const wall = notes.SimTime.map((n) => n.at);
    out('subscription', { count: notes.SimTime.length, sim, wall, temperatureCount: notes.Temperature.length,
        sources: notes.Temperature.map((n) => n.src), arrivals: notes.Temperature.map((n) => n.at), subStart });

    // operator writes the setpoint; the plant follows
    const sp0 = (await read(op.session, ids.Setpoint)).value.value;
    const writeOk = await write(op.session, ids.Setpoint, opt.setpoint_c);
    const spAfter = (await read(op.session, ids.Setpoint)).value.value;
    const tAtSet = (await read(op.session, ids.Temperature)).value.value;
    const followed = await waitFor(async () => {
        const t = (await read(op.session, ids.Temperature)).value.value;
        return Math.abs(t - opt.setpoint_c) <= opt.tolerance_c ? { t } : null;
    }, opt.follow_timeout_s, 200);
    out('setpoint', { before: sp0, status: writeOk, after: spAfter, temperatureAtSet: tAtSet, followed });

    // out of range: refused, the old value kept, the reason in LastError
    const badStatus = await write(op.session, ids.Setpoint, 500.0);
    const spKept = (await read(op.session, ids.Setpoint)).value.value;
    const lastError = (await read(op.session, ids.LastError)).value.value;
    // a viewer may not write
    const viewerStatus = await write(vi.session, ids.Setpoint, opt.setpoint_c - 5);
    const spKept2 = (await read(op.session, ids.Setpoint)).value.value;
    const viewerReads = (await read(vi.session, ids.Temperature)).statusCode.name;
    const lastError2 = (await read(op.session, ids.LastError)).value.value;
    out('refusals', { badStatus, spKept, lastError, viewerStatus, spKept2, viewerReads, lastError2 });

    // an operator may not add or delete nodes
    const addNodes = await attempt(() => new Promise((resolve, reject) => {
        const req = new types.AddNodesRequest({ nodesToAdd: [{ parentNodeId: ids.circuit,
            referenceTypeId: 'i=47', requestedNewNodeId: `ns=${ids.ns};s=intruder`,
            browseName: { namespaceIndex: ids.ns, name: 'Intruder' }, nodeClass: 2,
            typeDefinition: 'i=63' }] });
        op.session.performMessageTransaction(req, (err, resp) => (err ? reject(err) : resolve(
            resp.results.map((r) => r.statusCode.name))));
    }));
    const deleteNodes = await attempt(() => new Promise((resolve, reject) => {
        const req = new types.DeleteNodesRequest({ nodesToDelete: [{ nodeId: ids.Setpoint, deleteTargetReferences: true }] });
        op.session.performMessageTransaction(req, (err, resp) => (err ? reject(err) : resolve(
            resp.results.map((r) => r.name))));
    }));
    const stillThere = (await read(op.session, ids.Setpoint)).statusCode.name;
    out('nodemgmt', { addNodes, deleteNodes, stillThere });

    // over-temperature trip: an event; ResetTrip by a viewer refused, by an operator clears it
    await write(op.session, ids.Setpoint, opt.trip_setpoint_c);
    const tripEvent = await waitFor(() => events.find((e) => e.ConditionName === 'over_temperature_trip'
        && e['ActiveState.Id'] === true), opt.trip_timeout_s, 200);
    const trippedAfter = (await read(op.session, ids.Tripped)).value.value;
    const viewerReset = await call(vi.session, ids.circuit, ids.ResetTrip);
    await write(op.session, ids.Setpoint, opt.after_trip_setpoint_c);
    let operatorReset = null;
    const cleared = await waitFor(async () => {
        operatorReset = await call(op.session, ids.circuit, ids.ResetTrip);
        if (operatorReset.status !== 'Good') return null;
        return waitFor(async () => ((await read(op.session, ids.Tripped)).value.value === false ? true : null), 10);
    }, opt.reset_timeout_s, 1000);
    const trippedEnd = (await read(op.session, ids.Tripped)).value.value;
    // the clearing event comes with a later publish than the Tripped value a read sees
    if (cleared) {
        await waitFor(() => events.find((e) => e.ConditionName === 'over_temperature_trip'
            && e['ActiveState.Id'] === false), 20, 100);
    }
    const lastError3 = (await read(op.session, ids.LastError)).value.value;
    out('trip', { tripEvent, trippedAfter, viewerReset, operatorReset, cleared: !!cleared, trippedEnd, lastError3,
        events: events.slice(-50) });

    // the operating mode, written the same way: an unknown one refused, the old one kept
    const omBefore = (await read(op.session, ids.OperatingMode)).value.value;
    const omBad = await write(op.session, ids.OperatingMode, 'warp_speed');
    const omKept = (await read(op.session, ids.OperatingMode)).value.value;
    const omLastError = (await read(op.session, ids.LastError)).value.value;
    const omViewer = await write(vi.session, ids.OperatingMode, opt.operating_mode);
    const omOk = await write(op.session, ids.OperatingMode, opt.operating_mode);
    const omFollowed = await waitFor(async () => ((await read(op.session, ids.OperatingMode)).value.value
        === opt.operating_mode ? true : null), 20, 200);
    out('operatingMode', { before: omBefore, bad: omBad, kept: omKept, lastError: omLastError,
        viewer: omViewer, ok: omOk, followed: !!omFollowed });

    await sub.terminate();
    for (const s of [op, vi]) {
        await s.session.close();
        await s.client.disconnect();
    }
    out('done', {});
}

const phases = { untrusted: phaseUntrusted, insecure: phaseInsecure, badpw: phaseBadPassword, main: phaseMain };
phases[opt.phase]().then(() => process.exit(0), (err) => {
    out('error', { error: errText(err), stack: String(err && err.stack) });
    process.exit(1);
});
