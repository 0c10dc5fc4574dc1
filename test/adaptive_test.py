# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""Adaptive control (thesis ch. 6) without ROS: retuning, drifting plant, estimator input.

The closed-loop cases run the beam of config/beam_drift_*.yaml through
plate_saturation.tracking.closed_loop (the graph's core objects in the graph's
order), one mode and short records to stay fast.
"""

import copy
import math
from pathlib import Path

import numpy as np
from numpy.testing import assert_allclose
from plate_saturation.core.beam import beam_modal_model
from plate_saturation.core.controller import (ControllerGains, FrequencyTracker,
                                              SaturationController, TuningSettings)
from plate_saturation.core.estimator import EstimatorSettings, FrequencyEstimator
from plate_saturation.core.modal import ExcitationSettings, LinearRamp, ModalPlant
from plate_saturation.core.tracking import (controller_frequency, harmonic_levels, lockin,
                                            sliding_amplitudes, steadiness)
from plate_saturation.graph import graph_specs
from plate_saturation.tracking import closed_loop
import pytest
from scipy.integrate import quad
import yaml

ROOT = Path(__file__).resolve().parents[1]
FS = 2000.0


def _config(name, **plant):
    data = yaml.safe_load((ROOT / 'config' / f'{name}.yaml').read_text())
    data['plant']['ros__parameters'].update(plant)
    return data


# -- deliverable 1: retuning is smooth and bounded ------------------------------------

def test_retune_keeps_state_and_continues_as_the_new_oscillator():
    """v, v' are untouched by a retune; from then on the state follows the exact free
    oscillation at the new frequency (no kick, no jump)."""
    dt = 1.0 / FS
    ctrl = SaturationController(ControllerGains(alpha=0.0, xi=0.05, frequency=5.99), dt)
    ctrl.reset(0.3, 0.0)
    for _ in range(1234):
        ctrl.step(0.0)
    v0, dv0 = ctrl.v, ctrl.dv
    ctrl.retune(6.2)
    assert (ctrl.v, ctrl.dv) == (v0, dv0)
    assert ctrl.gains.frequency == 6.2 and ctrl.gains.alpha == 0.0
    vs = []
    for _ in range(4000):
        ctrl.step(0.0)
        vs.append(ctrl.v)
    lam, xi = 2 * math.pi * 6.2, 0.05
    wd = math.sqrt(lam ** 2 - xi ** 2)
    t = np.arange(1, 4001) * dt
    expected = np.exp(-xi * t) * (v0 * np.cos(wd * t)
                                  + (dv0 + xi * v0) / wd * np.sin(wd * t))
    assert_allclose(vs, expected, atol=1e-9)
    with pytest.raises(ValueError, match='frequency'):
        ctrl.retune(-1.0)


def test_tracker_clamps_to_the_band_and_lags_exactly():
    dt = 1.0 / FS
    tracker = FrequencyTracker(TuningSettings(5.5, 6.5, 2.0), dt, 5.9375)
    assert tracker.measure(20.0) == 6.5 and tracker.clamped == 1      # half of 20 Hz: clamped
    assert tracker.measure(10.0) == 5.5 and tracker.clamped == 2
    assert tracker.measure(11.98) == pytest.approx(5.99)
    assert tracker.measure(math.nan) == pytest.approx(5.99)          # ignored
    steps = [tracker.frequency]
    for _ in range(int(2.0 * FS)):
        steps.append(tracker.step())
    steps = np.array(steps)
    # one time constant: 63.2 % of the way from 5.9375 to 5.99
    assert steps[-1] == pytest.approx(5.99 - 0.0525 * math.exp(-1.0), abs=1e-9)
    # sample-to-sample change bounded by |target - f| dt / tau, never overshooting
    assert np.max(np.diff(steps)) <= 0.0525 * dt / 2.0 + 1e-15
    assert np.all(np.diff(steps) > 0) and steps.max() < 5.99
    direct = FrequencyTracker(TuningSettings(5.5, 6.5, 0.0), dt, 5.9375)
    direct.measure(11.98)
    assert direct.frequency == pytest.approx(5.99)                    # on arrival
    with pytest.raises(ValueError, match='min_frequency'):
        TuningSettings(6.5, 5.5).validate()


def test_adaptive_retunes_leave_v_and_dv_continuous_in_the_loop(naive_and_base):
    """In the closed loop the estimates retune the controller (band-limited), and the
    controller state never jumps: its sample-to-sample change stays within what the
    oscillator itself does at that amplitude."""
    out = naive_and_base['beam_drift_adaptive']
    f = out['frequency']
    assert f[0] == pytest.approx(5.9375)                              # before any estimate
    assert f[-1] == pytest.approx(11.98 / 2, abs=1e-6)               # half the excitation
    assert np.all((f >= 5.5) & (f <= 6.5))
    retunes = np.nonzero(np.diff(f) != 0)[0]
    assert retunes.size > 100 and retunes[0] < 2.0 * FS               # every period or so
    # the first estimate moves lambda/2pi by 52.5 mHz at once, later ones by < 0.1 mHz
    assert np.diff(f)[retunes[0]] == pytest.approx(0.0525, abs=1e-4)
    assert np.max(np.abs(np.diff(f)[retunes[1:]])) < 1e-4
    on = out['t'] >= 10.0 + 1.0 / FS
    v = out['state'][on]
    # |v_k+1 - v_k| <= max|v'| dt <= lambda max|v| dt for an oscillator at that amplitude
    assert np.max(np.abs(np.diff(v))) <= 2 * math.pi * 6.5 * np.max(np.abs(v)) / FS


# -- deliverable 3: drifting plant -----------------------------------------------------

def test_linear_ramp_integral_is_exact():
    ramp = LinearRamp(2.0, 5.0).validate()
    for a, b in [(0.0, 1.0), (0.0, 4.0), (3.0, 9.5), (8.0, 1.5), (-1.0, 20.0)]:
        assert ramp.integral(a, b) == pytest.approx(quad(ramp.value, a, b, points=[2, 7])[0],
                                                    abs=1e-10)
    with pytest.raises(ValueError, match='duration'):
        LinearRamp(0.0, 0.0).validate()


def test_swept_excitation_has_the_exact_chirp_phase():
    """Base acceleration = A cos(2 pi int f dt) for f ramping 11.98 -> 11.62 Hz."""
    model = beam_modal_model(1, [11.875], [0.005], 0.5, 10.0, 4000.0)
    exc = ExcitationSettings(35.8, 11.98, sweep_frequency=11.6206,
                             sweep_ramp=LinearRamp(1.0, 3.0))
    plant = ModalPlant(model, exc, FS)
    n = int(6.0 * FS)
    base = np.empty(n)
    for k in range(n):
        base[k] = plant.base_acceleration_mg()
        plant.step((0.0,))
    t = np.arange(n) / FS
    cycles = 11.98 * t - 0.3594 * np.array([LinearRamp(1.0, 3.0).integral(0.0, x) for x in t])
    assert_allclose(base, 35.8 * np.cos(2 * math.pi * cycles), atol=35.8 * 1e-5)
    assert plant.excitation_frequency == pytest.approx(11.6206)
    with pytest.raises(ValueError, match='sweep_frequency'):
        ExcitationSettings(35.8, 11.98, sweep_frequency=-1.0).validate()


def test_live_sweep_change_keeps_the_phase_continuous():
    model = beam_modal_model(1, [11.875], [0.005], 0.5, 10.0, 4000.0)
    plant = ModalPlant(model, ExcitationSettings(35.8, 11.98, sweep_frequency=12.5,
                                                 sweep_ramp=LinearRamp(0.0, 2.0)), FS)
    base = []
    for k in range(int(3.0 * FS)):
        if k == 1501:          # mid-block, mid-sweep: the profile (and frequency) jumps
            plant.set_excitation(ExcitationSettings(35.8, 11.0))
        base.append(plant.base_acceleration_mg())
        plant.step((0.0,))
    jumps = np.abs(np.diff(base))
    # a 12.5 Hz sine of 35.8 mg moves at most 2 pi f A / fs per sample
    assert jumps.max() <= 2 * math.pi * 12.5 * 35.8 / FS * 1.01
    t = np.arange(len(base)) / FS
    assert lockin(t, base, 11.0, 2.0, 3.0) == pytest.approx(35.8, rel=1e-4)


def test_frequency_shift_moves_the_natural_frequency():
    """mode_frequency_shift -3 % over 1 s: the free decay afterwards rings at 0.97 f1."""
    from dataclasses import replace
    model = replace(beam_modal_model(1, [11.875], [0.0], 0.5, 10.0, 0.0),
                    frequency_shift=-0.03, shift_ramp=LinearRamp(0.0, 1.0)).validate()
    plant = ModalPlant(model, ExcitationSettings(0.0, 11.875), FS, start_steady=False)
    plant.x[0] = 1e-4
    q = []
    for _ in range(int(6.0 * FS)):
        q.append(plant.x[0])
        plant.step((0.0,))
    q = np.array(q[int(2.0 * FS):])
    up = np.nonzero((q[:-1] < 0) & (q[1:] >= 0))[0]
    times = (up + -q[up] / (q[up + 1] - q[up])) / FS
    assert 1.0 / np.mean(np.diff(times)) == pytest.approx(11.875 * 0.97, rel=2e-5)
    assert plant.natural_frequencies[0] == pytest.approx(11.875 * 0.97)


def test_hardened_beam_starts_on_its_steady_state():
    """start_steady: harmonic balance of the cubic mode, so the first seconds already
    show the 35.8 mg response at 11.98 Hz (61.5 microstrain), not the linear guess."""
    model = beam_modal_model(1, [11.875], [0.005], 0.5, 10.0, 4000.0)
    plant = ModalPlant(model, ExcitationSettings(35.8, 11.98), FS)
    strain = []
    for _ in range(int(12.0 * FS)):
        strain.append(plant.strain())
        plant.step((0.0,))
    t = np.arange(len(strain)) / FS
    first, last = lockin(t, strain, 11.98, 0.0, 2.0), lockin(t, strain, 11.98, 10.0, 12.0)
    assert first == pytest.approx(61.5, abs=0.3)
    assert first == pytest.approx(last, rel=2e-3)


def test_estimator_on_base_acceleration_follows_the_drift():
    """The shaker signal through the beam_drift_adaptive estimator: a 3 % sweep in 10 s
    (six times the experiment's rate) is followed within 10 mHz, lag included."""
    data = _config('beam_drift_adaptive')
    e = data['frequency_estimator']['ros__parameters']
    settings = EstimatorSettings(sample_rate=FS, **{k: v for k, v in e.items()
                                                    if k != 'remappings'}).validate()
    exc = ExcitationSettings(35.8, 11.98, sweep_frequency=11.6206,
                             sweep_ramp=LinearRamp(2.0, 10.0))
    model = beam_modal_model(1, [11.875], [0.005], 0.5, 10.0, 4000.0)
    plant = ModalPlant(model, exc, FS)
    est = FrequencyEstimator(settings)
    times, errors = [], []
    for k in range(int(14.0 * FS)):
        f = est.step(plant.base_acceleration_mg())
        if f is not None:
            times.append(k / FS)
            errors.append(f - exc.frequency_at(k / FS))
        plant.step((0.0,))
    times, errors = np.array(times), np.array(errors)
    held = times > 12.5
    assert np.max(np.abs(errors[held])) < 0.5e-3                    # after the sweep
    during = (times > 3.0) & (times < 12.0)
    assert np.max(np.abs(errors[during])) < 10e-3
    assert np.mean(errors[during]) > 0                               # it lags a down-sweep


@pytest.fixture(scope='module')
def naive_and_base():
    """Beam, one mode, 25 s: control from 10 s; estimator on the response vs the shaker."""
    out = {}
    for name in ('beam_drift_naive', 'beam_drift_adaptive'):
        data = _config(name, modes=1, duration=25.0)
        assert [s.remaps for s in graph_specs(data) if s.exe == 'frequency_estimator'][0] \
            == (() if name.endswith('naive') else ('sensor/feedback:=plant/base_acceleration',))
        loop, steps = closed_loop(copy.deepcopy(data))
        out[name] = loop.run(steps)
    return out


def test_estimating_from_the_suppressed_response_mistunes(naive_and_base):
    """From 5 s after switch-on the response-fed estimator puts 2*lambda tens of mHz off
    the 11.98 Hz excitation while the level swings by many dB; fed by the shaker signal,
    2*lambda stays within 1 mHz of it (the levels at steady state: adaptive_graph_test)."""
    result = {}
    for name, out in naive_and_base.items():
        t = out['t']
        late = t >= 15.0
        mis = np.abs(2 * out['frequency'][late] - 11.98)
        ends, amps = sliding_amplitudes(t, out['strain'], 11.98, 10.0, 25.0)
        ref = lockin(t, out['strain'], 11.98, 8.0, 10.0)
        result[name] = (mis, steadiness(ends, amps, ref, 10.0, steady_time=10.0))
    naive, base = result['beam_drift_naive'], result['beam_drift_adaptive']
    assert np.max(naive[0]) > 0.02 and np.mean(naive[0]) > 0.01
    assert np.max(base[0]) < 1e-3
    assert naive[1]['final_spread_db'] > 3.0 and naive[1]['swings'] >= 2
    assert base[1]['max_suppression_db'] > 10.0


def test_alpha_sign_follows_the_loop_polarity(naive_and_base):
    """eq. 2.63 needs alpha_hat*gamma_hat > 0: with this model's sensor polarity alpha =
    +0.05 makes the saturated solution a saddle (the controller runs away and switches
    itself off, the beam is back at its open-loop level); -0.05 saturates."""
    data = _config('beam_adaptive', modes=1, duration=16.0, sensor_noise=0.0)
    data['saturation_controller']['ros__parameters']['alpha'] = 0.05
    loop, steps = closed_loop(data)
    out = loop.run(steps)
    t = out['t']
    ref = lockin(t, out['strain'], 11.98, 8.0, 10.0)
    assert loop.controller.diverged
    assert np.max(np.abs(out['state'])) > 100.0                      # v grew away
    grown = np.nonzero(np.abs(out['strain']) > 1.2 * ref)[0]
    assert grown.size and t[grown[0]] < 13.0                          # pumped, not damped
    right = naive_and_base['beam_drift_adaptive']
    assert lockin(right['t'], right['strain'], 11.98, 23.0, 25.0) < 0.3 * ref


# -- metrics -------------------------------------------------------------------------

def test_steadiness_tells_steady_from_in_and_out_of_tune():
    ends = np.arange(11.0, 61.0)
    settled = 10 ** (-(30 - 25 * np.exp(-(ends - 10) / 8)) / 20)          # decays to -30 dB
    swinging = 10 ** (-(15 + 8 * np.sin(2 * math.pi * ends / 12)) / 20)   # +-8 dB, 12 s
    s = steadiness(ends, settled, 1.0, 10.0)
    w = steadiness(ends, swinging, 1.0, 10.0)
    assert s['steady'] and not w['steady']
    # the last 20 s average 30 - 25 exp(-(t-10)/8) over t = 41..60: 29.80 dB
    assert s['suppression_db'] == pytest.approx(29.797, abs=0.005)
    # within 1 dB of -30 dB once 25 exp(-t/8) < 1: t > 8 ln 25 = 25.8 s after switch-on
    assert s['settle_time_s'] == pytest.approx(26.0, abs=1.0)
    assert w['final_spread_db'] == pytest.approx(16.0, abs=0.5)
    assert w['swings'] >= 8 and s['swings'] == 0


def test_controller_frequency_replay_and_harmonics():
    t = np.arange(0, 2.0, 1.0 / FS)
    lam = controller_frequency(t, 5.9375, True, [0.5, 1.0], [11.98, 12.2],
                               TuningSettings(5.5, 6.0, 0.0), 1.0 / FS)
    assert lam[0] == 5.9375 and lam[1500] == pytest.approx(5.99) and lam[-1] == 6.0
    assert np.all(controller_frequency(t, 5.9375, False, [0.5], [12.0]) == 5.9375)
    x = 2.0 * np.cos(2 * math.pi * 11.98 * t) + 1e-3 * np.sin(2 * math.pi * 23.96 * t + 1.0)
    h = harmonic_levels(t, x, 11.98, 0.0, 2.0, (1, 2, 3, 4))
    assert h[2] == pytest.approx(2.0, rel=1e-9) and h[4] == pytest.approx(1e-3, rel=1e-6)
    assert h[1] < 1e-9 and h[3] < 1e-9


def test_config_remappings_wire_the_estimator_input():
    """graph_specs reads a node's ``remappings`` (FROM:=TO) from the config: the
    estimator of beam_adaptive listens to the shaker signal, and the wiring counts it."""
    from plate_saturation.graph import consumers
    specs = graph_specs(_config('beam_adaptive'))
    est = next(s for s in specs if s.exe == 'frequency_estimator')
    assert est.remaps == ('sensor/feedback:=plant/base_acceleration',)
    wiring = consumers(specs)
    assert wiring['/plant/base_acceleration'] == 1 and wiring['/sensor/feedback'] == 1
    # explicit remaps of a namespaced node come first and are not redirected to the root
    ns = graph_specs({'/m1/frequency_estimator': {'ros__parameters': {
        'remappings': ['sensor/feedback:=/plant/base_acceleration']}},
        '/m1/saturation_controller': {'ros__parameters': {}}})
    est = next(s for s in ns if s.exe == 'frequency_estimator')
    ctrl = next(s for s in ns if s.exe == 'saturation_controller')
    assert est.remaps == ('sensor/feedback:=/plant/base_acceleration',)
    assert ctrl.remaps == ('sensor/feedback:=/sensor/feedback',)
    with pytest.raises(ValueError, match='FROM:=TO'):
        graph_specs({'frequency_estimator': {'ros__parameters': {'remappings': ['a=b']}}})
