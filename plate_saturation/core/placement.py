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
"""Actuator placement on the cantilever plate (thesis chapter 4).

Three tools are provided.

1. Control-gain maps (sec. 4.1). The factor gamma/C1 of eq. 2.36 for a
   patch covering one cell of the thesis's 81 x 41 node grid.
2. Modal controllability (sec. 4.2). The 18-point lumped model of Fig. 4.3,
   its state-space form (eq. 4.7), left eigenvectors (eq. 4.8), the
   Hamdan-Nayfeh measure cos(theta_ij) (eq. 4.10) and the global vectors f
   (per mode) and h (per input).
3. An optimiser, which goes beyond the thesis (its recommendation 7.2). It
   chooses a patch's position, and optionally its size, by
   ``scipy.optimize.differential_evolution``.

Grid convention (sec. 4.1, Table 4.1)
-------------------------------------
The grid has 81 nodes along x, the 7.5 in direction from the clamp (x = 0)
to the free edge, with spacing dx = a/80. It has 41 nodes along y, the 9 in
width, with spacing dy = b/40. Node (i, j) is 1-based and sits at
x = (i - 1) dx, y = (j - 1) dy, so i = 1 is the clamped edge. The patch whose
lower-left corner is node (i, j) covers [x_i, x_{i+1}] x [y_j, y_{j+1}], with
1 <= i <= 80 and 1 <= j <= 40. The map array is indexed ``[i - 1, j - 1]``.

The text settles this reading. Mirroring about the centre line y = b/2
takes cell j to cell 41 - j. Table 4.1 gives "(1,1) or (1,40)" for the
symmetric mode 3, and (1,1) and (1,40) are mirror cells only if j runs
along the 41-node width. (1,20) for modes 1 and 4 is then the cell just
below the centre line, and its mirror (1,21) has the same value. i = 1 in
every row of Table 4.1 puts all the thesis's optima at the clamp, and the
text calls (1,1) "the lower left corner of the plate".

The gain factor
---------------
Eq. 2.36 divided by C1 is a contour integral of grad(phi) . n. By the
divergence theorem it equals the integral of the Laplacian of phi over the
patch. The ``'analytic'`` method evaluates the edge integrals of eq. 2.36
with the solver's exact (Legendre-series) derivatives by Gauss-Legendre
quadrature, and is exact up to round-off. The ``'fd'`` method follows the
thesis (eq. 4.1). It samples phi at the nodes and differentiates it with
second-order central differences, and with second-order forward/backward
differences at the edges. It then integrates each edge by the trapezoid
rule. Its error is O(dx^2 + dy^2).

Comparison with the thesis (12 x 12 Ritz modes)
-----------------------------------------------
Table 4.1. The results for modes 1 and 4 are reproduced: (1,20), tied with
the mirror cell (1,21), with gamma/C1 = +0.00915 and -0.0603 kg^-1/2. For
modes 2, 3 and 5 the maximum is one cell in from the corner, at (1,2) or
(1,39). The thesis's corner cell falls short by 10.6 %, 2.5 % and 6.4 %
(by 6.1 %, 0 % and 2.7 % with the eq. 4.1 differences). The reason is that
a smooth solution has phi_yy = 0 along the clamp and M_y = 0 on the free
edge. Together these force phi_xx = 0, and hence lap(phi) = 0, at the
clamped-free corner point itself. The thesis's one-sided differences
(eq. 4.1) smear this steep corner gradient.

Sec. 4.2. The masses match the thesis to 0.15 %. The thesis's printed "K"
matrix is in fact the flexibility matrix G in in/lbf: its third row, 0.1061
0.1867 ... 0.2835, matches our G to 1-2 %. The absolute cos(theta) values
cannot match, because sum_j cos^2 theta_ij = 1/(1 + omega_i^2) (see
:func:`modal_controllability`). That gives f = (0.0089, 0.0042, 0.0024,
0.0015, 0.0012), where the thesis has (0.800, 0.383, 0.381, 0.214, 0.121).
The best inputs are 11, 5/17, 11, 9 and 3/15, where Table 4.2 has 7, 1/13,
7, 11 and 1/13. With a lumped diagonal M the measure is |m_j u_j|, so it
favours heavy points with large deflection, not the clamp. The lumped
model's third mode (chordwise bending, 66.8 Hz, plate 98.9 Hz) is poor with
only three points across the width.
"""

from dataclasses import dataclass, field
import math
import weakref

import numpy as np
import scipy.linalg
import scipy.optimize

from .materials import INCH, PatchGeometry

__all__ = [
    'GRID_NX', 'GRID_NY', 'THESIS_TABLE_4_1', 'THESIS_TABLE_4_2', 'THESIS_F', 'THESIS_H',
    'THESIS_LUMPED_MASSES_LBF_S2_PER_IN', 'LBF_S2_PER_IN', 'THESIS_PZT_SIZE',
    'grid_nodes', 'cell_patch', 'gain_map', 'map_maxima', 'gain_table',
    'lumped_points', 'lumped_areas', 'lumped_masses', 'influence_stiffness',
    'modal_matrices', 'LumpedModel', 'lumped_model', 'state_space',
    'ModalControllability', 'modal_controllability', 'controllability_vectors',
    'controllability_table', 'patch_gains', 'patch_controllability',
    'OptimisedPatch', 'thesis_reference_patch', 'optimise_patch',
]

GRID_NX = 81
"""Grid nodes along x, from the clamp to the free edge (sec. 4.1)."""

