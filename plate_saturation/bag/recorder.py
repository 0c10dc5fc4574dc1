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

Faults. The bag is written by :class:`~plate_saturation.bag.writer.CheckpointWriter`:
every ``flush_interval`` wall seconds the data so far reaches the file as a
complete bag (MCAP summary and footer, or an sqlite3 commit) with a
provisional ``metadata.yaml`` (``custom_data`` ``plate_saturation.state:
recording``), so a recorder killed with SIGKILL leaves a bag every reader
opens, up to the last checkpoint, and ``plate-saturation bag info`` calls it
truncated.

Gaps. When a node of the loop dies and comes back, the samples it would have
answered never exist; the recorder notes such gaps and re-anchors the
topic's stamps on the plant's ``/clock`` (:mod:`plate_saturation.bag.gaps`),
writes each as JSON on ``/recorder/events`` (``std_msgs/msg/String``, stamped
in simulated time; the topic exists only if something happened) and keeps them
in ``custom_data`` ``plate_saturation.gaps``. Nothing is dropped. Tapped topics
(a composed graph, one process) have no gaps to note.
"""

import json
from pathlib import Path
import time

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from ..graph.topology import CLOCK_OWNER
from ..nodes.transport import sample_qos
from ..wire import CDR_HEADER, decode_stamp, encode_clock, FLOAT64
from .batch import BatchWrites
from .gaps import GapNotes
from .stamps import ExactStamps
from .identity import OwnWriters
from .qos import get_message, qos_to_rosbags, subscriber_qos
from .types import EVENTS_TOPIC, typestore
from .writer import CheckpointWriter, END_KEY, FOREIGN_KEY, REASON_KEY, REPLAY_KEY

__all__ = ['BagRecorder', 'CLOCK_DEPTH', 'sample_topic']

CLOCK_DEPTH = 1000
"""The plant's /clock history (keep-last; nodes/plant_node.py), the QoS of a tapped
/clock in the bag's metadata."""


def _untaken(msg) -> None:
    """The subscriptions' callback: never called (:meth:`BagRecorder.take` takes)."""


def sample_topic(entry) -> tuple:
    """(topic, D) of a per-sample topic given as ``TOPIC`` or ``TOPIC:D`` (every D-th
    sample published; D = 1 without)."""
    name, _, every = str(entry).partition(':')
    return name, int(every) if every else 1


