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
"""Modal plant: eq. 2.35 for N modes, base-excited, with PZT inputs.

Each mode obeys (eq. 2.35 with modal damping and the base-excitation load of
eq. 2.22 in relative coordinates)::

    q_n'' + 2*zeta_n*omega_n*q_n' + omega_n^2*q_n
        = -P_n * a_base(t) + sum_j Gamma_nj * V_j

with ``P_n = int int rho*h*phi_n dA`` (the modal participation of a uniform
base acceleration), ``Gamma_nj`` the patch gain of eq. 2.36 and ``V_j`` the
patch voltage, held between samples as a DAC holds it. The harmonic part of
the base acceleration is generated inside the state (a rotating (cos, sin)
pair), so one matrix exponential (Van Loan's method, scipy.linalg.expm) gives
the exact sampled solution for the sine and for the held inputs: no
integration error at any sample rate.
"""

from dataclasses import dataclass, field, replace
import math

import numpy as np
from scipy import linalg

from .materials import MILLI_G

__all__ = ['ModalModel', 'ExcitationSettings', 'ModalPlant']


@dataclass(frozen=True)
class ModalModel:
    """Modal data of a structure: what eq. 2.35 needs, and the gage readout.

    Parameters
    ----------
    frequencies_hz : tuple of float
        Natural frequencies omega_n/(2*pi) in Hz.
    damping_ratios : tuple of float
        Modal damping ratios zeta_n (the thesis's mu-hat = 2*zeta*omega).
    participation : tuple of float
        P_n = int int rho*h*phi_n dA, modal force per m/s^2 of base
        acceleration (eq. 2.35's P_m / (Omega^2 F)).
    actuation : tuple of tuple of float
        Gamma_nj, modal force per volt of patch j (eq. 2.36), shape (N, J).
    gage_strain : tuple of float
        Microstrain at the gage per unit modal coordinate.
    names : tuple of str
        Mode names, e.g. '1st bending'.
    cubic : tuple of float
        c_n of a cubic modal stiffness force -c_n*q_n^3 (hardening for c_n > 0),
        the amplitude-dependent frequency of the beam of sec. 6.2; empty or
        zeros for a linear structure.
    tip : tuple of float
        phi_n at an output point (the beam's tip accelerometer); optional.
    """

    frequencies_hz: tuple
    damping_ratios: tuple
    participation: tuple
    actuation: tuple
    gage_strain: tuple
    names: tuple = ()
    cubic: tuple = ()
    tip: tuple = ()

    def validate(self) -> 'ModalModel':
        """Check shapes and values; raise ValueError."""
        n = len(self.frequencies_hz)
        if n == 0:
            raise ValueError('a modal model needs at least one mode')
        for name in ('damping_ratios', 'participation', 'gage_strain'):
            if len(getattr(self, name)) != n:
                raise ValueError(f'{name} must have one entry per mode ({n})')
        if len(self.actuation) != n or len({len(row) for row in self.actuation}) > 1:
            raise ValueError('actuation must be an N x J table (one row per mode)')
        arrays = [self.frequencies_hz, self.damping_ratios, self.participation,
                  self.gage_strain] + [list(r) for r in self.actuation]
        if not all(math.isfinite(v) for a in arrays for v in a):
            raise ValueError('modal data must be finite')
        if min(self.frequencies_hz) <= 0.0:
            raise ValueError('natural frequencies must be > 0 Hz')
        if not all(0.0 <= z < 1.0 for z in self.damping_ratios):
            raise ValueError('damping ratios must lie in [0, 1)')
        for name in ('cubic', 'tip'):
            values = getattr(self, name)
            if values and len(values) != n:
                raise ValueError(f'{name} must be empty or have one entry per mode ({n})')
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f'{name} must be finite')
        return self

    @property
    def nonlinear(self) -> bool:
        """True when any mode has a cubic stiffness."""
        return any(c != 0.0 for c in self.cubic)

    @property
    def modes(self) -> int:
        """Number of modes N."""
        return len(self.frequencies_hz)

    @property
    def patches(self) -> int:
        """Number of actuator inputs J."""
        return len(self.actuation[0]) if self.actuation else 0

    def truncated(self, modes: int) -> 'ModalModel':
        """The first ``modes`` modes."""
        if not 1 <= modes <= self.modes:
            raise ValueError(f'modes must lie in [1, {self.modes}]')
        return replace(self, frequencies_hz=self.frequencies_hz[:modes],
                       damping_ratios=self.damping_ratios[:modes],
                       participation=self.participation[:modes],
                       actuation=self.actuation[:modes], gage_strain=self.gage_strain[:modes],
                       names=self.names[:modes], cubic=self.cubic[:modes],
                       tip=self.tip[:modes])

    def with_damping(self, damping_ratios) -> 'ModalModel':
        """A copy with new damping ratios (one per mode)."""
        return replace(self, damping_ratios=tuple(float(z) for z in damping_ratios)).validate()

    def with_frequencies(self, frequencies_hz) -> 'ModalModel':
        """A copy with new natural frequencies (one per mode)."""
        return replace(self, frequencies_hz=tuple(float(f) for f in frequencies_hz)).validate()


