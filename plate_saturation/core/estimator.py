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
"""Frequency measurement by Schmitt-trigger period timing (thesis sec. 6.1).

The thesis converts the analog response to a square wave with a NAND gate
whose inputs have Schmitt-trigger action: the output snaps low when the input
rises through V_P and back high when it falls through V_N; V_P - V_N is the
hysteresis. The frequency is then "the time between two consecutive
high-to-low or low-to-high snaps". Here V_P = offset + hysteresis/2 and
V_N = offset - hysteresis/2, and each snap time is refined by linear
interpolation between the two samples that straddle the threshold.
"""

from collections import deque
from dataclasses import dataclass, replace
import math

__all__ = ['EstimatorSettings', 'SchmittTrigger', 'FrequencyEstimator']


@dataclass(frozen=True)
class EstimatorSettings:
    """Validated, immutable settings of the frequency estimator.

    Parameters
    ----------
    sample_rate : float
        Sample rate in Hz.
    hysteresis : float
        V_P - V_N in V (> 0); signals smaller than this give no estimate.
    offset : float
        Centre (V_P + V_N)/2 of the thresholds in V.
    periods_averaged : int
        Number of consecutive periods averaged per estimate (>= 1).
    min_frequency, max_frequency : float
        Estimates outside [min, max] Hz are discarded as implausible.
    """

    sample_rate: float = 2000.0
    hysteresis: float = 0.02
    offset: float = 0.0
    periods_averaged: int = 4
    min_frequency: float = 1.0
    max_frequency: float = 200.0

    def validate(self) -> 'EstimatorSettings':
        """Check every field; raise ValueError naming the first bad one."""
        for name in ('sample_rate', 'hysteresis', 'offset', 'min_frequency', 'max_frequency'):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f'{name} must be a finite number, got {value!r}')
        if self.sample_rate <= 0.0:
            raise ValueError('sample_rate must be > 0 Hz')
        if self.hysteresis <= 0.0:
            raise ValueError(f'hysteresis must be > 0 V, got {self.hysteresis}')
        if not (isinstance(self.periods_averaged, int) and self.periods_averaged >= 1):
            raise ValueError(f'periods_averaged must be an integer >= 1, '
                             f'got {self.periods_averaged!r}')
        if not 0.0 < self.min_frequency < self.max_frequency:
            raise ValueError('need 0 < min_frequency < max_frequency, got '
                             f'{self.min_frequency}, {self.max_frequency}')
        if self.max_frequency >= 0.5 * self.sample_rate:
            raise ValueError('max_frequency must be below the Nyquist frequency '
                             f'{0.5 * self.sample_rate} Hz')
        return self

    def with_changes(self, **changes) -> 'EstimatorSettings':
        """Return a validated copy with some fields replaced."""
        return replace(self, **changes).validate()


class SchmittTrigger:
    """Hysteresis comparator with sub-sample snap times (sec. 6.1, Fig. 6.1).

    Parameters
    ----------
    upper, lower : float
        V_P and V_N in V, ``upper > lower``.
    """

    def __init__(self, upper: float, lower: float):
        if not upper > lower:
            raise ValueError('upper threshold V_P must exceed lower threshold V_N')
        self.upper = upper
        self.lower = lower
        self.high = None          # input state: None until first decided
        self._prev = None

    def step(self, x: float, t: float, dt: float):
        """Feed one sample taken at time ``t``.

        Returns
        -------
        float or None
            Interpolated time of a rising snap (input crossing V_P upward
            while in the low state), else None. Falling snaps re-arm it.
        """
        prev = self._prev
        self._prev = x
        if self.high is None:
            if x >= self.upper:
                self.high = True
            elif x <= self.lower:
                self.high = False
            return None
        if not self.high and x >= self.upper:
            self.high = True
            if prev is not None and x != prev:
                frac = (self.upper - prev) / (x - prev)
                frac = min(max(frac, 0.0), 1.0)
                return t - dt + frac * dt
            return t
        if self.high and x <= self.lower:
            self.high = False
        return None


class FrequencyEstimator:
    """Period timing between consecutive rising snaps, averaged (sec. 6.1).

    :meth:`step` takes one sample and returns a new estimate in Hz when a
    period completes (and enough periods are in the average), else None.
    Non-finite samples are skipped and reset the comparator, so a fault
    never yields a wrong period.
    """

    def __init__(self, settings: EstimatorSettings):
        self.settings = settings.validate()
        self.dt = 1.0 / settings.sample_rate
        self.k = 0
        self.last_estimate = None
        self.rejected = 0
        self._reset_comparator()

    def _reset_comparator(self):
        s = self.settings
        self.trigger = SchmittTrigger(s.offset + 0.5 * s.hysteresis,
                                      s.offset - 0.5 * s.hysteresis)
        self._last_snap = None
        self._periods = deque(maxlen=s.periods_averaged)

    def set_settings(self, settings: EstimatorSettings) -> None:
        """Swap in new settings; the period history restarts."""
        settings = settings.validate()
        self.settings = settings
        self.dt = 1.0 / settings.sample_rate
        self._reset_comparator()

    @property
    def silent_for(self) -> float:
        """Seconds since the last rising snap (inf before the first)."""
        if self._last_snap is None:
            return math.inf
        return self.k * self.dt - self._last_snap

    def step(self, x: float):
        """Feed one sample; return a new frequency estimate in Hz or None."""
        t = self.k * self.dt
        self.k += 1
        if not math.isfinite(x):
            self.rejected += 1
            self._reset_comparator()
            return None
        snap = self.trigger.step(x, t, self.dt)
        if snap is None:
            return None
        last, self._last_snap = self._last_snap, snap
        if last is None:
            return None
        period = snap - last
        s = self.settings
        if not (1.0 / s.max_frequency <= period <= 1.0 / s.min_frequency):
            self._periods.clear()
            return None
        self._periods.append(period)
        if len(self._periods) < s.periods_averaged:
            return None
        estimate = len(self._periods) / sum(self._periods)
        self.last_estimate = estimate
        return estimate
