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
"""Is the controlled response steady, and is the controller tuned? (thesis ch. 6).

Fig. 6.6 (adaptive) reaches a steady state at about 60 s; Fig. 6.8 (fixed
controller) "does not reach steady state ... the beam response goes in and out
of tune". These functions put numbers on that from recorded signals:

* :func:`sliding_amplitudes`: the lock-in amplitude of the response at the
  excitation frequency (which may drift) over sliding windows;
* :func:`steadiness`: level, spread and settling of those amplitudes in the
  controlled interval, and a ``steady`` verdict;
* :func:`controller_frequency`: the controller's lambda/(2*pi) over time,
  replayed from the recorded ``estimator/frequency`` messages through the same
  :class:`~plate_saturation.core.controller.FrequencyTracker` the node uses;
* :func:`detuning`: |2*lambda - Omega|, the external mistuning sigma1 + sigma2 of
  eqs. 2.59-2.64 that sets the saturated level;
* :func:`harmonic_levels`: levels of the response at multiples of Omega/2
  (the actuator's superharmonic of order 4 in Fig. 6.7(a) is at 4*lambda = 2*Omega).
"""

import math

import numpy as np

from .controller import FrequencyTracker, TuningSettings

__all__ = ['sliding_amplitudes', 'steadiness', 'controller_frequency', 'detuning',
           'harmonic_levels', 'lockin']


def lockin(t, x, frequency_hz: float, start: float, stop: float, others=()) -> float:
    """Amplitude of the ``frequency_hz`` component of x over [start, stop).

    Least-squares fit of an offset and a cosine/sine pair at ``frequency_hz``
    and at each frequency in ``others`` (fitted jointly, so a neighbouring
    tone -- 18.9 Hz next to 17.9 Hz in sec. 5.3.3 -- does not leak in). The
    window is shortened to a whole number of periods of ``frequency_hz``
    ending at ``stop``; NaN for fewer than two periods or 8 samples. ``t``
    must be sorted (sample times).
    """
    t = np.asarray(t, dtype=float)
    period = 1.0 / frequency_hz
    periods = math.floor((stop - start) / period + 1e-9)
    if periods < 2:
        return math.nan
    start = stop - periods * period
    lo, hi = np.searchsorted(t, [start - 1e-12, stop - 1e-12])
    if hi - lo < 8:
        return math.nan
    ts = t[lo:hi]
    cols = [np.ones_like(ts)]
    for f in (frequency_hz,) + tuple(f for f in others if abs(f - frequency_hz) > 1e-9):
        om = 2.0 * math.pi * f
        cols += [np.cos(om * ts), np.sin(om * ts)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), np.asarray(x, dtype=float)[lo:hi],
                               rcond=None)
    return float(math.hypot(coef[1], coef[2]))


def sliding_amplitudes(t, x, frequency, start: float, stop: float, window: float = 2.0,
                       step: float = 1.0):
    """Lock-in amplitudes of x at the excitation frequency over sliding windows.

    Parameters
    ----------
    t, x : array_like
        Sample times (s) and signal.
    frequency : float or callable
        Excitation frequency in Hz, or ``frequency(t)`` for a drifting one
        (each window uses the frequency at its centre; a 3 %/60 s drift moves
        the phase by less than 0.02 rad against that over a 2 s window).
    start, stop : float
        Interval covered, s.
    window, step : float
        Window length and hop, s.

    Returns
    -------
    (ndarray, ndarray)
        Window end times and amplitudes.
    """
    f_of = frequency if callable(frequency) else (lambda _t: float(frequency))
    ends = np.arange(start + window, stop + 1e-9, step)
    amps = np.array([lockin(t, x, f_of(e - 0.5 * window), e - window, e) for e in ends])
    return ends, amps


