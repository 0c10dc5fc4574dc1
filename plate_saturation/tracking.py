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
"""Adaptive control (thesis ch. 6) in run summaries, and the no-ROS twin of a config.

:func:`tracking_summary` is what ``summary.json`` reports under ``tracking``:
whether the controlled response reached a steady state or keeps going in and
out of tune (Figs. 6.6 vs 6.8), how far the controller was from half the
excitation frequency, the tip-accelerometer reduction and the actuator's
superharmonic of order 4 (Fig. 6.7). The numbers come from the bag and the
experiment's parameters; the arithmetic is in :mod:`plate_saturation.core.tracking`.

:func:`closed_loop` builds the :class:`~plate_saturation.core.chain.ClosedLoop`
that an experiment config describes (single controller), with every node
default filled in from the nodes' own parameter declarations: the reference
the ROS graph must reproduce, and a fast way to explore gains (``studies/``).
"""

import math

import numpy as np

__all__ = ['closed_loop', 'node_values', 'tracking_summary', 'STEADY_TOLERANCE_DB']

STEADY_TOLERANCE_DB = 1.0
"""A controlled response is steady when its lock-in level over the last
:data:`STEADY_TIME` s spans at most this much."""

STEADY_TIME = 20.0
WINDOW = 2.0
ORDERS = (1, 2, 3, 4, 6)
"""Multiples of Omega/2 fitted jointly for the harmonic levels (2 = Omega, 4 = 2*Omega)."""


def node_values(data: dict, exe: str, key: str = None) -> dict:
    """A node's effective parameter values: its declared defaults, then the config.

    ``data`` is an experiment's parameter file (``ros__parameters`` form, as
    :func:`plate_saturation.launcher.merged_parameters` returns it); ``key``
    the node's key (``'plant'``, ``'mode2/saturation_controller'``).
    """
    from .graph import node_class
    from .launcher import _node_params
    from .nodes.common import COMMON_SPECS
    cls = node_class(exe)
    values = {s.name: s.default for s in COMMON_SPECS + tuple(cls.SPECS)}
    values.update(_node_params(data, key or exe))
    return values


def _excitation(plant: dict):
    from .core.modal import ExcitationSettings, LinearRamp
    tones = tuple((float(a), float(f)) for a, f in zip(plant['tone_amplitudes'],
                                                       plant['tone_frequencies'])
                  if float(a) > 0.0)
    return ExcitationSettings(float(plant['excitation_amplitude']),
                              float(plant['excitation_frequency']),
                              float(plant['excitation_noise']), tones,
                              sweep_frequency=float(plant['excitation_sweep_frequency']),
                              sweep_ramp=LinearRamp(float(plant['excitation_sweep_start']),
                                                    float(plant['excitation_sweep_duration'])))


