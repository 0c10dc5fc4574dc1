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
"""Node parameters: declared with descriptors, validated whole, swapped in at once.

Parameter practice (docs/design.md, "Parameters"): every parameter is
declared with a ParameterDescriptor (description with unit, range, read-only
flag); the on-set callback only validates -- it builds the candidate
settings object and rejects the whole set with the reason if any value, or
the combination, is invalid -- and the post-set callback builds the new
immutable settings and swaps it into the core object in one assignment. A
rejected set therefore changes nothing. The core settings classes build
themselves from the values (``Settings.from_values``), as the no-ROS twin of
the graph does (:mod:`plate_saturation.graph.twin`).
"""

from dataclasses import dataclass
import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.time import Time
from std_msgs.msg import Float64

from ..wire import decode_float64
from .transport import RateLimitedLog, sample_qos

__all__ = ['ParamSpec', 'COMMON_SPECS', 'SettingsNode']


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter: name, default, unit, range, read-only flag.

    ``kind`` is one of 'double', 'integer', 'bool', 'string', 'double_array',
    'integer_array', 'string_array'; ``low``/``high`` give a FloatingPointRange or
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
            'integer_array': ParameterType.PARAMETER_INTEGER_ARRAY,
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
        elif self.kind in ('double_array', 'integer_array'):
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
    ParamSpec('record_dir', '', 'Record at the source: append every sample this node '
              'publishes to a file of its own in this directory, which the recorder '
              '(bag record --sources) merges into the bag, instead of a DDS delivery per '
              'sample to it; empty = off.', kind='string', read_only=True),
)


SOURCE_FLUSH_PERIOD = 0.2
"""Wall seconds between flushes of a node's source files (``record_dir``)."""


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
            self._drop_dds_clock()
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
        if self.values.get('record_dir'):
            # recording at the source: what is buffered reaches the file at least this
            # often, so the recorder's bag follows within a fraction of a second
            self.create_timer(SOURCE_FLUSH_PERIOD, self._flush_sources,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

    def _flush_sources(self) -> None:
        for log in self.__dict__.get('_source_logs', ()):
            log.flush()

    def _drop_dds_clock(self, parameters=None) -> None:
        """On a bus, end the TimeSource's own ``/clock`` subscription over DDS.

        The plant's time reaches this node synchronously (:meth:`_on_bus_clock`); the
        DDS subscription only applied the same ticks again, late: once per yield of the
        loop, a tick behind (the clock stepped back by up to a clock period until the
        next bus tick). With a recorder in the domain that was a DDS delivery to each of
        the five nodes every 64 samples, a tenth of a composed run's time
        (docs/performance.md, section 7). The node stays on simulated time; a later
        ``use_sim_time`` set that makes the TimeSource subscribe again is undone after
        it (a post-set callback).
        """
        if parameters is not None and not any(p.name == 'use_sim_time' for p in parameters):
            return
        source = getattr(self, '_time_source', None)       # rclpy's Node keeps it there
        sub = getattr(source, '_clock_sub', None)
        if sub is not None:
            self.destroy_subscription(sub)
            source._clock_sub = None
        if parameters is None:                  # at construction: and after each set
            self.add_post_set_parameters_callback(self._drop_dds_clock)

    def _on_bus_clock(self, nanoseconds) -> None:
        # on a bus the plant's time is handed over synchronously, as the TimeSource
        # itself would apply a /clock message (its DDS subscription is ended:
        # _drop_dds_clock), so sim-time stamps (parameter events, logs) are exact
        clock = self.get_clock()
        if clock.ros_time_is_active:
            clock.set_ros_time_override(Time(nanoseconds=int(nanoseconds),
                                             clock_type=clock.clock_type))

    def sample_subscription(self, topic: str, handler) -> None:
        """Call ``handler(value)`` for each Float64 sample on ``topic``.

        On an intra-process bus the value comes straight from the publishing
        node (returns None); otherwise from a reliable raw DDS subscription (returned).
        """
        if self.bus is not None:
            name = self.resolve_topic_name(topic)
            self.bus.subscribe(name, handler)
            return
        decode = decode_float64

        seen = []

        def on_raw(raw):
            if not seen:
                # the first sample over DDS is worth a line (a node joining a
                # running loop, e.g. respawned)
                seen.append(True)
                self.get_logger().info(f'first sample on {self.resolve_topic_name(topic)}')
            handler(decode(raw))
        return self.create_subscription(Float64, topic, on_raw, sample_qos(), raw=True)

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