def steadiness(ends, amps, reference: float, start: float, tolerance_db: float = 1.0,
               steady_time: float = 20.0) -> dict:
    """Level, spread and settling of window amplitudes in a controlled interval.

    Parameters
    ----------
    ends, amps : array_like
        From :func:`sliding_amplitudes` (window end times, amplitudes).
    reference : float
        Uncontrolled amplitude the levels are referred to (dB below it are
        positive: a "suppression").
    start : float
        Controller switch-on time, s (settling is counted from here).
    tolerance_db : float
        Band around the final level within which the response counts as
        settled, and the largest spread over the last ``steady_time`` s that
        counts as steady.
    steady_time : float
        Length of the final stretch judged for ``steady``, s.

    Returns
    -------
    dict
        ``suppression_db`` (final level, mean of the last ``steady_time`` s),
        ``min_suppression_db``/``max_suppression_db`` over all windows after
        switch-on, ``final_spread_db`` (max - min over the last
        ``steady_time`` s), ``settle_time_s`` (time after switch-on from which
        every window stays within ``tolerance_db`` of the final level; NaN if
        none), ``steady`` (final spread <= ``tolerance_db``) and ``swings``
        (how often the level passes from more than ``tolerance_db`` on one side
        of its final value to more than that on the other: the "in and out of
        tune" count; 0 for a monotonic approach).
    """
    ends = np.asarray(ends, dtype=float)
    amps = np.asarray(amps, dtype=float)
    sel = (ends > start) & np.isfinite(amps) & (amps > 0)
    nan = math.nan
    if not (reference > 0 and sel.any()):
        return {'suppression_db': nan, 'min_suppression_db': nan, 'max_suppression_db': nan,
                'final_spread_db': nan, 'settle_time_s': nan, 'steady': False,
                'swings': 0}
    e, a = ends[sel], amps[sel]
    db = 20.0 * np.log10(reference / a)
    last = e >= e[-1] - steady_time + 1e-9
    final = float(np.mean(db[last]))
    spread = float(db[last].max() - db[last].min())
    dev = db - final
    outside = np.abs(dev) > tolerance_db
    settle = nan
    if not outside[-1]:
        idx = np.nonzero(outside)[0]
        settle = float((e[idx[-1] + 1] if idx.size else e[0]) - start)
    # in and out of tune: how often the level swings from one side of its final value
    # to the other by more than the tolerance (a monotonic settling has none)
    sides = np.sign(dev[outside])
    swings = int(np.count_nonzero(sides[1:] != sides[:-1]))
    return {'suppression_db': final, 'min_suppression_db': float(db.min()),
            'max_suppression_db': float(db.max()), 'final_spread_db': spread,
            'settle_time_s': settle, 'steady': bool(spread <= tolerance_db),
            'swings': swings}


def controller_frequency(times, fixed: float, adaptive: bool, estimate_times=(),
                         estimates=(), tuning: TuningSettings = None, dt: float = 5e-4):
    """Controller frequency lambda/(2*pi) at ``times``, replayed from the estimates.

    The node's :class:`~plate_saturation.core.controller.FrequencyTracker` is
    stepped once per sample with the recorded ``estimator/frequency`` messages
    applied at their stamps, so the replay is the controller's own frequency
    (exact for the composed graph, where estimates are applied on arrival).

    Parameters
    ----------
    times : array_like
        Sample times (s, increasing) at which to report the frequency.
    fixed : float
        The ``frequency`` parameter (Hz); the answer when not adaptive.
    adaptive : bool
        Whether the controller follows the estimates.
    estimate_times, estimates : array_like
        Stamps (s) and values (Hz) of the estimator's messages.
    tuning : TuningSettings
        The controller's band and lag (defaults: wide band, no lag).
    dt : float
        Sample period, s.
    """
    times = np.asarray(times, dtype=float)
    if not adaptive:
        return np.full(times.shape, float(fixed))
    tracker = FrequencyTracker(tuning or TuningSettings(), dt, fixed)
    est_t = np.asarray(estimate_times, dtype=float)
    est_f = np.asarray(estimates, dtype=float)
    out = np.empty(times.shape)
    j = 0
    smooth = tracker.settings.time_constant > 0.0
    for i, t in enumerate(times):
        while j < est_t.size and est_t[j] <= t + 0.25 * dt:
            tracker.measure(float(est_f[j]))
            j += 1
        out[i] = tracker.step() if smooth else tracker.frequency
    return out


def detuning(controller_hz, excitation_hz) -> np.ndarray:
    """|2*lambda - Omega|/(2*pi) in Hz: the mistuning sigma1 + sigma2 of eq. 2.59."""
    return np.abs(2.0 * np.asarray(controller_hz) - np.asarray(excitation_hz))


def harmonic_levels(t, x, fundamental_hz: float, start: float, stop: float,
                    orders=(1, 2, 3, 4, 6)) -> dict:
    """Amplitudes of x at ``order * fundamental/2`` over [start, stop) (joint lock-in).

    With ``fundamental_hz`` the excitation frequency Omega, order 2 is Omega
    itself and order 4 the actuator's superharmonic 4*lambda = 2*Omega of
    Fig. 6.7(a). All orders are fitted together (offset + a cosine/sine pair
    per order, least squares over a whole number of periods of Omega/2), so a
    strong component does not leak into a weak one's estimate. Returns
    {order: amplitude}.
    """
    t = np.asarray(t, dtype=float)
    base = 0.5 * fundamental_hz
    periods = math.floor((stop - start) * base + 1e-9)
    nan = {n: math.nan for n in orders}
    if periods < 2:
        return nan
    start = stop - periods / base
    lo, hi = np.searchsorted(t, [start - 1e-12, stop - 1e-12])
    if hi - lo < 4 * len(orders) + 2:
        return nan
    ts = t[lo:hi]
    cols = [np.ones_like(ts)]
    for n in orders:
        om = 2.0 * math.pi * n * base
        cols += [np.cos(om * ts), np.sin(om * ts)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), np.asarray(x, dtype=float)[lo:hi],
                               rcond=None)
    return {n: float(math.hypot(coef[1 + 2 * i], coef[2 + 2 * i]))
            for i, n in enumerate(orders)}