GRID_NY = 41
"""Grid nodes along y, across the 9 in width (sec. 4.1)."""

THESIS_TABLE_4_1 = {1: ((1, 20),), 2: ((1, 1), (1, 40)), 3: ((1, 1), (1, 40)),
                    4: ((1, 20),), 5: ((1, 1), (1, 40))}
"""Table 4.1: the lower-left corner (i, j) of the maximum-gain patch for each mode."""

THESIS_TABLE_4_2 = {1: (7,), 2: (1, 13), 3: (7,), 4: (11,), 5: (1, 13)}
"""Table 4.2: the input (Fig. 4.3 point) with the largest cos(theta) for each mode."""

THESIS_F = (0.800, 0.383, 0.381, 0.214, 0.121)
"""Vector f of sec. 4.2.2: row norms of cos(Theta), one per mode 1-5."""

THESIS_H = (0.202, 0.089, 0.156, 0.063, 0.078, 0.006, 0.630, 0.256, 0.475,
            0.202, 0.298, 0.024, 0.202, 0.089, 0.156, 0.063, 0.078, 0.006)
"""Vector h of sec. 4.2.2: column norms of cos(Theta) over modes 1-5, one per input."""

LBF_S2_PER_IN = 4.4482216152605 / INCH
"""One lbf s^2/in in kg. The thesis's lumped masses use this unit."""

THESIS_LUMPED_MASSES_LBF_S2_PER_IN = (
    1.8975e-5, 9.4875e-6, 1.8975e-5, 9.4875e-6, 1.8975e-5, 4.7438e-6,
    7.5900e-5, 3.7950e-5, 7.5900e-5, 3.7950e-5, 7.5900e-5, 1.8975e-5,
    1.8975e-5, 9.4875e-6, 1.8975e-5, 9.4875e-6, 1.8975e-5, 4.7438e-6)
"""Lumped masses m_1..m_18 of sec. 4.2.2 in lbf s^2/in.

The thesis prints m_14 and m_16 as 9.4875e-5. Symmetry with m_2 and m_4
shows this is a typo, corrected here to 9.4875e-6."""

THESIS_PZT_SIZE = (1.3 * INCH, 0.75 * INCH)
"""Side lengths of the thesis's PZT patches in m (sec. 5.1, 1.3 in x 0.75 in)."""


# ---------------------------------------------------------------------------
# 4.1 control-gain maps
# ---------------------------------------------------------------------------
def grid_nodes(geometry, nx=GRID_NX, ny=GRID_NY):
    """Node coordinates of the sec. 4.1 grid.

    Parameters
    ----------
    geometry : PlateGeometry
        The plate. x runs along ``length`` from the clamp, y along ``width``.
    nx, ny : int
        Node counts along x and y (the thesis uses 81 x 41).

    Returns
    -------
    xs, ys : ndarray
        Node coordinates in m. Node (i, j), 1-based, is at (xs[i-1], ys[j-1]).
    """
    return (np.linspace(0.0, geometry.length, int(nx)),
            np.linspace(0.0, geometry.width, int(ny)))


def cell_patch(geometry, i, j, nx=GRID_NX, ny=GRID_NY, thickness=None):
    """Return the patch whose lower-left corner is node (i, j), sec. 4.1.

    Parameters
    ----------
    geometry : PlateGeometry
        The plate.
    i, j : int
        1-based node indices, 1 <= i < nx and 1 <= j < ny.
    nx, ny : int
        Grid node counts.
    thickness : float, optional
        t_a in m. The default is that of :class:`PatchGeometry`.

    Returns
    -------
    PatchGeometry
        The patch spanning nodes (i, j) to (i + 1, j + 1).
    """
    if not (1 <= i < nx and 1 <= j < ny):
        raise ValueError(f'cell ({i}, {j}) outside 1..{nx - 1} x 1..{ny - 1}')
    xs, ys = grid_nodes(geometry, nx, ny)
    extra = {} if thickness is None else {'thickness': thickness}
    return PatchGeometry(xs[i - 1], xs[i], ys[j - 1], ys[j], **extra)


