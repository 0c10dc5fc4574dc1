#!/usr/bin/env python3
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
"""Accuracy of the Schmitt-trigger frequency estimator (thesis sec. 6.1, issue item 1).

For tones of 11.875 and 17.9 Hz, amplitudes 1 mV, 1 V and 5 V, white noise over
the whole band 0..fs/2 at 40 and 20 dB SNR (signal power / noise power), and
``periods_averaged`` 1, 2, 4, 8, 16: the standard deviation of the estimates
in mHz, pooled over many seeds (each seed: its own noise and initial phase),
and the mean lag in periods when the tone ramps at 1 %/s (the lag is the delay
between the true instantaneous frequency and the estimate, at the sample the
estimate is published, times the frequency).

The estimator runs sample by sample, exactly as the node runs it, once per
seed with ``periods_averaged=1``; the N-period averages are formed from its
published periods the way the estimator forms them (N / sum of the last N
periods) -- ``test/estimator_test.py`` checks that this equals running it with
``periods_averaged=N``.

    python benchmarks/bench_estimator.py [--seeds 16] [--seconds 20] [--json]
"""

import argparse
import json
import math
from pathlib import Path
import sys
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from plate_saturation.core.estimator import EstimatorSettings, FrequencyEstimator  # noqa: E402

FS = 2000.0
FREQUENCIES = (11.875, 17.9)
AMPLITUDES = (1e-3, 1.0, 5.0)
SNRS_DB = (40.0, 20.0)
PERIODS = (1, 2, 4, 8, 16)
RAMP_RATE = 0.01          # 1 %/s of the start frequency
SKIP = 1.0                # s discarded after the prefilter's own warm-up


def settings_for(f_expected: float, args) -> EstimatorSettings:
    """The estimator settings the benchmark measures (prefilter around ``f_expected``)."""
    return EstimatorSettings(
        sample_rate=FS, hysteresis=args.hysteresis_floor, offset=0.0, periods_averaged=1,
        min_frequency=5.0, max_frequency=100.0, hysteresis_mode=args.mode,
        hysteresis_ratio=args.ratio,
        prefilter_center=f_expected * (1.0 + args.detune) if args.bandwidth > 0 else 0.0,
        prefilter_bandwidth=args.bandwidth if args.bandwidth > 0 else 5.0,
        snap_timing=args.timing).validate()


def noisy(phase: np.ndarray, amp: float, snr_db: float, rng) -> np.ndarray:
    """``amp*sin(phase)`` plus white noise over 0..fs/2 at ``snr_db``."""
    sigma = amp / math.sqrt(2.0) * 10.0 ** (-snr_db / 20.0)
    return amp * np.sin(phase) + sigma * rng.standard_normal(phase.size)


def run(settings: EstimatorSettings, x: np.ndarray):
    """Feed ``x`` sample by sample; return (sample times, estimates) after the skip."""
    est = FrequencyEstimator(settings)
    step = est.step
    times, values = [], []
    dt = 1.0 / settings.sample_rate
    t0 = settings.prefilter_delay * 8.0 + SKIP
    for k, v in enumerate(x.tolist()):
        e = step(v)
        if e is not None and k * dt >= t0:
            times.append(k * dt)
            values.append(e)
    return np.array(times), np.array(values)


def averaged(times: np.ndarray, single: np.ndarray, n: int):
    """N-period sliding averages N / sum(periods) of single-period estimates."""
    if single.size < n:
        return times[:0], single[:0]
    periods = 1.0 / single
    c = np.concatenate(([0.0], np.cumsum(periods)))
    sums = c[n:] - c[:-n]
    return times[n - 1:], n / sums


def tone_stats(f, amp, snr, args):
    """Pooled std (mHz) and bias (mHz) of the estimates per N over the seeds."""
    n = int(args.seconds * FS)
    t = np.arange(n) / FS
    errors = {p: [] for p in PERIODS}
    for seed in range(args.seeds):
        rng = np.random.default_rng([int(f * 1000), int(amp * 1e6), int(snr), seed])
        x = noisy(2.0 * math.pi * f * t + rng.uniform(0, 2 * math.pi), amp, snr, rng)
        times, single = run(settings_for(f, args), x)
        for p in PERIODS:
            _, e = averaged(times, single, p)
            errors[p].append(e - f)
    out = {}
    for p in PERIODS:
        err = np.concatenate(errors[p])
        out[p] = {'std_mhz': 1e3 * float(err.std()), 'bias_mhz': 1e3 * float(err.mean()),
                  'count': int(err.size)}
    return out