def closed_loop(data: dict, controller_key: str = 'saturation_controller'):
    """The no-ROS :class:`~plate_saturation.core.chain.ClosedLoop` of a beam config.

    Same core objects, parameters and sample order as the graph the config
    starts (one controller, the beam of ch. 6); the estimator's input follows
    its ``remappings`` (``sensor/feedback`` or ``plant/base_acceleration``).

    Returns
    -------
    (ClosedLoop, int)
        The loop and the number of samples of the config's ``duration``.
    """
    from dataclasses import replace
    from .core.actuator import ActuatorSettings
    from .core.beam import beam_modal_model
    from .core.chain import ClosedLoop, Schedule
    from .core.controller import ControllerGains, TuningSettings
    from .core.estimator import EstimatorSettings
    from .core.modal import LinearRamp
    from .core.sensor import SensorSettings
    from .graph import graph_specs
    plant = node_values(data, 'plant')
    if plant['structure'] != 'beam':
        raise ValueError('closed_loop builds the beam experiments of ch. 6 only')
    fs = float(plant['sample_rate'])
    model = beam_modal_model(int(plant['modes']), plant['mode_frequencies'],
                             plant['damping_ratios'], plant['shaker_moving_mass'],
                             plant['terfenol_coefficient'], plant['cubic_stiffness'])
    model = replace(model, frequency_shift=float(plant['mode_frequency_shift']),
                    shift_ramp=LinearRamp(float(plant['mode_shift_start']),
                                          float(plant['mode_shift_duration']))).validate()
    s = node_values(data, 'sensor_filter')
    sensor = SensorSettings(sample_rate=fs, bridge_excitation=s['bridge_excitation'],
                            amplifier_gain=s['amplifier_gain'], gage_factor=s['gage_factor'],
                            lowpass_cutoff=s['lowpass_cutoff'],
                            lowpass_order=int(s['lowpass_order']),
                            highpass_cutoff=s['highpass_cutoff'],
                            output_gain_db=s['output_gain_db'],
                            input_range=s['input_range']).validate()
    c = node_values(data, 'saturation_controller', controller_key)
    gains = ControllerGains(alpha=c['alpha'], gamma=c['gamma'], xi=c['xi'],
                            frequency=c['frequency'], coupling=c['coupling'],
                            square_output=c['square_output'],
                            divergence_limit=c['divergence_limit']).validate()
    schedule = Schedule(enable_at=c['enable_at'], disable_at=c['disable_at'],
                        enabled=bool(c['enabled']),
                        initial_displacement=c['initial_displacement'],
                        initial_velocity=c['initial_velocity'])
    a = node_values(data, 'actuator_driver')
    actuator = ActuatorSettings(kind=a['kind'], amplifier_gain=a['amplifier_gain'],
                                input_limit=a['input_limit'],
                                terfenol_coefficient=a['terfenol_coefficient']).validate()
    e = node_values(data, 'frequency_estimator')
    estimator = EstimatorSettings(
        sample_rate=fs, hysteresis=e['hysteresis'], offset=e['offset'],
        periods_averaged=int(e['periods_averaged']), min_frequency=e['min_frequency'],
        max_frequency=e['max_frequency'], hysteresis_mode=e['hysteresis_mode'],
        hysteresis_ratio=e['hysteresis_ratio'], prefilter_center=e['prefilter_center'],
        prefilter_bandwidth=e['prefilter_bandwidth'], snap_timing=e['snap_timing'],
        settle_tolerance=e['settle_tolerance']).validate()
    spec = next(sp for sp in graph_specs(data) if sp.exe == 'frequency_estimator')
    remap = dict(r.split(':=') for r in spec.remaps)
    source = remap.get('sensor/feedback', 'sensor/feedback').lstrip('/')
    inputs = {'sensor/feedback': 'feedback', 'plant/base_acceleration': 'base_acceleration'}
    if source not in inputs:
        raise ValueError(f'no core equivalent of estimating from {source!r}')
    tuning = TuningSettings(c['min_frequency'], c['max_frequency'],
                            c['adaptation_time']) if c['adaptive'] else None
    loop = ClosedLoop(model, _excitation(plant), sensor, gains, actuator, schedule,
                      sensor_noise=float(plant['sensor_noise']), seed=int(plant['seed']),
                      start_steady=bool(plant['start_steady']), estimator=estimator,
                      estimator_input=inputs[source], tuning=tuning)
    return loop, int(round(float(plant['duration']) * fs))


def _series(series, name):
    for topic, value in series.items():
        if topic == '/' + name or topic.endswith('/' + name):
            return value
    return None


