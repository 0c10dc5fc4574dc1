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
"""What a run reports: steady amplitudes, the reduction in dB, the thesis-style plot.

Amplitudes are measured by a lock-in at the excitation frequency (least-
squares fit of offset + cos + sin over an integer number of excitation
periods), on the same window length before the controller is switched on
(uncontrolled) and just before it is switched off (controlled), as the
thesis quotes Fig. 5.2's reduction.
"""

import math

import numpy as np

__all__ = ['lockin_amplitude', 'steady_amplitudes', 'plot_run']


def lockin_amplitude(t, x, frequency_hz: float, start: float, stop: float,
                     others=()) -> float:
    """Amplitude of the ``frequency_hz`` component of x over [start, stop).

    Least-squares fit of an offset and a cosine/sine pair at ``frequency_hz``
    and at each frequency in ``others`` (fitted jointly, so a neighbouring
    tone -- 18.9 Hz next to 17.9 Hz in sec. 5.3.3 -- does not leak in). The
    window is shortened to a whole number of periods of ``frequency_hz``;
    returns NaN when fewer than two periods or 8 samples are available. The
    arithmetic is :func:`plate_saturation.core.tracking.lockin`.
    """
    from .core.tracking import lockin
    return lockin(t, x, frequency_hz, start, stop, others)


def steady_amplitudes(t, strain, frequency_hz, enable_at, disable_at, duration,
                      window=2.0, others=()) -> dict:
    """Uncontrolled, controlled and recovered strain amplitudes and the reduction.

    Windows of equal length ``window`` (s): [enable_at - window, enable_at),
    [disable_at - window, disable_at) and [duration - window, duration).
    """
    window = min(window, enable_at) if enable_at > 0 else window
    out = {'window_s': window}
    if enable_at <= 0 or window <= 0:
        out.update(uncontrolled_amplitude=math.nan, controlled_amplitude=math.nan,
                   reduction_db=math.nan, recovered_amplitude=math.nan)
        return out
    u = lockin_amplitude(t, strain, frequency_hz, enable_at - window, enable_at, others)
    stop = min(disable_at, duration) if disable_at > enable_at else duration
    c = lockin_amplitude(t, strain, frequency_hz, stop - window, stop, others)
    r = (lockin_amplitude(t, strain, frequency_hz, duration - window, duration, others)
         if disable_at > enable_at and duration - disable_at >= window else math.nan)
    out.update(uncontrolled_amplitude=u, controlled_amplitude=c,
               reduction_db=20.0 * math.log10(u / c) if u > 0 and c > 0 else math.nan,
               recovered_amplitude=r,
               controlled_window_s=[stop - window, stop],
               uncontrolled_window_s=[enable_at - window, enable_at])
    return out


def plot_run(series: dict, path, title: str = '', marks=(), spectra: bool = True) -> None:
    """Thesis-style figure: time histories (cf. Figs. 5.2, 5.12) and power spectra in
    dB (cf. Figs. 5.19, 5.20).

    ``series`` maps topic -> (t, values); uses ``sensor/strain`` (microstrain),
    ``plant/tip_acceleration`` (m/s^2, the beam's accelerometer: Figs. 6.6a,
    6.7), ``controller/state`` (V) and ``actuator/voltage`` (V, or A for
    Terfenol-D) where present.
    ``marks`` (s) are drawn as dashed lines; with two marks (controller on,
    off) the strain and tip-acceleration spectra are shown for the windows
    before each of them (uncontrolled and controlled), otherwise over the
    whole record.
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    from scipy import signal
    beam = _find(series, 'plant/tip_acceleration') is not None
    names = [('sensor/strain', ('root strain' if beam else 'plate response')
              + ' (microstrain)'),
             ('plant/tip_acceleration', 'tip acceleration (m/s^2)'),
             ('controller/state', 'controller response v (V)'),
             ('actuator/voltage', 'Terfenol-D current (A)' if beam else 'PZT voltage (V)')]
    present = [(k, label) for k, label in names if _find(series, k) is not None]
    if not present:
        raise ValueError('no sensor/strain, controller/state or actuator/voltage in the bag')
    cols = 2 if spectra else 1
    fig = Figure(figsize=(9 + 4 * (cols - 1), 2.6 * len(present) + 0.6), dpi=110)
    grid = fig.subplots(len(present), cols, squeeze=False,
                        gridspec_kw={'width_ratios': [2.2, 1][:cols]})
    for row, (key, label) in enumerate(present):
        t, v = _find(series, key)
        ax = grid[row, 0]
        matches = _find_all(series, key)
        if len(matches) > 1:          # one trace per namespaced instance (/mode1, /mode2)
            for name, (tt, vv) in matches:
                ax.plot(tt, vv, lw=0.4, label=name.rsplit('/', 2)[0] or '/')
            ax.legend(fontsize=7, loc='upper right')
        else:
            ax.plot(t, v, lw=0.4, color='k')
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
        for m in marks:
            ax.axvline(m, color='tab:red', lw=0.8, ls='--')
        if row == len(present) - 1:
            ax.set_xlabel('time (s)')
        if not spectra or len(t) < 16:
            continue
        fs = 1.0 / float(np.median(np.diff(t)))
        sp = grid[row, 1]
        windows = [('whole record', t[0], t[-1] + 1.0 / fs)]
        if len(marks) >= 2 and key in ('sensor/strain', 'plant/tip_acceleration'):
            span = min(10.0, marks[0] - t[0], marks[1] - marks[0])
            windows = [('no control', marks[0] - span, marks[0]),
                       ('with control', marks[1] - span, marks[1])]
        for name, a, b in windows:
            sel = (t >= a) & (t < b)
            if sel.sum() < 16:
                continue
            f, pxx = signal.welch(v[sel] - np.mean(v[sel]), fs=fs,
                                  nperseg=min(int(sel.sum()), int(4 * fs)))
            sp.plot(f, 10.0 * np.log10(np.maximum(pxx, 1e-30)), lw=0.7, label=name)
        sp.set_xlim(0, min(100.0, fs / 2))
        top = max(line.get_ydata().max() for line in sp.get_lines()) if sp.get_lines() else 0
        sp.set_ylim(top - 110.0, top + 10.0)
        sp.set_ylabel('power (dB)')
        sp.grid(True, lw=0.3)
        if len(windows) > 1:
            sp.legend(fontsize=7)
        if row == len(present) - 1:
            sp.set_xlabel('frequency (Hz)')
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(str(path))


def _find_all(series, key):
    return [(name, value) for name, value in sorted(series.items())
            if name == key or name.endswith('/' + key)]


def _find(series, key):
    for name, value in series.items():
        if name == key or name.endswith('/' + key):
            return value
    return None
