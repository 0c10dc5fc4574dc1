# Copyright 2026 The plate_saturation authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""``plate-saturation analyze``: frequency, force and gain studies with the offline engine.

Sub-subcommands (each with ``--json`` on stdout and ``--out DIR`` for CSV +
PNG; progress goes to stderr):

* ``frequency-response`` -- open vs closed loop over 10-40 Hz (thesis Figs.
  3.6, 3.7, 5.9, 5.15) for the controller at a fixed frequency and with
  lambda = Omega/2, AC- and DC-coupled feedback, with the stable/unstable
  branches of the perturbation theory (eqs. 2.58-2.64). Independent runs per
  point by default (every point starts from the open-loop steady state with
  the controller switched on at t = 0, v(0) = 0.1 V); ``--sweep continuation``
  sweeps up and down, each point starting from the previous one's state.
* ``force-response`` -- amplitude against excitation level (Figs. 5.10, 5.16).
* ``gain-study`` -- time histories over alpha (Fig. 3.2), gamma (Fig. 5.5),
  xi (Fig. 5.8), initial displacement and velocity (Figs. 5.6, 5.7).
"""

import csv
import json
import math
import os
import sys
import time

import numpy as np

from plate_saturation.core import perturbation as pt
from plate_saturation.core.actuator import ActuatorSettings
from plate_saturation.core.chain import Schedule
from plate_saturation.core.controller import ControllerGains
from plate_saturation.core.modal import ExcitationSettings
from plate_saturation.core.materials import MILLI_G
from plate_saturation.core.offline import (Case, OfflineLoop, lockin_amplitudes, measure,
                                           run_cases)
from plate_saturation.core.sensor import SensorSettings
from plate_saturation.core.theory import linear_amplitude

__all__ = ['add_arguments', 'run', 'frequency_response', 'force_response', 'gain_study',
           'mode_model']


def mode_model(natural_hz=17.9, damping=0.005):
    """The mode-1 plate of sec. 5.3.1 (plate solver shapes, THESIS_MODE1_PATCH)."""
    from plate_saturation.core.plate_modes import solve_plate_modes
    from plate_saturation.core.structures import THESIS_MODE1_PATCH, plate_modal_model
    return plate_modal_model(solve_plate_modes(count=6), [natural_hz], [damping],
                             [THESIS_MODE1_PATCH])


class _Progress:
    def __init__(self, label, enabled, total_s):
        self.label, self.enabled, self.total = label, enabled, total_s
        self.t0 = time.perf_counter()
        self.base = 0.0

    def __call__(self, done, steps, fs=2000.0):
        if not self.enabled:
            return
        sim = self.base + done / fs
        frac = min(sim / self.total, 1.0) if self.total else 1.0
        sys.stderr.write(f'\r[{self.label}] {100 * frac:5.1f}%  {sim:7.1f} of '
                         f'{self.total:.0f} s simulated, {time.perf_counter() - self.t0:5.1f} s')
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write('\n')


def _theory_at(case, mode=0):
    p = pt.loop_parameters(case.model, case.excitation, case.gains, case.sensor, case.actuator,
                           mode=mode)
    return p, pt.fixed_points(p)


def _configs(couplings, feedbacks):
    out = []
    for cp in couplings:
        for lam_mode in ('fixed', 'tracking'):
            for fb in feedbacks:
                out.append((f'{cp}-{lam_mode}-{fb}', cp, lam_mode, fb))
    return out


def frequency_response(fmin=10.0, fmax=40.0, points=41, excitation_mg=11.95, alpha=0.05,
                       gamma=1.0, xi=0.05, frequency=8.95, couplings=('position',),
                       feedbacks=('ac', 'dc'), duration=120.0, sweep='independent',
                       dwell=30.0, natural_hz=17.9, damping=0.005, sample_rate=2000.0,
                       progress=False) -> dict:
    """Steady plate amplitude against excitation frequency, open and closed loop.

    Closed-loop configurations: the controller at ``frequency`` (fixed) or
    at Omega/2 (tracking), AC-coupled (0.5 Hz) or DC-coupled feedback.
    Theory: eq. 2.58 (exact linear response for the open loop) and the fixed
    points of eqs. 2.57 with their stability (eqs. 2.59-2.64), with the
    static-deflection detuning for DC coupling.

    Returns
    -------
    dict
        JSON-ready: ``frequency_hz``, ``open_loop``, ``closed_loop`` (the
        first configuration), ``closed_loop_cases``, ``theory``.
    """
    model = mode_model(natural_hz, damping)
    freqs = np.linspace(fmin, fmax, points)
    sched = Schedule(enable_at=0.0, disable_at=-1.0, enabled=False, initial_displacement=0.1)
    off = Schedule(enable_at=-1.0, disable_at=-1.0, enabled=False)
    configs = _configs(couplings, feedbacks)
    sensors = {'ac': SensorSettings(sample_rate=sample_rate),
               'dc': SensorSettings(sample_rate=sample_rate, highpass_cutoff=0.0)}

    def case_for(cfg, f):
        _, cp, lam_mode, fb = cfg
        lam_f = frequency if lam_mode == 'fixed' else 0.5 * f
        return Case(model, excitation=ExcitationSettings(excitation_mg, float(f)),
                    sensor=sensors[fb], gains=ControllerGains(alpha, gamma, xi, float(lam_f),
                                                              cp),
                    actuator=ActuatorSettings(), schedule=sched)

    result = {'frequency_hz': freqs.tolist(), 'sweep': sweep,
              'settings': {'excitation_mg': excitation_mg, 'alpha': alpha, 'gamma': gamma,
                           'xi': xi, 'controller_frequency_hz': frequency,
                           'natural_hz': natural_hz, 'damping_ratio': damping,
                           'seconds_per_point': duration if sweep == 'independent' else dwell,
                           'sample_rate_hz': sample_rate}}
    closed = {}
    if sweep == 'independent':
        cases = [Case(model, excitation=ExcitationSettings(excitation_mg, float(f)),
                      sensor=sensors['ac'], schedule=off) for f in freqs]
        for cfg in configs:
            cases += [case_for(cfg, f) for f in freqs]
        prog = _Progress('frequency-response', progress, duration)
        res = run_cases(cases, duration, measure_periods=100,
                        progress=lambda d, s: prog(d, s, sample_rate))
        prog.close()
        result['open_loop'] = res['strain'][:points].tolist()
        for j, cfg in enumerate(configs):
            sl = slice(points * (j + 1), points * (j + 2))
            closed[cfg[0]] = {'strain': res['strain'][sl].tolist(),
                              'controller_v': res['state'][sl].tolist(),
                              'static_strain': res['strain_mean'][sl].tolist()}
    else:
        steps = int(round(dwell * sample_rate))
        order = {'up': list(range(points)), 'down': list(range(points))[::-1]}
        cases0 = [Case(model, excitation=ExcitationSettings(excitation_mg, float(freqs[0])),
                       sensor=sensors['ac'], schedule=off)]
        cases0 += [Case(model, excitation=ExcitationSettings(excitation_mg, float(freqs[0])),
                        sensor=sensors['ac'], schedule=off)]
        labels = [('open', 'up'), ('open', 'down')]
        for cfg in configs:
            for d in ('up', 'down'):
                idx0 = order[d][0]
                cases0.append(case_for(cfg, freqs[idx0]))
                labels.append((cfg, d))
        for i, (cfg, d) in enumerate(labels):
            f0 = freqs[order[d][0]]
            cases0[i] = cases0[i].with_changes(
                excitation=ExcitationSettings(excitation_mg, float(f0)))
        loop = OfflineLoop(cases0)
        store = {i: np.zeros(points) for i in range(len(labels))}
        vstore = {i: np.zeros(points) for i in range(len(labels))}
        prog = _Progress('frequency-response (continuation)', progress, dwell * points)
        for step_i in range(points):
            if step_i:
                exc, gains = [], []
                for i, (cfg, d) in enumerate(labels):
                    f = float(freqs[order[d][step_i]])
                    exc.append(ExcitationSettings(excitation_mg, f))
                    g = loop.cases[i].gains
                    if cfg != 'open' and cfg[2] == 'tracking':
                        g = g.with_changes(frequency=0.5 * f)
                    gains.append(g)
                loop.set_excitation(exc)
                loop.set_gains(gains)
            prog.base = step_i * dwell
            rec = loop.run(steps, record=('strain', 'feedback', 'state'),
                           record_from=steps // 2,
                           progress=lambda dd, ss: prog(dd, ss, sample_rate))
            m = measure(loop, rec, loop.cases)
            for i, (cfg, d) in enumerate(labels):
                store[i][order[d][step_i]] = m['strain'][i]
                vstore[i][order[d][step_i]] = m['state'][i]
        prog.close()
        result['open_loop'] = store[0].tolist()
        for i, (cfg, d) in enumerate(labels):
            if cfg == 'open':
                continue
            entry = closed.setdefault(cfg[0], {})
            entry[f'strain_{d}'] = store[i].tolist()
            entry[f'controller_v_{d}'] = vstore[i].tolist()
            entry['strain'] = entry.get('strain_up', store[i].tolist())
    result['closed_loop'] = closed[configs[0][0]]['strain']
    result['closed_loop_config'] = configs[0][0]
    result['closed_loop_cases'] = closed
    # theory
    om_n = 2 * math.pi * natural_hz
    p_n = model.participation[0] * excitation_mg * MILLI_G * abs(model.gage_strain[0])
    theory = {'open_loop_linear': [linear_amplitude(p_n, om_n, damping, 2 * math.pi * f)
                                   for f in freqs],
              'autoparametric_hz': {
                  'position': pt.autoparametric_frequency(natural_hz, 'position', damping),
                  'velocity': pt.autoparametric_frequency(natural_hz, 'velocity', damping)}}
    for cfg in configs:
        rows = {'linear': [], 'linear_stable': [], 'upper': [], 'upper_stable': [],
                'upper_kind': [], 'lower': [], 'lower_stable': [], 'lower_kind': []}
        for f in freqs:
            _, fps = _theory_at(case_for(cfg, f))
            by = {fp.branch: fp for fp in fps}
            for br in ('linear', 'upper', 'lower'):
                fp = by.get(br)
                rows[br].append(fp.strain if fp else None)
                rows[br + '_stable'].append(bool(fp.stable) if fp else None)
                if br != 'linear':
                    rows[br + '_kind'].append(fp.kind if fp else None)
        theory[cfg[0]] = rows
    result['theory'] = theory
    return result


def force_response(levels_mg=None, frequency_hz=17.9, alpha=0.05, gamma=1.0, xi=0.05,
                   frequency=8.95, coupling='position', highpass=0.5, duration=120.0,
                   natural_hz=17.9, damping=0.005, sample_rate=2000.0,
                   progress=False, sweep='independent', dwell=30.0) -> dict:
    """Steady plate amplitude against base-excitation level (Figs. 5.10, 5.16).

    Open loop is linear in the level; closed loop follows it up to the
    critical level of eq. 2.62 and stays at eq. 2.59 beyond. ``sweep =
    'independent'``: every level starts from its open-loop steady state with
    the controller switched on at t = 0 (v(0) = 0.1 V), run ``duration`` s;
    ``'continuation'``: the level is stepped up, ``dwell`` s per level, each
    from the previous level's state (the controller stays on).

    Returns
    -------
    dict
        ``excitation_mg``, ``open_loop``, ``closed_loop`` (microstrain),
        ``critical_mg`` (eq. 2.62 in mg), ``theory``.
    """
    model = mode_model(natural_hz, damping)
    if levels_mg is None:
        levels_mg = np.linspace(0.1, 20.0, 21)
    levels = np.asarray(levels_mg, dtype=float)
    sensor = SensorSettings(sample_rate=sample_rate, highpass_cutoff=highpass)
    gains = ControllerGains(alpha, gamma, xi, frequency, coupling)
    on = Schedule(enable_at=0.0, disable_at=-1.0, initial_displacement=0.1)
    off = Schedule(enable_at=-1.0, disable_at=-1.0)
    cases = [Case(model, excitation=ExcitationSettings(float(a), frequency_hz), sensor=sensor,
                  gains=gains, schedule=off) for a in levels]
    cases += [c.with_changes(schedule=on) for c in cases]
    n = len(levels)
    if sweep == 'independent':
        prog = _Progress('force-response', progress, duration)
        res = run_cases(cases, duration, measure_periods=100,
                        progress=lambda d, s: prog(d, s, sample_rate))
        prog.close()
    else:
        loop = OfflineLoop([cases[0], cases[n]])
        steps = int(round(dwell * sample_rate))
        res = {'strain': np.zeros(2 * n), 'state': np.zeros(2 * n)}
        prog = _Progress('force-response (continuation)', progress, dwell * n)
        for i, a in enumerate(levels):
            if i:
                exc = ExcitationSettings(float(a), frequency_hz)
                loop.set_excitation([exc, exc])
            prog.base = i * dwell
            rec = loop.run(steps, record=('strain', 'feedback', 'state'),
                           record_from=steps // 2,
                           progress=lambda d, s: prog(d, s, sample_rate))
            m = measure(loop, rec, loop.cases)
            res['strain'][[i, n + i]] = m['strain']
            res['state'][[i, n + i]] = m['state']
        prog.close()
    ref = cases[n].with_changes(excitation=ExcitationSettings(1.0, frequency_hz))
    p1 = pt.loop_parameters(ref.model, ref.excitation, ref.gains, ref.sensor, ref.actuator)
    critical_mg = pt.critical_forcing(p1) / p1.f
    th_lin, th_sat, th_kind = [], [], []
    for a in levels:
        p = p1.with_changes(f=p1.f * a)
        fps = pt.fixed_points(p)
        th_lin.append(fps[0].strain)
        stable = [fp for fp in fps if fp.stable]
        th_sat.append(stable[0].strain if stable else None)
        th_kind.append(stable[0].branch if stable else None)
    return {'excitation_mg': levels.tolist(), 'open_loop': res['strain'][:n].tolist(),
            'closed_loop': res['strain'][n:].tolist(),
            'controller_v': res['state'][n:].tolist(), 'critical_mg': critical_mg,
            'theory': {'linear': th_lin, 'stable_branch': th_sat, 'stable_kind': th_kind,
                       'saturated_strain': pt.fixed_points(p1.with_changes(
                           f=p1.f * max(levels.max(), 2 * critical_mg)))[1].strain},
            'settings': {'frequency_hz': frequency_hz, 'alpha': alpha, 'gamma': gamma,
                         'xi': xi, 'controller_frequency_hz': frequency,
                         'coupling': coupling, 'highpass_hz': highpass, 'sweep': sweep,
                         'seconds_per_point': duration if sweep == 'independent' else dwell}}


_STUDIES = {
    'alpha': ('Fig. 3.2', 'alpha', [0.005, 0.015, 0.06, 0.075, 0.085, 0.09, 0.11, 0.5], {}),
    'alpha_experiment': ('Fig. 5.4', 'alpha', [0.01, 0.05, 0.12], {}),
    'gamma': ('Fig. 5.5', 'gamma', [1.0, 0.5, 0.25], {}),
    'xi': ('Fig. 5.8', 'xi', [0.01, 0.05, 0.1], {}),
    'initial_displacement': ('Fig. 5.6', 'v0', [0.5, 1.0, 1.6, 2.0], {'alpha': 0.03}),
    'initial_velocity': ('Fig. 5.7', 'dv0', [0.5, 1.0], {'alpha': 0.03, 'v0': 1.6}),
}


def gain_study(studies=tuple(_STUDIES), excitation_mg=11.95, duration=80.0, enable_at=5.0,
               highpass=0.5, natural_hz=17.9, damping=0.005, sample_rate=2000.0,
               every=4, progress=False) -> dict:
    """Time histories for a set of gains and initial conditions, all run at once.

    Base: Fig. 5.2 (11.95 mg at 17.9 Hz, alpha 0.05, gamma 1, xi 0.05,
    v(0) = 0.1 V, controller on at 5 s). Each study varies one parameter as
    in the thesis figure named in ``_STUDIES``.

    Returns
    -------
    dict
        Per study: values, steady plate strain and controller amplitude over
        the last 10 s, the theory (eq. 2.59 in microstrain, b of eq. 2.60),
        and envelopes (peak |strain| and |v| per 0.25 s).
    """
    model = mode_model(natural_hz, damping)
    sensor = SensorSettings(sample_rate=sample_rate, highpass_cutoff=highpass)
    exc = ExcitationSettings(excitation_mg, natural_hz)
    cases, labels = [], []
    for name in studies:
        fig, key, values, base = _STUDIES[name]
        for val in values:
            kw = {'alpha': 0.05, 'gamma': 1.0, 'xi': 0.05, 'v0': 0.1, 'dv0': 0.0}
            kw.update(base)
            kw[key] = val
            gains = ControllerGains(kw['alpha'], kw['gamma'], kw['xi'], natural_hz / 2.0)
            sch = Schedule(enable_at=enable_at, disable_at=-1.0,
                           initial_displacement=kw['v0'], initial_velocity=kw['dv0'])
            cases.append(Case(model, excitation=exc, sensor=sensor, gains=gains, schedule=sch))
            labels.append((name, val))
    loop = OfflineLoop(cases)
    steps = int(round(duration * sample_rate))
    prog = _Progress('gain-study', progress, duration)
    rec = loop.run(steps, record=('strain', 'state'), every=every,
                   progress=lambda d, s: prog(d, s, sample_rate))
    prog.close()
    t = rec['t']
    last = t >= duration - 10.0
    block = max(int(round(0.25 * sample_rate / every)), 1)
    nb = len(t) // block
    out = {'settings': {'excitation_mg': excitation_mg, 'frequency_hz': natural_hz,
                        'enable_at': enable_at, 'highpass_hz': highpass,
                        'duration_s': duration},
           'envelope_t': t[:nb * block].reshape(nb, block)[:, 0].tolist(), 'studies': {}}
    for i, (name, val) in enumerate(labels):
        st = rec['strain'][:, i]
        v = rec['state'][:, i]
        a_s = lockin_amplitudes(t[last], st[last], natural_hz)[0][0]
        a_v = lockin_amplitudes(t[last], v[last], natural_hz / 2.0)[0][0]
        p = pt.loop_parameters(cases[i].model, cases[i].excitation, cases[i].gains,
                               cases[i].sensor, cases[i].actuator)
        fps = [fp for fp in pt.fixed_points(p) if fp.stable]
        entry = out['studies'].setdefault(name, {'figure': _STUDIES[name][0],
                                                 'parameter': _STUDIES[name][1],
                                                 'cases': []})
        entry['cases'].append({
            'value': val, 'strain': float(a_s), 'controller_v': float(a_v),
            'diverged': bool(loop.diverged[i]),
            'theory_strain': fps[0].strain if fps else None,
            'theory_controller_v': fps[0].b if fps else None,
            'theory_kind': fps[0].kind if fps else None,
            'transient_peak': float(np.abs(st[t >= enable_at]).max()) if t[-1] >= enable_at
            else None,
            'settling_s': _settling(t, st - np.mean(st[last]), a_s, enable_at),
            'envelope_strain': np.abs(st[:nb * block]).reshape(nb, block).max(1).tolist(),
            'envelope_v': np.abs(v[:nb * block]).reshape(nb, block).max(1).tolist()})
    return out


def _settling(t, x, steady, start):
    """Seconds after ``start`` until |x| stays below 1.2 x the steady amplitude."""
    above = np.flatnonzero((np.abs(x) > 1.2 * steady) & (t >= start))
    if above.size == 0:
        return 0.0
    if above[-1] >= len(t) - 1:
        return None
    return float(t[above[-1] + 1] - start)


# -- output -------------------------------------------------------------------------------

def _figure(rows, cols, w=5.0, h=3.4):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w * cols, h * rows))
    FigureCanvasAgg(fig)
    return fig


def _none_to_nan(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def _write_frequency(res, out):
    names = list(res['closed_loop_cases'])
    with open(os.path.join(out, 'frequency-response.csv'), 'w', newline='') as fh:
        w = csv.writer(fh)
        cols = []
        for n in names:
            cols += [k for k in res['closed_loop_cases'][n] if k.startswith('strain')]
        header = ['frequency_hz', 'open_loop']
        keys = []
        for n in names:
            for k in res['closed_loop_cases'][n]:
                if k.startswith('strain') and not (k == 'strain' and
                                                   'strain_up' in res['closed_loop_cases'][n]):
                    header.append(f'{n}:{k}')
                    keys.append((n, k))
        header += [f'theory:{n}:{b}' for n in names for b in ('linear', 'upper', 'lower')]
        w.writerow(header)
        for i, f in enumerate(res['frequency_hz']):
            row = [f, res['open_loop'][i]]
            row += [res['closed_loop_cases'][n][k][i] for n, k in keys]
            row += [res['theory'][n][b][i] for n in names for b in ('linear', 'upper', 'lower')]
            w.writerow(['' if v is None else v for v in row])
    cols = min(4, len(names))
    rows = int(math.ceil(len(names) / cols))
    fig = _figure(rows, cols, 4.6, 3.8)
    f = np.asarray(res['frequency_hz'])
    for j, n in enumerate(names):
        ax = fig.add_subplot(rows, cols, j + 1)
        ax.semilogy(f, res['theory']['open_loop_linear'], '-', color='0.6', lw=0.8,
                    label='open loop, exact linear')
        ax.semilogy(f, res['open_loop'], 'o', mfc='none', color='0.4', ms=4,
                    label='controller off')
        entry = res['closed_loop_cases'][n]
        for k, mk in (('strain', '+'), ('strain_up', '^'), ('strain_down', 'v')):
            if k in entry and not (k == 'strain' and 'strain_up' in entry):
                ax.semilogy(f, entry[k], mk, color='C3', ms=5, label=f'controller on {k[7:]}')
        th = res['theory'][n]
        for br, c in (('linear', 'C0'), ('upper', 'C2'), ('lower', 'C1')):
            y = _none_to_nan(th[br])
            st = np.array([bool(s) if s is not None else False for s in th[br + '_stable']])
            ax.semilogy(f, np.where(st, y, np.nan), '-', color=c, lw=1.4,
                        label=f'{br} stable (eq. 2.57)')
            ax.semilogy(f, np.where(~st, y, np.nan), '--', color=c, lw=1.0,
                        label=f'{br} unstable')
        for cp, fa in res['theory']['autoparametric_hz'].items():
            if n.startswith(cp):
                ax.axvline(fa, color='k', lw=0.6, ls=':')
        ax.set_title(n, fontsize=9)
        ax.set_xlabel('excitation frequency (Hz)')
        ax.set_ylabel('strain amplitude (microstrain)')
        ax.set_ylim(1e-2, 1e3)
        if j == 0:
            ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, 'frequency-response.png'), dpi=110)
    return ['frequency-response.csv', 'frequency-response.png']


def _write_force(res, out):
    with open(os.path.join(out, 'force-response.csv'), 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['excitation_mg', 'open_loop', 'closed_loop', 'controller_v',
                    'theory_linear', 'theory_stable'])
        for i, a in enumerate(res['excitation_mg']):
            row = [a, res['open_loop'][i], res['closed_loop'][i], res['controller_v'][i],
                   res['theory']['linear'][i], res['theory']['stable_branch'][i]]
            w.writerow(['' if v is None else v for v in row])
    fig = _figure(1, 1, 6, 4)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(res['excitation_mg'], res['open_loop'], 'o', mfc='none', label='controller off')
    ax.plot(res['excitation_mg'], res['closed_loop'], '+', ms=8, label='controller on')
    ax.plot(res['excitation_mg'], _none_to_nan(res['theory']['stable_branch']), '-',
            label='theory (stable branch)')
    ax.axvline(res['critical_mg'], ls=':', color='k', label='critical (eq. 2.62)')
    ax.set_xlabel('base excitation (mg)')
    ax.set_ylabel('strain amplitude (microstrain)')
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, 'force-response.png'), dpi=110)
    return ['force-response.csv', 'force-response.png']


def _write_gain(res, out):
    with open(os.path.join(out, 'gain-study.csv'), 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['study', 'figure', 'value', 'strain', 'controller_v', 'theory_strain',
                    'theory_controller_v', 'settling_s', 'transient_peak', 'diverged'])
        for name, st in res['studies'].items():
            for c in st['cases']:
                w.writerow([name, st['figure'], c['value'], c['strain'], c['controller_v'],
                            c['theory_strain'], c['theory_controller_v'], c['settling_s'],
                            c['transient_peak'], c['diverged']])
    studies = list(res['studies'])
    fig = _figure(len(studies), 2, 5.5, 2.8)
    t = res['envelope_t']
    for j, name in enumerate(studies):
        st = res['studies'][name]
        for col, key, lab in ((0, 'envelope_strain', 'peak strain (microstrain)'),
                              (1, 'envelope_v', 'peak |v| (V)')):
            ax = fig.add_subplot(len(studies), 2, 2 * j + col + 1)
            for c in st['cases']:
                ax.semilogy(t, np.maximum(c[key], 1e-4), lw=0.9,
                            label=f"{st['parameter']}={c['value']}")
            ax.set_title(f"{st['figure']}: {name}", fontsize=8)
            ax.set_ylabel(lab, fontsize=7)
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, 'gain-study.png'), dpi=100)
    return ['gain-study.csv', 'gain-study.png']


# -- CLI --------------------------------------------------------------------------------

def _common(p):
    p.add_argument('--json', action='store_true', help='print the result as JSON on stdout')
    p.add_argument('--out', metavar='DIR', default=None, help='write CSV and PNG into DIR')
    p.add_argument('--quiet', action='store_true', help='no progress on stderr')
    p.add_argument('--alpha', type=float, default=0.05, help='feedback gain, 1/V (0.05)')
    p.add_argument('--gamma', type=float, default=1.0, help='control gain, 1/V (1)')
    p.add_argument('--xi', type=float, default=0.05, help='controller damping, 1/s (0.05)')
    p.add_argument('--natural', type=float, default=17.9, help='mode frequency, Hz (17.9)')
    p.add_argument('--damping', type=float, default=0.005, help='mode damping ratio (0.005)')
    p.add_argument('--sample-rate', type=float, default=2000.0, help='Hz (2000)')


def add_arguments(parser):
    """Add the ``analyze`` sub-subcommands to an argparse parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The ``analyze`` subparser; gets ``frequency-response``,
        ``force-response`` and ``gain-study`` under ``args.analysis``.
    """
    sub = parser.add_subparsers(dest='analysis', metavar='STUDY')
    sub.required = True
    fr = sub.add_parser('frequency-response', help='open vs closed loop over frequency '
                        '(Figs. 3.6, 3.7, 5.9, 5.15)')
    _common(fr)
    fr.add_argument('--fmin', type=float, default=10.0)
    fr.add_argument('--fmax', type=float, default=40.0)
    fr.add_argument('--points', type=int, default=41)
    fr.add_argument('--excitation', type=float, default=11.95, help='mg (11.95)')
    fr.add_argument('--frequency', type=float, default=8.95,
                    help='fixed controller frequency, Hz (8.95)')
    fr.add_argument('--coupling', choices=('position', 'velocity', 'both'), default='both')
    fr.add_argument('--feedback', choices=('ac', 'dc', 'both'), default='both',
                    help='AC-coupled (0.5 Hz) or DC-coupled feedback (default both)')
    fr.add_argument('--duration', type=float, default=120.0, help='s per point (120)')
    fr.add_argument('--sweep', choices=('independent', 'continuation'), default='independent')
    fr.add_argument('--dwell', type=float, default=30.0,
                    help='s per point with --sweep continuation (30)')
    fo = sub.add_parser('force-response', help='amplitude vs excitation (Figs. 5.10, 5.16)')
    _common(fo)
    fo.add_argument('--levels', type=float, nargs='+', default=None, metavar='MG')
    fo.add_argument('--max-mg', type=float, default=20.0)
    fo.add_argument('--points', type=int, default=21)
    fo.add_argument('--excitation-frequency', type=float, default=17.9)
    fo.add_argument('--frequency', type=float, default=8.95)
    fo.add_argument('--coupling', choices=('position', 'velocity'), default='position')
    fo.add_argument('--highpass', type=float, default=0.5, help='AC coupling, Hz (0 = DC)')
    fo.add_argument('--duration', type=float, default=120.0, help='s per level (120)')
    fo.add_argument('--sweep', choices=('independent', 'continuation'), default='independent')
    fo.add_argument('--dwell', type=float, default=30.0,
                    help='s per level with --sweep continuation (30)')
    gs = sub.add_parser('gain-study', help='time histories over alpha, gamma, xi and '
                        'initial conditions (Figs. 3.2, 5.5-5.8)')
    _common(gs)
    gs.add_argument('--studies', nargs='+', choices=tuple(_STUDIES), default=list(_STUDIES))
    gs.add_argument('--excitation', type=float, default=11.95)
    gs.add_argument('--duration', type=float, default=80.0)
    gs.add_argument('--highpass', type=float, default=0.5)


def _summary(name, res):
    if name == 'frequency-response':
        f = res['frequency_hz']
        names = ' '.join(f'{n[:22]:>22}' for n in res['closed_loop_cases'])
        lines = [f'{"f (Hz)":>7} {"open":>9} ' + names]
        for i in range(len(f)):
            lines.append(f'{f[i]:7.2f} {res["open_loop"][i]:9.3f} ' + ' '.join(
                f'{res["closed_loop_cases"][n]["strain"][i]:22.3f}'
                for n in res['closed_loop_cases']))
        return '\n'.join(lines)
    if name == 'force-response':
        lines = [f'critical level (eq. 2.62): {res["critical_mg"]:.3f} mg',
                 f'{"mg":>7} {"open":>9} {"closed":>9} {"theory":>9}']
        for i, a in enumerate(res['excitation_mg']):
            th = res['theory']['stable_branch'][i]
            lines.append(f'{a:7.2f} {res["open_loop"][i]:9.3f} {res["closed_loop"][i]:9.3f} '
                         f'{th if th is not None else float("nan"):9.3f}')
        return '\n'.join(lines)
    lines = []
    for n, st in res['studies'].items():
        lines.append(f'{st["figure"]} ({n}):')
        for c in st['cases']:
            th = c['theory_strain']
            lines.append(f'  {st["parameter"]}={c["value"]:<6} strain {c["strain"]:9.3f} '
                         f'(theory {th if th is not None else float("nan"):8.3f})  '
                         f'v {c["controller_v"]:7.3f}  settles '
                         f'{c["settling_s"] if c["settling_s"] is not None else "never"} s'
                         f'{"  diverged" if c["diverged"] else ""}')
    return '\n'.join(lines)


def _clean(obj):
    """JSON-safe copy: NaN/inf become None, numpy scalars become floats."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def run(args) -> int:
    """Execute ``plate-saturation analyze STUDY``.

    Parameters
    ----------
    args : argparse.Namespace
        As added by :func:`add_arguments`.

    Returns
    -------
    int
        0 on success, 2 on a bad argument.
    """
    name = args.analysis
    progress = not args.quiet
    common = dict(natural_hz=args.natural, damping=args.damping,
                  sample_rate=args.sample_rate, progress=progress)
    try:
        if name == 'frequency-response':
            if args.points < 2 or args.fmin <= 0 or args.fmax <= args.fmin:
                raise ValueError('need --points >= 2 and 0 < --fmin < --fmax')
            couplings = ('position', 'velocity') if args.coupling == 'both' else (
                args.coupling,)
            feedbacks = ('ac', 'dc') if args.feedback == 'both' else (args.feedback,)
            res = frequency_response(args.fmin, args.fmax, args.points, args.excitation,
                                     args.alpha, args.gamma, args.xi, args.frequency,
                                     couplings, feedbacks, args.duration, args.sweep,
                                     args.dwell, **common)
            writer = _write_frequency
        elif name == 'force-response':
            levels = args.levels if args.levels else np.linspace(
                args.max_mg / args.points, args.max_mg, args.points)
            res = force_response(levels, args.excitation_frequency, args.alpha, args.gamma,
                                 args.xi, args.frequency, args.coupling, args.highpass,
                                 args.duration, sweep=args.sweep, dwell=args.dwell,
                                 **common)
            writer = _write_force
        else:
            res = gain_study(args.studies, args.excitation, args.duration,
                             highpass=args.highpass, **common)
            writer = _write_gain
    except ValueError as exc:
        sys.stderr.write(f'analyze {name}: {exc}\n')
        return 2
    res = _clean(res)
    written = []
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        written = [os.path.join(args.out, p) for p in writer(res, args.out)]
        with open(os.path.join(args.out, f'{name}.json'), 'w') as fh:
            json.dump(res, fh)
        written.append(os.path.join(args.out, f'{name}.json'))
    if args.json:
        json.dump(res, sys.stdout)
        sys.stdout.write('\n')
    else:
        sys.stdout.write(_summary(name, res) + '\n')
        for p in written:
            sys.stdout.write(f'wrote {p}\n')
    return 0