class BagRecorder(GapNotes, ExactStamps, BatchWrites, Node):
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
        Fully qualified per-sample topics; ``TOPIC:D`` for one published every
        D-th sample (stamped ``anchor + n*D/sample_rate``).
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
    own_pids : sequence of int
        The run's processes: a message of any other process's writer is foreign,
        counted in :attr:`foreign` and not recorded (empty: record every writer).
    """
    def __init__(self, out, topics=None, storage='mcap', sample_rate=None,
                 sample_topics=(), exclude=('/rosout',), start_time=None,
                 flush_interval=1.0, gap_timeout=0.5, on_event=None, own_pids=(), **kwargs):
        super().__init__('bag_recorder', **kwargs)
        self.typestore = typestore()
        self.path = Path(out)
        self.writer = CheckpointWriter(self.path, storage=storage,
                                       flush_interval=flush_interval)
        self.writer.open()
        self.end_ns = {}                 # topic -> stamp of its latest message (ns)
        raw_write = self.writer.write
        ends = self.end_ns

        def write(conn, stamp, raw):
            raw_write(conn, stamp, raw)
            if stamp > ends.get(conn.topic, -1):
                ends[conn.topic] = stamp
        self._write = write
        self.wanted = None if topics is None else set(topics)
        self.exclude = set(exclude) | {EVENTS_TOPIC}
        self._tapped = {}
        self.sample_rate = sample_rate
        self.decimation = {}
        for entry in sample_topics:
            name, every = sample_topic(entry)
            self.decimation[name] = every
        self.sample_topics = set(self.decimation)
        self.counts = {}
        self.connections = {}
        self._subs = []
        self._sub_of = {}               # topic -> its DDS subscription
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
        self.own = OwnWriters(own_pids, node_of=self._node_of)
        self.resumes = []                # the plant's resumes from a checkpoint
        self._have = {}                  # per-sample topic -> samples recorded
        self._switch = set()             # topics whose next sample starts a resumed run
        self.foreign = {}                # topic -> messages of writers not the run's
        self._writers = {}               # topic -> GIDs seen
        self._publisher_count = {}
        self._init_exact()
        self.discover()

    def _tick(self) -> None:
        """Every 0.1 s (the recorder's loop): discovery, gaps, a checkpoint."""
        self.discover()
        if self._unnamed():
            self._find_references()      # a publisher's node name came in late
        self._poll_publishers()
        self._stretches_due()
        self._settle_due()
        self.writer.maybe_checkpoint()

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
            if infos and all(i.node_name == CLOCK_OWNER for i in infos):
                self._clocked.add(name)
            self._publisher_of(name, infos)
            if not offered:
                continue
            conn = self.writer.add_connection(
                name, msgtype, typestore=self.typestore,
                offered_qos_profiles=[qos_to_rosbags(q) for q in offered])
            self.connections[name] = conn
            self.counts[name] = 0
            # taken by :meth:`take` with their MessageInfo (who sent each, its sequence
            # number), not by an executor: rclpy's EventsExecutor gives no MessageInfo
            sub = self.create_subscription(get_message(msgtype), name, _untaken,
                                           subscriber_qos(offered), raw=True)
            entry = (sub, self._dds_callback(name, self._callback(name, conn)))
            # /clock first in every round: the sample clock is current for what follows
            self._subs.insert(0, entry) if name == '/clock' else self._subs.append(entry)
            self._sub_of[name] = sub
            self._find_references()

    def take(self, limit: int = 64) -> int:
        """Take what the DDS subscriptions hold (up to ``limit`` per topic); how many.

        Called by the recorder's loop (:mod:`plate_saturation.bag.record`) instead of an
        executor's callbacks."""
        got = []
        for sub, handle in self._subs:
            take = sub.handle.take_message
            msgtype = sub.msg_type
            for _ in range(limit):
                message = take(msgtype, True)
                if message is None:
                    break
                got.append((message[1]['source_timestamp'], len(got), handle, message))
        # in the order they were sent (one host clock), as an executor would hand them
        # over as they arrive: the sample clock (/clock) is current for every sample
        got.sort(key=lambda g: (g[0], g[1]))
        for _, _, handle, message in got:
            handle(*message)
        return len(got)

    def _dds_callback(self, name, inner):
        """A DDS message of ``name`` with its MessageInfo: a foreign writer's is counted
        and dropped; a new writer of a per-sample topic is a publisher restart (gaps)."""
        own = self.own
        foreign = self.foreign
        writers = self._writers.setdefault(name, set())
        watched = name in self.sample_topics

        def on_message(raw, info):
            gid = info['publisher_gid']['data']
            if own.foreign(gid, name):
                foreign[name] = foreign.get(name, 0) + 1
                return
            self._src[0] = info['source_timestamp']
            if gid not in writers:
                writers.add(gid)
                if watched and len(writers) > 1:
                    self._publisher_event(name, appeared=True)
                    self._new_writer.add(name)
            resume = self.resumes[-1] if self.resumes else None
            if resume is not None and watched and name not in resume['topics'] \
                    and info['source_timestamp'] >= resume['wall_ns']:
                self._resumed_topic(name, resume)
            inner(raw)
        return on_message

    def _node_of(self, topic, gid):
        """The node whose writer ``gid`` publishes ``topic`` (None if not discovered)."""
        for info in self.get_publishers_info_by_topic(topic):
            if bytes(info.endpoint_gid) == gid:
                return info.node_name
        return None

    def _poll_publishers(self) -> None:
        """A per-sample topic that lost a publisher (the gap notes' ``left`` event)."""
        for name in self.sample_topics:
            sub = self._sub_of.get(name)
            if sub is None:
                continue
            count = sub.get_publisher_count()
            before = self._publisher_count.get(name)
            self._publisher_count[name] = count
            if before is not None and count < before:
                self._publisher_event(name, appeared=False)

    @property
    def subscribed(self):
        """Topics being recorded: a DDS topic once this side matched a publisher (until
        then its samples would be lost to a volatile reader)."""
        subs = self._sub_of
        return sorted(n for n, c in self.connections.items() if c is not None
                      and (n not in subs or subs[n].get_publisher_count() > 0))

    def _callback(self, name, conn, tapped=False):
        write = self._write
        counts = self.counts
        # tapped samples arrive in batches, DDS messages as they come: each path
        # keeps its own latest sample time so neither perturbs the other's stamps
        now = self._tap_now if tapped else self._dds_now
        tap_now = self._tap_now
        if name == '/parameter_events':
            def on_event(raw):
                # a ParameterEvent carries the node's (simulated) time first; a node
                # on wall-clock time is stamped with the sample clock instead
                stamp = decode_stamp(raw)
                # the sample clock: DDS's, or the tap's when /clock is tapped (composed)
                clock_now = max(now[0], tap_now[0])
                if self.sample_rate and abs(stamp - clock_now) > 10_000_000_000:
                    stamp = clock_now
                write(conn, stamp, raw)
                counts[name] += 1
            return on_event
        if name == '/clock':
            clock = self._sim_clock

            def on_clock(raw):
                stamp = decode_stamp(raw)
                if stamp <= clock[0]:            # a resumed plant's replayed tick
                    self._replayed(name)
                    return
                if stamp > now[0]:
                    now[0] = stamp
                if stamp > clock[0]:
                    clock[1] = stamp - clock[0]
                    clock[0] = stamp
                write(conn, stamp, raw)
                counts[name] += 1
            return on_clock
        if self.sample_rate and name in self.sample_topics:
            period_ns = self.decimation[name] * 1e9 / self.sample_rate
            self._index[name] = 0
            index = self._index
            anchor = self._anchor
            last_wall = self._last_wall
            watch = not tapped and self.gap_timeout > 0.0
            monotonic = time.monotonic

            settling = self._settling
            have = self._have
            switch = self._switch
            stretches = self._stretches
            new_writer = self._new_writer
            refs = self._refs
            plant_own = name.startswith('/plant/')
            last_src = self._last_src
            gap_ns = self.gap_timeout * 1e9

            def on_sample(raw):
                n = index[name]
                reference = not tapped and name in refs
                if reference:
                    self._reference(name, n)
                elif stretches and name in stretches:
                    self._hold_row(name, raw)        # its stamps are fixed together
                    last_wall[name] = monotonic()
                    last_src[name] = self._src[0]    # a held message ends a silence too
                    return
                if n < have.get(name, 0):
                    # after a plant resume: a sample the bag holds from the first pass
                    index[name] = n + 1
                    self._replayed(name)
                    return
                if n == 0:
                    anchor[name] = self._first_anchor(name, now[0], tapped)
                    self._origin[name] = anchor[name]
                if switch and name in switch:
                    switch.discard(name)     # a resumed plant's run: no gap to look for
                    last_wall[name] = monotonic()
                elif watch:
                    wall = monotonic()
                    # silent by the writer's own clock (its source timestamps): a recorder
                    # working off a backlog sees no silence where the writer had one
                    src, before = self._src[0], last_src.get(name)
                    last_src[name] = src
                    if not reference and not plant_own and self._ref_topic is not None \
                            and name not in self._clocked \
                            and (name in new_writer or (n and before is not None
                                                        and src - before > gap_ns)):
                        # a stretch after a silence or from a new writer: exact stamps
                        restarted = name in new_writer
                        new_writer.discard(name)
                        self._open_stretch(name, n, last_wall[name], restarted)
                        self._hold_row(name, raw)
                        last_wall[name] = wall
                        return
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
                have[name] = n + 1
                if stamp > now[0]:
                    now[0] = stamp
                write(conn, stamp, raw)
                counts[name] += 1
            return on_sample

        def on_message(raw):
            # tapped: the tap's sample clock; over DDS: DDS's (the tap's where /clock
            # is tapped and no DDS sample runs it, a composed graph)
            clock_now = now[0] if tapped else max(now[0], tap_now[0])
            stamp = clock_now if self.sample_rate else self.get_clock().now().nanoseconds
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

    def _record_event(self, event, stamp) -> None:
        """Log ``event`` on /recorder/events, stamped ``stamp`` ns of simulated time."""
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
        self._write(self._events_conn, max(int(stamp), 0), raw)
        self.counts[EVENTS_TOPIC] += 1
        if self.on_event is not None:
            self.on_event(event)

    def add_tapped(self, name: str, msgtype: str = 'std_msgs/msg/Float64', qos=None) -> None:
        """Record ``name`` from samples handed in by :meth:`write_value` (the
        in-process tap of a composed graph) instead of a DDS subscription; ``/clock``
        is tapped as its nanoseconds (a Clock message with the plant's QoS)."""
        if name == '/clock':
            msgtype = 'rosgraph_msgs/msg/Clock'
            qos = qos or QoSProfile(depth=CLOCK_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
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
        """Record one Float64 value of a tapped topic (``/clock``: its nanoseconds)."""
        if name == '/clock':
            self._tapped[name](encode_clock(int(value)))
            return
        self._tapped[name](FLOAT64.pack(CDR_HEADER, value))

    def end_times(self) -> dict:
        """Simulated time (s) of each recorded topic's latest message."""
        return {t: ns * 1e-9 for t, ns in sorted(self.end_ns.items())}

    def close(self, state: str = 'complete', reason: str = None) -> None:
        """Finish the bag: final metadata.yaml, ``plate_saturation.state`` ``state``
        (``complete``; ``aborted``: the run driving the recorder went away;
        ``truncated``: closed before it held what the run sent) with ``reason``,
        the topics' end times; idempotent. After a write failure the bag stays the
        last good checkpoint."""
        if not self.closed:
            self.closed = True
            for name in list(self._stretches):
                self._fix_stretch(name, closing=True)
            for name in list(self._settling):
                self._settle(name)
            self.writer.set_gaps(self.gaps)
            self.writer.set_custom_data(END_KEY, json.dumps(self.end_times()))
            if self.foreign:
                self.writer.set_custom_data(FOREIGN_KEY, json.dumps(self.foreign))
            if self.resumes:
                self.writer.set_custom_data(REPLAY_KEY, json.dumps(self.replay_notes()))
            if reason:
                self.writer.set_custom_data(REASON_KEY, reason)
            self.writer.close(state)
