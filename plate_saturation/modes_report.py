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
"""Report of the plate's natural modes: table, CSV/JSON and Fig. 3.1-style plot.

Backs the CLI subcommand ``plate-saturation modes [--count N] [--json]
[--out DIR]``: JSON on stdout is the list returned by :func:`modes_table`;
``--out DIR`` writes ``modes.csv`` and ``modes.png``; otherwise a readable
table is printed, next to the thesis's ABAQUS values (sec. 3.1).
"""

import csv
import json
import math
import os
import sys

import numpy as np

from plate_saturation.core.materials import ALUMINIUM, THESIS_PLATE
from plate_saturation.core.plate_modes import THESIS_ABAQUS_FREQUENCIES_HZ, solve_plate_modes

__all__ = ['modes_table', 'plot_mode_shapes', 'add_arguments', 'run']

_FIELDS = ('mode', 'frequency_hz', 'type')


def _table_from(modes):
    return [{'mode': n + 1, 'frequency_hz': float(modes.frequencies_hz[n]),
             'type': modes.types[n]} for n in range(modes.count)]


def modes_table(count=6, geometry=THESIS_PLATE, material=ALUMINIUM):
    """Return the first natural modes as JSON-ready rows.

    Parameters
    ----------
    count : int
        Number of modes.
    geometry : PlateGeometry
        Plate (default: the thesis plate of sec. 3.1).
    material : Material
        Plate material (default: aluminium, E = 69 GPa).

    Returns
    -------
    list of dict
        ``[{"mode": 1, "frequency_hz": 17.92, "type": "1st bending"}, ...]``
        with 1-based mode numbers as in the thesis.
    """
    return _table_from(solve_plate_modes(geometry, material, count=count))


def plot_mode_shapes(modes, path, count=None, resolution=121):
    """Draw mode shapes as filled contour maps with nodal lines (cf. Fig. 3.1).

    Each panel shows phi_n over the plate (x from the clamp, drawn hatched on
    the left, y across), normalised to a peak magnitude of 1; the nodal line
    phi_n = 0 is drawn bold.

    Parameters
    ----------
    modes : PlateModes
        Solved modes.
    path : str or os.PathLike
        Output PNG file.
    count : int, optional
        Number of modes to draw (default: all of ``modes``).
    resolution : int
        Grid points per side.

    Returns
    -------
    str
        The path written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    count = modes.count if count is None else min(int(count), modes.count)
    a, b = modes.geometry.length, modes.geometry.width
    inch = 0.0254
    x = np.linspace(0.0, a, resolution)
    y = np.linspace(0.0, b, resolution)
    xx, yy = np.meshgrid(x, y)
    cols = min(3, count)
    rows = int(math.ceil(count / cols))
    fig = Figure(figsize=(3.6 * cols, 3.9 * rows))
    FigureCanvasAgg(fig)
    levels = np.linspace(-1.0, 1.0, 21)
    for n in range(count):
        ax = fig.add_subplot(rows, cols, n + 1)
        z = modes.phi(n, xx, yy)
        z = z / np.max(np.abs(z))
        cf = ax.contourf(xx / inch, yy / inch, z, levels=levels, cmap='coolwarm')
        ax.contour(xx / inch, yy / inch, z, levels=levels[::2], colors='k',
                   linewidths=0.3)
        ax.contour(xx / inch, yy / inch, z, levels=[0.0], colors='k', linewidths=2.5)
        ax.axvline(0.0, color='k', linewidth=4)
        ax.set_aspect('equal')
        ax.set_title(f'Mode {n + 1}: {modes.frequencies_hz[n]:.1f} Hz\n{modes.types[n]}',
                     fontsize=9)
        ax.set_xlabel('x (in) from clamp', fontsize=8)
        ax.set_ylabel('y (in)', fontsize=8)
        ax.tick_params(labelsize=7)
    fig.colorbar(cf, ax=fig.axes, shrink=0.6, label='phi / max|phi|')
    fig.savefig(os.fspath(path), dpi=110)
    return os.fspath(path)


def add_arguments(parser):
    """Add the ``modes`` subcommand's options to an argparse parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument('--count', type=int, default=6, metavar='N',
                        help='number of modes (default: 6)')
    parser.add_argument('--json', action='store_true',
                        help='print the mode table as JSON on stdout')
    parser.add_argument('--out', metavar='DIR', default=None,
                        help='write modes.csv and modes.png into DIR')


def _print_table(rows, stream):
    stream.write(f'{"mode":>4}  {"f (Hz)":>9}  {"ABAQUS (Hz)":>11}  {"diff":>7}  type\n')
    for row in rows:
        k = row['mode'] - 1
        if k < len(THESIS_ABAQUS_FREQUENCIES_HZ):
            ref = THESIS_ABAQUS_FREQUENCIES_HZ[k]
            extra = f'{ref:>11.1f}  {100.0 * (row["frequency_hz"] / ref - 1.0):>+6.2f}%'
        else:
            extra = f'{"-":>11}  {"-":>7}'
        stream.write(f'{row["mode"]:>4}  {row["frequency_hz"]:>9.2f}  {extra}  {row["type"]}\n')


def run(args):
    """Execute the ``modes`` subcommand.

    Parameters
    ----------
    args : argparse.Namespace
        With ``count``, ``json`` and ``out`` as added by :func:`add_arguments`.

    Returns
    -------
    int
        Process exit status (0 on success, 2 on a bad argument).
    """
    count = getattr(args, 'count', 6)
    if count is None or count < 1:
        sys.stderr.write('modes: --count must be >= 1\n')
        return 2
    modes = solve_plate_modes(count=count)
    rows = _table_from(modes)
    out = getattr(args, 'out', None)
    if out:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, 'modes.csv'), 'w', newline='') as fh:
            writer = csv.DictWriter(fh, fieldnames=_FIELDS)
            writer.writeheader()
            writer.writerows(rows)
        plot_mode_shapes(modes, os.path.join(out, 'modes.png'))
    if getattr(args, 'json', False):
        json.dump(rows, sys.stdout, indent=2)
        sys.stdout.write('\n')
    else:
        _print_table(rows, sys.stdout)
        if out:
            sys.stdout.write(f'wrote {os.path.join(out, "modes.csv")} and '
                             f'{os.path.join(out, "modes.png")}\n')
    return 0
