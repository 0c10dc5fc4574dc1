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
"""How samples move between the nodes: QoS, the intra-process bus, publishers, spinning.

Samples travel as ``std_msgs/msg/Float64`` in its standard CDR form
(:mod:`plate_saturation.wire`), taken and published as raw bytes
(``create_subscription(..., raw=True)``, ``Publisher.publish(bytes)``): the
same bytes any ROS 2 tool sends and receives, without the per-message
Python conversion. In one process the nodes can share an
:class:`IntraProcessBus` instead (rclpy has no intra-process delivery of its
own).
"""

from collections import deque
import sys
import time

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from std_msgs.msg import Float64

from ..wire import CDR_HEADER, FLOAT64
from .lifetime import drain, parent_alive, report_counts, StopSignals
from .source_log import SourceLog

__all__ = ['sample_qos', 'SAMPLE_QOS_DEPTH', 'IntraProcessBus', 'SamplePublisher',
           'RateLimitedLog', 'spin_node', 'close_sources']

SAMPLE_QOS_DEPTH = 1000


def sample_qos(depth: int = SAMPLE_QOS_DEPTH) -> QoSProfile:
    """QoS of the sample loop: reliable, keep-all, volatile.

    Reliable so that lockstep counts line up (best effort resends or drops
    under load), and keep-all so a recorder that lags behind the loop still
    gets every sample: with keep-last a reliable writer overwrites samples
    a slow reader has not acknowledged (measured here: 14,349 of 20,000
    delivered with depth 1000; all 20,000 with keep-all).
    """
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


class IntraProcessBus:
    """Intra-process delivery of Float64 samples between composed nodes.

    rclpy has no counterpart of rclcpp's intra-process communication, so a
    composed graph would pay a full DDS round trip (about 25 us measured
    here) per hop. With a bus, a publisher hands each value straight to the
    handlers of the nodes in the same process that subscribe to the same
    fully qualified topic, in publish order (a FIFO drained by the outermost
    publish, so a closed loop does not recurse), and publishes it on DDS as
    well whenever a subscriber outside the process is matched -- the way
    rclcpp combines intra-process delivery with ``ignore_local_publications``.
    Nodes on a bus create no DDS subscription for bus-served inputs.

    ``taps`` (topic -> ``tap(value)``) receive every value published on their
    topic, at its publish: that is how the composed runner records the loop
    without a DDS copy per sample (bag/tap.py: a per-sample topic's tap is an
    ``array.append``).
    """

    def __init__(self):
        self.handlers = {}
        self.taps = {}
        self._queue = deque()
        self._draining = False

    def subscribe(self, topic: str, handler) -> None:
        """Register ``handler(value)`` for a fully qualified topic."""
        self.handlers.setdefault(topic, []).append(handler)

    def deliver(self, topic: str, value: float) -> None:
        """Queue ``value`` for every local handler of ``topic`` and run the queue."""
        tap = self.taps.get(topic)
        if tap is not None:
            tap(value)
        handlers = self.handlers.get(topic)
        if not handlers:
            return
        queue = self._queue
        for handler in handlers:
            queue.append((handler, value))
        if self._draining:
            return
        self._draining = True
        try:
            while queue:
                handler, v = queue.popleft()
                handler(v)
        finally:
            self._draining = False
            queue.clear()


