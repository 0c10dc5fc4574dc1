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
"""``plate-saturation run``: start the graph from a config, record it, report.

Arrangements (DESIGN sec. 6):

* composed (default): the five nodes in this process on one EventsExecutor,
  the rclpy counterpart of an rclcpp component container;
* ``--processes``: one process per node, as ``ros2 run`` starts them.

Either way the bag recorder runs in a process of its own (as ``ros2 bag
record`` would), so recording uses the second core. The plant is launched
with ``autostart: false`` and started only once every endpoint of the loop --
recorder included -- is matched, so the first sample reaches everyone and
the run is deterministic.
"""

import copy
import datetime
import json
import math
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import time

import yaml

from .graph import graph_specs, published_topics

__all__ = ['find_config', 'merged_parameters', 'run_experiment', 'isolate_environment']


_DOMAIN_LOCK = None
FASTDDS_PROFILE = Path(__file__).resolve().parent / 'fastdds_profile.xml'


def _claim_domain() -> int:
    """A ROS domain in [1, 101] no other run on this machine holds (lock files)."""
    import fcntl
    import tempfile
    global _DOMAIN_LOCK
    lock_dir = Path(tempfile.gettempdir()) / 'plate_saturation_domains'
    lock_dir.mkdir(exist_ok=True)
    ids = list(range(1, 102))
    random.SystemRandom().shuffle(ids)
    for domain in ids:
        handle = open(lock_dir / f'{domain}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN_LOCK = handle            # held until this process exits
        return domain
    return random.SystemRandom().randint(1, 101)


def isolate_environment(env=None) -> dict:
    """Keep DDS on this machine and in a domain of its own (DESIGN sec. 7).

    Sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` unless already set, and
    unless ``ROS_DOMAIN_ID`` is set, a domain in [1, 101] that no other run on
    this machine holds (an flock'ed file per domain in the temp directory),
    so two runs started at once never meet. Export either variable yourself to
    join a real multi-machine rig or to tune a run from another terminal.

    It also points ``FASTDDS_DEFAULT_PROFILES_FILE`` at the package's
    participant profile (a 2 s discovery lease, so a killed node's readers
    are dropped in about 2 s instead of 20 s), unless one is set.
    """
    env = os.environ if env is None else env
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('FASTDDS_DEFAULT_PROFILES_FILE', str(FASTDDS_PROFILE))
    if 'ROS_DOMAIN_ID' not in env:
        env['ROS_DOMAIN_ID'] = str(_claim_domain())
    return env


def config_dirs():
    """Where experiment configs are looked up, in order."""
    dirs = [Path.cwd() / 'config']
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]:
        if prefix:
            dirs.append(Path(prefix) / 'share' / 'plate_saturation' / 'config')
    dirs.append(Path(__file__).resolve().parents[1] / 'config')
    return dirs


def find_config(experiment: str) -> Path:
    """``config/EXPERIMENT.yaml`` (or a path to a YAML file)."""
    p = Path(experiment)
    if p.suffix in ('.yaml', '.yml') and p.is_file():
        return p
    for d in config_dirs():
        candidate = d / f'{experiment}.yaml'
        if candidate.is_file():
            return candidate
    known = sorted({c.stem for d in config_dirs() if d.is_dir() for c in d.glob('*.yaml')})
    raise FileNotFoundError(f'no experiment {experiment!r}; known: {", ".join(known)}')


def parse_set(items):
    """``NODE.PARAM=VALUE`` strings -> {node: {param: value}} (YAML values)."""
    out = {}
    for item in items or ():
        try:
            key, value = item.split('=', 1)
            node, param = key.rsplit('.', 1)
        except ValueError:
            raise ValueError(f'--set expects NODE.PARAM=VALUE, got {item!r}')
        out.setdefault(node, {})[param] = yaml.safe_load(value)
    return out


def merged_parameters(config: Path, overrides: dict) -> dict:
    """The config's YAML with per-node overrides applied (ros__parameters form)."""
    data = yaml.safe_load(Path(config).read_text()) or {}
    data = copy.deepcopy(data)
    for node, params in overrides.items():
        key = node if node in data else next(
            (k for k in data if k.strip('/').split('/')[-1] == node), node)
        data.setdefault(key, {}).setdefault('ros__parameters', {}).update(params)
    return data


