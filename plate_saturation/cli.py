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
"""The ``plate-saturation`` command: run, node, bag and the numerical chapters.

For machines without the ``ros2`` tools (the PyPI wheels ship rclpy but no
ros2cli, rosbag2 or launch). Everything here speaks the standard ROS 2
protocols, so the real tools interoperate with what it starts.
"""

import argparse
import json
import math
import sys

__all__ = ['main']


def _cmd_inject(args) -> int:
    from .faults import inject_main
    return inject_main(args.rest)


def _cmd_run(args) -> int:
    from .launcher import run_experiment
    summary = run_experiment(args.experiment, out=args.out, duration=args.duration,
                             sets=args.set, processes=args.processes, storage=args.storage,
                             realtime=args.realtime, plot=not args.no_plot,
                             respawn=args.respawn)
    r = summary.get('reduction_db')
    print(json.dumps({k: summary[k] for k in (
        'experiment', 'complete', 'uncontrolled_amplitude', 'controlled_amplitude',
        'reduction_db', 'wall_time_s', 'real_time_factor_achieved', 'steps_per_second')},
        indent=2, default=str))
    from pathlib import Path
    out = Path(summary['bag']).parent
    if isinstance(r, float) and math.isfinite(r):
        print(f'reduction: {r:.1f} dB ({summary["uncontrolled_amplitude"]:.2f} -> '
              f'{summary["controlled_amplitude"]:.3f} microstrain)')
    print(f'bag:     {summary["bag"]}')
    print(f'summary: {out / "summary.json"}')
    for png in sorted(out.glob('*.png')):
        print(f'plot:    {png}')
    return 0 if summary.get('complete') else 1


def _cmd_node(args) -> int:
    from .graph import node_class
    from .nodes.common import spin_node
    cls = node_class(args.exe)
    return spin_node(cls, [sys.argv[0]] + args.ros_args)


def _cmd_bag(args) -> int:
    from . import bagtools
    if args.bag_cmd == 'record':
        from .recording import record_main
        return record_main(args.rest)
    if args.bag_cmd == 'play':
        from .playback import play_main
        return play_main(args.rest)
    if args.bag_cmd == 'info':
        info = bagtools.bag_info(args.path, parameters=True)
        if args.json:
            print(json.dumps(info, indent=2))
            return 0
        print(f'bag:      {info["path"]} ({info["storage"]}, format v{info["version"]})')
        if info['truncated']:
            print('state:    TRUNCATED (truncated: true)')
            for reason in info['truncation']:
                print(f'  - {reason}')
            if info.get('error'):
                print(f'  - rosbags cannot open it ({info["error"]}); below is what the '
                      'storage file holds (bag reindex rebuilds it)')
        else:
            print('state:    complete (truncated: false)')
        print(f'duration: {info["duration_s"]:.3f} s from {info["start_s"]:.3f} s')
        print(f'messages: {info["message_count"]}')
        width = max(len(t) for t in info['topics']) if info['topics'] else 10
        for topic, t in sorted(info['topics'].items()):
            qos = t.get('qos', {})
            print(f'  {topic:<{width}}  {t["count"]:>9}  {t["type"]}  '
                  f'{qos.get("reliability", "")} {qos.get("history", "")}'
                  f'({qos.get("depth", "")})')
        file_counts = info.get('file_counts')
        if file_counts:
            print('in the storage file:')
            for topic, n in sorted(file_counts.items()):
                print(f'  {topic:<{width}}  {n:>9}')
        gaps = info.get('gaps', [])
        print(f'gaps: {len(gaps)}')
        for g in gaps:
            end = 'end of recording' if g.get('end_s') is None else f'{g["end_s"]:.4f} s'
            missing = g.get('missing_samples')
            missing = '' if missing is None else f', {missing} samples missing'
            print(f'  {g["topic"]}: t = {g["start_s"]:.4f} s .. {end}{missing} '
                  f'({g.get("cause", "")}, silent {g.get("silent_wall_s", "?")} s wall)')
        start = info.get('parameters_at_start')
        if start:
            print('parameters at start (params.yaml):')
            for node, entry in start.items():
                values = (entry or {}).get('ros__parameters', {})
                text = ', '.join(f'{k}={v}' for k, v in values.items())
                print(f'  {node}: {text}')
        changes = info.get('parameter_changes', [])
        print(f'parameter changes: {len(changes)}')
        for e in changes:
            text = ', '.join(f'{k}={v}' for k, v in e['values'].items())
            print(f'  t = {e["t"]:9.4f} s  {e["node"]}: {text}')
        return 0
    if args.bag_cmd == 'reindex':
        result = bagtools.reindex(args.path, backup=not args.no_backup)
        if args.json:
            print(json.dumps(result, indent=2))
            return 0
        print(f'reindexed {result["path"]}')
        for reason in result['before']:
            print(f'  was: {reason}')
        for topic, n in sorted(result['topics'].items()):
            print(f'  {topic}  {n}')
        return 0
    if args.bag_cmd == 'export':
        for path in bagtools.export_csv(args.path, args.csv):
            print(path)
        return 0
    if args.bag_cmd == 'plot':
        from .report import plot_run
        marks = []
        for e in bagtools.read_parameter_events(args.path):
            if 'enabled' in e['values'] and e['node'].endswith('saturation_controller'):
                marks.append(e['t'])
        plot_run(bagtools.read_float64(args.path), args.out, title=str(args.path),
                 marks=marks[:2])
        print(args.out)
        return 0
    return 2


