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
"""Recording every topic of a run to a rosbag2 bag (MCAP or sqlite3) with rosbags.

:class:`BagRecorder` is a ROS 2 node, the counterpart of ``ros2 bag record``
for machines without rosbag2: it discovers topics, subscribes to each with
the QoS its publishers offer, takes messages as raw CDR bytes
(``raw=True``) and writes them unchanged with ``rosbags.rosbag2.Writer``
(format version 9, QoS profiles in ``metadata.yaml``), so any rosbag2 reader
-- ``ros2 bag``, rosbags, the ``mcap`` tools -- opens the result.

Timestamps are simulated time. Float64 samples have no header, so the
recorder keeps a sample clock: with a known ``sample_rate``, the n-th message
of a per-sample topic is stamped ``anchor + n/sample_rate``, ``/clock`` with
its own value, and every other message with the latest sample time -- the
time of the sample that caused it.

Faults. The bag is written by :class:`~plate_saturation.bagwriter.CheckpointWriter`:
every ``flush_interval`` wall seconds the data so far reaches the file as a
complete bag (MCAP summary and footer, or an sqlite3 commit) with a
provisional ``metadata.yaml`` (``custom_data`` ``plate_saturation.state:
recording``), so a recorder killed with SIGKILL leaves a bag every reader
opens, up to the last checkpoint, and ``plate-saturation bag info`` calls it
truncated.

Gaps. When a node of the loop dies and comes back (kill -9 and a respawn), the
plant runs on with its input held and the samples the dead node would have
answered never exist: the sample count of its topics, and of the topics
downstream of it, falls behind simulated time. The recorder notices at the
first sample after ``gap_timeout`` wall seconds of silence: if some per-sample
topic got a new publisher or lost one shortly before or during the silence
(``matched`` events) and the plant's ``/clock`` has run ahead of the count by
more than :data:`GAP_TOLERANCE`, the topic is re-anchored so that this sample
is stamped with the plant's time (held briefly while the restarted node
catches up on its input backlog: the anchor is the latest every held sample
allows, since none arrives before the plant's ``/clock`` reached it). The gap is logged,
written as JSON on ``/recorder/events`` (``std_msgs/msg/String``, stamped in
simulated time; the topic exists only if something happened) and kept in
``custom_data`` ``plate_saturation.gaps``. Nothing is dropped.
The plant's own topics are the clock and never gap, and a silence without a
restart is the recorder's own backlog (reliable KEEP_ALL delivers every
sample): the count stands. Tapped topics (a composed graph, one process) have
no gaps to note.
"""

import json
import math
import os
from pathlib import Path
import signal
import struct
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

__all__ = ['BagRecorder', 'EVENTS_TOPIC', 'qos_to_rosbags', 'record_main']

TYPESTORE_NAME = 'ROS2_KILTED'
EVENTS_TOPIC = '/recorder/events'
TAP_BACKLOG_FRAMES = 64
"""Tap frames (4096 samples each) the recorder holds before the graph has to wait."""
CLOCK_NODE = 'plant'
"""The node that owns simulated time: it publishes every sample, so its topics
cannot have gaps (a silence there is the recorder's own backlog)."""
GAP_TOLERANCE = 0.05
"""Seconds of samples a re-anchoring must move a topic by before it is a gap:
less is jitter of the recorder's sample-time reference, and the count stands."""
RESTART_MARGIN = 5.0
"""Wall seconds before a silence within which a publisher restart still explains it."""
UPSTREAM = {'sensor_filter': set(), 'frequency_estimator': {'sensor_filter'},
            'saturation_controller': {'sensor_filter'},
            'actuator_driver': {'sensor_filter', 'saturation_controller'}}
"""Nodes whose death stops a node's per-sample output (its inputs, recursively)."""
SETTLE_TIME = 0.5
"""Wall seconds a re-anchoring topic must keep pace before its held samples go out."""
SETTLE_LIMIT = 5.0
"""Longest settling window, wall seconds."""
_CLOCK = struct.Struct('<4xiI')
_FLOAT64 = struct.Struct('<4sd')
_HEADER = b'\x00\x01\x00\x00'
_FRAME = struct.Struct('<cI')


