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
"""The recorder process: ``plate-saturation bag record`` and ``run``'s recorder.

``python -m plate_saturation.bag.record -o BAG [--control] ...`` runs one
:class:`~plate_saturation.bag.recorder.BagRecorder` in a process of its own
(as ``ros2 bag record`` would), so recording uses a core of its own.
"""

import argparse
import json
import os
import queue
import signal
import sys
import threading
import time

import rclpy

from .batch import write_tapped
from .recorder import BagRecorder
from .sources import SourceMerger
from .tap import decode_samples, read_frames, sample_count, TAP_BACKLOG_FRAMES

__all__ = ['main', 'WRITE_FAILED', 'close_state', 'write_recorder_summary']


def main(argv=None) -> int:
    """``plate-saturation bag record``: record until SIGINT/SIGTERM.

    With ``--control`` (used by ``plate-saturation run``) it also prints one
    JSON line per event on stdout (``subscribed`` topics, ``silent``,
    ``late`` and ``gap`` per-sample topics, ``closed`` with the counts and
    the gaps) and reads binary frames on stdin (:func:`~plate_saturation.bag.tap.write_frame`):
    ``S`` frames carry the samples of the topics named by ``--tap`` (the
    in-process tap of a composed graph,
    :class:`~plate_saturation.bag.tap.SampleTap`), and JSON ``{"expect": {topic: count},
    "timeout": s}`` makes it finish once it has that many messages per topic
    (or after the timeout) and close the bag. End of input stops it too.
    """
    parser = argparse.ArgumentParser(prog='plate-saturation bag record')
    parser.add_argument('topics', nargs='*', help='topics to record (default: all)')
    parser.add_argument('-o', '--output', required=True, help='bag directory to create')
    parser.add_argument('-s', '--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--sample-rate', type=float, default=None,
                        help='loop sample rate, Hz, for sample-clock timestamps')
    parser.add_argument('--sample-topics', nargs='*', default=[],
                        help='per-sample topics (stamped by sample index); TOPIC:D for one '
                        'published every D-th sample')
    parser.add_argument('--control', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--tap', nargs='*', default=[], help=argparse.SUPPRESS)
    parser.add_argument('--start-time', type=float, default=None,
                        help='simulated time of the first sample of each per-sample topic')
    parser.add_argument('--flush-interval', type=float, default=1.0,
                        help='wall seconds between checkpoints: the bag on disk is complete '
                        'and readable up to the last one, even after SIGKILL (0: at close '
                        'only)')
    parser.add_argument('--sources', default=None, metavar='DIR',
                        help='merge the source files the nodes write into DIR (their '
                        'record_dir: recording at the source) into the bag')
    parser.add_argument('--source-topics', nargs='*', default=[], metavar='TOPIC',
                        help='the topics the sources carry (not recorded over DDS)')
    parser.add_argument('--gap-timeout', type=float, default=0.5,
                        help='wall seconds of silence on a per-sample topic, while simulated '
                        'time runs on, that count as a gap (0: no gap detection)')
    parser.add_argument('--own-pids', nargs='*', type=int, default=[],
                        help='the processes of the run: messages of any other process\'s '
                        'writers are counted as foreign and not recorded (default: record all)')
    args, ros_args = parser.parse_known_args(argv)

    stop = {'flag': False, 'signal': None}

    def on_signal(signum, frame):
        stop['flag'] = True
        stop['signal'] = signum
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    pipe = {'open': args.control}

    def emit(**event):
        # the launcher reads these; once it is gone (killed) nothing is sent any more
        if pipe['open']:
            try:
                sys.stdout.write(json.dumps(event) + '\n')
                sys.stdout.flush()
            except (BrokenPipeError, OSError, ValueError):
                pipe['open'] = False

    # bounded: a recorder slower than the composed graph pushes back through the pipe
    # (the graph waits) instead of holding a backlog in memory (benchmarks/soak.py)
    frames = queue.Queue(maxsize=TAP_BACKLOG_FRAMES)
    if args.control:
        threading.Thread(target=read_frames, args=(sys.stdin.buffer, frames),
                         daemon=True).start()
    context = rclpy.Context()
    rclpy.init(args=['plate-saturation'] + ros_args, context=context,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    recorder = None
    merger = None
    tap_topics = list(args.tap)
    try:
        recorder = BagRecorder(args.output, topics=args.topics or None, storage=args.storage,
                               sample_rate=args.sample_rate,
                               sample_topics=args.sample_topics, context=context,
                               exclude=('/rosout', *tap_topics, *args.source_topics),
                               start_time=args.start_time,
                               flush_interval=args.flush_interval,
                               gap_timeout=args.gap_timeout,
                               on_event=lambda e: emit(**e),
                               own_pids=args.own_pids + [os.getpid()] if args.own_pids
                               else ())
        for name in tap_topics:
            recorder.add_tapped(name)
        merger = None
        if args.sources:
            merger = SourceMerger(recorder, args.sources, args.source_topics,
                                  args.sample_rate or 2000.0, args.start_time or 0.0)
        # driven by a run: the launcher says when the loop is in lockstep again
        recorder.await_lockstep = bool(args.control and args.own_pids)
        aborted = False
        expect = None
        deadline = None
        announced = set()
        next_tick = 0.0
        while not stop['flag']:
            # the recorder's own loop: DDS messages taken with their MessageInfo
            # (BagRecorder.take), the tap's frames, the 0.1 s tick
            busy = recorder.take() > 0
            now = time.monotonic()
            if now >= next_tick:
                recorder._tick()
                if merger is not None:
                    merger.poll()          # the nodes' source files (recording at source)
                next_tick = now + 0.1
            while not stop['flag'] and not recorder.writer.failed:   # a signal ends it now
                try:
                    frame = frames.get_nowait() if busy else frames.get(timeout=0.002)
                except queue.Empty:
                    break
                busy = True
                if frame is None:
                    # end of input before any request to finish: the run that drives
                    # this recorder went away (killed): the bag is closed as aborted
                    aborted = expect is None
                    stop['flag'] = True
                    break
                kind, payload = frame
                if kind == b'S':
                    ids, vals = decode_samples(payload)
                    # a whole frame at once, as write_value would one by one (bag/batch.py)
                    write_tapped(recorder, tap_topics, ids, vals)
                    # a steady stream of frames: let DDS messages in now and then, and
                    # checkpoint from here too
                    recorder.writer.maybe_checkpoint()
                    if time.monotonic() - now > 0.05:
                        recorder.take()
                        now = time.monotonic()
                    continue
                request = json.loads(payload)
                if 'own' in request:
                    recorder.own.add(request['own'])
                if 'lockstep' in request:
                    recorder.lockstep_from(request['lockstep'])
                if 'resume' in request:
                    recorder.resume(request['resume']['sample'], request['resume']['wall_ns'])
                if 'expect' in request:
                    expect = request['expect']
                    deadline = time.monotonic() + float(request.get('timeout', 30.0))
            if recorder.writer.failed:
                break
            subscribed = set(recorder.subscribed) | (set(merger.topics) if merger else set())
            if subscribed != announced:
                announced = subscribed
                emit(event='subscribed', topics=sorted(subscribed))
            if expect is not None:
                if all(recorder.counts.get(t, 0) >= c for t, c in expect.items()):
                    end = time.monotonic() + 0.3
                    while time.monotonic() < end:
                        if not recorder.take():
                            time.sleep(0.01)
                    break
                if time.monotonic() > deadline:
                    emit(event='timeout', counts=recorder.counts)
                    break
    finally:
        code = 0
        if recorder is not None:
            if merger is not None and not recorder.writer.failed:
                merger.close()             # what the nodes wrote last
            if args.control and expect is None and stop['signal'] == signal.SIGINT:
                # the launcher closes the bag now (a stop during its close-down): its
                # request to finish may still be queued behind samples never written
                expect, _ = _queued_expect(frames)
            if args.control and expect is None and stop['signal'] is not None:
                aborted = True           # SIGTERM: the launcher died (or failed)
            state, reason = close_state(aborted, expect, recorder.counts, stop['signal'])
            recorder.close(state=state, reason=reason)
            writer = recorder.writer
            closed = dict(counts=recorder.counts, path=str(recorder.path), gaps=recorder.gaps,
                          foreign=recorder.foreign, end_times=recorder.end_times(),
                          replayed=recorder.replay_notes(),
                          state=writer.failed or state, reason=reason)
            if args.control and state == 'aborted':
                # the launcher is gone: no one else writes the run's summary
                write_recorder_summary(recorder, closed)
            if writer.failed:
                # what the bag holds: the last good checkpoint, not what was received
                closed.update(failed=writer.failed, error=writer.error,
                              received=dict(recorder.counts), counts=writer.file_counts())
                print(f'error: {writer.error}', file=sys.stderr, flush=True)
                code = WRITE_FAILED
            emit(event='closed', **closed)
            recorder.destroy_node()
        rclpy.try_shutdown(context=context)
    return code


def _queued_expect(frames):
    """(the expected counts of a finish request still queued or None, samples queued
    before it that were not written)."""
    samples = 0
    while True:
        try:
            # the reader thread refills the queue from the pipe as it empties
            frame = frames.get(timeout=0.2)
        except queue.Empty:
            return None, samples
        if frame is None:
            return None, samples
        kind, payload = frame
        if kind == b'S':
            samples += sample_count(payload)
            continue
        request = json.loads(payload)
        if 'expect' in request:
            return request['expect'], samples


def close_state(aborted, expect, counts, signum):
    """(state, reason) of a closing bag: ``aborted`` (the run driving the recorder went
    away before it asked to finish), ``truncated`` (closed before it held what the run
    said it sent: a stop during the close-down, or the wait timed out) or ``complete``."""
    if aborted:
        how = (f'{signal.Signals(signum).name} before the run asked it to finish (its '
               'launcher died or failed)' if signum else 'its control pipe closed before '
               'the run asked it to finish (its launcher died or failed)')
        return 'aborted', f'the run recording it went away: {how}'
    short = {t: n - counts.get(t, 0) for t, n in (expect or {}).items()
             if counts.get(t, 0) < n}
    if not short:
        return 'complete', None
    t = sorted(short)[0]
    why = (f'stopped by {signal.Signals(signum).name} during the close-down' if signum
           else 'the wait for the rest timed out')
    return 'truncated', (f'closed before it held every message the run sent ({why}): '
                         f'{sum(short.values())} missing on {len(short)} topic(s), e.g. {t}: '
                         f'{counts.get(t, 0)} of {expect[t]}')


def write_recorder_summary(recorder, closed) -> None:
    """summary.json beside the bag, written by the recorder when its launcher is gone:
    what it knows (counts, end times, gaps, the reason); an existing one is kept."""
    path = recorder.path.parent / 'summary.json'
    clock = closed['end_times'].get('/clock')
    loop = [v for t, v in closed['end_times'].items() if t != '/clock'
            and t in recorder.sample_topics]
    summary = {'complete': False, 'written_by': 'recorder', 'bag_state': closed['state'],
               'incomplete_reason': closed['reason'], 'topics': dict(closed['counts']),
               'end_times_s': closed['end_times'], 'clock_end_s': clock,
               'loop_end_s': max(loop) if loop else None,
               'foreign_messages': dict(closed['foreign']), 'recorder_gaps': closed['gaps'],
               'bag': str(recorder.path)}
    try:
        with open(path, 'x') as f:
            json.dump(summary, f, indent=2)
    except OSError:
        pass


WRITE_FAILED = 3
"""Exit status of a recorder that stopped because its bag could not be written
(``disk_full``, or another write error); the bag holds the last checkpoint."""


if __name__ == '__main__':
    _code = main()
    sys.stdout.flush()
    # the stdin reader thread may still block in read(): leave without joining it
    os._exit(_code)
