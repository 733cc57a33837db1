"""CLI verbs em, thermal and design.

JSON keys are a contract; values must equal what the pure modules compute;
bad input exits 2 with one line on stderr and no traceback. One case of each
verb, and one bad input, run as the user runs them (``./skintrace ...`` in a
subprocess: em's table and plot, thermal's JSON, design's "not feasible", em's
bad frequency); the others call the same dispatcher,
``skintrace_bringup.cli.main(argv)``, in process, because every Python start
costs seconds on a loaded machine (em and design import scipy: ~1.2 CPU s).
"""

import json
import os
import subprocess

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))
SKINTRACE = os.path.join(TOP, 'skintrace')

from skintrace_bringup.cli import main  # noqa: E402
from skintrace_plant import electromagnetics as em  # noqa: E402
from skintrace_plant.presets import get_preset  # noqa: E402


def skintrace(*args):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return subprocess.run([SKINTRACE, *args], cwd=TOP, env=env, capture_output=True,
                          text=True, timeout=300)


def skintrace_json(*args, rc=0):
    proc = skintrace(*args, '--json')
    assert proc.returncode == rc, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    return json.loads(lines[0])


def inproc(capsys, *args):
    """(exit code, stdout, stderr) of ``skintrace ARGS`` through the dispatcher, in process."""
    rc = main(list(args))
    out = capsys.readouterr()
    return rc, out.out, out.err


def inproc_json(capsys, *args, rc=0):
    code, out, err = inproc(capsys, *args, '--json')
    assert code == rc, err
    lines = out.strip().splitlines()
    assert len(lines) == 1, out
    return json.loads(lines[0])


EM_KEYS = ('skin_depth_m', 'kr', 'M', 'N', 'resistance_ohm_eq13', 'reactance_ohm_eq14',
           'k0_eq16', 'wire_ac_resistance_ratio', 'pipe_resistance_ohm', 'power_w')


def test_em_json_matches_module(capsys):
    out = inproc_json(capsys, 'em', '--frequency-hz', '200')
    ref = em.em_summary(200.0)
    for key in EM_KEYS:
        assert key in out
    for key, value in ref.items():
        if isinstance(value, float):
            assert out[key] == pytest.approx(value, rel=1e-12), key
        else:
            assert out[key] == value, key
    # the docs/paper.md figures, through the CLI
    assert out['skin_depth_m'] == pytest.approx(0.515e-3, abs=0.5e-6)
    assert out['M'] == pytest.approx(0.0271, abs=5e-5)
    assert out['N'] == pytest.approx(0.0204, abs=5e-5)
    assert out['k0_eq16'] == pytest.approx(18.0, abs=0.5)
    assert out['pipe_resistance_ohm'] == pytest.approx(1.86, abs=0.01)
    assert 23500 < out['power_w'] < 24500


def test_em_options_reach_the_module(capsys):
    out = inproc_json(capsys, 'em', '--frequency-hz', '50', '--relative-permeability', '500',
                         '--conductivity-s-per-m', '5e6', '--radius-m', '0.03',
                         '--current-a', '80', '--length-m', '500', '--bessel-argument', 'exact')
    ref = em.em_summary(50.0, relative_permeability=500.0, conductivity_s_per_m=5e6,
                        radius_m=0.03, current_a=80.0, length_m=500.0, bessel_argument='exact')
    for key in EM_KEYS:
        assert out[key] == pytest.approx(ref[key], rel=1e-12), key


def test_em_table_and_plot(tmp_path):
    png = tmp_path / 'b.png'
    proc = skintrace('em', '--frequency-hz', '200', '--plot', str(png))
    assert proc.returncode == 0, proc.stderr
    assert 'skin depth' in proc.stdout and 'ohm' in proc.stdout and 'W/Hz^2' in proc.stdout
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_thermal_json_subprocess():
    out = skintrace_json('thermal', '--velocity-m-s', '0.5')
    assert (out['a1'], out['b1'], out['d']) == (-0.2308, 0.0023, 6)          # Eq. 29
    assert out['gain_k_per_w'] == pytest.approx(0.0023 / (1 - 0.2308), rel=1e-12)
    assert out['dead_time_s'] == 60.0