def _node_params(data: dict, key: str) -> dict:
    """Parameters of one node ('plant', 'mode1/saturation_controller') incl. /**."""
    merged = dict(data.get('/**', {}).get('ros__parameters', {}))
    for k, value in data.items():
        if k != '/**' and k.strip('/') == key.strip('/'):
            merged.update((value or {}).get('ros__parameters', {}))
    return merged


class _Recorder:
    """The recorder subprocess, driven over its --control JSON lines."""

    def __init__(self, bag, storage, sample_rate, sample_topics, env, tap=()):
        cmd = [sys.executable, '-m', 'plate_saturation.recording', '-o', str(bag),
               '-s', storage, '--control', '--sample-rate', str(sample_rate),
               '--sample-topics', *sample_topics, '--start-time', '0.0']
        if tap:
            cmd += ['--tap', *tap]
        self.tap_topics = list(tap)
        # unbuffered: select() on stdout must see every event line
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     env=env, start_new_session=True, bufsize=0)
        self.subscribed = set()
        self.closed = None

    def poll_events(self, timeout=0.0):
        import select
        while True:
            ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
            if not ready:
                return
            line = self.proc.stdout.readline()
            if not line:
                return
            event = json.loads(line)
            if event['event'] == 'subscribed':
                self.subscribed = set(event['topics'])
            elif event['event'] == 'closed':
                self.closed = event
                return
            timeout = 0.0

    def finish(self, expect, timeout=60.0, idle=None):
        """Ask for the expected counts, wait for the bag to close.

        ``idle(seconds)`` keeps the caller's executor turning meanwhile.
        """
        from .recording import write_frame
        try:
            write_frame(self.proc.stdin, b'J',
                        json.dumps({'expect': expect, 'timeout': timeout}).encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, ValueError):
            pass
        end = time.monotonic() + timeout + 10.0
        while self.closed is None and time.monotonic() < end and self.proc.poll() is None:
            self.poll_events(0.05 if idle else 0.2)
            if idle is not None:
                try:
                    idle(0.05)
                except Exception:      # a node process ended: keep waiting for the bag
                    idle = None
        self.poll_events(0.0)
        self.stop()
        return self.closed

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.closed is None and self.proc.stdout:
            for line in self.proc.stdout.read().splitlines():
                try:
                    event = json.loads(line)
                except ValueError:
                    continue
                if event.get('event') == 'closed':
                    self.closed = event


def _log(*args):
    print(*args, flush=True)