def write_frame(stream, kind: bytes, payload: bytes) -> None:
    """One control frame to the recorder: kind b'J' (JSON) or b'S' (samples)."""
    stream.write(_FRAME.pack(kind, len(payload)))
    stream.write(payload)


def _read_frames(stream, out_queue):
    while True:
        head = stream.read(_FRAME.size)
        if len(head) < _FRAME.size:
            out_queue.put(None)
            return
        kind, size = _FRAME.unpack(head)
        payload = stream.read(size)
        out_queue.put((kind, payload))


class SampleTap:
    """The composed graph's side of in-process recording.

    Registered as a tap on the graph's IntraProcessBus, it batches every
    (topic, value) pair of the chosen topics and ships them to the recorder
    process as b'S' frames (uint16 topic ids, then float64 values), so the
    loop pays a list append per sample instead of a DDS copy per sample.
    """

    def __init__(self, stream, topics, batch: int = 4096):
        import array
        self.stream = stream
        self.ids = {t: i for i, t in enumerate(topics)}
        self.batch = batch
        self._id = array.array('H')
        self._val = array.array('d')

    def __call__(self, topic, value):
        i = self.ids.get(topic)
        if i is None:
            return
        self._id.append(i)
        self._val.append(value)
        if len(self._id) >= self.batch:
            self.flush()

    def flush(self):
        """Send what is buffered."""
        import array
        if not self._id:
            return
        payload = (struct.pack('<I', len(self._id)) + self._id.tobytes()
                   + self._val.tobytes())
        write_frame(self.stream, b'S', payload)
        self.stream.flush()
        self._id = array.array('H')
        self._val = array.array('d')


def get_message(msgtype: str):
    """Python class of a ROS message type such as 'std_msgs/msg/Float64'."""
    import importlib
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def _typestore():
    from rosbags.typesys import get_typestore, Stores
    return get_typestore(getattr(Stores, TYPESTORE_NAME))


