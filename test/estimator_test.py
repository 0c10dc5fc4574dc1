# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""Schmitt-trigger frequency estimator (sec. 6.1), no ROS."""

import math

import numpy as np
from plate_saturation.core.estimator import EstimatorSettings, FrequencyEstimator
import pytest


def _estimates(x, **kw):
    est = FrequencyEstimator(EstimatorSettings(**kw))
    return [e for e in (est.step(float(v)) for v in x) if e is not None]


@pytest.mark.parametrize('f', [11.875, 17.9])
def test_clean_tone_sub_sample_accuracy(f):
    fs = 2000.0
    t = np.arange(int(10 * fs)) / fs
    out = _estimates(np.sin(2 * math.pi * f * t + 0.3), sample_rate=fs, hysteresis=0.1,
                     periods_averaged=1)
    assert len(out) > 5 * f
    # linear interpolation of the snap times: far below the 5 mHz of sec. 6.1
    assert max(abs(e - f) for e in out) < 5e-3


def test_noisy_tone_40db():
    fs, f = 2000.0, 17.9
    rng = np.random.default_rng(11)
    t = np.arange(int(20 * fs)) / fs
    amp = 1.0
    noise = amp / math.sqrt(2) / 100.0            # 40 dB SNR
    x = amp * np.sin(2 * math.pi * f * t) + noise * rng.standard_normal(t.size)
    out = np.array(_estimates(x, sample_rate=fs, hysteresis=0.2, periods_averaged=4))
    assert abs(out.mean() - f) < 5e-3
    assert out.std() < 0.05


def test_signal_inside_hysteresis_gives_no_estimate():
    fs = 2000.0
    t = np.arange(int(5 * fs)) / fs
    est = FrequencyEstimator(EstimatorSettings(sample_rate=fs, hysteresis=0.5))
    out = [est.step(float(v)) for v in 0.2 * np.sin(2 * math.pi * 17.9 * t)]
    assert all(o is None for o in out)
    assert est.silent_for == math.inf


def test_nan_resets_instead_of_producing_a_wrong_period():
    fs, f = 2000.0, 10.0
    t = np.arange(int(4 * fs)) / fs
    x = np.sin(2 * math.pi * f * t)
    x[3000] = math.nan
    out = _estimates(x, sample_rate=fs, hysteresis=0.1, periods_averaged=1)
    assert all(abs(e - f) < 1e-2 for e in out)


def test_implausible_periods_are_discarded():
    fs = 2000.0
    t = np.arange(int(4 * fs)) / fs
    out = _estimates(np.sin(2 * math.pi * 3.0 * t), sample_rate=fs, hysteresis=0.1,
                     min_frequency=5.0, max_frequency=100.0)
    assert out == []
