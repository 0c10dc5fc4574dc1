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
"""saturation_controller: the eq. 2.37/2.38 controller as a ROS 2 node.

Subscribes ``sensor/feedback`` (V, the w of eq. 2.38) and, when adaptive,
``estimator/frequency`` (Hz); publishes ``controller/state`` (v, V) and
``controller/command`` (gamma*v^2 or its variants, V) once per feedback
sample. Several instances (one per controlled mode) run side by side in
namespaces, e.g. ``--ros-args -r __ns:=/mode2``.

``enabled`` is the switch; ``enable_at``/``disable_at`` flip it at a given
simulated time (counted in samples, so a run is deterministic) by setting the
parameter itself, which puts every switch into ``/parameter_events`` and thus
into the bag. Each switch-on restarts the controller from
``initial_displacement``/``initial_velocity`` (thesis Fig. 5.2: 0.1 V, 0).
"""

import math

from plate_saturation.core.controller import ControllerGains, SaturationController
from plate_saturation.nodes.common import ParamSpec, SamplePublisher, SettingsNode, spin_node
from rclpy.parameter import Parameter


class SaturationControllerNode(SettingsNode):
    """One saturation controller (one controlled mode)."""

    SPECS = (
        ParamSpec('alpha', 0.05, 'Feedback gain alpha of eq. 2.38, 1/V.', low=-10.0, high=10.0),
        ParamSpec('gamma', 1.0, 'Control gain gamma (K1 of eq. 2.37), 1/V.',
                  low=-100.0, high=100.0),
        ParamSpec('xi', 0.05, 'Controller damping xi of eq. 2.38, 1/s.', low=0.0, high=100.0),
        ParamSpec('frequency', 8.95, 'Controller frequency lambda/(2*pi), Hz: half the '
                  'frequency of the mode to control.', low=0.01, high=5000.0),
        ParamSpec('adaptive', False, 'Follow half the measured frequency '
                  '(estimator/frequency) instead of the frequency parameter (sec. 6.2).',
                  kind='bool'),
        ParamSpec('coupling', 'position', 'Quadratic coupling: position gamma*v^2 (eq. 2.37) '
                  'or velocity -gamma*v\'^2/lambda^2 (eq. 3.4).', kind='string',
                  choices=('position', 'velocity')),
        ParamSpec('square_output', True, 'Square in the controller (PZT); false when the '
                  'actuator squares (unbiased Terfenol-D).', kind='bool'),
        ParamSpec('enabled', False, 'Controller switch; a rising edge restarts it from the '
                  'initial conditions, a falling edge zeroes its output.', kind='bool'),
        ParamSpec('initial_displacement', 0.1, 'v at switch-on, V.', low=-100.0, high=100.0),
        ParamSpec('initial_velocity', 0.0, "v' at switch-on, V/s.", low=-1.0e4, high=1.0e4),
        ParamSpec('enable_at', -1.0, 'Simulated time at which enabled is set true, s '
                  '(negative = never).', low=-1.0, high=1.0e7),
        ParamSpec('disable_at', -1.0, 'Simulated time at which enabled is set false, s '
                  '(negative = never).', low=-1.0, high=1.0e7),
        ParamSpec('divergence_limit', 1000.0, '|v| beyond which the controller declares '
                  'runaway and switches itself off, V.', low=1e-3, high=1e9),
    )

    def __init__(self, **kwargs):
        super().__init__('saturation_controller', **kwargs)
        self.controller = SaturationController(self.settings, 1.0 / self.sample_rate)
        self.k = None
        self.measured = math.nan
        self._pending = []
        self.state_pub = SamplePublisher(self, 'controller/state')
        self.command_pub = SamplePublisher(self, 'controller/command')
        self.sample_subscription('sensor/feedback', self.on_feedback)
        self.sample_subscription('estimator/frequency', self.on_frequency)
        if self.values['enabled']:
            self.controller.reset(self.values['initial_displacement'],
                                  self.values['initial_velocity'])

    def build(self, values):
        frequency = values['frequency']
        if values['adaptive'] and math.isfinite(getattr(self, 'measured', math.nan)):
            frequency = 0.5 * self.measured
        gains = ControllerGains(alpha=values['alpha'], gamma=values['gamma'], xi=values['xi'],
                                frequency=frequency, coupling=values['coupling'],
                                square_output=values['square_output'],
                                divergence_limit=values['divergence_limit']).validate()
        if gains.frequency >= 0.5 * values['sample_rate']:
            raise ValueError('frequency must lie below the Nyquist frequency')
        return gains

    def apply(self, settings, changed):
        self.settings = settings
        self.controller.set_gains(settings)
        if 'enabled' in changed:
            if self.values['enabled']:
                self.controller.reset(self.values['initial_displacement'],
                                      self.values['initial_velocity'])
                self.get_logger().info('controller enabled')
            else:
                self.controller.reset(0.0, 0.0)
                self.get_logger().info('controller disabled')

    def _sample_time(self) -> float:
        if self.k is None:
            now = self.get_clock().now().nanoseconds * 1e-9
            self.k = int(round(now * self.sample_rate))
        t = self.k / self.sample_rate
        self.k += 1
        return t

    def _switch(self, t: float, dt: float) -> None:
        values = self.values
        on, off = values['enable_at'], values['disable_at']
        want = None
        if on >= 0.0 and t - 0.5 * dt < on <= t + 0.5 * dt:
            want = True
        if off >= 0.0 and t - 0.5 * dt < off <= t + 0.5 * dt:
            want = False
        if want is not None and want != values['enabled']:
            self.set_parameters([Parameter('enabled', Parameter.Type.BOOL, want)])

    def on_frequency(self, f: float) -> None:
        """Adaptive tuning: lambda follows half the measured frequency."""
        if not (math.isfinite(f) and f > 0.0):
            return
        self.measured = f
        if self.values['adaptive']:
            try:
                gains = self.build(self.values)
            except ValueError as exc:
                self.warn.warn('adaptive', f'ignoring frequency estimate {f} Hz: {exc}')
                return
            self.settings = gains
            self.controller.set_gains(gains)

    def on_feedback(self, w: float) -> None:
        """One sample: switch if due, command from the state, advance."""
        dt = self.controller.dt
        self._switch(self._sample_time(), dt)
        if not math.isfinite(w):
            self.warn.warn('nan', f'non-finite feedback sample {w}; holding the last value')
        ctrl = self.controller
        if self.values['enabled']:
            state = ctrl.v
            command = ctrl.step(w)
            if ctrl.diverged:
                self.get_logger().error(
                    f'controller diverged (|v| > {self.settings.divergence_limit} V): '
                    'switched off; set enabled true to restart')
                self.set_parameters([Parameter('enabled', Parameter.Type.BOOL, False)])
                state = command = 0.0
        else:
            state = command = 0.0
        self.state_pub.publish(state)
        self.command_pub.publish(command)


def main(args=None):
    """Entry point of ``ros2 run plate_saturation saturation_controller``."""
    return spin_node(SaturationControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
