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
"""Shared plumbing of the nodes: parameters, QoS, Float64 wire format, sample time.

Parameter practice (REFERENCE sec. 2): every parameter is declared with a
ParameterDescriptor (description with unit, range, read-only flag); the
on-set callback only validates -- it builds the candidate settings object and
rejects the whole set with the reason if any value, or the combination, is
invalid -- and the post-set callback builds the new immutable settings and
swaps it into the core object in one assignment. A rejected set therefore
changes nothing.

Samples travel as ``std_msgs/msg/Float64`` in its standard CDR form, taken
and published as raw bytes (``create_subscription(..., raw=True)``,
``Publisher.publish(bytes)``): the same bytes any ROS 2 tool sends and
receives, without the per-message Python conversion.
"""

from dataclasses import dataclass
import math
import struct
import sys
import time

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType, SetParametersResult
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['ParamSpec', 'SettingsNode', 'sample_qos', 'encode_float64', 'decode_float64',
           'SamplePublisher', 'spin_node', 'RateLimitedLog', 'IntraProcessBus']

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


_LE = struct.Struct('<4xd')
_BE = struct.Struct('>4xd')
_PACK = struct.Struct('<4sd')
_HEADER_LE = b'\x00\x01\x00\x00'


def encode_float64(value: float) -> bytes:
    """CDR (little-endian) bytes of a std_msgs/msg/Float64."""
    return _PACK.pack(_HEADER_LE, value)


def decode_float64(raw: bytes) -> float:
    """Value of a CDR-encoded std_msgs/msg/Float64 (either byte order)."""
    if len(raw) < 12:
        return math.nan
    if raw[1] & 1:
        return _LE.unpack_from(raw)[0]
    return _BE.unpack_from(raw)[0]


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

    ``taps`` receive every (topic, value) published on the bus: that is how
    the composed runner records the loop without a DDS copy per sample.
    """

    def __init__(self):
        from collections import deque
        self.handlers = {}
        self.taps = []
        self._queue = deque()
        self._draining = False

    def subscribe(self, topic: str, handler) -> None:
        """Register ``handler(value)`` for a fully qualified topic."""
        self.handlers.setdefault(topic, []).append(handler)

    def deliver(self, topic: str, value: float) -> None:
        """Queue ``value`` for every local handler of ``topic`` and run the queue."""
        for tap in self.taps:
            tap(topic, value)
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
                 '_node')

    def __init__(self, node: Node, topic: str, qos: QoSProfile = None):
        from std_msgs.msg import Float64
        self.pub = node.create_publisher(Float64, topic, qos or sample_qos())
        self.topic = self.pub.topic_name
        self.count = 0
        self.failed = 0
        self.bus = getattr(node, 'bus', None)
        self.external = True
        self._since_check = 0
        self._node = node

    def _send(self, value: float) -> None:
        try:
            self.pub.publish(_PACK.pack(_HEADER_LE, value))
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
        """Publish one value."""
        self.count += 1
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


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter: name, default, unit, range, read-only flag.

    ``kind`` is one of 'double', 'integer', 'bool', 'string', 'double_array',
    'string_array'; ``low``/``high`` give a FloatingPointRange or
    IntegerRange; ``choices`` restricts a string.
    """

    name: str
    default: object
    description: str
    kind: str = 'double'
    low: float = None
    high: float = None
    read_only: bool = False
    choices: tuple = ()

    def descriptor(self) -> ParameterDescriptor:
        """The ParameterDescriptor that rclpy enforces."""
        desc = self.description
        if self.choices:
            desc += ' One of: ' + ', '.join(self.choices) + '.'
        d = ParameterDescriptor(name=self.name, description=desc, read_only=self.read_only)
        d.type = {
            'double': ParameterType.PARAMETER_DOUBLE,
            'integer': ParameterType.PARAMETER_INTEGER,
            'bool': ParameterType.PARAMETER_BOOL,
            'string': ParameterType.PARAMETER_STRING,
            'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
            'string_array': ParameterType.PARAMETER_STRING_ARRAY,
        }[self.kind]
        if self.low is not None and self.kind == 'double':
            d.floating_point_range = [FloatingPointRange(
                from_value=float(self.low), to_value=float(self.high), step=0.0)]
        if self.low is not None and self.kind == 'integer':
            d.integer_range = [IntegerRange(
                from_value=int(self.low), to_value=int(self.high), step=1)]
        if self.choices:
            d.additional_constraints = 'one of: ' + ', '.join(self.choices)
        return d

    def check(self, value) -> str:
        """Return '' if ``value`` is acceptable, else the reason.

        rclpy has already enforced type and range; this adds what the
        descriptor cannot say: finiteness (NaN and inf), array element
        ranges, string choices.
        """
        if self.kind == 'double':
            if not math.isfinite(value):
                return f'{self.name} must be finite, got {value}'
        elif self.kind == 'double_array':
            values = list(value)
            if not values:
                return f'{self.name} must not be empty'
            for v in values:
                if not math.isfinite(v):
                    return f'{self.name} elements must be finite, got {v}'
                if self.low is not None and not self.low <= v <= self.high:
                    return (f'{self.name} elements must lie in [{self.low}, {self.high}], '
                            f'got {v}')
        elif self.kind == 'string' and self.choices and value not in self.choices:
            return f'{self.name} must be one of {", ".join(self.choices)}, got {value!r}'
        elif self.kind == 'string_array':
            if not list(value):
                return f'{self.name} must not be empty'
        return ''


