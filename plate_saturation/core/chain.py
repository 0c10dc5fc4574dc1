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
"""The closed loop of the node graph, chained in one Python loop without ROS.

plant -> gage volts (+ sensor noise) -> :class:`SensorFilter` ->
:class:`SaturationController` -> :class:`ActuatorDriver` -> plant, the same
objects and the same sample order the nodes use, so it is the reference the
ROS graph must reproduce and the baseline of the throughput benchmark.
"""

from dataclasses import dataclass
import math

import numpy as np

from .actuator import ActuatorDriver, ActuatorSettings
from .controller import ControllerGains, SaturationController
from .modal import ExcitationSettings, ModalModel, ModalPlant
from .sensor import SensorFilter, SensorSettings

__all__ = ['Schedule', 'ClosedLoop', 'amplitude_at']


@dataclass(frozen=True)
class Schedule:
    """When the controller is on, and its initial conditions at switch-on.

    Parameters
    ----------
    enable_at, disable_at : float
        Switch-on / switch-off times in s (negative = never).
    enabled : bool
        State before ``enable_at``.
    initial_displacement, initial_velocity : float
        v and v' set at each switch-on (V, V/s), Fig. 5.2: 0.1 V, 0.
    """

    enable_at: float = 5.0
    disable_at: float = 40.0
    enabled: bool = False
    initial_displacement: float = 0.1
    initial_velocity: float = 0.0


class ClosedLoop:
    """One closed loop stepped sample by sample (no ROS)."""

    def __init__(self, model: ModalModel, excitation: ExcitationSettings,
                 sensor: SensorSettings, gains: ControllerGains,
                 actuator: ActuatorSettings, schedule: Schedule = Schedule(),
                 sensor_noise: float = 0.0, seed: int = 0, start_steady: bool = True):
        fs = sensor.sample_rate
        self.dt = 1.0 / fs
        self.plant = ModalPlant(model, excitation, fs, seed=seed, start_steady=start_steady)
        self.filter = SensorFilter(sensor)
        self.controller = SaturationController(gains, self.dt)
        self.actuator = ActuatorDriver(actuator)
        self.schedule = schedule
        self.enabled = schedule.enabled
        self.sensor_noise = sensor_noise
        self._rng = np.random.default_rng(seed + 1)
        if self.enabled:
            self.controller.reset(schedule.initial_displacement, schedule.initial_velocity)

    def _update_enable(self, t: float):
        s = self.schedule
        if s.enable_at >= 0.0 and not self.enabled and abs(t - s.enable_at) < 0.5 * self.dt:
            self.enabled = True
            self.controller.reset(s.initial_displacement, s.initial_velocity)
        if s.disable_at >= 0.0 and self.enabled and abs(t - s.disable_at) < 0.5 * self.dt:
            self.enabled = False
            self.controller.reset(0.0, 0.0)

    def run(self, steps: int) -> dict:
        """Run ``steps`` samples; return the recorded signals as arrays."""
        bridge = self.filter.settings.bridge
        out = {name: np.empty(steps) for name in (
            't', 'gage_voltage', 'strain', 'feedback', 'state', 'command', 'voltage')}
        noise = (self._rng.standard_normal(steps) * self.sensor_noise
                 if self.sensor_noise > 0 else np.zeros(steps))
        plant, filt, ctrl, act = self.plant, self.filter, self.controller, self.actuator
        for k in range(steps):
            t = plant.t
            self._update_enable(t)
            gage = bridge.to_volts(plant.strain()) + noise[k]
            strain, w = filt.step(gage)
            if self.enabled:
                state = ctrl.v
                command = ctrl.step(w)
            else:
                state = 0.0
                command = 0.0
            volts = act.step(command)
            plant.step((volts,))
            out['t'][k] = t
            out['gage_voltage'][k] = gage
            out['strain'][k] = strain
            out['feedback'][k] = w
            out['state'][k] = state
            out['command'][k] = command
            out['voltage'][k] = volts
        return out


def amplitude_at(t, x, frequency_hz: float, start: float, stop: float) -> float:
    """Amplitude of the component of x at frequency_hz over [start, stop) (lock-in).

    Least-squares fit of ``c0 + a*cos + b*sin`` over the window; returns
    sqrt(a^2 + b^2).
    """
    t = np.asarray(t)
    x = np.asarray(x)
    sel = (t >= start) & (t < stop)
    if sel.sum() < 4:
        return math.nan
    ts = t[sel]
    om = 2.0 * math.pi * frequency_hz
    basis = np.column_stack([np.ones_like(ts), np.cos(om * ts), np.sin(om * ts)])
    coef, *_ = np.linalg.lstsq(basis, x[sel], rcond=None)
    return float(math.hypot(coef[1], coef[2]))
