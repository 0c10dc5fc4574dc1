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
"""frequency_estimator: Schmitt-trigger period timing (thesis sec. 6.1) as a node.

``sensor/feedback`` in (remap it to estimate from another signal, e.g.
``-r sensor/feedback:=plant/base_acceleration``); ``estimator/frequency``
(Hz) out, once per completed period once ``periods_averaged`` are in.
A signal that stays inside the hysteresis band gives no estimate, and the
node says so (rate-limited), never a wrong value.
"""

from plate_saturation.core.estimator import EstimatorSettings, FrequencyEstimator
from plate_saturation.nodes.common import ParamSpec, SamplePublisher, SettingsNode, spin_node


class FrequencyEstimatorNode(SettingsNode):
    """Hysteresis comparator and period averaging."""

    SPECS = (
        ParamSpec('hysteresis', 0.02, 'V_P - V_N of the Schmitt trigger, V.',
                  low=1e-9, high=100.0),
        ParamSpec('offset', 0.0, 'Centre (V_P + V_N)/2 of the thresholds, V.',
                  low=-100.0, high=100.0),
        ParamSpec('periods_averaged', 4, 'Periods averaged per estimate.', kind='integer',
                  low=1, high=10000),
        ParamSpec('min_frequency', 1.0, 'Lowest plausible frequency, Hz.',
                  low=1e-3, high=1.0e5),
        ParamSpec('max_frequency', 200.0, 'Highest plausible frequency, Hz.',
                  low=1e-3, high=1.0e5),
    )

    def __init__(self, **kwargs):
        super().__init__('frequency_estimator', **kwargs)
        self.estimator = FrequencyEstimator(self.settings)
        self.frequency_pub = SamplePublisher(self, 'estimator/frequency')
        self.sample_subscription('sensor/feedback', self.on_sample)

    def build(self, values):
        return EstimatorSettings(
            sample_rate=values['sample_rate'], hysteresis=values['hysteresis'],
            offset=values['offset'], periods_averaged=values['periods_averaged'],
            min_frequency=values['min_frequency'],
            max_frequency=values['max_frequency']).validate()

    def apply(self, settings, changed):
        self.settings = settings
        self.estimator.set_settings(settings)

    def on_sample(self, x: float) -> None:
        """Feed one sample; publish when a period completes."""
        estimate = self.estimator.step(x)
        if estimate is not None:
            self.frequency_pub.publish(estimate)
        elif self.estimator.silent_for > 2.0 / self.settings.min_frequency:
            self.warn.warn('silent', 'no frequency estimate: the signal stays within the '
                           f'hysteresis band {self.settings.hysteresis} V around '
                           f'{self.settings.offset} V')


def main(args=None):
    """Entry point of ``ros2 run plate_saturation frequency_estimator``."""
    return spin_node(FrequencyEstimatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
