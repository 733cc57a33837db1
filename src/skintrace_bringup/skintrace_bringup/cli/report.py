"""``skintrace report OUTDIR``: the paper's figures and a metrics table, with the targets.

Runs a fixed set of in-process closed-loop scenarios on the paper plant
(f limited to 0..300 Hz, 2000 s, setpoint 80 C) and writes into OUTDIR:

- ``fig7_adrc_vs_pid.png``: pipe temperature under the robust LADRC and the
  SIMC PID with D(z) at the input, 0.5 m/s (the paper's Fig. 7);
- ``fig8_frequency_power.png``: f and P under the LADRC (Fig. 8);
- ``fig9_flows.png``: 0.3 / 0.5 / 0.8 m/s with one tuning (Fig. 9);
- ``paper_literal.png``: the paper's own controller (Sec. 5 numbers, Eqs. 40-42)
  on the paper's plant: it runs into the frequency limits and never settles;
- ``dead_time_handling.png``: delayed-input ESO against the Smith predictor;
- ``scenario_NAME.png`` (with ``--scenario NAME``): an operating scenario on
  the ``pipeline`` plant, temperatures along the line over time and the
  coldest point against protection + margin (its summary in ``report.json``
  under ``operating_scenario``);
- ``metrics.md``: every scenario's metrics and the targets with pass/fail;
- ``report.json``: the same as data.

The scenario set and the target checks live here (:func:`collect`) so that
``bench/bench_control_quality.py`` reports the very same numbers.
"""

import json
import os

from skintrace_control.closed_loop import build, design_model, simulate
from skintrace_plant.presets import HammersteinPreset, get_preset
from skintrace_plant.simulator import PlantConfig

from .output import print_json

SETPOINT_C = 80.0
FLOWS = (0.3, 0.5, 0.8)


def _s(sid, label, controller='ladrc', tuning='robust', disturbance='none', v=0.5,
       handling=None, inverse='model', noise=0.0, slew=None, plant='paper', plant_gain=1.0):
    return dict(id=sid, label=label, controller=controller, tuning=tuning,
                disturbance=disturbance, velocity_m_s=v, dead_time_handling=handling,
                inverse=inverse, noise_c=noise, slew_hz_per_s=slew, plant=plant,
                plant_gain=plant_gain)


def scenarios():
    """The scenario list (ids are used by the targets and the figures)."""
    out = []
    for v in FLOWS:
        out.append(_s(f'robust_D_{v}', f'LADRC robust, D(z) at input, {v} m/s', disturbance='input', v=v))
        out.append(_s(f'pid_D_{v}', f'PID (SIMC), D(z) at input, {v} m/s', controller='pid',
                      tuning=None, disturbance='input', v=v))
    for v in FLOWS:
        out.append(_s(f'robust_nominal_{v}', f'LADRC robust, no D(z), {v} m/s', v=v))
    out.append(_s('pid_nominal_0.5', 'PID (SIMC), no D(z), 0.5 m/s', controller='pid', tuning=None))
    out.append(_s('fast_nominal_0.5', 'LADRC fast, no D(z), 0.5 m/s (nominal plant)', tuning='fast'))
    out.append(_s('fast_D_0.5', 'LADRC fast, D(z) at input, 0.5 m/s (outside its design)',
                  tuning='fast', disturbance='input'))
    out.append(_s('paper_D_0.5', "paper's controller as printed, D(z) at input, 0.5 m/s",
                  controller='ladrc-paper', tuning=None, disturbance='input'))
    out.append(_s('paper_nominal_0.5', "paper's controller as printed, no D(z), 0.5 m/s",
                  controller='ladrc-paper', tuning=None))
    for v in FLOWS:
        out.append(_s(f'robust_smith_D_{v}', f'LADRC robust, Smith predictor variant, D(z), {v} m/s',
                      disturbance='input', v=v, handling='smith'))
    out.append(_s('robust_smith_nominal_0.5', 'LADRC robust, Smith predictor variant, no D(z), 0.5 m/s',
                  handling='smith'))
    out.append(_s('fast_delayed_nominal_0.5', 'LADRC fast, delayed-input variant, no D(z), 0.5 m/s',
                  tuning='fast', handling='delayed_input'))
    out.append(_s('robust_D_0.5_printed_inverse', 'LADRC robust, D(z), paper-printed inverse 1.49 sqrt(P)',
                  disturbance='input', inverse='paper_printed'))
    out.append(_s('robust_D_0.5_slew', 'LADRC robust, D(z), soft start 2 Hz/s', disturbance='input',
                  slew=2.0))
    out.append(_s('robust_outnoise_0.5', 'LADRC robust, D(z) as output noise, 0.2 K', disturbance='output_noise',
                  noise=0.2))
    out.append(_s('robust_physical_0.5', "LADRC robust on the 'physical' plant (4 C ambient)",
                  plant='physical'))
    # beyond the target set: the plant's b1 off by -20 % / +25 % (the spread of Tab. 2's
    # b1 estimates), the controllers still designed on the nominal model
    for g in (0.8, 1.25):
        for handling, name in ((None, 'robust'), ('smith', 'robust, Smith variant')):
            out.append(_s(f'{name}_D_0.3_b1x{g}', f'LADRC {name}, D(z), 0.3 m/s, plant b1 x {g}',
                          disturbance='input', v=0.3, handling=handling, plant_gain=g))
        out.append(_s(f'robust_nominal_0.5_b1x{g}', f'LADRC robust, no D(z), 0.5 m/s, plant b1 x {g}',
                      plant_gain=g))
    return out


