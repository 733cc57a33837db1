#!/usr/bin/env python3
"""Sample-to-notification latency of the OPC UA gateway against a bare asyncua server.

    python bench/bench_opcua.py [--seconds S] [--circuits 1 10] [--rtf X]

For each circuit count N, both servers run at the same time on one machine (the
same load), each measured by its own client session in this process:

- gateway: ``./skintrace up --circuits N --opcua PORT ... --real-time-factor X``
  (h = 10 s: a sample every 10/X s wall per circuit); the client subscribes to
  every circuit's ``SimTime``;
- bare: a plain asyncua Server in its own process with the same security
  (SignAndEncrypt Basic256Sha256, user name) and N objects of the same
  variables, writing them at the same rate with the same call
  (``write_attribute_value``, SourceTimestamp = now).

Latency of a notification = its arrival at the client (asyncua's client, this
process) minus its SourceTimestamp, which is the wall time the value reached
the server's process: for the gateway, the moment its ROS subscription took
the controller's state (so DDS is not in the figure, the asyncio hand-over, the
address space, the subscription and the secure channel are). Both clocks are
this machine's. Prints a markdown table, then one JSON line. The ratio
gateway p99 / bare p99 is the figure to keep; absolute numbers depend on the
load of the machine.
"""

import argparse
import asyncio
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TOP = Path(__file__).resolve().parents[1]
SKINTRACE = str(TOP / 'skintrace')

BARE = r'''
import asyncio, datetime, sys, time
from asyncua import Server, ua
from asyncua.crypto.cert_gen import setup_self_signed_certificate
from asyncua.crypto.permission_rules import User, UserRole
from cryptography.x509.oid import ExtendedKeyUsageOID
from pathlib import Path

port, n, period_s, folder = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), Path(sys.argv[4])

class Users:
    def get_user(self, iserver, username=None, password=None, certificate=None):
        return User(role=UserRole.User, name=username) if username else None

async def main():
    server = Server(user_manager=Users())
    await server.init()
    server.set_endpoint(f'opc.tcp://127.0.0.1:{port}/bare')
    await setup_self_signed_certificate(folder / 'key.pem', folder / 'cert.der', 'urn:bare',
                                        '127.0.0.1', [ExtendedKeyUsageOID.SERVER_AUTH], {})
    await server.load_certificate(str(folder / 'cert.der'))
    await server.load_private_key(str(folder / 'key.pem'))
    server.set_security_policy([ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt])
    server.set_identity_tokens([ua.UserNameIdentityToken])
    idx = await server.register_namespace('urn:bare')
    folder_node = await server.nodes.objects.add_folder(idx, 'Circuits')
    nodes = []
    for i in range(n):
        obj = await folder_node.add_object(idx, f'circuit_{i + 1}')
        vs = {}
        for name in ('Temperature', 'Setpoint', 'HeatingPower', 'Frequency', 'SimTime'):
            vs[name] = (await obj.add_variable(ua.NodeId(f'c{i + 1}.{name}', idx),
                                               ua.QualifiedName(name, idx), 0.0)).nodeid
        nodes.append(vs)
    async with server:
        print('ready', flush=True)
        aspace = server.iserver.aspace
        k = 0
        next_t = time.monotonic()
        while True:
            k += 1
            for vs in nodes:
                now = datetime.datetime.now(datetime.timezone.utc)
                for name, nid in vs.items():
                    value = float(k * 10) if name == 'SimTime' else 50.0 + k * 1e-6
                    dv = ua.DataValue(ua.Variant(value, ua.VariantType.Double), SourceTimestamp=now,
                                      ServerTimestamp=now)
                    await aspace.write_attribute_value(nid, ua.AttributeIds.Value, dv)
            next_t += period_s
            await asyncio.sleep(max(0.0, next_t - time.monotonic()))

asyncio.run(main())
'''


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def wait_port(port, proc, timeout_s):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f'server exited with {proc.returncode}')
        with socket.socket() as s:
            s.settimeout(0.2)
            if s.connect_ex(('127.0.0.1', port)) == 0:
                return
        time.sleep(0.2)
    raise RuntimeError(f'nothing listens on {port} after {timeout_s:g} s')


async def client_cert(folder):
    from asyncua.crypto.cert_gen import setup_self_signed_certificate
    from cryptography.x509.oid import ExtendedKeyUsageOID
    key, cert = folder / 'client_key.pem', folder / 'client_cert.der'
    await setup_self_signed_certificate(key, cert, 'urn:skintrace-bench:client', 'localhost',
                                        [ExtendedKeyUsageOID.CLIENT_AUTH], {})
    return key, cert


async def measure(url, ns_uri, circuits, key, cert, user, password, seconds):
    """Latencies [ms] of SimTime notifications of every circuit over ``seconds``."""
    from asyncua import Client, ua
    from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256
    client = Client(url, timeout=30)
    client.application_uri = 'urn:skintrace-bench:client'
    client.set_user(user)
    client.set_password(password)
    await client.set_security(SecurityPolicyBasic256Sha256, str(cert), str(key),
                              mode=ua.MessageSecurityMode.SignAndEncrypt)
    lat = []

    class Handler:
        def datachange_notification(self, node, val, data):
            src = data.monitored_item.Value.SourceTimestamp
            if src is not None:
                lat.append((time.time() - src.timestamp()) * 1e3)

    async with client:
        idx = await client.get_namespace_index(ns_uri)
        nodes = [await client.nodes.objects.get_child([f'{idx}:Circuits', f'{idx}:{c}',
                                                      f'{idx}:SimTime']) for c in circuits]
        sub = await client.create_subscription(10, Handler())
        await sub.subscribe_data_change(nodes, queuesize=100, sampling_interval=0)
        await asyncio.sleep(2.0)          # the first notifications carry the current values
        lat.clear()
        await asyncio.sleep(seconds)
        got = list(lat)
        await sub.delete()
    return got


