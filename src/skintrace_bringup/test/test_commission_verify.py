"""The commission command's stage lines, its clean in-process verification where no true
plant exists (the identified model stands in), and tables within a width."""

import io

import yaml

from skintrace_bringup.cli.output import print_table
from skintrace_bringup.commission_verify import ON_IDENTIFIED_MODEL, StageLog, verify_clean


def test_stage_lines_start_and_end_with_elapsed_time():
    ticks = iter([0.0, 1.25, 1.25, 4.0])
    out = io.StringIO()
    log = StageLog(stream=out, clock=lambda: next(ticks))
    log.start('experiment', '150 samples')
    log.start('identification')          # ends the experiment
    log.end('d 6')
    log.end()                            # nothing open: nothing written
    assert out.getvalue().splitlines() == [
        'skintrace commission: experiment ... (150 samples)',
        'skintrace commission: experiment done in 1.2 s',
        'skintrace commission: identification ...',
        'skintrace commission: identification done in 2.8 s: d 6']
    quiet = io.StringIO()
    q = StageLog(enabled=False, stream=quiet)
    q.start('tuning')
    q.end()
    assert quiet.getvalue() == ''


def test_print_table_wraps_long_values_within_the_width():
    rows = [('static curve', 'square law P = k0 f^2 from the measured power (rms residual '
                             '1.417e-12 W, 0.00 % of the largest)', ''),
            ('params file', '/a/very/long/path/' + 'x' * 120 + '/params.yaml', ''),
            ('wall time', 98.6, 's')]
    out = io.StringIO()
    print_table(rows, stream=out, width=100)
    lines = out.getvalue().splitlines()
    assert max(len(x) for x in lines) <= 100 and len(lines) > 3
    text = ''.join(x.strip() for x in lines)
    assert 'x' * 60 in text.replace(' ', '')
    wide = io.StringIO()
    print_table(rows, stream=wide)
    assert len(wide.getvalue().splitlines()) == 3


def test_print_table_shows_an_absent_value_as_a_dash_without_its_unit():
    out = io.StringIO()
    print_table([('settling time (2%)', None, 's'), ('steps per wall second', float('nan'),
                                                    '1/s'),
                 ('bag', None, ''), ('steps', 80, '')], stream=out)
    lines = [x.split() for x in out.getvalue().splitlines()]
    assert lines == [['settling', 'time', '(2%)', '-'], ['steps', 'per', 'wall', 'second', '-'],
                     ['bag', '-'], ['steps', '80']]


def test_clean_verification_on_the_identified_model_says_so(tmp_path):
    """No true plant: the paper plant's model (as commissioned) stands in; the report has
    the graph verification's keys and ``on`` says what it ran on. Oracle: the fast tuning
    settles the paper model at its floor, 70 s (docs/control.md), no overshoot."""
    from skintrace_bringup.commissioning import load_report, step_report
    from skintrace_plant.presets import PAPER, model_inline
    inline = model_inline(PAPER)
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({
        '/**/ladrc_controller': {'ros__parameters': {
            'controller_type': 'ladrc', 'tuning': 'fast', 'plant_preset': inline}},
        '/**/frequency_commander': {'ros__parameters': {'plant_preset': inline}}}))
    r = verify_clean(str(path), None, inline, 60, 60, 80.0, step_report, load_report)
    assert r['on'] == ON_IDENTIFIED_MODEL and r['noise_c'] == 0.0
    for key in ('settling_time_s', 'overshoot_pct', 'undershoot_pct', 'iae',
                'final_temperature_c', 'load', 'samples'):
        assert key in r
    assert r['samples'] == 120 and r['modes'] == ['run']
    assert r['settling_time_s'] == 70.0 and r['overshoot_pct'] < 0.5