COMMON_SPECS = (
    ParamSpec('sample_rate', 2000.0, 'Sample rate of the loop in Hz, shared by every node '
              '(set it once for all nodes with a /** entry).', low=10.0, high=1.0e6,
              read_only=True),
)


class SettingsNode(Node):
    """A node whose parameters map onto one immutable core settings object.

    Subclasses set ``SPECS`` and implement ``build(values) -> settings``
    (raise ValueError with a reason) and ``apply(settings, changed)``.
    """

    SPECS = ()

    def __init__(self, name: str, intra_process_bus=None, **kwargs):
        super().__init__(name, **kwargs)
        self.bus = intra_process_bus
        if intra_process_bus is not None:
            intra_process_bus.subscribe('/clock', self._on_bus_clock)
        self.specs = {s.name: s for s in COMMON_SPECS + tuple(self.SPECS)}
        for spec in self.specs.values():
            self.declare_parameter(spec.name, spec.default, spec.descriptor())
        self.values = {n: self.get_parameter(n).value for n in self.specs}
        for name, spec in self.specs.items():
            reason = spec.check(self.values[name])
            if reason:
                raise ValueError(f'{self.get_name()}: {reason}')
        self.settings = self.build(dict(self.values))
        self.warn = RateLimitedLog(self.get_logger())
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

    def _on_bus_clock(self, nanoseconds) -> None:
        # /clock reaches the TimeSource over DDS only when the executor runs; on
        # a bus the plant's time is handed over synchronously as well, as the
        # TimeSource itself applies it, so sim-time stamps (parameter events,
        # logs) are exact.
        clock = self.get_clock()
        if clock.ros_time_is_active:
            from rclpy.time import Time
            clock.set_ros_time_override(Time(nanoseconds=int(nanoseconds),
                                             clock_type=clock.clock_type))

    def sample_subscription(self, topic: str, handler) -> None:
        """Call ``handler(value)`` for each Float64 sample on ``topic``.

        On an intra-process bus the value comes straight from the publishing
        node; otherwise from a reliable raw DDS subscription.
        """
        if self.bus is not None:
            name = self.resolve_topic_name(topic)
            self.bus.subscribe(name, handler)
            return
        from std_msgs.msg import Float64
        decode = decode_float64

        seen = []

        def on_raw(raw):
            if not seen:
                # the first sample over DDS is worth a line (a node joining a
                # running loop, e.g. respawned)
                seen.append(True)
                self.get_logger().info(f'first sample on {self.resolve_topic_name(topic)}')
            handler(decode(raw))
        self.create_subscription(Float64, topic, on_raw, sample_qos(), raw=True)

    @property
    def sample_rate(self) -> float:
        """Loop sample rate in Hz."""
        return self.values['sample_rate']

    def build(self, values: dict):
        """Return the settings object for ``values`` or raise ValueError."""
        raise NotImplementedError

    def apply(self, settings, changed: set) -> None:
        """Swap ``settings`` in (called after a successful set)."""
        self.settings = settings

    def _candidate(self, parameters):
        values = dict(self.values)
        for p in parameters:
            if p.name in self.specs:
                values[p.name] = p.value
        return values

    def _validate(self, parameters) -> SetParametersResult:
        for p in parameters:
            spec = self.specs.get(p.name)
            if spec is None:
                continue
            reason = spec.check(p.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        values = self._candidate(parameters)
        try:
            settings = self.build(values)
        except (ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        # post-set gets the same set right after: it applies this very object
        self._validated = (_set_key(parameters), values, settings)
        return SetParametersResult(successful=True)

    _validated = None

    def _apply(self, parameters) -> None:
        changed = {p.name for p in parameters if p.name in self.specs}
        validated, self._validated = self._validated, None
        if not changed:
            return
        if validated is not None and validated[0] == _set_key(parameters):
            _, values, settings = validated
        else:
            values = self._candidate(parameters)
            settings = self.build(values)
        self.values = values
        self.apply(settings, changed)


def _set_key(parameters) -> tuple:
    return tuple((p.name, repr(p.value)) for p in parameters)


def spin_node(node_class, args=None) -> int:
    """Run one node until Ctrl-C or until it reports ``done`` (the plant).

    Uses rclpy's EventsExecutor, spun with finite timeouts (in rclpy 9.1.2
    its ``spin()`` busy-spins and never fires timers).
    """
    from rclpy.experimental import EventsExecutor
    from rclpy.task import Future
    args = sys.argv if args is None else args
    code = 0
    try:
        with rclpy.init(args=args):
            node = node_class()
            executor = EventsExecutor()
            executor.add_node(node)
            done = getattr(node, 'done_future', None) or Future()
            try:
                while rclpy.ok() and not done.done():
                    executor.spin_until_future_complete(done, timeout_sec=0.2)
            finally:
                executor.remove_node(node)
                node.destroy_node()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    return code