def _qos_time(duration):
    ns = getattr(duration, 'nanoseconds', 0) or 0
    from rosbags.interfaces import QosTime
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def qos_to_rosbags(qos: QoSProfile):
    """rclpy QoSProfile -> rosbags Qos (for the bag's offered_qos_profiles)."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability)
    return Qos(QosHistory(int(qos.history)), int(qos.depth),
               QosReliability(int(qos.reliability)), QosDurability(int(qos.durability)),
               _qos_time(qos.deadline), _qos_time(qos.lifespan),
               QosLiveliness(int(qos.liveliness)), _qos_time(qos.liveliness_lease_duration),
               bool(qos.avoid_ros_namespace_conventions))


def _subscriber_qos(offered):
    """A QoS compatible with every offered profile (as rosbag2 adapts it)."""
    reliable = bool(offered) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    transient = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL, depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE),
        liveliness=LivelinessPolicy.AUTOMATIC)


class BagRecorder(Node):
    """Record topics to a rosbag2 bag.

    Parameters
    ----------
    out : path
        Bag directory to create (must not exist).
    topics : sequence of str, optional
        Fully qualified topics to record; all discovered topics if None.
    storage : {'mcap', 'sqlite3'}
        Storage plugin.
    sample_rate : float, optional
        Loop sample rate for the sample clock (see module docstring).
    sample_topics : sequence of str
        Fully qualified per-sample topics.
    start_time : float, optional
        Simulated time (s) of the first sample of every per-sample topic,
        when known (``plate-saturation run`` starts the plant at 0 after the
        recorder is ready); otherwise each topic is anchored at the latest
        sample time when its first message arrives.
    flush_interval : float
        Wall seconds between checkpoints of the bag (0: only at close).
    gap_timeout : float
        Wall seconds of silence on a per-sample topic, while simulated time
        runs on, that make a gap.
    on_event : callable, optional
        Called with each recorder event (a dict: ``silent``, ``late``,
        ``gap``).
    """

    def __init__(self, out, topics=None, storage='mcap', sample_rate=None,
                 sample_topics=(), exclude=('/rosout',), start_time=None,
                 flush_interval=1.0, gap_timeout=0.5, on_event=None, **kwargs):
        super().__init__('bag_recorder', **kwargs)
        from .bagwriter import CheckpointWriter
        self.typestore = _typestore()
        self.path = Path(out)
        self.writer = CheckpointWriter(self.path, storage=storage,
                                       flush_interval=flush_interval)
        self.writer.open()
        self.wanted = None if topics is None else set(topics)
        self.exclude = set(exclude) | {EVENTS_TOPIC}
        self._tapped = {}
        self.sample_rate = sample_rate
        self.sample_topics = set(sample_topics)
        self.counts = {}
        self.connections = {}
        self._subs = []
        self._index = {}
        self._anchor = {}
        self._origin = {}
        self._dds_now = [0]
        self._tap_now = [0]
        self.start_ns = None if start_time is None else int(round(start_time * 1e9))
        self.gap_timeout = float(gap_timeout)
        self.on_event = on_event
        self.gaps = []
        self.events = []
        self._last_wall = {}
        self._settling = {}
        self._sim_clock = [-1, 0]        # latest /clock stamp, its last step (ns)
        self._matched = {}
        self._events_conn = None
        self._clocked = set()            # topics of the plant itself: no gaps by design
        self._publisher = {}             # topic -> name of the node publishing it
        self.closed = False
        self.discover()
        self.create_timer(0.1, self._tick)

    def _tick(self) -> None:
        self.discover()
        self._settle_due()
        self.writer.maybe_checkpoint()

    def discover(self) -> None:
        """Subscribe to newly appeared topics (rosbag2's discovery loop)."""
        from rclpy.event_handler import SubscriptionEventCallbacks
        for name, types in self.get_topic_names_and_types():
            if name in self.connections or name in self.exclude:
                continue
            if self.wanted is not None and name not in self.wanted:
                continue
            msgtype = types[0]
            if msgtype not in self.typestore.types:
                self.get_logger().warning(f'skipping {name}: unknown type {msgtype}')
                self.connections[name] = None
                continue
            infos = self.get_publishers_info_by_topic(name)
            offered = [i.qos_profile for i in infos]
            if infos and all(i.node_name == CLOCK_NODE for i in infos):
                self._clocked.add(name)
            if infos:
                self._publisher[name] = infos[0].node_name
            if not offered:
                continue
            conn = self.writer.add_connection(
                name, msgtype, typestore=self.typestore,
                offered_qos_profiles=[qos_to_rosbags(q) for q in offered])
            self.connections[name] = conn
            self.counts[name] = 0
            # publishers coming and going matter for the per-sample topics (gaps)
            events = SubscriptionEventCallbacks(
                matched=self._on_matched(name) if name in self.sample_topics else None)
            self._subs.append(self.create_subscription(
                get_message(msgtype), name, self._callback(name, conn),
                _subscriber_qos(offered), raw=True, event_callbacks=events))

    @property
    def subscribed(self):
        """Topics being recorded."""
        return sorted(n for n, c in self.connections.items() if c is not None)

    def _on_matched(self, name):
        def on_matched(info):
            # a restarted node is a new writer: matched at once. The writer of a
            # process killed with SIGKILL leaves only when its DDS lease expires.
            state = self._matched.setdefault(name, {'total': 0, 'new_wall': None,
                                                    'left_wall': None})
            if info.total_count_change > 0 and state['total'] > 0:
                state['new_wall'] = time.monotonic()
                self.get_logger().info(f'{name}: a new publisher appeared '
                                       f'({info.current_count} now)')
            elif info.current_count_change < 0:
                state['left_wall'] = time.monotonic()
                self.get_logger().info(f'{name}: a publisher left '
                                       f'({info.current_count} now)')
            state['total'] = info.total_count
        return on_matched

    def _callback(self, name, conn, tapped=False):
        write = self.writer.write
        counts = self.counts
        # tapped samples arrive in batches, DDS messages as they come: each path
        # keeps its own latest sample time so neither perturbs the other's stamps
        now = self._tap_now if tapped else self._dds_now
        if name == '/parameter_events':
            def on_event(raw):
                # a ParameterEvent carries the node's (simulated) time first; a node
                # on wall-clock time is stamped with the sample clock instead
                sec, nsec = _CLOCK.unpack_from(raw)
                stamp = sec * 1_000_000_000 + nsec
                if self.sample_rate and abs(stamp - now[0]) > 10_000_000_000:
                    stamp = now[0]
                write(conn, stamp, raw)
                counts[name] += 1
            return on_event
        if name == '/clock':
            clock = self._sim_clock

            def on_clock(raw):
                sec, nsec = _CLOCK.unpack_from(raw)
                stamp = sec * 1_000_000_000 + nsec
                if stamp > now[0]:
                    now[0] = stamp
                if stamp > clock[0]:
                    clock[1] = stamp - clock[0]
                    clock[0] = stamp
                write(conn, stamp, raw)
                counts[name] += 1
            return on_clock
        if self.sample_rate and name in self.sample_topics:
            period_ns = 1e9 / self.sample_rate
            self._index[name] = 0
            index = self._index
            anchor = self._anchor
            last_wall = self._last_wall
            watch = not tapped and self.gap_timeout > 0.0
            monotonic = time.monotonic

            settling = self._settling

            def on_sample(raw):
                n = index[name]
                if n == 0:
                    anchor[name] = self._first_anchor(name, now[0], tapped)
                    self._origin[name] = anchor[name]
                if watch:
                    wall = monotonic()
                    if settling and name in settling:
                        self._hold(name, n, raw, wall)
                        last_wall[name] = wall
                        index[name] = n + 1
                        counts[name] += 1
                        return
                    if n and wall - last_wall[name] > self.gap_timeout \
                            and self._after_silence(name, n, raw, last_wall[name], wall):
                        last_wall[name] = wall
                        index[name] = n + 1
                        counts[name] += 1
                        return
                    last_wall[name] = wall
                stamp = anchor[name] + int(round(n * period_ns))
                index[name] = n + 1
                if stamp > now[0]:
                    now[0] = stamp
                write(conn, stamp, raw)
                counts[name] += 1
            return on_sample

        def on_message(raw):
            stamp = now[0] if self.sample_rate else self.get_clock().now().nanoseconds
            write(conn, stamp, raw)
            counts[name] += 1
        return on_message

    def _first_anchor(self, name, now, tapped):
        """Stamp of a per-sample topic's first message."""
        if self.start_ns is None:
            return now
        if tapped or now - self.start_ns < 1_000_000_000:
            return self.start_ns
        # a publisher that appeared (or came back) long after the start: its first
        # sample is the current one, on the sample grid of the start time
        period = 1e9 / self.sample_rate
        grid = self.start_ns + int(round(round((now - self.start_ns) / period) * period))
        self.get_logger().info(f'{name}: first sample at t = {grid * 1e-9:.4f} s, '
                               'after the start of the recording')
        return grid

    def _stamp_of(self, name, n):
        return self._anchor[name] + int(round(n * 1e9 / self.sample_rate))

    def _restarted_since(self, wall: float, name: str) -> bool:
        """True if the node publishing ``name``, or one upstream of it in the loop,
        got a new publisher or lost one after ``wall``: it died (or came back), so
        samples can be missing. Without that, a silence is the recorder's own
        backlog (reliable KEEP_ALL delivers every sample) and the count stands.
        A node not in :data:`UPSTREAM` counts any restart."""
        node = self._publisher.get(name)
        suspects = None if node not in UPSTREAM else {node} | UPSTREAM[node]
        for topic, state in self._matched.items():
            if suspects is not None and self._publisher.get(topic) not in suspects:
                continue
            if max(state['new_wall'] or -math.inf, state['left_wall'] or -math.inf) >= wall:
                return True
        return False

    def _after_silence(self, name, n, raw, silent_from, wall) -> bool:
        """The first sample of ``name`` after ``gap_timeout`` wall seconds without one.

        If the plant's ``/clock`` has run past the sample count by more than
        :data:`GAP_TOLERANCE`, the sample is held (True) and a settling window
        starts (:meth:`_hold`). When it ends, the topic is re-anchored if a node
        restarted meanwhile (samples are missing); otherwise the silence was
        the recorder's own backlog and the count stands. The plant's own
        topics are the clock and never gap.
        """
        if name in self._clocked or name.startswith('/plant/'):
            return False
        clock = self._sim_clock[0]
        if clock < 0:
            return False
        period = 1e9 / self.sample_rate
        lower = self._anchor[name]
        best = self._grid(name, clock) - int(round(n * period))
        if best - lower < GAP_TOLERANCE * 1e9:
            return False
        # whether a node restarted is decided when the window ends (:meth:`_settle`):
        # the restart's matched event can reach this node after the restarted
        # node's first sample (a fast restart)
        self._settling[name] = {'first': n, 'rows': [(n, raw)], 'lower': lower,
                                'best': best, 'since_wall': silent_from,
                                'until': wall + SETTLE_TIME, 'limit': wall + SETTLE_LIMIT}
        return True

    def _hold(self, name, n, raw, wall) -> None:
        """A sample of a topic re-anchoring after a gap: held until it keeps pace.

        A restarted node starts on its input's backlog (its subscription
        matched before it spun) and catches up, so its first samples arrive
        later than their time. No sample can arrive before the plant's
        ``/clock`` reached it, so the anchor is the latest every held sample
        allows, min(clock_i - n_i / rate); the window ends once that bound
        has not moved by more than 1.5 samples for :data:`SETTLE_TIME` wall
        seconds (:data:`SETTLE_LIMIT` at most).
        """
        held = self._settling[name]
        held['rows'].append((n, raw))
        clock = self._sim_clock[0]
        period = 1e9 / self.sample_rate
        candidate = self._grid(name, clock) - int(round(n * period))
        if candidate < held['best'] - 1.5 * period:
            held['until'] = min(wall + SETTLE_TIME, held['limit'])
        held['best'] = min(held['best'], candidate)

    def _settle(self, name, wall=None) -> None:
        """End a settling window: re-anchor ``name``, write the held samples, note the gap."""
        held = self._settling.pop(name)
        period = 1e9 / self.sample_rate
        anchor = max(held['best'], held['lower'])
        if not self._restarted_since(held['since_wall'] - RESTART_MARGIN, name):
            anchor = held['lower']       # no node restarted: the recorder's own backlog
        missing = int(round((anchor - held['lower']) / period))
        if missing * period < GAP_TOLERANCE * 1e9:
            anchor, missing = held['lower'], 0
        self._anchor[name] = anchor
        conn = self.connections[name]
        now = self._dds_now
        for n, raw in held['rows']:
            stamp = anchor + int(round(n * period))
            if stamp > now[0]:
                now[0] = stamp
            self.writer.write(conn, stamp, raw)
        if not missing:
            return
        last = held['lower'] + int(round((held['first'] - 1) * period))
        end = self._stamp_of(name, held['first'])
        state = self._matched.get(name, {})
        seen = max(state.get('new_wall') or -math.inf, state.get('left_wall') or -math.inf)
        restarted = seen >= held['since_wall'] - RESTART_MARGIN
        wall = time.monotonic() if wall is None else wall
        gap = {'topic': name, 'start_s': last * 1e-9, 'end_s': end * 1e-9,
               'missing_samples': missing,
               'silent_wall_s': round(wall - held['since_wall'], 3),
               'cause': 'publisher restarted' if restarted else 'an upstream node restarted'}
        self.gaps.append(gap)
        self.writer.set_gaps(self.gaps)
        self.get_logger().warning(
            f'{name}: gap from t = {gap["start_s"]:.4f} s to {gap["end_s"]:.4f} s '
            f'({missing} samples missing, {gap["cause"]}); the samples after it '
            're-anchored on the plant\'s /clock')
        self._record_event(dict(event='gap', **gap), end)

    def _settle_due(self) -> None:
        wall = time.monotonic()
        for name in [k for k, v in self._settling.items() if wall >= v['until']]:
            self._settle(name, wall)

    def _grid(self, name, t):
        """``t`` (ns) rounded to the sample grid of ``name``."""
        period = 1e9 / self.sample_rate
        origin = self._origin[name]
        return origin + int(round(round((t - origin) / period) * period))

    def _record_event(self, event, stamp) -> None:
        """Log ``event`` on /recorder/events, stamped ``stamp`` ns of simulated time."""
        from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                        QosReliability, QosTime)
        self.events.append(event)
        if self._events_conn is None:
            never = QosTime(0, 0)
            qos = Qos(QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE,
                      QosDurability.VOLATILE, never, never, QosLiveliness.AUTOMATIC,
                      never, False)
            self._events_conn = self.writer.add_connection(
                EVENTS_TOPIC, 'std_msgs/msg/String', typestore=self.typestore,
                offered_qos_profiles=[qos])
            self.counts[EVENTS_TOPIC] = 0
        String = self.typestore.types['std_msgs/msg/String']
        raw = self.typestore.serialize_cdr(String(data=json.dumps(event)),
                                           'std_msgs/msg/String')
        self.writer.write(self._events_conn, max(int(stamp), 0), raw)
        self.counts[EVENTS_TOPIC] += 1
        if self.on_event is not None:
            self.on_event(event)

    def add_tapped(self, name: str, msgtype: str = 'std_msgs/msg/Float64', qos=None) -> None:
        """Record ``name`` from samples handed in by :meth:`write_value` (the
        in-process tap of a composed graph) instead of a DDS subscription."""
        from .nodes.common import sample_qos
        self.exclude.add(name)
        if name in self.connections:
            return
        conn = self.writer.add_connection(
            name, msgtype, typestore=self.typestore,
            offered_qos_profiles=[qos_to_rosbags(qos or sample_qos())])
        self.connections[name] = conn
        self.counts[name] = 0
        self._tapped[name] = self._callback(name, conn, tapped=True)

    def write_value(self, name: str, value: float) -> None:
        """Record one Float64 value of a tapped topic."""
        self._tapped[name](_FLOAT64.pack(_HEADER, value))

    def close(self) -> None:
        """Finish the bag: final metadata.yaml, marked complete (idempotent)."""
        if not self.closed:
            self.closed = True
            for name in list(self._settling):
                self._settle(name)
            self.writer.set_gaps(self.gaps)
            self.writer.close()