def ramp_lags(f0, snr, args):
    """Mean lag in periods per N for a ramp f0 (1 + r (t - T/2)), r = 1 %/s."""
    duration = 8.0
    n = int(duration * FS)
    t = np.arange(n) / FS
    c = duration / 2.0
    rate = RAMP_RATE * f0
    # f(t) = f0 + rate (t - c): the ramp passes the prefilter's centre halfway
    lags = {p: [] for p in PERIODS}
    err = {p: [] for p in PERIODS}
    for seed in range(args.ramp_seeds):
        rng = np.random.default_rng([int(f0 * 1000), int(snr), 7, seed])
        phase = 2.0 * math.pi * (f0 * t + 0.5 * rate * (t - c) ** 2) + rng.uniform(0, 6.28)
        x = noisy(phase, 1.0, snr, rng)
        times, single = run(settings_for(f0, args), x)
        for p in PERIODS:
            tk, e = averaged(times, single, p)
            t_true = c + (e - f0) / rate
            f_now = f0 + rate * (tk - c)
            lags[p].append((tk - t_true) * f_now)
            err[p].append(e - f_now)
    return {p: {'lag_periods': float(np.mean(np.concatenate(lags[p]))),
                'lag_std_periods': float(np.std(np.concatenate(lags[p])))}
            for p in PERIODS}


def main(argv=None) -> int:
    """Print the accuracy table (or JSON with ``--json``)."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seeds', type=int, default=16)
    ap.add_argument('--ramp-seeds', type=int, default=8)
    ap.add_argument('--seconds', type=float, default=20.0)
    ap.add_argument('--bandwidth', type=float, default=5.0,
                    help='prefilter_bandwidth in Hz; 0 = no prefilter')
    ap.add_argument('--detune', type=float, default=0.02,
                    help='prefilter_center = f * (1 + detune): the expected frequency')
    ap.add_argument('--mode', default='relative', choices=('absolute', 'relative'))
    ap.add_argument('--ratio', type=float, default=0.2)
    ap.add_argument('--hysteresis-floor', type=float, default=2e-4)
    ap.add_argument('--timing', default='centre', choices=('threshold', 'centre'))
    ap.add_argument('--amplitudes', type=float, nargs='+', default=list(AMPLITUDES))
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args(argv)
    start = time.perf_counter()
    rows = []
    for f in FREQUENCIES:
        for snr in SNRS_DB:
            lag = ramp_lags(f, snr, args)
            for amp in args.amplitudes:
                rows.append({'frequency': f, 'amplitude': amp, 'snr_db': snr,
                             'stats': tone_stats(f, amp, snr, args), 'ramp': lag})
    elapsed = time.perf_counter() - start
    s = settings_for(17.9, args)
    config = {k: v for k, v in vars(args).items() if k != 'json'}
    if args.json:
        print(json.dumps({'config': config, 'rows': rows, 'seconds': elapsed},
                         indent=1, default=str))
        return 0
    print(f'# sec. 6.1 estimator, fs {FS:g} Hz, {args.seeds} seeds x {args.seconds:g} s; '
          f'prefilter {args.bandwidth:g} Hz at f*(1{args.detune:+g})')
    print(f'# group delay {1e3 * s.prefilter_delay:.1f} ms; hysteresis {args.mode} '
          f'(ratio {args.ratio:g}, floor {args.hysteresis_floor:g} V); timing {args.timing}')
    head = ' '.join(f'{"N=" + str(p):>7}' for p in PERIODS)
    print(f'{"f Hz":>7} {"A V":>6} {"SNR":>4} | std mHz {head} | bias N=1')
    for r in rows:
        st = r['stats']
        stds = ' '.join(f'{st[p]["std_mhz"]:7.2f}' for p in PERIODS)
        print(f'{r["frequency"]:7.3f} {r["amplitude"]:6g} {r["snr_db"]:4.0f} |         '
              f'{stds} | {st[1]["bias_mhz"]:+8.2f}')
    print(f'{"f Hz":>7} {"SNR":>4} | ramp lag, periods {head}')
    for r in rows:
        if r['amplitude'] == args.amplitudes[0]:
            lags = ' '.join(f'{r["ramp"][p]["lag_periods"]:7.2f}' for p in PERIODS)
            print(f'{r["frequency"]:7.3f} {r["snr_db"]:4.0f} |                   {lags}')
    print(f'# {elapsed:.1f} s')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
