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
"""Clamped-free beam functions and a one-dimensional plate approximation.

The plate's bending modes are close to the clamped-free beam functions
psi_n(x) uniform across the width; :class:`BeamFunctionPlate` packages them
with the mass normalisation of eq. 2.33 behind the same interface as the
two-dimensional solver, so the plant, eq. 2.35, and the patch gain, eq. 2.36,
can use either. It has no torsion modes: use the plate solver for those.
"""

import math

import numpy as np

from .materials import ALUMINIUM, Material, PlateGeometry, THESIS_PLATE

__all__ = ['cantilever_roots', 'CantileverBeamFunction', 'BeamFunctionPlate']


def cantilever_roots(count: int) -> np.ndarray:
    """Roots beta_n*L of 1 + cos(bL)*cosh(bL) = 0 (clamped-free beam).

    1.8751, 4.6941, 7.8548, ... solved by Newton's method from the
    asymptote (2n - 1)*pi/2.
    """
    roots = []
    for n in range(1, count + 1):
        b = (2 * n - 1) * math.pi / 2.0
        for _ in range(50):
            f = 1.0 + math.cos(b) * math.cosh(b)
            fp = -math.sin(b) * math.cosh(b) + math.cos(b) * math.sinh(b)
            step = f / fp
            b -= step
            if abs(step) < 1e-14:
                break
        roots.append(b)
    return np.array(roots)


class CantileverBeamFunction:
    """psi_n(x) of a clamped-free Euler-Bernoulli beam, int_0^L psi^2 dx = L.

    The textbook form cosh - cos - sigma*(sinh - sin); it loses digits to
    cancellation beyond about the 8th mode, far above what is used here.
    """

    def __init__(self, n: int, length: float):
        self.n = n
        self.length = length
        self.bl = float(cantilever_roots(n)[-1])
        self.beta = self.bl / length
        bl = self.bl
        self.sigma = (math.sinh(bl) - math.sin(bl)) / (math.cosh(bl) + math.cos(bl))

    def _terms(self, x):
        z = self.beta * np.asarray(x, dtype=float)
        return z, np.cosh(z), np.sinh(z), np.cos(z), np.sin(z)

    def psi(self, x):
        """Shape psi_n(x)."""
        _, ch, sh, c, s = self._terms(x)
        return ch - c - self.sigma * (sh - s)

    def dpsi(self, x):
        """Slope psi_n'(x) in 1/m."""
        _, ch, sh, c, s = self._terms(x)
        return self.beta * (sh + s - self.sigma * (ch - c))

    def d2psi(self, x):
        """Curvature psi_n''(x) in 1/m^2."""
        _, ch, sh, c, s = self._terms(x)
        return self.beta ** 2 * (ch + c - self.sigma * (sh + s))

    def integral(self) -> float:
        """int_0^L psi_n dx in m (closed form: 2*sigma*L/(beta*L))."""
        return 2.0 * self.sigma / self.beta

    def frequency_hz(self, material: Material, thickness: float, plate: bool = True) -> float:
        """Euler-Bernoulli natural frequency (plate strip: D = E h^3/12/(1-nu^2))."""
        e = material.youngs_modulus
        if plate:
            e = e / (1.0 - material.poisson_ratio ** 2)
        stiffness = e * thickness ** 3 / 12.0
        mass = material.density * thickness
        return self.beta ** 2 * math.sqrt(stiffness / mass) / (2.0 * math.pi)


class BeamFunctionPlate:
    """Bending modes of a cantilever plate approximated by beam functions.

    phi_n(x, y) = psi_n(x) / sqrt(rho*h*a*b), mass-normalised per eq. 2.33.

    Parameters
    ----------
    geometry : PlateGeometry
        Plate dimensions.
    material : Material
        Plate material.
    count : int
        Number of bending modes.
    """

    def __init__(self, geometry: PlateGeometry = THESIS_PLATE,
                 material: Material = ALUMINIUM, count: int = 1):
        self.geometry = geometry
        self.material = material
        self.count = count
        self._beams = [CantileverBeamFunction(n, geometry.length) for n in range(1, count + 1)]
        areal = material.density * geometry.thickness
        self._scale = 1.0 / math.sqrt(areal * geometry.length * geometry.width)
        self.frequencies_hz = np.array(
            [b.frequency_hz(material, geometry.thickness) for b in self._beams])
        self.types = [f'{_ordinal(n)} bending' for n in range(1, count + 1)]

    def phi(self, n, x, y):
        """Mass-normalised shape phi_n(x, y)."""
        return self._scale * self._beams[n].psi(x) + 0.0 * np.asarray(y, dtype=float)

    def dphi_dx(self, n, x, y):
        """d phi_n / dx."""
        return self._scale * self._beams[n].dpsi(x) + 0.0 * np.asarray(y, dtype=float)

    def dphi_dy(self, n, x, y):
        """d phi_n / dy (zero: the shape is uniform across the width)."""
        return np.zeros(np.broadcast(np.asarray(x), np.asarray(y)).shape)

    def d2phi_dx2(self, n, x, y):
        """d^2 phi_n / dx^2."""
        return self._scale * self._beams[n].d2psi(x) + 0.0 * np.asarray(y, dtype=float)

    def integral_phi(self, n) -> float:
        """int int phi_n dx dy over the plate."""
        return self._scale * self._beams[n].integral() * self.geometry.width

    def surface_strain(self, n, x, y):
        """Top-surface bending strain eps_x per unit modal coordinate, -(h/2)*phi_xx."""
        return -0.5 * self.geometry.thickness * self.d2phi_dx2(n, x, y)


def _ordinal(n: int) -> str:
    return {1: '1st', 2: '2nd', 3: '3rd'}.get(n, f'{n}th')
