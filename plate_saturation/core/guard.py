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
"""Bad input samples: what every input of the chain does with them.

A sample that is not finite, or lies beyond the input's full scale (the
+/-10 V of the dSPACE board's ADCs the thesis's controller read, sec. 5.2),
is not a measurement: a cable fault, a dropped conversion, a spike. The
sensor filter and the controller each put one :class:`SampleGuard` in front
of their state, so such a sample is replaced by the last good one (a
sample-and-hold) and counted, and never reaches a filter state or the
oscillator of eq. 2.38.

The frequency estimator (sec. 6.1) does not hold: a held value would move
the comparator's crossing times and so bias the period. Its node turns a
bad sample into NaN, and :meth:`FrequencyEstimator.step` restarts the
period timing on it (counted in ``rejected``).
"""

import math

__all__ = ['SampleGuard', 'check_finite']


def check_finite(settings, names, prefix: str = '') -> None:
    """Raise ValueError unless every named field of ``settings`` is a finite number.

    The common first check of the validated settings types (ControllerGains,
    TuningSettings, SensorSettings, EstimatorSettings, ActuatorSettings,
    ExcitationSettings, ModalModel, LinearRamp). A bool is not a number here.
    ``prefix`` starts the message (e.g. ``'ramp '``).
    """
    for name in names:
        value = getattr(settings, name)
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value)):
            raise ValueError(f'{prefix}{name} must be a finite number, got {value!r}')


class SampleGuard:
    """Sample-and-hold of the last good sample in place of a bad one.

    Parameters
    ----------
    limit : float
        Full scale: samples with ``|x| > limit`` count as bad.
    hold : float
        Value returned before any good sample has been seen.

    Attributes
    ----------
    rejected : int
        Bad samples so far.
    last_bad : float or None
        The bad value of the latest call, None if it was good.
    """

    __slots__ = ('limit', 'last', 'rejected', 'last_bad')

    def __init__(self, limit: float, hold: float = 0.0):
        if not (limit > 0.0 and math.isfinite(limit)):
            raise ValueError(f'limit must be a positive finite number, got {limit!r}')
        self.limit = float(limit)
        self.last = float(hold)
        self.rejected = 0
        self.last_bad = None

    def __call__(self, x: float) -> float:
        """Return ``x`` if it is good, else the last good sample."""
        if -self.limit <= x <= self.limit:        # False for NaN
            self.last = x
            self.last_bad = None
            return x
        self.rejected += 1
        self.last_bad = x
        return self.last
