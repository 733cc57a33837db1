"""The what-if replay of one circuit of a multi-circuit run's bag (circuit:=NAME), and
the one-line error naming the circuits without it."""

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy', reason='rclpy (ROS 2) is not installed: what-if '
                                            'circuit tests NOT RUN')

from skintrace_bringup.bag import samples as bagdata  # noqa: E402
from skintrace_bringup.bag.reader import open_bag  # noqa: E402

from rosgraph import fresh_domain_id, ros_env, run_cli  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.graph]
N = 12


@pytest.fixture
def two_circuit_bag(tmp_path):
    t = 10.0 * np.arange(N)
    y = 20.0 + 2.0 * np.arange(N)
    return bagdata.write_bag(str(tmp_path / 'two'), t, y, np.full(N, 100.0),
                             namespaces=('circuit_1', 'circuit_2'))


def test_whatif_replays_the_named_circuit(two_circuit_bag, tmp_path):
    out = tmp_path / 'whatif'
    env = ros_env(fresh_domain_id())
    res, summary = run_cli(['up', '--launch', 'whatif.launch.yaml', '--arg',
                            f'bag:={two_circuit_bag}', '--arg', 'circuit:=circuit_2',
                            '--arg', 'rate:=50.0', '--record', str(out), '--json',
                            '--log-dir', str(tmp_path / 'logs')], env)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    reader = open_bag(str(out))
    counts = {name: t.count for name, t in reader.info.topics.items()}
    reader.close()
    # the what-if controller ran in the circuit's namespace and answered its samples
    assert counts.get('/circuit_2/heating/power', 0) >= N, counts
    # and only there: no controller answered under the other circuit or at the root
    assert not {'/circuit_1/heating/power', '/heating/power'} & set(counts), counts


def test_whatif_without_the_circuit_names_them(two_circuit_bag, tmp_path):
    env = ros_env(fresh_domain_id())
    res, _ = run_cli(['up', '--launch', 'whatif.launch.yaml', '--arg',
                      f'bag:={two_circuit_bag}', '--json', '--log-dir', str(tmp_path / 'logs'),
                      '--timeout-s', '60'], env, timeout_s=120)
    assert res.returncode != 0
    logs = '\n'.join(p.read_text(errors='replace') for p in (tmp_path / 'logs').rglob('*.log'))
    assert 'Traceback' not in logs
    assert 'under the circuits circuit_1, circuit_2: give the circuit (circuit:=NAME)' in logs, \
        logs[-3000:]


def _whatif_powers(tmp_path, bag, *extra):
    out = tmp_path / ('whatif' + '_'.join(a.replace(':=', '-') for a in extra[1::2]))
    env = ros_env(fresh_domain_id())
    args = ['up', '--launch', 'whatif.launch.yaml', '--arg', f'bag:={bag}', '--arg',
            'rate:=50.0', '--record', str(out), '--json', '--log-dir', str(tmp_path / 'logs')]
    res, _ = run_cli(args + list(extra), env)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    from rclpy.serialization import deserialize_message
    from skintrace_msgs.msg import HeatingPower
    reader = open_bag(str(out))
    powers = [deserialize_message(m.data, HeatingPower).power_w
              for m in reader.messages(['/heating/power'])]
    reader.close()
    return np.asarray(powers)


def test_the_default_whatif_tuning_answers_a_recorded_rise_steadily(tmp_path):
    """A recorded rise to 80 C (the demo's shape: dead time, then a first-order rise)
    replayed into the default what-if controller: its requests settle once the recording
    has (they do not swing between 0 W and the limit). A model-based tuning
    ('fast', a Smith predictor) compares the replayed measurement with its own model's
    response to its own power, which a replay never gives: it is no default."""
    n = 100
    t = 10.0 * np.arange(n)
    y = np.where(t < 60.0, 0.0, 80.0 * (1.0 - np.exp(-(t - 60.0) / 30.0)))
    bag = bagdata.write_bag(str(tmp_path / 'rise'), t, y, np.full(n, 18000.0))
    p = _whatif_powers(tmp_path, bag)
    assert p.size >= n - 2, p.size
    tail = p[n // 2:]
    assert tail.max() - tail.min() < 0.05 * 60300.0, tail