def gain_map(modes, n, nx=GRID_NX, ny=GRID_NY, method='analytic', points=8):
    """Control-gain factor gamma/C1 of eq. 2.36 for every grid-cell patch (sec. 4.1).

    ``gamma/C1 = int_{y1}^{y2} [phi_x(x2, y) - phi_x(x1, y)] dy
    + int_{x1}^{x2} [phi_y(x, y2) - phi_y(x, y1)] dx``. The patch covers
    [x_i, x_{i+1}] x [y_j, y_{j+1}].

    Parameters
    ----------
    modes : PlateModes
        Solved modes (needs ``geometry``, and ``phi``, ``dphi_dx`` and ``dphi_dy``).
    n : int
        Mode index, 0-based (n = 0 is the thesis's mode 1).
    nx, ny : int
        Grid node counts (thesis: 81 x 41).
    method : {'analytic', 'fd'}
        ``'analytic'`` uses the solver's exact derivatives and ``points``-point
        Gauss-Legendre quadrature on each edge. It is exact for the polynomial
        modes when ``2 * points`` exceeds their degree. ``'fd'`` uses the
        thesis's finite differences (eq. 4.1) on nodal values of phi and the
        trapezoid rule along each edge.
    points : int
        Gauss points per cell edge (``'analytic'`` only).

    Returns
    -------
    ndarray, shape (nx - 1, ny - 1)
        ``out[i - 1, j - 1]`` is gamma/C1 (in kg^-1/2) for the patch with
        lower-left corner (i, j).
    """
    geometry = modes.geometry
    xs, ys = grid_nodes(geometry, nx, ny)
    if method == 'analytic':
        g, w = np.polynomial.legendre.leggauss(int(points))
        u = 0.5 * (g + 1.0)
        dx = np.diff(xs)
        dy = np.diff(ys)
        # Vertical edges x = xs[i], segments [ys[j], ys[j+1]], Gauss points along y.
        yq = ys[:-1, None] + dy[:, None] * u[None, :]                 # (ny-1, p)
        px = modes.dphi_dx(n, xs[:, None, None], yq[None, :, :])      # (nx, ny-1, p)
        vert = np.einsum('ijp,p->ij', px, w) * 0.5 * dy[None, :]      # (nx, ny-1)
        # Horizontal edges y = ys[j], segments [xs[i], xs[i+1]].
        xq = xs[:-1, None] + dx[:, None] * u[None, :]                 # (nx-1, p)
        py = modes.dphi_dy(n, xq[None, :, :], ys[:, None, None])      # (ny, nx-1, p)
        horiz = (np.einsum('jip,p->ij', py, w) * 0.5 * dx[:, None])   # (nx-1, ny)
    elif method == 'fd':
        xx, yy = np.meshgrid(xs, ys, indexing='ij')
        f = modes.phi(n, xx, yy)
        fx = np.gradient(f, xs, axis=0, edge_order=2)   # eq. 4.1 (central / one-sided)
        fy = np.gradient(f, ys, axis=1, edge_order=2)
        vert = 0.5 * (fx[:, 1:] + fx[:, :-1]) * np.diff(ys)[None, :]
        horiz = 0.5 * (fy[1:, :] + fy[:-1, :]) * np.diff(xs)[:, None]
    else:
        raise ValueError(f"method must be 'analytic' or 'fd', not {method!r}")
    return (vert[1:, :] - vert[:-1, :]) + (horiz[:, 1:] - horiz[:, :-1])


def map_maxima(values, rtol=1e-6):
    """Cells of largest |gamma/C1| in a gain map (Table 4.1).

    Parameters
    ----------
    values : ndarray, shape (nx - 1, ny - 1)
        A map from :func:`gain_map`.
    rtol : float
        Cells whose |value| is within ``rtol`` of the maximum count as ties.
        Symmetric modes give mirror cells (i, j) and (i, ny - j), which tie.

    Returns
    -------
    list of tuple
        ``(i, j, value)`` with 1-based (i, j) and signed value for the tied
        maxima, ordered by (i, j).
    """
    mags = np.abs(values)
    top = mags.max()
    idx = np.argwhere(mags >= top * (1.0 - rtol))
    out = [(int(i) + 1, int(j) + 1, float(values[i, j])) for i, j in idx]
    out.sort(key=lambda r: (r[0], r[1]))
    return out


def gain_table(modes, mode_numbers=(1, 2, 3, 4, 5), nx=GRID_NX, ny=GRID_NY,
               method='analytic', thesis=THESIS_TABLE_4_1):
    """Maximum-gain cells compared with Table 4.1 (sec. 4.1).

    Parameters
    ----------
    modes : PlateModes
        Solved modes (at least ``max(mode_numbers)`` of them).
    mode_numbers : sequence of int
        1-based mode numbers.
    nx, ny : int
        Grid node counts.
    method : {'analytic', 'fd'}
        As in :func:`gain_map`.
    thesis : dict
        Mode number mapped to the Table 4.1 cells.

    Returns
    -------
    list of dict
        One row per mode with these keys. ``mode``. ``best`` is [i, j] of the
        largest |gamma/C1| (1-based), and ``ties`` lists every cell tied with
        it (e.g. the mirror cell). ``value`` is the signed gamma/C1 at
        ``best``. ``thesis`` is the first Table 4.1 cell, ``value_at_thesis``
        is the signed value there, and ``shortfall`` is
        ``1 - |value_at_thesis| / |value|``. ``sign`` is the sign at
        ``best``. ``map`` holds the full array.
    """
    rows = []
    for m in mode_numbers:
        values = gain_map(modes, m - 1, nx, ny, method)
        tops = map_maxima(values)
        i, j, v = tops[0]
        ref = thesis.get(m, ((None, None),))[0]
        if ref[0] is not None and ref[0] < nx and ref[1] < ny:
            at = float(values[ref[0] - 1, ref[1] - 1])
        else:
            at = float('nan')
        rows.append({'mode': m, 'best': [i, j], 'ties': [[t[0], t[1]] for t in tops],
                     'value': v, 'sign': int(np.sign(v)),
                     'thesis': list(ref), 'value_at_thesis': at,
                     'shortfall': 1.0 - abs(at) / abs(v), 'map': values})
    return rows


# ---------------------------------------------------------------------------
# 4.2 lumped model and modal controllability
# ---------------------------------------------------------------------------
def lumped_points(geometry):
    """Modelling points of the 18-point lumped model (Fig. 4.3).

    The figure is not in the text. This layout is reconstructed from the
    listed masses and the remarks of sec. 4.2.2. Six stations lie along x
    at x = k a / 6, k = 1..6 (none on the clamp). There are three rows:
    points 1-6 on the lower edge y = 0, 7-12 on the centre line y = b/2 (the
    nodal line of the antisymmetric modes 2 and 5, where the thesis finds
    zero controllability from inputs 7-12), and 13-18 on the upper edge
    y = b. Points 6 and 18 are the free corners, as the thesis states.

    Parameters
    ----------
    geometry : PlateGeometry
        The plate.

    Returns
    -------
    ndarray, shape (18, 2)
        (x, y) in m. Row k - 1 is point k.
    """
    xs = geometry.length * np.arange(1, 7) / 6.0
    rows = [np.column_stack([xs, np.full(6, y)])
            for y in (0.0, 0.5 * geometry.width, geometry.width)]
    return np.vstack(rows)