@pytest.mark.parametrize('preset, v', [('paper', '0.5'), ('paper', '0.8'), ('physical', '0.3')])
def test_thermal_json_matches_preset(capsys, preset, v):
    out = inproc_json(capsys, 'thermal', '--velocity-m-s', v, '--preset', preset)
    m = get_preset(preset).discrete_model(float(v), 10.0)
    for key in ('gain_k_per_w', 'time_constant_s', 'dead_time_s', 'a1', 'b1', 'd'):
        assert out[key] == pytest.approx(getattr(m, key), rel=1e-12), key
    if preset == 'paper' and v == '0.5':
        assert (out['a1'], out['b1'], out['d']) == (-0.2308, 0.0023, 6)   # Eq. 29


def test_thermal_table(capsys):
    rc, out, _ = inproc(capsys, 'thermal', '--velocity-m-s', '0.5')
    assert rc == 0
    assert 'K/W' in out and 'samples' in out


def test_design_defaults(capsys):
    out = inproc_json(capsys, 'design')
    for key in ('heat_loss_w_per_m', 'power_w', 'frequency_hz', 'supply_voltage_v', 'power_factor',
                'feasible', 'reason', 'paper_frequency_hz', 'current_at_f_max_a',
                'margin_to_f_max_hz'):
        assert key in out, key
    assert out['feasible'] is True and out['reason'] is None
    assert out['heat_loss_w_per_m'] == pytest.approx(25.76, abs=0.01)     # 1.74 pi 0.062 76
    assert out['power_w'] == pytest.approx(25.76e3, abs=5.0)
    assert out['paper_frequency_hz'] == pytest.approx((out['power_w'] / 0.67) ** 0.5, rel=1e-12)
    nl = em.PhysicalPower(100.0, 300.0)
    assert out['frequency_hz'] == pytest.approx(nl.frequency_hz(out['power_w']), rel=1e-9)
    op = em.HeatTracingCircuit().operating_point(out['frequency_hz'], current_a=100.0)
    assert out['supply_voltage_v'] == pytest.approx(op.supply_voltage_v, rel=1e-9)
    assert out['power_factor'] == pytest.approx(op.power_factor, rel=1e-9)
    assert out['margin_to_f_max_hz'] == pytest.approx(300.0 - out['frequency_hz'], rel=1e-12)


def test_design_not_reachable_subprocess():
    proc = skintrace('design', '--current-a', '80')
    assert proc.returncode == 1
    assert 'not feasible' in proc.stdout and 'Traceback' not in proc.stderr


@pytest.mark.parametrize('current, word', [('80', 'at most'), ('300', '0 Hz')])
def test_design_not_reachable_says_so(capsys, current, word):
    out = inproc_json(capsys, 'design', '--current-a', current, rc=1)
    assert out['feasible'] is False
    assert word in out['reason']
    assert out['frequency_hz'] is None and out['supply_voltage_v'] is None
    assert out['current_at_f_max_a'] == pytest.approx(95.4, abs=0.05)


def test_bad_input_subprocess_exits_2_with_one_line():
    proc = skintrace('em', '--frequency-hz', '-1')
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        'skintrace em: error: frequency_hz must be > 0, got -1.0']
    assert proc.stdout == ''


@pytest.mark.parametrize('args, name', [
    (('em', '--frequency-hz', '-1'), 'frequency_hz'),
    (('em', '--frequency-hz', 'nan'), 'frequency_hz'),
    (('em', '--frequency-hz', '200', '--conductivity-s-per-m=-6e6'), 'conductivity_s_per_m'),
    (('em', '--frequency-hz', '200', '--radius-m', '0'), 'radius_m'),
    (('thermal', '--velocity-m-s', '0'), 'velocity_m_s'),
    (('thermal', '--velocity-m-s', '0.5', '--preset', 'nope'), 'preset'),
    (('thermal', '--velocity-m-s', '0.5', '--sample-period-s', '7'), 'dead_time_s'),
    (('design', '--maintain-c', '2'), 'maintain_c'),
    (('design', '--length-m', 'nan'), 'length_m'),
    (('design', '--f-max-hz', '0'), 'f_max_hz'),
])
def test_bad_input_exits_2_with_one_line(capsys, args, name):
    rc, out, err = inproc(capsys, *args)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f'skintrace {args[0]}: error: ')
    assert name in lines[0]
    assert out == ''