def stats(xs):
    xs = sorted(xs)
    if not xs:
        return {'n': 0, 'p50_ms': None, 'p99_ms': None, 'max_ms': None}
    q = lambda p: xs[min(len(xs) - 1, int(p * len(xs)))]  # noqa: E731
    return {'n': len(xs), 'p50_ms': round(q(0.5), 3), 'p99_ms': round(q(0.99), 3),
            'max_ms': round(xs[-1], 3)}


def run_case(n, rtf, seconds, work, key, cert):
    """Both servers at once (the same load on the machine), measured side by side."""
    users = work / f'users_{n}.yaml'
    subprocess.run([SKINTRACE, 'opcua', 'user', 'add', '--users', str(users), '--name', 'bench',
                    '--role', 'viewer', '--iterations', '1000'], input='bench-pw\n', text=True,
                   check=True, capture_output=True)
    pki = work / f'pki_{n}'
    (pki / 'trusted' / 'certs').mkdir(parents=True)
    (pki / 'trusted' / 'certs' / 'bench_client.der').write_bytes(cert.read_bytes())
    port, bare_port = free_port(), free_port()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    up = subprocess.Popen([SKINTRACE, 'up', '--circuits', str(n), '--opcua', str(port),
                           '--opcua-users', str(users), '--opcua-pki', str(pki),
                           '--real-time-factor', str(rtf), '--duration-s', '0',
                           '--log-dir', str(work / f'logs_{n}')],
                          env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                          start_new_session=True)
    folder = work / f'bare_{n}'
    folder.mkdir()
    bare = subprocess.Popen([sys.executable, '-c', BARE, str(bare_port), str(n), str(10.0 / rtf),
                             str(folder)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_port(port, up, 180.0)
        wait_port(bare_port, bare, 60.0)
        circuits = ['circuit'] if n == 1 else [f'circuit_{i}' for i in range(1, n + 1)]

        async def both():
            return await asyncio.gather(
                measure(f'opc.tcp://127.0.0.1:{port}/skintrace', 'urn:skintrace', circuits,
                        key, cert, 'bench', 'bench-pw', seconds),
                measure(f'opc.tcp://127.0.0.1:{bare_port}/bare', 'urn:bare',
                        [f'circuit_{i}' for i in range(1, n + 1)], key, cert, 'bench', 'x',
                        seconds))
        return asyncio.run(both())
    finally:
        bare.terminate()
        up.send_signal(signal.SIGINT)
        try:
            up.wait(60)
        except subprocess.TimeoutExpired:
            os.killpg(up.pid, signal.SIGKILL)
            up.wait()
        bare.wait(30)


HEADING = '## OPC UA gateway: sample-to-notification latency (bench/bench_opcua.py)'


def section(result):
    """The BENCHMARKS.md section of one run (``result``: the JSON line)."""
    out = [HEADING, '',
           f"`python bench/bench_opcua.py --seconds {result['seconds']:g} --rtf {result['rtf']:g}`: "
           'the gateway (`up --circuits N --opcua`) and a bare asyncua server with the same '
           'variables, security (SignAndEncrypt Basic256Sha256, user name) and rate running at '
           'the same time, one client session each; latency = arrival at the client - '
           "SourceTimestamp (the sample's arrival in the server's process). "
           f"Load average at the end: {result.get('load_average')} on 2 CPUs (the machine was "
           'loaded: other sessions ran beside it).', '',
           '| circuits | gateway n | gateway p50 ms | gateway p99 ms | bare n | bare p50 ms | '
           'bare p99 ms | p99 gateway / bare |',
           '| --- | --- | --- | --- | --- | --- | --- | --- |']
    for r in result['rows']:
        g, b = r['gateway'], r['bare']
        out.append(f"| {r['circuits']} | {g['n']} | {g['p50_ms']} | {g['p99_ms']} | {b['n']} | "
                   f"{b['p50_ms']} | {b['p99_ms']} | {r['p99_ratio']} |")
    return '\n'.join(out) + '\n'


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=15.0, help='measurement per case [s wall]')
    ap.add_argument('--circuits', type=int, nargs='+', default=[1, 10])
    ap.add_argument('--rtf', type=float, default=50.0, help='real-time factor (h = 10 s)')
    ap.add_argument('--update', action='store_true', help='also render BENCHMARKS.md from the results files')
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix='bench_opcua_') as tmp:
        work = Path(tmp)
        key, cert = asyncio.run(client_cert(work))
        rows = []
        for n in args.circuits:
            gw, bare = (stats(x) for x in run_case(n, args.rtf, args.seconds, work, key, cert))
            ratio = (gw['p99_ms'] / bare['p99_ms']) if gw['p99_ms'] and bare['p99_ms'] else None
            rows.append({'circuits': n, 'gateway': gw, 'bare': bare,
                         'p99_ratio': round(ratio, 2) if ratio else None})
    result = {'bench': 'opcua_latency', 'rtf': args.rtf, 'seconds': args.seconds, 'rows': rows,
              'load_average': [round(x, 1) for x in os.getloadavg()]}
    text = section(result)
    print(text)
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    import benchlib
    sys.exit(benchlib.run(main))