class SamplePublisher:
    """A Float64 publisher that counts what it sends (and uses the bus if any).

    A sample DDS refuses (a keep-all writer whose history is full because a
    matched reader died without saying so, until discovery drops it) is
    counted in ``failed`` and reported, rate-limited, instead of ending the
    node: the loop's other readers still get it on the bus, and the plant's
    watchdog bridges the gap.
    """

    __slots__ = ('pub', 'count', 'failed', 'topic', 'bus', 'external', '_since_check',
                 '_node', 'source', '_index', '_event', 'decimation')

    def __init__(self, node: Node, topic: str, qos: QoSProfile = None, event: bool = False,
                 index=None, decimation: int = 1):
        self.pub = node.create_publisher(Float64, topic, qos or sample_qos())
        self.topic = self.pub.topic_name
        self.count = 0
        self.failed = 0
        self.bus = getattr(node, 'bus', None)
        self.external = True
        self._since_check = 0
        self._node = node
        # recording at the source (the common parameter record_dir; nodes/source_log.py):
        # the file is opened at the first sample, when the node knows where it stands
        self.source = None
        self._event = bool(event)
        self._index = index
        self.decimation = int(decimation)
        if self._event and index is None:
            raise ValueError('an event topic recorded at the source needs its sample index')

    def _open_source(self):
        node = self._node
        directory = getattr(node, 'values', {}).get('record_dir', '')
        self.source = False
        if not directory:
            return
        if self._index is not None:
            first = int(self._index())
        else:
            clock = node.get_clock()
            rate = node.values.get('sample_rate', 0.0)
            first = (int(round(clock.now().nanoseconds * 1e-9 * rate))
                     if clock.ros_time_is_active else 0)
        self.source = SourceLog(directory, self.topic, node.get_fully_qualified_name(),
                                kind='event' if self._event else 'sample',
                                first=0 if self._event else first // self.decimation,
                                decimation=self.decimation)
        node.__dict__.setdefault('_source_logs', []).append(self.source)

    def _record(self, value: float) -> None:
        if self.source is None:
            self._open_source()
        if self.source:
            if self._event:
                self.source.append_event(self._index(), value)
            else:
                self.source.append(value)

    def _send(self, value: float) -> None:
        try:
            self.pub.publish(FLOAT64.pack(CDR_HEADER, value))
        except RCLError as exc:
            self.count -= 1
            self.failed += 1
            warn = getattr(self._node, 'warn', None)
            if warn is not None:
                warn.warn('publish ' + self.topic, f'{self.topic}: sample dropped by DDS '
                          f'({exc}); {self.failed} so far (a reader may have died)')

    def connected(self, ignore=('bag_recorder',)) -> bool:
        """True when a consumer listens: a bus handler or a DDS reader of a node
        not named in ``ignore`` (a recorder hears everything and drives nothing)."""
        if self.bus is not None and self.bus.handlers.get(self.topic):
            return True
        if self.pub.get_subscription_count() == 0:
            return False
        infos = self._node.get_subscriptions_info_by_topic(self.topic)
        return any(i.node_name not in ignore for i in infos)

    def refresh(self) -> None:
        """Re-check whether DDS subscribers are matched (bus mode)."""
        self.external = self.pub.get_subscription_count() > 0
        self._since_check = 0

    def publish(self, value: float) -> None:
        """Publish one value (and record it at the source with ``record_dir``)."""
        self.count += 1
        if self.source is not False:
            self._record(value)
        bus = self.bus
        if bus is None:
            self._send(value)
            return
        self._since_check += 1
        if self._since_check >= 64:
            self.refresh()
        if self.external:
            self._send(value)
        bus.deliver(self.topic, value)


class RateLimitedLog:
    """Say a recurring problem once, then at most every ``period`` seconds."""

    def __init__(self, logger, period: float = 5.0):
        self.logger = logger
        self.period = period
        self._last = {}
        self._suppressed = {}

    def warn(self, key: str, message: str) -> None:
        """Warn about ``key`` unless it was reported less than ``period`` ago."""
        now = time.monotonic()
        last = self._last.get(key)
        if last is not None and now - last < self.period:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return
        extra = self._suppressed.pop(key, 0)
        if extra:
            message += f' ({extra} more since the last report)'
        self._last[key] = now
        self.logger.warning(message)


def spin_node(node_class, args=None) -> int:
    """Run one node until SIGINT/SIGTERM or until it reports ``done`` (the plant).

    Uses rclpy's EventsExecutor, spun with finite timeouts (in rclpy 9.1.2
    its ``spin()`` busy-spins and never fires timers). A signal ends the loop
    with the context still valid, and the node waits until its readers have
    acknowledged everything before its publishers go (:mod:`.lifetime`).
    """
    args = sys.argv if args is None else args
    code = 0
    try:
        with StopSignals() as stop, rclpy.init(
                args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO):
            node = node_class()
            executor = EventsExecutor()
            executor.add_node(node)
            done = getattr(node, 'done_future', None) or Future()
            try:
                while rclpy.ok() and not done.done() and not stop.future.done():
                    executor.spin_until_future_complete(stop.future, timeout_sec=0.2)
            finally:
                executor.remove_node(node)
                close_sources(node)           # what it recorded at the source, first
                acked = drain(node, DRAIN_TIMEOUT if parent_alive() else 0.0)
                report_counts(node, acked, stop.signum)
                # a node that ended on a fault of its own says so (the plant's divergence)
                code = int(getattr(node, 'exit_code', 0) or 0)
                node.destroy_node()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    return code


def close_sources(node) -> None:
    """Flush and close the source files of ``node`` (recording at the source)."""
    for log in node.__dict__.get('_source_logs', ()):
        log.close()


DRAIN_TIMEOUT = 120.0
"""Wall seconds a node that ends waits for its readers to acknowledge what it sent."""