def lumped_areas(geometry):
    """Tributary areas of the 18 modelling points (sec. 4.2, "lumping the mass").

    These are the weights of the 2-D composite Simpson rule on the 7 x 3
    lattice x = 0, a/6, .., a and y = 0, b/2, b. The clamped column x = 0
    is dropped because it does not move. The x weights are (4, 2, 4, 2, 4,
    1) a/18 and the y weights (1, 4, 1) b/6. This reproduces every mass the
    thesis lists: with rho h in lbf s^2/in^3, point 1 gets 2.5 in^2 and
    1.8975e-5 lbf s^2/in, point 7 gets 10 in^2. The areas sum to 63.75 in^2,
    i.e. a b less the clamp column's weight.

    Parameters
    ----------
    geometry : PlateGeometry
        The plate.

    Returns
    -------
    ndarray, shape (18,)
        Areas in m^2, in point order.
    """
    wx = np.array([4.0, 2.0, 4.0, 2.0, 4.0, 1.0]) * geometry.length / 18.0
    wy = np.array([1.0, 4.0, 1.0]) * geometry.width / 6.0
    return np.concatenate([wx * wy[0], wx * wy[1], wx * wy[2]])


def lumped_masses(geometry, material):
    """Lumped point masses of sec. 4.2.2 in kg, rho h times :func:`lumped_areas`.

    Parameters
    ----------
    geometry : PlateGeometry
    material : Material

    Returns
    -------
    ndarray, shape (18,)
        Masses in kg. Divide by :data:`LBF_S2_PER_IN` to compare with
        :data:`THESIS_LUMPED_MASSES_LBF_S2_PER_IN`.
    """
    return material.density * geometry.thickness * lumped_areas(geometry)


def influence_stiffness(all_modes, points):
    """Stiffness from the influence coefficients, sec. 4.2 (K = G^-1).

    The flexibility G_ij is the static deflection at point i under a unit
    load at point j. It is the complete modal sum
    ``G = sum_n phi_n(p_i) phi_n(p_j) / omega_n^2``. Passing *every* Ritz
    mode (``count = nx * ny``) makes this the exact static Ritz solution and
    not a truncated one. G is symmetric positive definite. It is inverted
    by Cholesky, so the ill-conditioned inversions of eq. 4.4 that the
    thesis warns about are avoided.

    Parameters
    ----------
    all_modes : PlateModes
        Preferably all nx*ny Ritz modes.
    points : ndarray, shape (n, 2)
        Point coordinates in m.

    Returns
    -------
    k : ndarray, shape (n, n)
        Stiffness in N/m.
    g : ndarray, shape (n, n)
        Flexibility in m/N.
    """
    phi = np.array([all_modes.phi(r, points[:, 0], points[:, 1])
                    for r in range(all_modes.count)])              # (modes, n)
    w2 = all_modes.angular_frequencies ** 2
    g = (phi / w2[:, None]).T @ phi
    g = 0.5 * (g + g.T)
    cho = scipy.linalg.cho_factor(g)
    k = scipy.linalg.cho_solve(cho, np.eye(g.shape[0]))
    return 0.5 * (k + k.T), g


def modal_matrices(modes, points, rtol=1e-8):
    """Mass and stiffness of the discrete model from the mode matrix, eq. 4.4.

    ``M = (Phi Phi^T)^-1`` and ``K = Phi^-T [omega^2] Phi^-1``, where Phi_ik =
    phi_k(p_i). Both are computed by solving with an LU factorisation of
    Phi, without forming an explicit inverse.

    Taking the first n modes for n points, as the thesis does, makes Phi
    *singular* for the Fig. 4.3 layout. That layout has 12 symmetric
    degrees of freedom (6 edge pairs and 6 centre points) and 6
    antisymmetric ones (the edge pairs; the centre line is a nodal line).
    The first 18 plate modes are not split 12/6 between the two classes
    (cond(Phi) ~ 1e17). This is the ill-conditioning that sec. 4.2 warns
    about. Modes are therefore taken in order of frequency, and a mode is
    skipped when it does not raise the numerical rank of Phi (relative
    singular-value tolerance ``rtol``). The skipped modes are reported.

    Parameters
    ----------
    modes : PlateModes
        Enough modes to reach rank n (about 30 for the 18 points).
    points : ndarray, shape (n, 2)
    rtol : float
        Rank tolerance on the smallest singular value of the normalised
        columns.

    Returns
    -------
    m, k : ndarray, shape (n, n)
        In kg and N/m.
    cond : float
        2-norm condition number of the chosen Phi, with its columns scaled
        to unit norm.
    used : list of int
        0-based indices of the modes used.
    """
    n = points.shape[0]
    cols, used = [], []
    for r in range(modes.count):
        col = np.asarray(modes.phi(r, points[:, 0], points[:, 1]), dtype=float)
        trial = np.column_stack(cols + [col / np.linalg.norm(col)])
        sv = np.linalg.svd(trial, compute_uv=False)
        if sv[-1] > rtol * sv[0]:
            cols.append(col / np.linalg.norm(col))
            used.append(r)
        if len(used) == n:
            break
    if len(used) < n:
        raise ValueError(f'only {len(used)} independent modes at the {n} points; '
                         'solve more modes')
    phi = np.column_stack([modes.phi(r, points[:, 0], points[:, 1]) for r in used])
    lu = scipy.linalg.lu_factor(phi)
    inv = scipy.linalg.lu_solve(lu, np.eye(n))                  # Phi^-1
    m = inv.T @ inv                                             # (Phi Phi^T)^-1
    k = inv.T @ np.diag(modes.angular_frequencies[used] ** 2) @ inv
    return 0.5 * (m + m.T), 0.5 * (k + k.T), float(np.linalg.cond(np.column_stack(cols))), used