def record_main(argv=None) -> int:
    """``plate-saturation bag record``: record until SIGINT/SIGTERM.

    With ``--control`` (used by ``plate-saturation run``) it also prints one
    JSON line per event on stdout (``subscribed`` topics, ``silent``,
    ``late`` and ``gap`` per-sample topics, ``closed`` with the counts and
    the gaps) and reads binary frames on stdin (:func:`write_frame`):
    ``S`` frames carry the samples of the topics named by ``--tap`` (the
    in-process tap of a composed graph, :class:`SampleTap`), and JSON ``{"expect": {topic: count},
    "timeout": s}`` makes it finish once it has that many messages per topic
    (or after the timeout) and close the bag. End of input stops it too.
    """
    import argparse
    import queue
    import threading
    from rclpy.experimental import EventsExecutor
    from rclpy.task import Future
    parser = argparse.ArgumentParser(prog='plate-saturation bag record')
    parser.add_argument('topics', nargs='*', help='topics to record (default: all)')
    parser.add_argument('-o', '--output', required=True, help='bag directory to create')
    parser.add_argument('-s', '--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--sample-rate', type=float, default=None,
                        help='loop sample rate, Hz, for sample-clock timestamps')
    parser.add_argument('--sample-topics', nargs='*', default=[],
                        help='per-sample topics (stamped by sample index)')
    parser.add_argument('--control', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--tap', nargs='*', default=[], help=argparse.SUPPRESS)
    parser.add_argument('--start-time', type=float, default=None,
                        help='simulated time of the first sample of each per-sample topic')
    parser.add_argument('--flush-interval', type=float, default=1.0,
                        help='wall seconds between checkpoints: the bag on disk is complete '
                        'and readable up to the last one, even after SIGKILL (0: at close '
                        'only)')
    parser.add_argument('--gap-timeout', type=float, default=0.5,
                        help='wall seconds of silence on a per-sample topic, while simulated '
                        'time runs on, that count as a gap (0: no gap detection)')
    args, ros_args = parser.parse_known_args(argv)

    stop = {'flag': False}

    def on_signal(signum, frame):
        stop['flag'] = True
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)

    def emit(**event):
        if args.control:
            sys.stdout.write(json.dumps(event) + '\n')
            sys.stdout.flush()

    # bounded: a recorder slower than the composed graph pushes back through the pipe
    # (the graph waits) instead of holding a backlog in memory (benchmarks/soak.py)
    frames = queue.Queue(maxsize=TAP_BACKLOG_FRAMES)
    if args.control:
        threading.Thread(target=_read_frames, args=(sys.stdin.buffer, frames),
                         daemon=True).start()
    context = rclpy.Context()
    rclpy.init(args=['plate-saturation'] + ros_args, context=context,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    recorder = None
    tap_topics = list(args.tap)
    try:
        recorder = BagRecorder(args.output, topics=args.topics or None, storage=args.storage,
                               sample_rate=args.sample_rate,
                               sample_topics=args.sample_topics, context=context,
                               exclude=('/rosout', *tap_topics), start_time=args.start_time,
                               flush_interval=args.flush_interval,
                               gap_timeout=args.gap_timeout,
                               on_event=lambda e: emit(**e))
        for name in tap_topics:
            recorder.add_tapped(name)
        executor = EventsExecutor(context=context)
        executor.add_node(recorder)
        never = Future()
        expect = None
        deadline = None
        announced = set()
        while not stop['flag']:
            executor.spin_until_future_complete(never, timeout_sec=0.02)
            last_spin = time.monotonic()
            while True:
                try:
                    frame = frames.get_nowait()
                except queue.Empty:
                    break
                if frame is None:
                    stop['flag'] = True
                    break
                kind, payload = frame
                if kind == b'S':
                    (n,) = struct.unpack_from('<I', payload)
                    import array
                    ids = array.array('H')
                    ids.frombytes(payload[4:4 + 2 * n])
                    vals = array.array('d')
                    vals.frombytes(payload[4 + 2 * n:4 + 10 * n])
                    write = recorder.write_value
                    for i, v in zip(ids, vals):
                        write(tap_topics[i], v)
                    # a steady stream of frames keeps this loop from spinning the
                    # executor: let DDS messages and timers in now and then, and
                    # checkpoint from here too
                    recorder.writer.maybe_checkpoint()
                    if time.monotonic() - last_spin > 0.05:
                        executor.spin_until_future_complete(never, timeout_sec=0.0)
                        last_spin = time.monotonic()
                    continue
                request = json.loads(payload)
                if 'expect' in request:
                    expect = request['expect']
                    deadline = time.monotonic() + float(request.get('timeout', 30.0))
            subscribed = set(recorder.subscribed)
            if subscribed != announced:
                announced = subscribed
                emit(event='subscribed', topics=sorted(subscribed))
            if expect is not None:
                if all(recorder.counts.get(t, 0) >= c for t, c in expect.items()):
                    executor.spin_until_future_complete(never, timeout_sec=0.3)
                    break
                if time.monotonic() > deadline:
                    emit(event='timeout', counts=recorder.counts)
                    break
    finally:
        if recorder is not None:
            recorder.close()
            emit(event='closed', counts=recorder.counts, path=str(recorder.path),
                 gaps=recorder.gaps)
            recorder.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


if __name__ == '__main__':
    _code = record_main()
    sys.stdout.flush()
    # the stdin reader thread may still block in read(): leave without joining it
    os._exit(_code)