@dataclass(frozen=True)
class ExcitationSettings:
    """Shaker base excitation: a sine plus optional broadband noise.

    Parameters
    ----------
    amplitude_mg : float
        Amplitude of the harmonic base acceleration in mg (>= 0).
    frequency_hz : float
        Excitation frequency Omega/(2*pi) in Hz (> 0).
    noise_mg : float
        RMS of white base-acceleration noise in mg, held per sample (>= 0).
    tones : tuple of (float, float)
        Further harmonic components (amplitude mg, frequency Hz), e.g. the
        second mode's 958 mg at 36.8 Hz and the 18.9 Hz "noise signal" of
        thesis sec. 5.3.3.
    """

    amplitude_mg: float = 11.95
    frequency_hz: float = 17.9
    noise_mg: float = 0.0
    tones: tuple = ()

    @property
    def components(self) -> tuple:
        """All harmonic components ((amplitude_mg, frequency_hz), ...), main first."""
        return ((self.amplitude_mg, self.frequency_hz),) + tuple(self.tones)

    def validate(self) -> 'ExcitationSettings':
        """Check fields; raise ValueError."""
        for name in ('amplitude_mg', 'frequency_hz', 'noise_mg'):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f'{name} must be a finite number, got {v!r}')
        if self.amplitude_mg < 0.0 or self.noise_mg < 0.0:
            raise ValueError('excitation amplitude and noise must be >= 0 mg')
        if self.frequency_hz <= 0.0:
            raise ValueError('excitation frequency must be > 0 Hz')
        for tone in self.tones:
            if len(tone) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v)
                                         for v in tone):
                raise ValueError('each extra tone is (amplitude mg, frequency Hz), finite')
            if tone[0] < 0.0 or tone[1] <= 0.0:
                raise ValueError('extra tones need amplitude >= 0 mg and frequency > 0 Hz')
        return self


@dataclass
class _Discrete:
    ad: np.ndarray
    bd: np.ndarray
    key: tuple = field(default=())