@dataclass
class LumpedModel:
    """Discrete model of eq. 4.2, M x'' + C x' + K x = F u.

    Attributes
    ----------
    points : ndarray, shape (n, 2)
        Modelling-point coordinates in m.
    m, c, k : ndarray, shape (n, n)
        Mass (kg), damping (N s/m) and stiffness (N/m). C = alpha1 M +
        beta1 K (eq. 4.5).
    frequencies_hz : ndarray
        Undamped natural frequencies of (M, K), ascending.
    stiffness : str
        ``'influence'`` or ``'modal'``.
    mass : str
        ``'lumped'`` or ``'modal'``.
    """

    points: np.ndarray
    m: np.ndarray
    c: np.ndarray
    k: np.ndarray
    frequencies_hz: np.ndarray
    stiffness: str = 'influence'
    mass: str = 'lumped'


def lumped_model(modes, all_modes=None, stiffness='influence', mass='lumped',
                 alpha1=0.001, beta1=0.0):
    """Build the 18-point model of Fig. 4.3 (sec. 4.2.2).

    Parameters
    ----------
    modes : PlateModes
        Modes of the plate. They supply ``geometry`` and ``material``, and the
        mode matrix when ``stiffness`` or ``mass`` is ``'modal'``. Then about
        30 modes are needed, see :func:`modal_matrices`.
    all_modes : PlateModes, optional
        The complete Ritz mode set for the influence coefficients. By default
        it is solved with ``count = nx * ny`` of ``modes``.
    stiffness : {'influence', 'modal'}
        K from the influence coefficients (:func:`influence_stiffness`) or
        from eq. 4.4 (:func:`modal_matrices`).
    mass : {'lumped', 'modal'}
        Diagonal lumped M (:func:`lumped_masses`, the thesis's choice) or
        ``(Phi Phi^T)^-1`` of eq. 4.4.
    alpha1, beta1 : float
        Proportional damping C = alpha1 M + beta1 K, eq. 4.5. The thesis
        uses 0.001 and 0.

    Returns
    -------
    LumpedModel
    """
    from .plate_modes import solve_plate_modes

    geometry, material = modes.geometry, modes.material
    pts = lumped_points(geometry)
    if stiffness == 'modal' or mass == 'modal':
        m_modal, k_modal, _, _ = modal_matrices(modes, pts)
    if mass == 'lumped':
        m = np.diag(lumped_masses(geometry, material))
    elif mass == 'modal':
        m = m_modal
    else:
        raise ValueError(f"mass must be 'lumped' or 'modal', not {mass!r}")
    if stiffness == 'influence':
        if all_modes is None:
            all_modes = solve_plate_modes(geometry, material, count=modes.nx * modes.ny,
                                          nx=modes.nx, ny=modes.ny)
        k, _ = influence_stiffness(all_modes, pts)
    elif stiffness == 'modal':
        k = k_modal
    else:
        raise ValueError(f"stiffness must be 'influence' or 'modal', not {stiffness!r}")
    c = alpha1 * m + beta1 * k
    w2 = scipy.linalg.eigh(k, m, eigvals_only=True)
    freqs = np.sqrt(np.maximum(w2, 0.0)) / (2.0 * math.pi)
    return LumpedModel(pts, m, c, k, freqs, stiffness, mass)


def state_space(m, c, k, f=None):
    """First-order form of eq. 4.2, X' = A X + B u with X = [x; x'] (eqs. 4.6-4.7).

    ``A = [[0, I], [-M^-1 K, -M^-1 C]]`` and ``B = [[0], [M^-1 F]]``.

    Parameters
    ----------
    m, c, k : ndarray, shape (n, n)
        Mass, damping and stiffness.
    f : ndarray, shape (n, l), optional
        Input-influence matrix. The default is I, an actuator at every point
        (sec. 4.2).

    Returns
    -------
    a : ndarray, shape (2n, 2n)
    b : ndarray, shape (2n, l)
    """
    n = m.shape[0]
    f = np.eye(n) if f is None else np.asarray(f, dtype=float).reshape(n, -1)
    lu = scipy.linalg.lu_factor(m)
    minv_k = scipy.linalg.lu_solve(lu, k)
    minv_c = scipy.linalg.lu_solve(lu, c)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv_k, -minv_c]])
    b = np.vstack([np.zeros_like(f), scipy.linalg.lu_solve(lu, f)])
    return a, b


@dataclass
class ModalControllability:
    """Hamdan-Nayfeh controllability measures of a state-space model (eq. 4.10).

    Attributes
    ----------
    eigenvalues : ndarray, complex, shape (modes,)
        One eigenvalue per oscillatory mode (the one with positive imaginary
        part), in order of increasing |Im|.
    cos_theta : ndarray, shape (modes, inputs)
        ``|q_i^T b_j| / (||q_i|| ||b_j||)``, where q_i is the left
        eigenvector of mode i.
    frequencies_hz : ndarray
        ``|eigenvalue| / 2 pi``.
    """

    eigenvalues: np.ndarray
    cos_theta: np.ndarray
    frequencies_hz: np.ndarray = field(default=None)


