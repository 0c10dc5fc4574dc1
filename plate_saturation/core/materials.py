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
"""Materials, geometry and unit constants of the thesis's test articles.

Every physical constant the package uses is stated here once, with its
source, so that the plate solver, the PZT model (eqs. 2.27-2.29) and the
plant read the same numbers.
"""

from dataclasses import dataclass

__all__ = [
    'INCH', 'STANDARD_GRAVITY', 'MILLI_G',
    'Material', 'ALUMINIUM', 'STEEL', 'PZT_5A',
    'PlateGeometry', 'THESIS_PLATE',
    'PatchGeometry', 'GagePosition', 'THESIS_GAGE',
]

INCH = 0.0254
"""One inch in metres (exact)."""

STANDARD_GRAVITY = 9.80665
"""Standard gravity g in m/s^2 (exact, CGPM 1901)."""

MILLI_G = STANDARD_GRAVITY / 1000.0
"""One mg (thousandth of g) in m/s^2; the shaker level unit of ch. 5."""


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material.

    Parameters
    ----------
    name : str
        Human-readable name.
    youngs_modulus : float
        E in Pa.
    poisson_ratio : float
        nu, dimensionless.
    density : float
        rho in kg/m^3 (volume density; the thesis's rho in eq. 2.3 is the
        areal density rho*h).
    d31 : float
        Piezoelectric strain constant in m/V (0 for passive materials).
    """

    name: str
    youngs_modulus: float
    poisson_ratio: float
    density: float
    d31: float = 0.0


ALUMINIUM = Material('aluminium 6061-T6', 69.0e9, 0.33, 2700.0)
"""Plate material (thesis sec. 3.1, 5.1). E = 69 GPa, nu = 0.33,
rho = 2700 kg/m^3: ASM handbook values for 6061-T6."""

STEEL = Material('structural steel', 200.0e9, 0.29, 7850.0)
"""Beam material (thesis sec. 6.2). Typical carbon-steel values."""

PZT_5A = Material('PZT-5A (lead zirconate titanate)', 63.0e9, 0.31, 7750.0,
                  d31=-171e-12)
"""PZT actuator ceramic (thesis sec. 5.1: "Lead-Zirconate-Titanate").
Navy type II / PZT-5A manufacturer data (Piezo Systems Inc. catalogue,
PSI-5A4E): Y11 = 63 GPa (short circuit), d31 = -171 pm/V, rho = 7750
kg/m^3; nu = 0.31 is the usual value for PZT-5A."""


@dataclass(frozen=True)
class PlateGeometry:
    """Rectangular cantilever plate, clamped along x = 0.

    Parameters
    ----------
    length : float
        Clamped-to-free dimension a along x, in m.
    width : float
        Dimension b along y, in m.
    thickness : float
        h in m.
    """

    length: float
    width: float
    thickness: float


THESIS_PLATE = PlateGeometry(7.5 * INCH, 9.0 * INCH, 0.03 * INCH)
"""The plate of thesis sec. 3.1/5.1: 7.5 in from the clamp (x) by 9.0 in
wide (y) by 0.03 in thick."""


@dataclass(frozen=True)
class PatchGeometry:
    """A PZT patch pair (top and bottom, wired in opposition), eq. 2.30.

    Parameters
    ----------
    x1, x2, y1, y2 : float
        Patch extent on the plate in m (x from the clamp).
    thickness : float
        t_a in m.
    """

    x1: float
    x2: float
    y1: float
    y2: float
    thickness: float = 0.0075 * INCH


@dataclass(frozen=True)
class GagePosition:
    """Strain-gage location in m (x from the clamp, y from the lower edge)."""

    x: float
    y: float


THESIS_GAGE = GagePosition(0.18 * INCH, 2.16 * INCH)
"""Strain gage of thesis sec. 3.1/5.1: x = 0.18 in, y = 2.16 in."""
