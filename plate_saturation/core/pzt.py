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
"""PZT patch pair as distributed edge moments (thesis eqs. 2.1, 2.26-2.30, 2.36)."""

import numpy as np

from .materials import Material, PatchGeometry

__all__ = ['pzt_c0', 'pzt_c1', 'patch_gain']


def pzt_c0(plate: Material, h: float, pzt: Material, t_a: float) -> float:
    """Strain-transfer coefficient C0 of a perfectly bonded PZT pair, eq. 2.27.

    Parameters
    ----------
    plate, pzt : Material
        Plate and actuator materials (E, nu).
    h, t_a : float
        Plate and actuator thicknesses in m.

    Returns
    -------
    float
        C0 (dimensionless): plate interface strain per free PZT strain, eq. 2.26.
    """
    e, nu = plate.youngs_modulus, plate.poisson_ratio
    ep, nup = pzt.youngs_modulus, pzt.poisson_ratio
    num = 6.0 * ep * (1.0 + nup) * (1.0 - nu ** 2) * t_a * h * (h + t_a)
    den = (e * (1.0 + nu) * (1.0 - nup ** 2) * (h ** 3 + 8.0 * t_a ** 3 + 6.0 * h * t_a ** 2)
           + num)
    return num / den


def pzt_c1(plate: Material, h: float, pzt: Material, t_a: float) -> float:
    """Edge moment per volt C1 of a PZT pair, eqs. 2.28-2.29, in N*m/m per V.

    ``C1 = C0 * E * h^2 * d31 / (6 * (1 - nu) * t_a)``; the magnitude of
    d31 is used, the sign of the wiring being a convention.
    """
    c0 = pzt_c0(plate, h, pzt, t_a)
    return c0 * plate.youngs_modulus * h ** 2 * abs(pzt.d31) / (
        6.0 * (1.0 - plate.poisson_ratio) * t_a)


def patch_gain(shapes, n: int, patch: PatchGeometry, c1: float, points: int = 24) -> float:
    """Modal actuation gain gamma_n of one patch pair, eq. 2.36.

    ``gamma = C1 * { int_{y1}^{y2} [phi_x(x2, y) - phi_x(x1, y)] dy
    + int_{x1}^{x2} [phi_y(x, y2) - phi_y(x, y1)] dx }``, the line
    integrals evaluated by Gauss-Legendre quadrature.

    Parameters
    ----------
    shapes : object
        Mode shapes with ``dphi_dx(n, x, y)`` and ``dphi_dy(n, x, y)``.
    n : int
        Mode index (0-based).
    patch : PatchGeometry
        Patch extent in m.
    c1 : float
        Edge moment per volt, eq. 2.29.

    Returns
    -------
    float
        Modal force per volt at the patch.
    """
    nodes, weights = np.polynomial.legendre.leggauss(points)
    ys = patch.y1 + (nodes + 1.0) * 0.5 * (patch.y2 - patch.y1)
    xs = patch.x1 + (nodes + 1.0) * 0.5 * (patch.x2 - patch.x1)
    wy = weights * 0.5 * (patch.y2 - patch.y1)
    wx = weights * 0.5 * (patch.x2 - patch.x1)
    along_y = np.sum(wy * (shapes.dphi_dx(n, np.full_like(ys, patch.x2), ys)
                           - shapes.dphi_dx(n, np.full_like(ys, patch.x1), ys)))
    along_x = np.sum(wx * (shapes.dphi_dy(n, xs, np.full_like(xs, patch.y2))
                           - shapes.dphi_dy(n, xs, np.full_like(xs, patch.y1))))
    return float(c1 * (along_y + along_x))