def run_scenario(sc, duration_s=2000.0):
    """One scenario -> (Trajectory, metrics dict); None if its plant preset is unavailable."""
    try:
        preset = get_preset(sc['plant'])
    except ValueError:
        return None
    pc = PlantConfig(preset=sc['plant'], flow_velocity_m_s=sc['velocity_m_s'],
                     disturbance=sc['disturbance'], noise_std_c=sc['noise_c'], seed=0)
    model = design_model(pc, preset)          # designed on the nominal model, always
    g = sc.get('plant_gain', 1.0)
    if g != 1.0:
        m = preset.model
        preset = HammersteinPreset(f"{preset.name}-b1x{g:g}", preset.k0_w_per_hz2, m.a1, m.b1 * g,
                                   m.d, m.sample_period_s, preset.nominal_velocity_m_s,
                                   preset.ambient_c, source=f'{preset.name} with b1 x {g:g}')
    ctl, cmd = build(sc['controller'], sc['tuning'] or 'robust', pc, inverse=sc['inverse'],
                     slew_rate_hz_per_s=sc['slew_hz_per_s'],
                     dead_time_handling=sc['dead_time_handling'], model=model, preset=preset)
    tr = simulate(pc, ctl, cmd, SETPOINT_C, duration_s, preset=preset)
    m = tr.metrics()
    m['dead_time_handling'] = getattr(ctl.config, 'dead_time_handling', None)
    m['config'] = ctl.config.describe()
    return tr, m


def _target(name, sid, key, limit, value, ok, unit=''):
    return dict(target=name, scenario=sid, metric=key, limit=limit, value=value, pass_=bool(ok),
                unit=unit)


def check_targets(res):
    """The targets of the brief, each with the measured value and pass/fail."""
    t = []

    def m(sid):
        return res[sid][1] if res.get(sid) else None

    for v in FLOWS:
        a, p = m(f'robust_D_{v}'), m(f'pid_D_{v}')
        ts = a['settling_time_s']
        t.append(_target(f'robust, D(z), {v} m/s: settling', f'robust_D_{v}', 'settling_time_s',
                         '<= 250 s', ts, ts is not None and ts <= 250.0, 's'))
        t.append(_target(f'robust, D(z), {v} m/s: overshoot', f'robust_D_{v}', 'overshoot_pct',
                         '<= 5 %', a['overshoot_pct'], a['overshoot_pct'] <= 5.0, '%'))
        ratio = a['iae'] / p['iae']
        t.append(_target(f'robust, D(z), {v} m/s: IAE / IAE(PID)', f'robust_D_{v}', 'iae_ratio',
                         '<= 0.67', ratio, ratio <= 0.67))
    a = m('robust_nominal_0.5')
    ts = a['settling_time_s']
    t.append(_target('robust, nominal plant: settling', 'robust_nominal_0.5', 'settling_time_s',
                     '<= 400 s', ts, ts is not None and ts <= 400.0, 's'))
    t.append(_target('robust, nominal plant: overshoot', 'robust_nominal_0.5', 'overshoot_pct',
                     '<= 2 %', a['overshoot_pct'], a['overshoot_pct'] <= 2.0, '%'))
    a = m('fast_nominal_0.5')
    ts = a['settling_time_s']
    t.append(_target('fast, nominal plant: settling (floor 70 s)', 'fast_nominal_0.5',
                     'settling_time_s', '<= 160 s', ts, ts is not None and ts <= 160.0, 's'))
    t.append(_target('fast, nominal plant: overshoot', 'fast_nominal_0.5', 'overshoot_pct',
                     '<= 2 %', a['overshoot_pct'], a['overshoot_pct'] <= 2.0, '%'))
    f = a['steady_state_frequency_hz']
    t.append(_target('fast, nominal plant: steady f', 'fast_nominal_0.5', 'steady_state_frequency_hz',
                     '199.8 +- 0.5 Hz', f, abs(f - 199.8) <= 0.5, 'Hz'))
    return t