class ModalPlant:
    """Exact sampled integration of eq. 2.35 with held actuator inputs.

    Parameters
    ----------
    model : ModalModel
        Modal data.
    excitation : ExcitationSettings
        Shaker settings.
    sample_rate : float
        Sample rate in Hz.
    seed : int
        Seed of the excitation-noise generator (numpy PCG64).
    start_steady : bool
        Start on the open-loop steady-state response to the sine (the
        shaker has been running for a long time, as in the experiments),
        instead of at rest.

    Notes
    -----
    State vector ``[q_1, q_1', ..., q_N, q_N', c, s, c_2, s_2, ...]`` with
    ``c + i*s = exp(i*Omega*t)`` (one rotating pair per harmonic component).
    :meth:`step` advances one sample with the patch
    voltages held; :meth:`strain` and :meth:`base_acceleration_mg` read the
    outputs at the present sample.
    """

    def __init__(self, model: ModalModel, excitation: ExcitationSettings,
                 sample_rate: float, seed: int = 0, start_steady: bool = True):
        if not (sample_rate > 0.0 and math.isfinite(sample_rate)):
            raise ValueError('sample_rate must be a positive frequency')
        self.dt = 1.0 / float(sample_rate)
        self.model = model.validate()
        self.excitation = excitation.validate()
        self.k = 0
        self._rng = np.random.default_rng(seed)
        self._noise_block = np.empty(0)
        self._noise_i = 0
        self._noise = 0.0
        n = model.modes
        tones = len(self.excitation.components)
        self.x = np.zeros(2 * n + 2 * tones)
        self.x[2 * n::2] = 1.0
        self._discretise()
        if start_steady:
            self.x[:2 * n] = self.steady_state_modal()
        self._draw_noise()

    @property
    def t(self) -> float:
        """Simulated time of the present sample in s."""
        return self.k * self.dt

    def _discretise(self):
        m = self.model
        n = m.modes
        components = self.excitation.components
        size = 2 * n + 2 * len(components)
        inputs = m.patches + 1 + (n if m.nonlinear else 0)
        a = np.zeros((size, size))
        b = np.zeros((size, inputs))
        for i in range(n):
            w = 2.0 * math.pi * m.frequencies_hz[i]
            a[2 * i, 2 * i + 1] = 1.0
            a[2 * i + 1, 2 * i] = -w * w
            a[2 * i + 1, 2 * i + 1] = -2.0 * m.damping_ratios[i] * w
            for k, (amp_mg, _) in enumerate(components):
                a[2 * i + 1, 2 * n + 2 * k] = -m.participation[i] * amp_mg * MILLI_G
            for j in range(m.patches):
                b[2 * i + 1, j] = m.actuation[i][j]
            b[2 * i + 1, m.patches] = -m.participation[i] * MILLI_G
            if m.nonlinear:
                b[2 * i + 1, m.patches + 1 + i] = 1.0
        for k, (_, f_hz) in enumerate(components):
            om_ex = 2.0 * math.pi * f_hz
            a[2 * n + 2 * k, 2 * n + 2 * k + 1] = -om_ex
            a[2 * n + 2 * k + 1, 2 * n + 2 * k] = om_ex
        big = np.zeros((size + inputs, size + inputs))
        big[:size, :size] = a
        big[:size, size:] = b
        e = linalg.expm(big * self.dt)
        self._ad = e[:size, :size].copy()
        self._bd = e[:size, size:].copy()
        self._a = a
        self._b = b
        if m.nonlinear:
            half = linalg.expm(big * 0.5 * self.dt)
            self._ah = half[:size, :size].copy()
            self._bh = half[:size, size:].copy()
            self._cubic = np.asarray(m.cubic, dtype=float)
            self._u = np.zeros(inputs)
        else:
            self._u = np.zeros(inputs)
        self._gage = np.zeros(size)
        self._gage[0:2 * n:2] = m.gage_strain
        self._tip = np.zeros(n)
        if m.tip:
            self._tip[:] = m.tip

    def steady_state_modal(self) -> np.ndarray:
        """Open-loop steady state [q_n, q_n'] at the present generator phase.

        q_n = Re{ -P_n*A / (omega_n^2 - Omega^2 + 2i*zeta_n*omega_n*Omega)
        * (c + i*s) } -- the linear forced response behind eq. 2.58.
        """
        m = self.model
        n = m.modes
        out = np.zeros(2 * n)
        for k, (amp_mg, f_hz) in enumerate(self.excitation.components):
            amp = amp_mg * MILLI_G
            om = 2.0 * math.pi * f_hz
            phase = complex(self.x[2 * n + 2 * k], self.x[2 * n + 2 * k + 1])
            for i in range(n):
                w = 2.0 * math.pi * m.frequencies_hz[i]
                h = 1.0 / complex(w * w - om * om, 2.0 * m.damping_ratios[i] * w * om)
                z = -m.participation[i] * amp * h * phase
                out[2 * i] += z.real
                out[2 * i + 1] += (1j * om * z).real
        return out

    def set_model(self, model: ModalModel) -> None:
        """Swap modal data with the same number of modes and patches; the
        modal state is kept (e.g. a live change of damping ratios)."""
        model = model.validate()
        if model.modes != self.model.modes or model.patches != self.model.patches:
            raise ValueError('set_model keeps the number of modes and patches')
        self.model = model
        self._discretise()

    def set_excitation(self, excitation: ExcitationSettings) -> None:
        """Swap shaker settings; the phase of every kept component stays continuous
        (a new component starts at phase 0)."""
        excitation = excitation.validate()
        n = self.model.modes
        old = len(self.excitation.components)
        new = len(excitation.components)
        if new != old:
            x = np.zeros(2 * n + 2 * new)
            x[2 * n::2] = 1.0
            keep = 2 * n + 2 * min(old, new)
            x[:keep] = self.x[:keep]
            self.x = x
        self.excitation = excitation
        self._discretise()

    def _draw_noise(self):
        if self.excitation.noise_mg <= 0.0:
            self._noise = 0.0
            return
        if self._noise_i >= self._noise_block.size:
            self._noise_block = self._rng.standard_normal(4096)
            self._noise_i = 0
        self._noise = self.excitation.noise_mg * float(self._noise_block[self._noise_i])
        self._noise_i += 1

    def base_acceleration_mg(self) -> float:
        """Base acceleration at the present sample in mg (sine + noise)."""
        n = self.model.modes
        total = self._noise
        for k, (amp_mg, _) in enumerate(self.excitation.components):
            total += amp_mg * float(self.x[2 * n + 2 * k])
        return total

    def strain(self) -> float:
        """Bending strain at the gage at the present sample in microstrain."""
        return float(self._gage @ self.x)

    def modal_coordinates(self) -> np.ndarray:
        """Present q_n (copy)."""
        return self.x[0:2 * self.model.modes:2].copy()

    def step(self, patch_voltages) -> None:
        """Advance one sample with the patch voltages (V) held over it.

        Linear part exact (matrix exponential). A cubic stiffness is treated
        as one more held input whose value is the cubic force at the step's
        midpoint, predicted with the exact half-step of the linear part (a
        second-order exponential midpoint scheme).
        """
        u = self._u
        p = self.model.patches
        u[:p] = patch_voltages
        u[p] = self._noise
        if self.model.nonlinear:
            n = self.model.modes
            u[p + 1:] = -self._cubic * self.x[0:2 * n:2] ** 3
            mid = self._ah @ self.x + self._bh @ u
            u[p + 1:] = -self._cubic * mid[0:2 * n:2] ** 3
        self._last_u = u.copy()
        self.x = self._ad @ self.x + self._bd @ u
        self.k += 1
        self._draw_noise()

    def tip_acceleration(self) -> float:
        """Acceleration at the model's output point in m/s^2 at the present sample,
        sum of tip_n * q_n'' with q'' from the equations of motion and the
        inputs held over the last step."""
        n = self.model.modes
        u = getattr(self, '_last_u', None)
        if u is None:
            u = np.zeros(self._b.shape[1])
        if self.model.nonlinear:
            u = u.copy()
            u[self.model.patches + 1:] = -self._cubic * self.x[0:2 * n:2] ** 3
        qdd = (self._a @ self.x + self._b @ u)[1:2 * n:2]
        return float(self._tip @ qdd)