def _cmd_param(args) -> int:
    from . import paramcli
    return paramcli.run(args)


def _cmd_analyze(args) -> int:
    from . import analysis
    return analysis.run(args)


def _cmd_placement(args) -> int:
    from . import placement_report
    return placement_report.run(args)


def _cmd_modes(args) -> int:
    from . import modes_report
    return modes_report.run(args)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``plate-saturation``."""
    parser = argparse.ArgumentParser(
        prog='plate-saturation',
        description='Nonlinear saturation control of plate vibrations on ROS 2.')
    sub = parser.add_subparsers(dest='command', required=True)

    p = sub.add_parser('run', help='run an experiment (config/EXPERIMENT.yaml), record, '
                       'report')
    p.add_argument('experiment', nargs='?', default='mode1')
    p.add_argument('--duration', type=float, help='simulated seconds (plant.duration)')
    p.add_argument('--out', help='output directory (default runs/EXPERIMENT-TIME)')
    p.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                   help='override a parameter (YAML value: 1.0 is a double, 1 an integer)')
    p.add_argument('--processes', action='store_true', help='one process per node')
    p.add_argument('--respawn', action='store_true',
                   help='with --processes: start a node that dies again (the plant holds '
                   'its input meanwhile); summary.json lists the faults')
    p.add_argument('--realtime', action='store_true', help='pace at wall-clock time')
    p.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--no-plot', action='store_true')
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser('node', help='run one node, as ros2 run plate_saturation EXE')
    p.add_argument('exe')
    p.add_argument('ros_args', nargs=argparse.REMAINDER)
    p.set_defaults(func=_cmd_node)

    p = sub.add_parser('inject', help='publish bad samples (NaN, inf, 1e6) into a running '
                       'graph, for fault tests', add_help=False)
    p.add_argument('rest', nargs=argparse.REMAINDER)
    p.set_defaults(func=_cmd_inject)

    p = sub.add_parser('bag', help='record, inspect, export and plot rosbag2 bags')
    bag = p.add_subparsers(dest='bag_cmd', required=True)
    b = bag.add_parser('record', help='record topics (plate-saturation bag record -h)',
                       add_help=False)
    b.add_argument('rest', nargs=argparse.REMAINDER)
    b = bag.add_parser('play', help='republish a bag with /clock (bag play -h)',
                       add_help=False)
    b.add_argument('rest', nargs=argparse.REMAINDER)
    b = bag.add_parser('info', help='topics, types, counts, duration, complete or '
                       'truncated, recording gaps')
    b.add_argument('path')
    b.add_argument('--json', action='store_true')
    b = bag.add_parser('reindex', help='rebuild a bag its recorder did not close '
                       '(killed): storage file and metadata.yaml')
    b.add_argument('path')
    b.add_argument('--no-backup', action='store_true',
                   help='do not keep the old files as *.orig')
    b.add_argument('--json', action='store_true')
    b = bag.add_parser('export', help='one CSV per Float64 topic')
    b.add_argument('path')
    b.add_argument('--csv', required=True, help='output directory')
    b = bag.add_parser('plot', help='thesis-style time histories')
    b.add_argument('path')
    b.add_argument('--out', required=True, help='PNG file')
    p.set_defaults(func=_cmd_bag)

    p = sub.add_parser('param', help='list/get/set/dump/load parameters of running nodes')
    from . import paramcli
    paramcli.add_arguments(p)
    p.set_defaults(func=_cmd_param)

    p = sub.add_parser('modes', help='plate natural frequencies and mode shapes (sec. 3.1)')
    from . import modes_report
    modes_report.add_arguments(p)
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser('analyze', help='frequency-response, force-response, gain-study '
                       '(sec. 2.2, 3.2, 5.3)')
    from . import analysis
    analysis.add_arguments(p)
    p.set_defaults(func=_cmd_analyze)

    p = sub.add_parser('placement', help='actuator placement: gain maps, controllability, '
                       'optimiser (ch. 4)')
    from . import placement_report
    placement_report.add_arguments(p)
    p.set_defaults(func=_cmd_placement)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``plate-saturation`` console script."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ['node']:
        # pass everything after the executable through untouched (--ros-args ...)
        from .graph import node_class
        from .nodes.common import spin_node
        if len(argv) < 2:
            print('usage: plate-saturation node EXE [--ros-args ...]', file=sys.stderr)
            return 2
        try:
            cls = node_class(argv[1])
        except ValueError as exc:
            print(f'error: {exc}', file=sys.stderr)
            return 2
        return spin_node(cls, [f'plate-saturation-{argv[1]}'] + argv[2:])
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (FileNotFoundError, FileExistsError, ValueError, RuntimeError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    raise SystemExit(main())
