#!/usr/bin/env python3
# Copyright 2026 The plate_saturation authors
# Licensed under the Apache License, Version 2.0.
"""Wall time of a 41-point frequency response with the offline engine (issue deliverable 2).

41 closed loops (mode-1 plate, 11.95 mg, 10-40 Hz, alpha 0.05, gamma 1,
xi 0.05, controller at 8.95 Hz, SensorSettings() defaults: 2 kHz) stepped
together for 120 s each (240,000 samples) with
:class:`plate_saturation.core.offline.OfflineLoop`, then the steady strain
amplitude fitted over the last 100 periods. Prints the wall time and its
ratio to the 60 s target.

    python benchmarks/bench_offline.py [--points 41] [--seconds 120] [--json]
"""

import argparse
import json
from pathlib import Path
import sys
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from plate_saturation.core.chain import Schedule  # noqa: E402
from plate_saturation.core.modal import ExcitationSettings  # noqa: E402
from plate_saturation.core.offline import Case, run_cases  # noqa: E402
from plate_saturation.core.plate_modes import solve_plate_modes  # noqa: E402
from plate_saturation.core.structures import THESIS_MODE1_PATCH, plate_modal_model  # noqa: E402

TARGET_S = 60.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--points', type=int, default=41)
    parser.add_argument('--seconds', type=float, default=120.0)
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    model = plate_modal_model(solve_plate_modes(count=6), [17.9], [0.005], [THESIS_MODE1_PATCH])
    sched = Schedule(enable_at=0.0, disable_at=-1.0, initial_displacement=0.1)
    freqs = np.linspace(10.0, 40.0, args.points)
    cases = [Case(model, excitation=ExcitationSettings(11.95, float(f)), schedule=sched)
             for f in freqs]
    t1 = time.perf_counter()
    res = run_cases(cases, args.seconds, measure_periods=100)
    t2 = time.perf_counter()
    steps = int(round(args.seconds * 2000.0))
    wall = t2 - t0
    out = {'points': args.points, 'seconds_per_point': args.seconds, 'sample_rate_hz': 2000.0,
           'steps_per_point': steps, 'setup_s': t1 - t0, 'run_s': t2 - t1, 'wall_s': wall,
           'target_s': TARGET_S, 'ratio_to_target': wall / TARGET_S,
           'us_per_step': 1e6 * (t2 - t1) / steps,
           'case_steps_per_s': args.points * steps / (t2 - t1),
           'closed_loop_microstrain_at_17_9hz': float(
               res['strain'][int(np.argmin(np.abs(freqs - 17.9)))])}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"{args.points} points x {steps} steps: wall {wall:.1f} s "
              f"(setup {t1 - t0:.2f} s, {out['us_per_step']:.1f} us/step, "
              f"{out['case_steps_per_s']:.3g} case-steps/s)")
        print(f"ratio to the {TARGET_S:.0f} s target: {wall / TARGET_S:.2f} "
              f"({'met' if wall <= TARGET_S else 'NOT met'})")
    return 0 if wall <= TARGET_S else 1


if __name__ == '__main__':
    sys.exit(main())
