"""Traffic: trace every datagram a whole graph run sends (strace on the runner
and all node processes) and show that each one went to loopback. This is what
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST must guarantee (no multicast to
239.255.0.1, nothing on other interfaces)."""

import json
import os
import re
import shutil
import subprocess

import pytest

from rosgraph import fresh_domain_id, ros_env

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..'))
ADDR = re.compile(r'sin6?_addr=inet_(?:addr|pton)\((?:AF_INET6, )?"([^"]+)"')

pytestmark = [pytest.mark.ros, pytest.mark.graph]


def test_every_datagram_goes_to_loopback(tmp_path):
    if shutil.which('strace') is None:
        pytest.skip('strace is not installed: cannot trace the datagrams')
    trace = tmp_path / 'trace'
    env = ros_env(fresh_domain_id())
    # --seccomp-bpf (strace >= 5.3): the traced processes stop only at the three traced
    # calls, not at every system call (the run takes half the CPU time); same trace
    probe = subprocess.run(['strace', '-f', '--seccomp-bpf', '-qq', '-e', 'trace=sendto',
                            '-o', os.devnull, 'true'], capture_output=True, text=True)
    seccomp = ['--seccomp-bpf'] if probe.returncode == 0 and not probe.stderr else []
    res = subprocess.run(
        ['strace', '-f', *seccomp, '-qq', '-e', 'trace=sendto,sendmsg,sendmmsg', '-e', 'signal=none',
         '-o', str(trace), os.path.join(TOP, 'skintrace'), 'up', '--duration-s', '300',
         '--json', '--log-dir', str(tmp_path / 'logs')],
        env=env, capture_output=True, text=True, timeout=300, cwd=TOP)
    if res.returncode != 0 and 'ptrace' in res.stderr:
        pytest.skip(f'strace cannot trace here: {res.stderr.strip()[:200]}')
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert summary['ok'] and summary['steps'] == 30
    text = trace.read_text(errors='replace')
    addrs = ADDR.findall(text)
    assert addrs, 'the trace shows no datagram at all: nothing was checked'
    foreign = sorted({a for a in addrs if not (a.startswith('127.') or a == '::1')})
    assert not foreign, f'datagrams left loopback: {foreign}'
    assert '239.255.0.1' not in text
