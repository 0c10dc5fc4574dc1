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
"""

import json
import os
from pathlib import Path
import signal
import struct
import sys

import rclpy
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

__all__ = ['BagRecorder', 'qos_to_rosbags', 'record_main']

TYPESTORE_NAME = 'ROS2_KILTED'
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
    """

    def __init__(self, out, topics=None, storage='mcap', sample_rate=None,
                 sample_topics=(), exclude=('/rosout',), start_time=None, **kwargs):
        super().__init__('bag_recorder', **kwargs)
        from rosbags.rosbag2 import StoragePlugin, Writer
        self.typestore = _typestore()
        plugin = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}[storage]
        self.path = Path(out)
        self.writer = Writer(self.path, version=9, storage_plugin=plugin)
        self.writer.open()
        self.wanted = None if topics is None else set(topics)
        self.exclude = set(exclude)
        self._tapped = {}
        self.sample_rate = sample_rate
        self.sample_topics = set(sample_topics)
        self.counts = {}
        self.connections = {}
        self._subs = []
        self._index = {}
        self._anchor = {}
        self._dds_now = [0]
        self._tap_now = [0]
        self.start_ns = None if start_time is None else int(round(start_time * 1e9))
        self.closed = False
        self.discover()
        self.create_timer(0.1, self.discover)

    def discover(self) -> None:
        """Subscribe to newly appeared topics (rosbag2's discovery loop)."""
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
            if not offered:
                continue
            conn = self.writer.add_connection(
                name, msgtype, typestore=self.typestore,
                offered_qos_profiles=[qos_to_rosbags(q) for q in offered])
            self.connections[name] = conn
            self.counts[name] = 0
            self._subs.append(self.create_subscription(
                get_message(msgtype), name, self._callback(name, conn),
                _subscriber_qos(offered), raw=True))

    @property
    def subscribed(self):
        """Topics being recorded."""
        return sorted(n for n, c in self.connections.items() if c is not None)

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
            def on_clock(raw):
                sec, nsec = _CLOCK.unpack_from(raw)
                stamp = sec * 1_000_000_000 + nsec
                if stamp > now[0]:
                    now[0] = stamp
                write(conn, stamp, raw)
                counts[name] += 1
            return on_clock
        if self.sample_rate and name in self.sample_topics:
            period_ns = 1e9 / self.sample_rate
            self._index[name] = 0

            def on_sample(raw):
                n = self._index[name]
                if n == 0:
                    self._anchor[name] = now[0] if self.start_ns is None else self.start_ns
                stamp = self._anchor[name] + int(round(n * period_ns))
                self._index[name] = n + 1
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
        """Finish the bag: write metadata.yaml (idempotent)."""
        if not self.closed:
            self.closed = True
            self.writer.close()


def record_main(argv=None) -> int:
    """``plate-saturation bag record``: record until SIGINT/SIGTERM.

    With ``--control`` (used by ``plate-saturation run``) it also prints one
    JSON line per event on stdout (``subscribed`` topics, ``closed`` with
    the counts) and reads binary frames on stdin (:func:`write_frame`):
    ``S`` frames carry the samples of the topics named by ``--tap`` (the
    in-process tap of a composed graph, :class:`SampleTap`), and JSON ``{"expect": {topic: count},
    "timeout": s}`` makes it finish once it has that many messages per topic
    (or after the timeout) and close the bag. End of input stops it too.
    """
    import argparse
    import queue
    import threading
    import time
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

    frames = queue.Queue()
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
                               exclude=('/rosout', *tap_topics), start_time=args.start_time)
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
            emit(event='closed', counts=recorder.counts, path=str(recorder.path))
            recorder.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


if __name__ == '__main__':
    _code = record_main()
    sys.stdout.flush()
    # the stdin reader thread may still block in read(): leave without joining it
    os._exit(_code)