def modal_controllability(a, b):
    """Measure cos(theta_ij) of Hamdan and Nayfeh (1989), eqs. 4.8-4.10.

    A = P Lambda Q^T (eq. 4.8). The rows q_i^T of Q^T are left eigenvectors
    of A, and ``cos theta_ij = |q_i^H b_j| / (||q_i|| ||b_j||)`` (eq. 4.10,
    with complex vectors). The two eigenvalues of a conjugate pair give the
    same measure, so only the one with Im > 0 is kept. Real eigenvalues
    (overdamped) are kept as well.

    For the model of eq. 4.7 with a diagonal M, F = I and light damping, the
    left eigenvector is q_i ~ [lambda_i M u_i; M u_i] (u_i is the mode
    shape). Then ``sum_j cos^2 theta_ij = 1 / (1 + |lambda_i|^2)``: the
    measure carries a factor of about 1/omega_i in rad/s, because the state
    mixes displacements and velocities. So the row norms f are physically
    about 1/omega_i (time in seconds, whatever the length and mass units),
    while rankings within a row are not affected.

    Parameters
    ----------
    a : ndarray, shape (N, N)
    b : ndarray, shape (N, l)

    Returns
    -------
    ModalControllability
    """
    w, vl = scipy.linalg.eig(a, left=True, right=False)
    keep = np.where(np.abs(w.imag) <= 1e-12 * np.max(np.abs(w)), True, w.imag > 0.0)
    w = w[keep]
    vl = vl[:, keep]
    order = np.lexsort((np.abs(w.real), np.abs(w.imag)))
    w = w[order]
    vl = vl[:, order]
    qb = np.abs(vl.conj().T @ b)
    norms = np.linalg.norm(vl, axis=0)[:, None] * np.linalg.norm(b, axis=0)[None, :]
    with np.errstate(invalid='ignore', divide='ignore'):
        cos = np.where(norms > 0.0, qb / norms, 0.0)
    return ModalControllability(w, cos, np.abs(w) / (2.0 * math.pi))


def controllability_vectors(cos_theta, count=5):
    """Global measures f (per mode) and h (per input) of sec. 4.2.2.

    Parameters
    ----------
    cos_theta : ndarray, shape (modes, inputs)
        From :func:`modal_controllability`.
    count : int
        Number of leading modes kept (the thesis uses 5).

    Returns
    -------
    f : ndarray, shape (count,)
        Row norms: the controllability of each mode from all inputs.
    h : ndarray, shape (inputs,)
        Column norms over the ``count`` modes: the controllability of all
        those modes from one input.
    """
    c = np.asarray(cos_theta)[:count]
    return np.linalg.norm(c, axis=1), np.linalg.norm(c, axis=0)


def controllability_table(model, mode_numbers=(1, 2, 3, 4, 5), thesis=THESIS_TABLE_4_2):
    """Best input per mode of the lumped model, compared with Table 4.2.

    Parameters
    ----------
    model : LumpedModel
        From :func:`lumped_model`.
    mode_numbers : sequence of int
        1-based mode numbers of the lumped model (ordered by frequency).
    thesis : dict
        Mode number mapped to the Table 4.2 inputs.

    Returns
    -------
    rows : list of dict
        One row per mode. ``mode``. ``best`` is the best input (1-based point
        number), and ``ties`` lists the inputs within 1e-6 relative of it.
        ``value`` is the cos(theta) at ``best``, ``thesis`` the first Table
        4.2 input and ``value_at_thesis`` the cos(theta) there.
        ``frequency_hz`` is the lumped model's frequency.
    result : ModalControllability
        The full measure (eq. 4.10).
    """
    a, b = state_space(model.m, model.c, model.k)
    res = modal_controllability(a, b)
    rows = []
    for mnum in mode_numbers:
        row = res.cos_theta[mnum - 1]
        top = row.max()
        ties = [int(j) + 1 for j in np.flatnonzero(row >= top * (1.0 - 1e-6))]
        ref = thesis.get(mnum, (None,))[0]
        rows.append({'mode': mnum, 'best': ties[0], 'ties': ties, 'value': float(top),
                     'thesis': ref,
                     'value_at_thesis': float(row[ref - 1]) if ref else float('nan'),
                     'frequency_hz': float(res.frequencies_hz[mnum - 1])})
    return rows, res


# ---------------------------------------------------------------------------
# optimiser (beyond the thesis, recommendation 7.2)
# ---------------------------------------------------------------------------
_POTENTIALS = weakref.WeakKeyDictionary()


def _corner_potential(modes, n):
    """2-D Legendre series F with gamma/C1 = F(x2,y2) - F(x1,y2) - F(x2,y1) + F(x1,y1)."""
    a, b = modes.geometry.length, modes.geometry.width
    c = np.asarray(modes.coefficients(n))
    leg = np.polynomial.legendre
    pa = leg.legint(leg.legder(c, 1, scl=2.0 / a, axis=0), 1, scl=0.5 * b, axis=1)
    pb = leg.legint(leg.legder(c, 1, scl=2.0 / b, axis=1), 1, scl=0.5 * a, axis=0)
    out = np.zeros((max(pa.shape[0], pb.shape[0]), max(pa.shape[1], pb.shape[1])))
    out[:pa.shape[0], :pa.shape[1]] += pa
    out[:pb.shape[0], :pb.shape[1]] += pb
    return out