def run_experiment(experiment='mode1', out=None, duration=None, sets=(), processes=False,
                   storage='mcap', realtime=False, plot=True, log=_log,
                   intra_process=True, respawn=False) -> dict:
    """Run an experiment end to end; return the summary (also in out/summary.json).

    With ``processes`` and ``respawn``, a node process other than the plant
    that dies is started again (as ``respawn=True`` does in ROS 2 launch);
    the plant holds its input meanwhile, and ``summary['faults']`` says when
    each node died, came back and when the loop resumed.
    """
    isolate_environment()
    config = find_config(experiment)
    name = Path(config).stem
    overrides = parse_set(sets)
    plant_over = overrides.setdefault('plant', {})
    if duration is not None:
        plant_over['duration'] = float(duration)
    if realtime:
        plant_over['real_time_factor'] = 1.0
    plant_over['autostart'] = False
    data = merged_parameters(config, overrides)
    plant_params = _node_params(data, 'plant')
    specs = graph_specs(data)
    controllers = {spec.key: _node_params(data, spec.key) for spec in specs
                   if spec.exe == 'saturation_controller'}
    fs = float(plant_params.get('sample_rate', 2000.0))
    run_duration = float(plant_params.get('duration', 0.0))
    if run_duration <= 0.0:
        raise ValueError('run needs a finite plant duration (--duration S)')
    if out is None:
        stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
        out = Path('runs') / f'{name}-{stamp}'
    out = Path(out)
    if (out / 'bag').exists():
        raise FileExistsError(f'{out / "bag"} exists; choose another --out')
    out.mkdir(parents=True, exist_ok=True)
    params_file = out / 'params.yaml'
    params_file.write_text(yaml.safe_dump(data, sort_keys=False))
    env = dict(os.environ)
    log(f'experiment {name}: {config} -> {out} (ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, '
        f'{"processes" if processes else "composed"})')
    structure = str(plant_params.get('structure', 'plate'))
    sample_topics, event_topics = published_topics(specs, structure)
    expected_topics = set(sample_topics) | set(event_topics) | {'/clock', '/parameter_events'}
    tapped = () if processes or not intra_process else sorted(
        set(sample_topics) | set(event_topics))
    if processes:
        runner = _ProcessesRunner(params_file, env, log, specs, respawn=respawn,
                                  pid_file=out / 'processes.json')
    else:
        runner = _ComposedRunner(params_file, env, log, intra_process=intra_process,
                                 specs=specs)
    interrupted = False
    wall0 = time.monotonic()
    recorder = None
    # SIGINT/SIGTERM only raise a flag: the loop may be inside a node callback, where
    # an exception would be caught by the executor instead of ending the run
    stop = {'signal': None}

    def on_signal(signum, frame):
        stop['signal'] = signum
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        # nodes first, recorder second: every parameter event the bag holds is one
        # made while the graph was being recorded, so two runs give the same bag
        runner.start()
        runner.wait_nodes(time.monotonic() + 60.0)
        recorder = _Recorder(out / 'bag', storage, fs, sample_topics, env, tap=tapped)
        if tapped:
            runner.attach_tap(recorder)
        deadline = time.monotonic() + 60.0
        while not expected_topics <= recorder.subscribed:
            if stop['signal'] is not None:
                raise KeyboardInterrupt
            recorder.poll_events(0.1)
            if recorder.proc.poll() is not None:
                raise RuntimeError(f'the recorder exited with status {recorder.proc.returncode}')
            runner.spin(0.05)
            if time.monotonic() > deadline:
                raise RuntimeError('recorder did not see the graph within 60 s: missing '
                                   + ', '.join(sorted(expected_topics - recorder.subscribed)))
        runner.wait_matched(deadline)
        log(f'graph connected; recording {len(recorder.subscribed)} topics; running '
            f'{run_duration:g} s of simulated time at {fs:g} samples/s')
        wall_start = time.monotonic()
        runner.start_plant()
        last = time.monotonic()
        while not runner.done():
            if stop['signal'] is not None:
                raise KeyboardInterrupt
            runner.spin(0.2)
            recorder.poll_events(0.0)
            if time.monotonic() - last > 5.0:
                last = time.monotonic()
                t = runner.sim_time()
                if t is not None:
                    log(f'  t = {t:6.1f} s simulated, {t * fs / (last - wall_start):8.0f} '
                        'steps/s')
        wall_run = time.monotonic() - wall_start
    except KeyboardInterrupt:
        interrupted = True
        wall_run = time.monotonic() - wall0
        log('interrupted: closing the bag')
        if recorder is None:
            runner.stop()
            raise
    except BaseException:
        runner.stop()
        if recorder is not None:
            recorder.stop()
        raise
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    params = runner.parameters()
    published = runner.published()
    log(f'loop finished after {wall_run:.1f} s wall; closing the bag')
    faults = runner.faults()
    if not published and not interrupted:
        # separate processes: every loop topic carries one message per sample
        steps = int(round(run_duration * fs))
        published = {t: steps for t in sample_topics}
        if faults or runner.watch.outages or runner.watch.drops:
            # a node that died took its count with it: only the plant's are known
            published = {t: n for t, n in published.items() if t.startswith('/plant/')}
            runner.spin(1.0)
    expect = dict(published)
    # the publishers stay alive until the recorder has everything: a reliable writer
    # destroyed before its reader acknowledged drops what is still in flight
    runner.flush()
    try:
        # a stopped run closes fast; after faults the recorder may be far behind
        closed = recorder.finish(expect, timeout=10.0 if interrupted else 120.0,
                                 idle=runner.spin)
    finally:
        runner.stop()
    summary = summarize(out, name, data, params, closed, published, fs, run_duration,
                        wall_run, interrupted, controllers)
    summary.update(health(runner.watch, faults))
    summary['recorder_gaps'] = _recorded_gaps(out / 'bag')
    (out / 'summary.json').write_text(json.dumps(summary, indent=2, default=_json_default))
    if plot:
        _plot(out, name, summary, controllers)
    return summary