#: The scenarios :func:`check_targets` reads (the targets' own and the PID baselines).
TARGET_SCENARIOS = tuple([f'robust_D_{v}' for v in FLOWS] + [f'pid_D_{v}' for v in FLOWS]
                         + ['robust_nominal_0.5', 'fast_nominal_0.5'])


def collect_targets(duration_s=2000.0):
    """Only the scenarios of the targets (about 1 s): the CI gate of the tunings.

    Returns the list of :func:`check_targets`; the values are those of
    :func:`collect` (same scenarios, same code).
    """
    res = {sc['id']: run_scenario(sc, duration_s) for sc in scenarios()
           if sc['id'] in TARGET_SCENARIOS}
    return check_targets(res)


def collect(duration_s=2000.0):
    """Run every scenario; returns (results {id: (traj, metrics) or None}, targets, scenario list)."""
    scs = scenarios()
    res = {sc['id']: run_scenario(sc, duration_s) for sc in scs}
    return res, check_targets(res), scs


# --- output ------------------------------------------------------------------

def _fmt(v, nd=1):
    if v is None:
        return 'never'
    if isinstance(v, bool):
        return 'yes' if v else 'no'
    if isinstance(v, float):
        return f'{v:.{nd}f}'
    return str(v)


def targets_markdown(targets):
    lines = ['| target | measured | limit | result |', '| --- | --- | --- | --- |']
    for t in targets:
        v = t['value']
        vs = _fmt(v, 3 if t['metric'] == 'iae_ratio' else (2 if t['metric'] != 'settling_time_s' else 0))
        if t['unit'] and v is not None:
            vs += f" {t['unit']}"
        lines.append(f"| {t['target']} | {vs} | {t['limit']} | {'pass' if t['pass_'] else 'FAIL'} |")
    return '\n'.join(lines)