def patch_gains(modes, patch, mode_indices, points=12):
    """gamma_n / C1 of eq. 2.36 for one patch and several modes.

    If ``modes`` exposes its Legendre series (``coefficients``, as
    :class:`PlateModes` does), the two line integrals of eq. 2.36 are
    evaluated exactly: d phi/dx is integrated in y and d phi/dy in x by
    series antiderivatives, and the sum is evaluated at the four corners.
    Otherwise :func:`plate_saturation.core.pzt.patch_gain` (Gauss-Legendre)
    is used.

    Parameters
    ----------
    modes : PlateModes
    patch : PatchGeometry
    mode_indices : sequence of int
        0-based mode indices.
    points : int
        Gauss points per edge for the fallback.

    Returns
    -------
    ndarray
        gamma_n / C1 in kg^-1/2, one per index.
    """
    idx = list(mode_indices)
    if not hasattr(modes, 'coefficients'):
        from .pzt import patch_gain
        return np.array([patch_gain(modes, n, patch, 1.0, points=points) for n in idx])
    try:
        cache = _POTENTIALS.setdefault(modes, {})
    except TypeError:
        cache = {}
    a, b = modes.geometry.length, modes.geometry.width
    s = np.array([2.0 * patch.x1 / a - 1.0, 2.0 * patch.x2 / a - 1.0])
    t = np.array([2.0 * patch.y1 / b - 1.0, 2.0 * patch.y2 / b - 1.0])
    out = np.empty(len(idx))
    for k, n in enumerate(idx):
        if n not in cache:
            cache[n] = _corner_potential(modes, n)
        v = np.polynomial.legendre.leggrid2d(s, t, cache[n])
        out[k] = v[1, 1] - v[0, 1] - v[1, 0] + v[0, 0]
    return out


def patch_controllability(modes, patch, count, alpha1=0.001):
    """Hamdan-Nayfeh measure (eq. 4.10) of one patch on the truncated modal model.

    The modal equations 2.35 for modes 1..count, ``q'' + alpha1 q' + Omega^2
    q = Gamma V``, in the first-order form of eq. 4.7 with X = [q; q'] and
    B = [0; Gamma], where Gamma_n = gamma_n / C1 (eq. 2.36). Mass-normalised
    modes make M = I and C = alpha1 I (eq. 4.5). The resulting
    ``cos theta_n = |gamma_n| / (sqrt(1 + |lambda_n|^2) ||Gamma||)`` rewards
    a patch that drives mode n *more than the other retained modes*. This
    differs from the gain factor, which rewards |gamma_n| alone.

    Parameters
    ----------
    modes : PlateModes
    patch : PatchGeometry
    count : int
        Number of retained modes.
    alpha1 : float
        Mass-proportional damping (eq. 4.5).

    Returns
    -------
    ndarray, shape (count,)
        cos(theta_n) for modes 1..count.
    """
    gam = patch_gains(modes, patch, range(count))
    w2 = modes.angular_frequencies[:count] ** 2
    a, b = state_space(np.eye(count), alpha1 * np.eye(count), np.diag(w2), gam[:, None])
    return modal_controllability(a, b).cos_theta[:, 0]


@dataclass
class OptimisedPatch:
    """Result of :func:`optimise_patch`.

    Attributes
    ----------
    patch : PatchGeometry
        Optimal patch (m).
    value : float
        Objective at the optimum.
    value_at_thesis : float
        Objective of the same-size patch at the thesis's location
        (:func:`thesis_reference_patch`).
    ratio : float
        ``value / value_at_thesis``.
    gains : ndarray
        gamma_n / C1 of the optimum for the weighted modes.
    reference : PatchGeometry
        The thesis-location patch used for ``value_at_thesis``.
    corner : tuple of int
        Nearest 1-based grid node (i, j) to the optimum's lower-left corner.
    result : scipy.optimize.OptimizeResult
    """

    patch: PatchGeometry
    value: float
    value_at_thesis: float
    ratio: float
    gains: np.ndarray
    reference: PatchGeometry
    corner: tuple
    result: object = None


def thesis_reference_patch(geometry, mode, size, nx=GRID_NX, ny=GRID_NY):
    """Patch of a given size at the thesis's Table 4.1 location for a mode.

    The patch is centred on the Table 4.1 grid cell and shifted, if
    needed, to lie on the plate. For mode 1 this puts it against the clamp
    just below the centre line. For modes 2, 3 and 5 it goes in the corner
    x = 0, y = 0.

    Parameters
    ----------
    geometry : PlateGeometry
    mode : int
        1-based mode number (1-5).
    size : tuple of float
        (lx, ly) in m.
    nx, ny : int
        Grid node counts.

    Returns
    -------
    PatchGeometry
    """
    i, j = THESIS_TABLE_4_1[mode][0]
    cell = cell_patch(geometry, i, j, nx, ny)
    lx, ly = size
    x1 = min(max(0.5 * (cell.x1 + cell.x2) - 0.5 * lx, 0.0), geometry.length - lx)
    y1 = min(max(0.5 * (cell.y1 + cell.y2) - 0.5 * ly, 0.0), geometry.width - ly)
    return PatchGeometry(x1, x1 + lx, y1, y1 + ly)