def tracking_summary(bag, data: dict, controllers: dict) -> dict:
    """The ``tracking`` block of summary.json (one controller; None otherwise).

    Keys
    ----
    ``steady``, ``suppression_db``, ``min_suppression_db``, ``max_suppression_db``,
    ``final_spread_db``, ``settle_time_s``, ``swings``
        From 2 s lock-in windows (1 s hop) of ``sensor/strain`` at the
        excitation frequency (drifting if the shaker sweeps) after switch-on,
        referred to the level in the 2 s before it (see
        :func:`plate_saturation.core.tracking.steadiness`; steady = the last
        20 s span <= 1 dB).
    ``detuning_hz_mean``, ``detuning_hz_final``, ``detuning_hz_max``
        |2*lambda - Omega| (Hz) averaged over the controlled interval, over its
        last 20 s, and its maximum; lambda replayed from ``estimator/frequency``
        when adaptive.
    ``tip_reduction_db``
        The tip accelerometer's level at Omega before switch-on over its level
        in the last 2 s (the beam's output in Figs. 6.6-6.7).
    ``superharmonic_4_db``, ``superharmonic_4_uncontrolled_db``
        Tip acceleration at 2*Omega (= 4*lambda, the actuator's superharmonic
        of order 4, Fig. 6.7(a)) relative to its level at Omega, in the last
        10 s and in the 10 s before switch-on.
    ``windows``
        The window end times (s) and suppressions (dB) themselves.
    """
    from .bagtools import read_float64
    from .core.controller import TuningSettings
    from .core.tracking import (controller_frequency, detuning, harmonic_levels, lockin,
                                sliding_amplitudes, steadiness)
    if len(controllers) != 1:
        return None
    key = next(iter(controllers))
    ctrl = node_values(data, 'saturation_controller', key)
    plant = node_values(data, 'plant')
    enable = float(ctrl['enable_at'])
    if enable <= WINDOW:
        return None
    excitation = _excitation(plant)
    f_of = excitation.frequency_at
    from .bagtools import bag_info
    wanted = ('sensor/strain', 'estimator/frequency', 'plant/tip_acceleration')
    # only the topics used: a long run's bag holds tens of millions of samples
    topics = [t for t in bag_info(bag)['topics']
              if any(t == '/' + w or t.endswith('/' + w) for w in wanted)]
    series = read_float64(bag, topics=topics)
    strain = _series(series, 'sensor/strain')
    if strain is None:
        return None
    t, x = strain
    end = float(t[-1]) + (t[1] - t[0] if t.size > 1 else 0.0)
    off = float(ctrl['disable_at'])
    stop = min(off, end) if off > enable else end
    reference = lockin(t, x, f_of(enable - 0.5 * WINDOW), enable - WINDOW, enable)
    ends, amps = sliding_amplitudes(t, x, f_of, enable, stop, WINDOW, 1.0)
    out = steadiness(ends, amps, reference, enable, STEADY_TOLERANCE_DB, STEADY_TIME)
    out['uncontrolled_amplitude'] = reference
    out['controlled_amplitude'] = float(amps[-1]) if amps.size else math.nan
    # the controller's frequency, replayed from the estimates it received
    est = _series(series, 'estimator/frequency')
    fs = float(plant['sample_rate'])
    grid = np.arange(int(round(enable * fs)), int(round(stop * fs))) / fs
    tuning = TuningSettings(ctrl['min_frequency'], ctrl['max_frequency'],
                            ctrl['adaptation_time'])
    lam = controller_frequency(grid, ctrl['frequency'], bool(ctrl['adaptive']),
                               *(est if est is not None else ((), ())), tuning=tuning,
                               dt=1.0 / fs)
    omega = np.array([f_of(g) for g in grid[::20]])
    mis = detuning(lam[::20], omega)
    last = grid[::20] >= stop - STEADY_TIME
    out.update(detuning_hz_mean=float(np.mean(mis)) if mis.size else math.nan,
               detuning_hz_final=float(np.mean(mis[last])) if last.any() else math.nan,
               detuning_hz_max=float(np.max(mis)) if mis.size else math.nan,
               controller_frequency_final=float(lam[-1]) if lam.size else math.nan,
               excitation_frequency_final=f_of(stop))
    tip = _series(series, 'plant/tip_acceleration')
    if tip is not None:
        tt, xa = tip
        before = harmonic_levels(tt, xa, f_of(enable), enable - 10.0, enable, ORDERS)
        after = harmonic_levels(tt, xa, f_of(stop), stop - 10.0, stop, ORDERS)
        u0 = lockin(tt, xa, f_of(enable), enable - WINDOW, enable)
        c0 = lockin(tt, xa, f_of(stop), stop - WINDOW, stop)
        out['tip_reduction_db'] = (20.0 * math.log10(u0 / c0) if u0 > 0 and c0 > 0
                                   else math.nan)
        out['tip_amplitude_uncontrolled'] = u0
        out['tip_amplitude_controlled'] = c0
        out['superharmonic_4_db'] = _ratio_db(after[4], after[2])
        out['superharmonic_4_uncontrolled_db'] = _ratio_db(before[4], before[2])
    out['windows'] = {'end_s': [round(float(e), 3) for e in ends],
                      'suppression_db': [round(20.0 * math.log10(reference / a), 2)
                                         if a > 0 and reference > 0 else None
                                         for a in amps]}
    return out


def _ratio_db(a, b) -> float:
    return 20.0 * math.log10(a / b) if a > 0 and b > 0 else math.nan