def scenarios_markdown(res, scs):
    pid_iae = {v: res[f'pid_D_{v}'][1]['iae'] for v in FLOWS if res.get(f'pid_D_{v}')}
    lines = ['| scenario | dead time | settling [s] | overshoot [%] | IAE [K s] | IAE / PID | '
             'final T [C] | final f [Hz] | energy [kWh] | samples at a limit |',
             '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for sc in scs:
        r = res.get(sc['id'])
        if r is None:
            lines.append(f"| {sc['label']} | - | plant preset '{sc['plant']}' not available | | | | | | | |")
            continue
        m = r[1]
        ratio = ''
        if (sc['disturbance'] == 'input' and sc['velocity_m_s'] in pid_iae and sc['controller'] != 'pid'
                and sc['plant_gain'] == 1.0 and sc['plant'] == 'paper'):
            ratio = f"{m['iae'] / pid_iae[sc['velocity_m_s']]:.3f}"
        lines.append(f"| {sc['label']} | {m['dead_time_handling'] or '-'} | {_fmt(m['settling_time_s'], 0)} | "
                     f"{m['overshoot_pct']:.2f} | {m['iae']:.0f} | {ratio} | "
                     f"{m['final_temperature_c']:.2f} | {m['final_frequency_hz']:.2f} | "
                     f"{m['energy_kwh']:.2f} | {m['saturated_samples']} |")
    return '\n'.join(lines)


def _paper_literal_text(res):
    r = res.get('paper_D_0.5')
    if not r:
        return ''
    tr, m = r
    import numpy as np
    late = tr.frequency_hz[-50:]
    lo, hi = float(np.min(late)), float(np.max(late))
    tl, th = float(np.min(tr.true_c[-50:])), float(np.max(tr.true_c[-50:]))
    return ("The paper's controller taken literally (order-2 ESO, omega_c 0.35, omega_o 0.7, "
            "b0 0.0023, h 10 s, Eqs. 40-42, no dead-time handling) does not settle on the paper's "
            "own plant (docs/paper.md, C3): its linear loop is unstable (the request alternates "
            "in sign every sample and grows), so the output runs into both frequency limits and "
            f"stays in a limit cycle between {lo:.0f} and {hi:.0f} Hz, the temperature swinging "
            f"between {tl:.0f} and {th:.0f} C ({m['saturated_samples']} of {len(tr)} samples at a "
            "limit). Fig. 7 of the paper cannot be reproduced from the printed numbers; the rows "
            "above show it, and paper_literal.png plots it.")


def write_markdown(path, res, targets, scs):
    n_pass = sum(t['pass_'] for t in targets)
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write('# Control metrics (skintrace report)\n\n')
        fh.write('Paper plant y(k) = 0.2308 y(k-1) + 0.0023 P(k-7), P = 0.67 f^2, f in 0..300 Hz, '
                 'h = 10 s, setpoint 80 C from 0 C, 2000 s. Metrics on the true (noise-free) '
                 'temperature; settling = first sample after which it stays within 2 % of the '
                 'step (1.6 K); IAE/ITAE as left Riemann sums. "D(z)" is D(z) = 1 + 0.5 z^-1 at '
                 'the input port. One robust tuning for every row marked robust.\n\n')
        fh.write(f'## Targets ({n_pass} of {len(targets)} pass)\n\n')
        fh.write(targets_markdown(targets) + '\n\n')
        fh.write('## All scenarios\n\n')
        fh.write(scenarios_markdown(res, scs) + '\n\n')
        fh.write("## The paper's controller\n\n" + _paper_literal_text(res) + '\n')


def write_figures(outdir, res):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    def traj(sid):
        r = res.get(sid)
        return r[0] if r else None

    files = []

    def save(fig, name):
        p = os.path.join(outdir, name)
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        files.append(p)

    a, p = traj('robust_D_0.5'), traj('pid_D_0.5')
    fig, ax = plt.subplots(figsize=(8, 4.2))
    ax.plot(a.time_s, a.true_c, label='LADRC (robust)')
    ax.plot(p.time_s, p.true_c, '--', label='PID (SIMC)')
    ax.axhline(SETPOINT_C, color='k', lw=0.6)
    ax.axhspan(SETPOINT_C * 0.98, SETPOINT_C * 1.02, color='0.9')
    ax.set_xlabel('t [s]')
    ax.set_ylabel('tracing temperature [degC]')
    ax.set_title('Fig. 7: output, D(z) = 1 + 0.5 z^-1 at the input, 0.5 m/s')
    ax.legend()
    save(fig, 'fig7_adrc_vs_pid.png')

    fig, ax = plt.subplots(figsize=(8, 4.2))
    ax.plot(a.time_s, a.frequency_hz, 'C0--', label='f [Hz]')
    ax.set_xlabel('t [s]')
    ax.set_ylabel('supply frequency f [Hz]')
    ax2 = ax.twinx()
    ax2.plot(a.time_s, a.applied_power_w / 1000.0, 'C1', label='P [kW]')
    ax2.set_ylabel('heating power P [kW]')
    ax.set_ylim(0, 1.15 * max(1.0, float(a.frequency_hz.max())))
    ax2.set_ylim(0, 1.15 * max(1.0, float(a.applied_power_w.max()) / 1000.0))
    ax.set_title(f'Fig. 8: f and P under the LADRC (steady f = {a.frequency_hz[-1]:.1f} Hz with D(z))')
    fig.legend(loc='lower right', bbox_to_anchor=(0.88, 0.15))
    save(fig, 'fig8_frequency_power.png')

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for v in FLOWS:
        t = traj(f'robust_D_{v}')
        ax.plot(t.time_s, t.true_c, label=f'{v} m/s')
    ax.axhline(SETPOINT_C, color='k', lw=0.6)
    ax.axhspan(SETPOINT_C * 0.98, SETPOINT_C * 1.02, color='0.9')
    ax.set_xlim(0, 800)
    ax.set_xlabel('t [s]')
    ax.set_ylabel('tracing temperature [degC]')
    ax.set_title('Fig. 9: three flows, one (robust) tuning, D(z) at the input')
    ax.legend()
    save(fig, 'fig9_flows.png')

    t = traj('paper_D_0.5')
    fig, (x1, x2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    x1.plot(t.time_s, t.true_c, label='temperature')
    x1.axhline(SETPOINT_C, color='k', lw=0.6, label='setpoint')
    x1.set_ylabel('T [degC]')
    x1.set_title("The paper's controller as printed (Eqs. 40-42, wc 0.35, wo 0.7, b0 0.0023): no settling")
    x1.legend(loc='lower right')
    x2.plot(t.time_s, t.frequency_hz, label='f sent [Hz]')
    x2.set_ylabel('f [Hz]')
    x3 = x2.twinx()
    x3.plot(t.time_s, t.unlimited_power_w / 1000.0, 'C3', lw=0.6, label='unlimited request [kW]')
    x3.set_ylabel('request [kW]')
    x2.set_xlim(0, 400)
    x2.set_xlabel('t [s]')
    x2.legend(loc='upper left')
    x3.legend(loc='upper right')
    save(fig, 'paper_literal.png')

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for sid, lab, st in (('robust_D_0.5', 'delayed-input ESO, D(z)', 'C0'),
                         ('robust_smith_D_0.5', 'Smith predictor, D(z)', 'C1'),
                         ('robust_nominal_0.5', 'delayed-input ESO, no D(z)', 'C0--'),
                         ('robust_smith_nominal_0.5', 'Smith predictor, no D(z)', 'C1--'),
                         ('fast_nominal_0.5', "'fast' (Smith), no D(z)", 'C2')):
        tt = traj(sid)
        if tt is not None:
            ax.plot(tt.time_s, tt.true_c, st, label=lab)
    ax.axhline(SETPOINT_C, color='k', lw=0.6)
    ax.set_xlim(0, 800)
    ax.set_xlabel('t [s]')
    ax.set_ylabel('tracing temperature [degC]')
    ax.set_title('Dead-time handling: each variant with its own searched tuning')
    ax.legend()
    save(fig, 'dead_time_handling.png')
    return files


def add_arguments(parser):
    parser.add_argument('outdir', metavar='OUTDIR', help='directory for the figures and metrics.md')
    parser.add_argument('--duration-s', type=float, default=2000.0, help='run length [s] (2000)')
    parser.add_argument('--no-figures', action='store_true', help='only metrics.md and report.json')
    parser.add_argument('--scenario', metavar='FILE|NAME', default=None,
                        help='also run this operating scenario (e.g. shutdown.yaml) and write '
                             'scenario_NAME.png: temperatures along the line over time and the '
                             'coldest point against protection + margin')
    parser.add_argument('--json', action='store_true', help='print one JSON summary line')


def run(args):
    os.makedirs(args.outdir, exist_ok=True)
    res, targets, scs = collect(args.duration_s)
    md = os.path.join(args.outdir, 'metrics.md')
    write_markdown(md, res, targets, scs)
    files = [] if args.no_figures else write_figures(args.outdir, res)
    data = {
        'targets': [dict(t, **{'pass': t.pop('pass_')}) for t in [dict(x) for x in targets]],
        'scenarios': [dict(sc, metrics=(res[sc['id']][1] if res.get(sc['id']) else None))
                      for sc in scs],
    }
    if getattr(args, 'scenario', None):
        from .scenario_report import run_named, write_figure
        sc, tr, ssum = run_named(args.scenario)
        data['operating_scenario'] = ssum
        if not args.no_figures:
            files.append(write_figure(tr, ssum, os.path.join(args.outdir,
                                                             f'scenario_{sc.name}.png')))
    with open(os.path.join(args.outdir, 'report.json'), 'w', encoding='utf-8') as fh:
        json.dump(data, fh, indent=1, default=float)
    n_pass = sum(t['pass'] for t in data['targets'])
    summary = {'outdir': args.outdir, 'metrics_md': md, 'figures': files,
               'targets_passed': n_pass, 'targets_total': len(targets),
               'all_targets_pass': n_pass == len(targets)}
    if args.json:
        print_json(summary)
    else:
        print(targets_markdown(targets))
        print(f'\nwrote {md} and {len(files)} figures to {args.outdir}')
    return 0