def measure_graph(experiment='mode1', duration=10.0, processes=False, intra_process=True,
                  sets=()) -> dict:
    """Lockstep steps per second of the graph alone (no recorder), for benchmarks."""
    import tempfile
    isolate_environment()
    overrides = parse_set(sets)
    overrides.setdefault('plant', {}).update(duration=float(duration), autostart=False,
                                             real_time_factor=0.0)
    data = merged_parameters(find_config(experiment), overrides)
    fs = float(_node_params(data, 'plant').get('sample_rate', 2000.0))
    with tempfile.TemporaryDirectory() as tmp:
        params_file = Path(tmp) / 'params.yaml'
        params_file.write_text(yaml.safe_dump(data, sort_keys=False))
        env = dict(os.environ)
        specs = graph_specs(data)
        runner = (_ProcessesRunner(params_file, env, lambda *a: None, specs) if processes
                  else _ComposedRunner(params_file, env, lambda *a: None,
                                       intra_process=intra_process, specs=specs))
        try:
            runner.start()
            deadline = time.monotonic() + 60.0
            runner.wait_nodes(deadline)
            runner.wait_matched(deadline, recorder=False)
            t0 = time.monotonic()
            runner.start_plant()
            while not runner.done():
                runner.spin(0.05)
            wall = time.monotonic() - t0
        finally:
            runner.stop()
    steps = int(round(duration * fs))
    return {'steps': steps, 'wall_s': wall, 'steps_per_s': steps / wall}