def _objective_value(modes, patch, weights, objective, count):
    idx = sorted(weights)
    if objective == 'gain':
        g = patch_gains(modes, patch, [n - 1 for n in idx])
        return float(sum(weights[n] * abs(v) for n, v in zip(idx, g)))
    cos = patch_controllability(modes, patch, count)
    return float(sum(weights[n] * cos[n - 1] for n in idx))


def optimise_patch(modes, weights, size=THESIS_PZT_SIZE, size_bounds=None,
                   objective='gain', clamp_margin=0.0, controllability_modes=None,
                   seed=0, maxiter=60, popsize=15, tol=1e-8):
    """Choose a patch position (and size) by differential evolution (beyond ch. 4).

    Maximises ``J = sum_n w_n |gamma_n / C1|`` (eq. 2.36, ``objective='gain'``)
    or ``J = sum_n w_n cos theta_n`` (eq. 4.10 on the modal model,
    ``objective='controllability'``, see :func:`patch_controllability`).
    Because the modes are mass-normalised, the gains of different modes are
    modal forces per volt in the same units, and unit weights compare them
    directly. The patch must lie on the plate, ``clamp_margin <= x1`` and
    ``x2 <= a``, ``0 <= y1`` and ``y2 <= b``. The optimiser searches the
    lower-left corner in the box that keeps the patch on the plate.

    Parameters
    ----------
    modes : PlateModes
    weights : dict or sequence of int
        ``{mode_number: weight}`` with 1-based numbers, or a list of mode
        numbers with unit weights.
    size : tuple of float
        (lx, ly) in m when ``size_bounds`` is None. The default is the
        thesis's PZT, 1.3 in along x by 0.75 in along y (sec. 5.1; the
        thesis gives no orientation).
    size_bounds : tuple of (float, float), optional
        ((lx_min, lx_max), (ly_min, ly_max)) in m. The side lengths are then
        optimised too. For the gain objective they tend to the upper
        bounds, since gamma grows with area where the Laplacian of phi
        keeps one sign.
    objective : {'gain', 'controllability'}
    clamp_margin : float
        Minimum distance (m) of the patch from the clamped edge.
    controllability_modes : int, optional
        Retained modes for the controllability objective. The default is
        ``modes.count``.
    seed : int
        Seed for ``differential_evolution`` (deterministic result). The
        search starts from the best point of a 21 x 21 scan of the corner.
    maxiter, popsize, tol : optional
        Passed to ``scipy.optimize.differential_evolution``. The result is
        then polished with L-BFGS-B.

    Returns
    -------
    OptimisedPatch
        ``value_at_thesis`` is for a patch of the same size at the Table 4.1
        location of the heaviest-weighted mode.
    """
    if not isinstance(weights, dict):
        weights = {int(m): 1.0 for m in weights}
    if objective not in ('gain', 'controllability'):
        raise ValueError(f"objective must be 'gain' or 'controllability', not {objective!r}")
    count = modes.count if controllability_modes is None else int(controllability_modes)
    if max(weights) > count:
        raise ValueError('weighted mode beyond the modes available')
    a, b = modes.geometry.length, modes.geometry.width
    if size_bounds is None:
        lx_b = (size[0], size[0])
        ly_b = (size[1], size[1])
    else:
        lx_b, ly_b = size_bounds
    if lx_b[1] > a - clamp_margin or ly_b[1] > b:
        raise ValueError('patch larger than the plate')

    # unit-cube parameters: (sx, sy, ux, uy). Lengths are lerped in their bounds and
    # the corner is lerped in the box that keeps the patch on the plate, so the
    # constraints hold by construction.
    def decode(z):
        lx = lx_b[0] + z[2] * (lx_b[1] - lx_b[0])
        ly = ly_b[0] + z[3] * (ly_b[1] - ly_b[0])
        x1 = clamp_margin + z[0] * (a - clamp_margin - lx)
        y1 = z[1] * (b - ly)
        return PatchGeometry(x1, x1 + lx, y1, y1 + ly)

    def cost(z):
        return -_objective_value(modes, decode(z), weights, objective, count)

    free = [0, 1] + ([2, 3] if size_bounds is not None else [])
    bounds = [(0.0, 1.0)] * len(free)

    def full(zf):
        z = np.zeros(4)
        z[free] = zf
        return z

    # a coarse scan of the corner position seeds the search (x0), so that
    # differential evolution does not settle in a worse local optimum
    scan = np.linspace(0.0, 1.0, 21)
    tries = [np.array([u, v] + [1.0] * (len(free) - 2)) for u in scan for v in scan]
    x0 = min(tries, key=lambda zf: cost(full(zf)))
    res = scipy.optimize.differential_evolution(
        lambda zf: cost(full(zf)), bounds, seed=seed, maxiter=maxiter, popsize=popsize,
        tol=tol, polish=True, x0=x0)
    best = decode(full(res.x))
    value = -float(res.fun)
    lead = max(weights, key=lambda m: (weights[m], -m))
    ref = thesis_reference_patch(modes.geometry, lead,
                                 (best.x2 - best.x1, best.y2 - best.y1)) \
        if lead in THESIS_TABLE_4_1 else best
    at = _objective_value(modes, ref, weights, objective, count)
    gains = patch_gains(modes, best, [n - 1 for n in sorted(weights)])
    dx = a / (GRID_NX - 1)
    dy = b / (GRID_NY - 1)
    corner = (int(round(best.x1 / dx)) + 1, int(round(best.y1 / dy)) + 1)
    return OptimisedPatch(best, value, at, value / at if at else float('inf'), gains, ref,
                          corner, res)