def _json_default(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return str(o)


def _node_params_from_file(path, key) -> dict:
    return _node_params(yaml.safe_load(Path(path).read_text()) or {}, key)


def _component_levels(plant) -> list:
    out = [(float(plant.get('excitation_amplitude', 0.0)),
            float(plant.get('excitation_frequency', 17.9)))]
    for a, f in zip(plant.get('tone_amplitudes', []) or [], plant.get('tone_frequencies', [])
                    or []):
        if float(a) > 0:
            out.append((float(a), float(f)))
    return out


def _components(plant) -> list:
    return [f for _, f in _component_levels(plant)]


def summarize(out, name, data, params, closed, published, fs, duration, wall_run,
              interrupted, controllers) -> dict:
    """Build summary.json from the bag (the bag is the record, not memory).

    Each controller is credited with the excitation component nearest twice
    its frequency (its internally resonant mode); its reduction is that
    component's strain amplitude just before switch-on against just before
    switch-off. With several controllers the per-namespace figures are
    ``reduction_db_<ns>``; excitation components no controller is tuned to
    report ``tone_change_db`` (level with control minus without, dB).
    """
    from .bagtools import bag_info, read_float64
    from .report import lockin_amplitude, steady_amplitudes
    bag = out / 'bag'
    info = bag_info(bag)
    topics = {t: v['count'] for t, v in info['topics'].items()}
    series = read_float64(bag, topics=[t for t in topics if t.endswith('sensor/strain')])
    plant = _node_params(data, 'plant')
    comps = _components(plant)
    strain = next((v for k, v in series.items() if k.endswith('sensor/strain')), None)
    steps = max((topics.get(t, 0) for t in topics if t.endswith('plant/gage_voltage')),
                default=0)
    sim_duration = steps / fs
    window = 2.0 if len(comps) == 1 else 4.0
    per = {}
    targeted = set()
    for key in sorted(controllers):
        c = controllers[key]
        f_target = min(comps, key=lambda f: abs(f - 2.0 * float(c.get('frequency', 8.95))))
        targeted.add(f_target)
        amps = {}
        if strain is not None:
            amps = steady_amplitudes(strain[0], strain[1], f_target,
                                     float(c.get('enable_at', -1.0)),
                                     float(c.get('disable_at', -1.0)), duration,
                                     window=window, others=comps)
        level = next((a for a, f in _component_levels(plant) if f == f_target), None)
        u, ctl = amps.get('uncontrolled_amplitude'), amps.get('controlled_amplitude')
        if level is not None and u and ctl and math.isfinite(u) and math.isfinite(ctl):
            # eq. 2.62: the forcing whose linear response equals the saturated level
            amps['critical_mg'] = level * ctl / u
        per[key] = dict(amps, frequency_hz=f_target)
    first = per[sorted(per)[0]] if per else {}
    # fewer recorded than published: lost data, the run is incomplete; more: messages
    # from outside the graph (a fault injector, a second publisher), reported apart
    count_mismatch = {t: {'published': n, 'recorded': topics.get(t, 0)}
                      for t, n in published.items() if topics.get(t, 0) < n}
    foreign = {t: topics[t] - n for t, n in published.items() if topics.get(t, 0) > n}
    summary = {
        'experiment': name,
        'complete': not interrupted and not count_mismatch,
        'interrupted': bool(interrupted),
        'duration_s': duration,
        'simulated_s': sim_duration,
        'sample_rate_hz': fs,
        'uncontrolled_amplitude': first.get('uncontrolled_amplitude'),
        'controlled_amplitude': first.get('controlled_amplitude'),
        'reduction_db': first.get('reduction_db'),
        'critical_mg': first.get('critical_mg'),
        'recovered_amplitude': first.get('recovered_amplitude'),
        'amplitude_unit': 'microstrain (lock-in at the excitation frequency)',
        'amplitude_windows_s': {'uncontrolled': first.get('uncontrolled_window_s'),
                                'controlled': first.get('controlled_window_s')},
    }
    if len(per) > 1:
        for key, amps in per.items():
            ns = key.split('/')[0] if '/' in key else key
            summary[f'reduction_db_{ns}'] = amps.get('reduction_db')
        summary['controllers'] = per
    others = [f for f in comps if f not in targeted]
    if others and strain is not None and per:
        on = min(float(c.get('enable_at', -1.0)) for c in controllers.values())
        offs = [float(c.get('disable_at', -1.0)) for c in controllers.values()]
        off = min([o for o in offs if o > on] + [duration])
        changes = {}
        for f in others:
            before = lockin_amplitude(strain[0], strain[1], f, on - window, on, comps)
            after = lockin_amplitude(strain[0], strain[1], f, off - window, off, comps)
            changes[f] = (20.0 * math.log10(after / before)
                          if before > 0 and after > 0 else math.nan)
        summary['tone_change_db'] = changes[others[0]] if len(others) == 1 else changes
    summary.update({
        'topics': topics,
        'published': published,
        'count_mismatch': count_mismatch,
        'foreign_messages': foreign,
        'wall_time_s': wall_run,
        'real_time_factor_achieved': (sim_duration / wall_run) if wall_run > 0 else None,
        'steps_per_second': (sim_duration * fs / wall_run) if wall_run > 0 else None,
        'parameters': params,
        'bag': str(bag),
        'storage': info['storage'],
        'ros_domain_id': int(os.environ.get('ROS_DOMAIN_ID', '0')),
    })
    # adaptive control (thesis ch. 6): steady state vs in and out of tune, detuning
    from .tracking import tracking_summary
    try:
        summary['tracking'] = tracking_summary(bag, data, controllers)
    except (ValueError, KeyError, IndexError) as exc:
        summary['tracking'] = {'error': str(exc)}
    tracked = summary['tracking'] or {}
    if 'suppression_db' in tracked and _node_params(data, 'plant').get(
            'excitation_sweep_frequency', 0.0):
        # a sweeping shaker: the lock-in above used the starting frequency at the end
        summary.update(controlled_amplitude=tracked['controlled_amplitude'],
                       reduction_db=tracked['suppression_db'])
    return summary


LOOP_INPUTS = {'sensor_filter': 'plant/gage_voltage', 'frequency_estimator': 'sensor/feedback',
               'saturation_controller': 'sensor/feedback',
               'actuator_driver': 'controller/command'}
"""The per-sample input of each non-plant node (the one that carries the loop)."""


def _recorded_gaps(bag) -> list:
    """The gaps the recorder noted in the bag's metadata (``plate_saturation.gaps``)."""
    from .bagwriter import GAPS_KEY
    try:
        import yaml
        meta = yaml.safe_load((Path(bag) / 'metadata.yaml').read_text())
        custom = meta['rosbag2_bagfile_information'].get('custom_data') or {}
        return json.loads(custom.get(GAPS_KEY, '[]'))
    except (OSError, KeyError, TypeError, ValueError):
        return []


def health(watch, faults=()) -> dict:
    """summary.json's account of what went wrong during a run.

    ``diverged``: each controller runaway (thesis Fig. 3.2h) the controllers
    logged, with its simulated time; ``outages``: each time the plant lost an
    actuator input and held it, with the simulated span and how many samples
    it ran on its own; ``faults``: node processes that died and were
    respawned (``--respawn``), with wall times relative to the death (respawn,
    parameter service answering, first input sample, loop resumed) and the
    delays from the node's return and from its first sample to the loop's;
    ``log``: WARN/ERROR counts per node and the messages (see
    :class:`~plate_saturation.monitoring.LogWatch`).
    """
    outages = [dict((k, v) for k, v in o.items() if not k.endswith('_wall'))
               for o in watch.outages]
    out_faults = []
    for fault in faults:
        died = fault['died_wall']
        item = {'node': fault['node'], 'exit_code': fault['exit_code'],
                'respawned_after_s': fault['respawned_wall'] - died}
        if fault.get('ready_wall') is not None:
            item['back_after_s'] = fault['ready_wall'] - died
        if fault.get('hung'):
            # killed by the launcher, no answer after its respawn: what follows
            # belongs to the next fault's process
            item['hung'] = True
            out_faults.append(item)
            continue
        # the restarted node's first sample on its loop input (its subscription matched)
        loop_input = LOOP_INPUTS.get(fault['node'].rsplit('/', 1)[-1], '')
        first = [w for n, topic, w in getattr(watch, 'first_samples', ())
                 if n == '/' + fault['node'].lstrip('/') and w > died
                 and topic.endswith(loop_input)]
        if first:
            item['first_sample_after_s'] = first[0] - died
        resumed = [o['resumed_wall'] for o in watch.outages
                   if o.get('resumed_wall', 0.0) > died]
        if resumed:
            item['loop_resumed_after_s'] = resumed[0] - died
            if fault.get('ready_wall') is not None:
                item['resume_delay_s'] = resumed[0] - fault['ready_wall']
            if first:
                item['resume_after_first_sample_s'] = resumed[0] - first[0]
        out_faults.append(item)
    for fault in faults:
        fault.pop('probe', None)
        fault.pop('proc', None)
    return {'diverged': list(watch.diverged), 'outages': outages, 'faults': out_faults,
            'log': watch.summary()}


def _plot(out, name, summary, controllers):
    from .bagtools import read_float64
    from .report import plot_run
    from .bagtools import bag_info
    wanted = [t for t in bag_info(out / 'bag')['topics']
              if t.endswith(('sensor/strain', 'controller/state', 'actuator/voltage',
                             'plant/tip_acceleration'))]
    series = read_float64(out / 'bag', topics=wanted)
    first = controllers[sorted(controllers)[0]] if controllers else {}
    marks = [m for m in (float(first.get('enable_at', -1)),
                         float(first.get('disable_at', -1))) if m >= 0]
    if len(marks) == 1:
        marks.append(float(summary.get('duration_s') or 0.0))
    r = summary.get('reduction_db')
    title = f'{name}: reduction {r:.1f} dB' if isinstance(r, float) and math.isfinite(r) \
        else name
    plot_run(series, out / f'{name}.png', title=title, marks=marks)


class _ComposedRunner:
    """The five nodes in this process on one EventsExecutor.

    With a ``tap_recorder`` the nodes share an intra-process bus and the
    loop topics are recorded through its tap (no DDS copy per sample);
    without, every hop and the recording go through DDS.
    """

    def __init__(self, params_file, env, log, intra_process=True, specs=None):
        self.params_file = params_file
        self.log = log
        self.specs = specs
        self.nodes = {}
        self.intra_process = intra_process
        self.bus = None
        self.tap = None

    def start(self):
        import rclpy
        from rclpy.experimental import EventsExecutor
        from .graph import create_nodes
        from .nodes.common import IntraProcessBus
        self.context = rclpy.Context()
        rclpy.init(context=self.context,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.bus = IntraProcessBus() if self.intra_process else None
        self.nodes = create_nodes(self.context, self.params_file,
                                  intra_process=self.bus is not None, bus=self.bus,
                                  specs=self.specs)
        self.executor = EventsExecutor(context=self.context)
        for node in self.nodes.values():
            self.executor.add_node(node)
        from .monitoring import LogWatch
        self.monitor = rclpy.create_node('run_monitor', context=self.context)
        self.watch = LogWatch(self.monitor)
        self.executor.add_node(self.monitor)
        self.plant = self.nodes['plant']
        from rclpy.task import Future
        self._never = Future()

    def spin(self, seconds):
        self.executor.spin_until_future_complete(self.plant.done_future, timeout_sec=seconds)

    def wait_nodes(self, deadline):
        pass

    def attach_tap(self, recorder):
        from .recording import SampleTap
        self.tap = SampleTap(recorder.proc.stdin, recorder.tap_topics)
        self.bus.taps.append(self.tap)

    def _publishers(self):
        from .nodes.common import SamplePublisher
        for node in self.nodes.values():
            for value in vars(node).values():
                if isinstance(value, SamplePublisher):
                    yield value

    def wait_matched(self, deadline, recorder=True):
        if self.bus is not None:
            return          # bus links exist from construction; the tap records
        # each loop publisher: its in-graph subscribers plus the recorder
        need = {}
        for pub in self._publishers():
            local = sum(1 for node in self.nodes.values()
                        for sub in node.subscriptions if sub.topic_name == pub.topic)
            need[pub.topic] = local + (1 if recorder else 0)
        while True:
            missing = [p.topic for p in self._publishers()
                       if p.pub.get_subscription_count() < need[p.topic]]
            if not missing:
                return
            if time.monotonic() > deadline:
                raise RuntimeError('loop not connected: ' + ', '.join(missing))
            self.spin(0.05)

    def start_plant(self):
        self.plant.start()

    def done(self):
        return self.plant.done

    def sim_time(self):
        return self.plant.plant.t

    def published(self):
        return {p.topic: p.count for p in self._publishers()}

    def faults(self):
        return []

    def parameters(self):
        out = {}
        for node in self.nodes.values():
            names = sorted(node._parameters)
            out[node.get_fully_qualified_name()] = {
                n: node.get_parameter(n).value for n in names}
        return out

    def flush(self):
        if self.tap is not None:
            try:
                self.tap.flush()
            except (BrokenPipeError, ValueError):
                pass

    def stop(self):
        import rclpy
        self.flush()
        for node in list(self.nodes.values()) + [self.monitor]:
            self.executor.remove_node(node)
            node.destroy_node()
        self.nodes = {}
        rclpy.try_shutdown(context=self.context)


class _ProcessesRunner:
    """One process per node (``plate-saturation node EXE``), watched from here."""

    MAX_RESPAWNS = 10
    READY_TIMEOUT = 30.0
    """Wall seconds a respawned node has to answer on its parameter service.

    A node restarted after kill -9 has, rarely, hung before it ever answered
    (seen once in about a dozen kill runs here, plausibly in Fast DDS's
    shared-memory transport). Its reader still took samples into its history
    until that was full, and then the reliable writer feeding it refused to
    publish: the loop stopped 50 s of samples later. Such a node is killed and
    respawned again, as a watchdog would (it counts as another fault)."""

    def __init__(self, params_file, env, log, specs, respawn=False, pid_file=None):
        self.params_file = params_file
        self.env = env
        self.log = log
        self.specs = specs
        self.respawn = respawn
        self.pid_file = pid_file
        self.procs = {}
        self.cmds = {}
        self._published = {}
        self._faults = []

    def _spawn(self, key):
        self.procs[key] = subprocess.Popen(self.cmds[key], env=self.env,
                                           start_new_session=True)
        if self.pid_file is not None:
            self.pid_file.write_text(json.dumps(
                {k: p.pid for k, p in self.procs.items()}, indent=2))

    def start(self):
        import rclpy
        from rclpy.experimental import EventsExecutor
        for spec in self.specs:
            cmd = [sys.executable, '-m', 'plate_saturation.cli', 'node', spec.exe,
                   '--ros-args', '--params-file', str(self.params_file)]
            if spec.namespace != '/':
                cmd += ['-r', f'__ns:={spec.namespace}']
            for remap in spec.remaps:
                cmd += ['-r', remap]
            self.cmds[spec.key] = cmd
            self._spawn(spec.key)
        self.context = rclpy.Context()
        rclpy.init(context=self.context,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.monitor = rclpy.create_node('run_monitor', context=self.context)
        from .monitoring import LogWatch
        self.watch = LogWatch(self.monitor)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.monitor)
        from rclpy.task import Future
        self._never = Future()
        self._sim = None
        from rosgraph_msgs.msg import Clock
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.monitor.create_subscription(
            Clock, '/clock', self._on_clock,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))

    def wait_nodes(self, deadline):
        want = {'/' + spec.key for spec in self.specs}
        while True:
            names = {ns.rstrip('/') + '/' + n
                     for n, ns in self.monitor.get_node_names_and_namespaces()}
            if want <= names:
                return
            if time.monotonic() > deadline:
                raise RuntimeError('nodes did not start: ' + ', '.join(sorted(want - names)))
            self.spin(0.1)

    def attach_tap(self, recorder):
        raise RuntimeError('separate processes are recorded over DDS')

    def _on_clock(self, msg):
        self._sim = msg.clock.sec + msg.clock.nanosec * 1e-9

    def spin(self, seconds):
        self.executor.spin_until_future_complete(self._never, timeout_sec=seconds)
        for key, proc in list(self.procs.items()):
            code = proc.poll()
            if code in (None, 0) or key == 'plant':
                continue
            restarts = sum(1 for f in self._faults if f['node'] == key)
            if not self.respawn or restarts >= self.MAX_RESPAWNS or self.done():
                raise RuntimeError(f'node {key} exited with status {code}')
            died = time.monotonic()
            self._spawn(key)
            self.log(f'node {key} (pid {proc.pid}) exited with status {code}: respawned as '
                     f'pid {self.procs[key].pid}')
            self._faults.append({'node': key, 'exit_code': code, 'died_wall': died,
                                 'respawned_wall': time.monotonic(), 'ready_wall': None,
                                 'probe': None, 'proc': self.procs[key]})
        now = time.monotonic()
        for fault in self._faults:
            if fault['ready_wall'] is not None or fault.get('hung'):
                continue
            proc = fault['proc']
            if proc.poll() is not None:
                continue                 # it died again: a later fault follows it
            self._probe(fault)
            if fault['ready_wall'] is None and now - fault['respawned_wall'] > self.READY_TIMEOUT:
                fault['hung'] = True
                self.log(f'node {fault["node"]} (pid {proc.pid}) did not answer within '
                         f'{self.READY_TIMEOUT:g} s of its respawn: killed, to be respawned')
                proc.kill()

    def _probe(self, fault):
        """A respawned node is back once its parameter service answers (the dead
        one's endpoints linger in discovery for a while and answer nothing)."""
        from rcl_interfaces.srv import ListParameters
        probe = fault['probe']
        now = time.monotonic()
        if probe is not None and probe[1].done():
            fault['ready_wall'] = now
            self.monitor.destroy_client(probe[0])
            return
        if probe is None or now - probe[2] > 0.5:
            client = probe[0] if probe else self.monitor.create_client(
                ListParameters, f'/{fault["node"]}/list_parameters')
            fault['probe'] = (client, client.call_async(ListParameters.Request(depth=1)), now)

    def faults(self):
        return list(self._faults)

    def wait_matched(self, deadline, recorder=True):
        # every loop topic: its publisher, each of its graph subscribers and, when
        # recording, the recorder; the plant's own inputs count as graph subscribers
        from .graph import consumers
        topics, _ = published_topics(self.specs)
        need = consumers(self.specs)
        plant = _node_params_from_file(self.params_file, 'plant')
        for t in plant.get('actuator_inputs', ['actuator/voltage']):
            full = t if t.startswith('/') else '/' + t
            need[full] = need.get(full, 0) + 1
        while True:
            missing = [t for t in topics if self.monitor.count_publishers(t) < 1
                       or self.monitor.count_subscribers(t)
                       < need.get(t, 0) + (1 if recorder else 0)]
            if not missing:
                break
            if time.monotonic() > deadline:
                raise RuntimeError('loop not connected: ' + ', '.join(missing))
            self.spin(0.05)
        self.spin(0.5)

    def start_plant(self):
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient
        client = AsyncParameterClient(self.monitor, '/plant')
        if not client.wait_for_services(timeout_sec=10.0):
            raise RuntimeError('plant parameter services not available')
        future = client.set_parameters([Parameter('autostart', Parameter.Type.BOOL, True)])
        self.executor.spin_until_future_complete(future, timeout_sec=10.0)
        result = future.result()
        if not result or not result.results[0].successful:
            raise RuntimeError('could not start the plant')

    def done(self):
        return self.procs['plant'].poll() is not None

    def sim_time(self):
        return self._sim

    def published(self):
        return self._published

    def parameters(self):
        from rclpy.parameter_client import AsyncParameterClient
        out = {}
        for node in ['/' + spec.key for spec in self.specs if spec.exe != 'plant']:
            client = AsyncParameterClient(self.monitor, node)
            if not client.wait_for_services(timeout_sec=2.0):
                continue
            fut = client.list_parameters()
            self.executor.spin_until_future_complete(fut, timeout_sec=5.0)
            if not fut.done():
                continue
            names = list(fut.result().result.names)
            fut = client.get_parameters(names)
            self.executor.spin_until_future_complete(fut, timeout_sec=5.0)
            if not fut.done():
                continue
            from rclpy.parameter import parameter_value_to_python
            out[node] = {n: parameter_value_to_python(v)
                         for n, v in zip(names, fut.result().values)}
        return out

    def flush(self):
        pass

    def stop(self):
        import rclpy
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in self.procs.values():
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        self.monitor.destroy_node()
        rclpy.try_shutdown(context=self.context)
