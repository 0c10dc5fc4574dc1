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
"""The node graph: which executables exist, and composing them in one process.

Composition is the rclpy counterpart of rclcpp component containers: the
five nodes stay separate ROS nodes -- own names, parameters, topics, services
-- but share one process and one EventsExecutor, so a sample hop costs a few
microseconds instead of an inter-process delivery.
"""

import importlib

__all__ = ['EXECUTABLES', 'node_class', 'node_args', 'create_nodes', 'LOOP_TOPICS',
           'NodeSpec', 'graph_specs', 'published_topics']

from dataclasses import dataclass, field

EXECUTABLES = {
    'plant': 'plate_saturation.nodes.plant_node:PlantNode',
    'sensor_filter': 'plate_saturation.nodes.sensor_filter_node:SensorFilterNode',
    'frequency_estimator':
        'plate_saturation.nodes.frequency_estimator_node:FrequencyEstimatorNode',
    'saturation_controller':
        'plate_saturation.nodes.saturation_controller_node:SaturationControllerNode',
    'actuator_driver': 'plate_saturation.nodes.actuator_driver_node:ActuatorDriverNode',
}
"""Executable name -> node class (module:Class)."""

LOOP_TOPICS = ('plant/gage_voltage', 'plant/base_acceleration', 'sensor/strain',
               'sensor/feedback', 'controller/state', 'controller/command',
               'actuator/voltage')
"""Topics carrying one message per loop sample (relative names)."""


INPUTS = {
    'sensor_filter': {'plant/gage_voltage': 'plant'},
    'frequency_estimator': {'sensor/feedback': 'sensor_filter'},
    'saturation_controller': {'sensor/feedback': 'sensor_filter',
                              'estimator/frequency': 'frequency_estimator'},
    'actuator_driver': {'controller/command': 'saturation_controller'},
    'plant': {},
}
"""Input topics of each executable and the executable that publishes them."""


@dataclass(frozen=True)
class NodeSpec:
    """One node of a graph: executable, namespace and remappings."""

    exe: str
    namespace: str = '/'
    remaps: tuple = field(default=())

    @property
    def key(self) -> str:
        """Fully qualified name without the leading slash ('plant', 'mode1/...')."""
        ns = self.namespace.strip('/')
        return f'{ns}/{self.exe}' if ns else self.exe


def graph_specs(params: dict) -> list:
    """The nodes an experiment's parameter file describes.

    Every top-level key naming an executable (``plant``, ``/mode2/actuator_driver``)
    is one node, in that key's namespace; each of the five executables that has
    no key runs once in the root namespace. A namespaced node whose input's
    producer has no instance in the same namespace reads that input from the
    root namespace (``sensor/feedback:=/sensor/feedback``): that is how two
    controllers in ``/mode1`` and ``/mode2`` share one strain gage.

    A node's entry may also list explicit remappings, ``FROM:=TO`` strings under
    ``remappings`` next to its parameters (read here, not declared by the node;
    rcl's parameter files have no other place for them)::

        frequency_estimator:
          ros__parameters:
            remappings: ['sensor/feedback:=plant/base_acceleration']
            hysteresis: 0.5

    They come first, in the given order, and an explicitly remapped input is not
    redirected to the root namespace.
    """
    specs = {}
    for key, entry in params.items():
        if key == '/**':
            continue
        parts = key.strip('/').split('/')
        if parts[-1] in EXECUTABLES:
            ns = '/' + '/'.join(parts[:-1])
            specs[(parts[-1], ns)] = _explicit_remaps(key, entry)
    for exe in EXECUTABLES:
        if not any(e == exe for e, _ in specs):
            specs[(exe, '/')] = ()
    out = []
    for (exe, ns), explicit in specs.items():
        remaps = list(explicit)
        mapped = {r.split(':=')[0] for r in explicit}
        if ns != '/':
            for topic, producer in INPUTS[exe].items():
                if (producer, ns) not in specs and topic not in mapped:
                    remaps.append(f'{topic}:=/{topic}')
        out.append(NodeSpec(exe, ns, tuple(remaps)))
    order = list(EXECUTABLES)
    return sorted(out, key=lambda s: (order.index(s.exe), s.namespace))


def _explicit_remaps(key: str, entry) -> tuple:
    """The ``remappings`` list of one node entry, checked (``FROM:=TO`` strings)."""
    params = (entry or {}).get('ros__parameters', {}) if isinstance(entry, dict) else {}
    remaps = params.get('remappings', ())
    if isinstance(remaps, str):
        remaps = [remaps]
    out = []
    for remap in remaps or ():
        src, sep, dst = str(remap).partition(':=')
        if not (sep and src.strip() and dst.strip()) or ':=' in dst:
            raise ValueError(f'{key}: remappings entries must read FROM:=TO, got {remap!r}')
        out.append(f'{src.strip()}:={dst.strip()}')
    return tuple(out)


OUTPUTS = {
    'plant': ('plant/gage_voltage', 'plant/base_acceleration'),
    'sensor_filter': ('sensor/strain', 'sensor/feedback'),
    'frequency_estimator': ('estimator/frequency',),
    'saturation_controller': ('controller/state', 'controller/command'),
    'actuator_driver': ('actuator/voltage',),
}
"""Float64 topics each executable publishes (relative names)."""


def published_topics(specs, structure='plate'):
    """Fully qualified Float64 topics of a graph: (per-sample topics, event topics)."""
    samples, events = [], []
    for spec in specs:
        ns = spec.namespace.rstrip('/')
        outs = OUTPUTS[spec.exe] + (('plant/tip_acceleration',)
                                    if spec.exe == 'plant' and structure == 'beam' else ())
        for topic in outs:
            full = f'{ns}/{topic}'
            (events if spec.exe == 'frequency_estimator' else samples).append(full)
    return samples, events


def consumers(specs) -> dict:
    """Fully qualified topic -> number of graph nodes subscribing to it."""
    out = {}
    for spec in specs:
        ns = spec.namespace.rstrip('/')
        remap = dict(r.split(':=') for r in spec.remaps)
        for topic in INPUTS[spec.exe]:
            target = remap.get(topic, topic)
            full = target if target.startswith('/') else f'{ns}/{target}'
            out[full] = out.get(full, 0) + 1
    return out


def node_class(exe: str):
    """The node class behind executable ``exe``."""
    try:
        module, cls = EXECUTABLES[exe].split(':')
    except KeyError:
        raise ValueError(f'unknown executable {exe!r}; one of {", ".join(EXECUTABLES)}')
    return getattr(importlib.import_module(module), cls)


def node_args(params_file=None, overrides=(), namespace=None, remaps=()):
    """``--ros-args`` list for one node: params file, -p overrides, remaps."""
    args = ['--ros-args']
    if params_file:
        args += ['--params-file', str(params_file)]
    for name, value in overrides:
        args += ['-p', f'{name}:={value}']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    for remap in remaps:
        args += ['-r', remap]
    return args


def create_nodes(context, params_file, overrides=None, exes=tuple(EXECUTABLES),
                 intra_process=True, bus=None, specs=None):
    """Instantiate the nodes in ``context``; return {spec.key: node}.

    ``specs`` (see :func:`graph_specs`) default to one node per executable
    in ``exes``, in the root namespace; root nodes are keyed by their
    executable name ('plant'), namespaced ones by 'ns/exe'.

    ``overrides`` maps exe -> [(param, value), ...] (parameter overrides,
    which take precedence over the params file). With ``intra_process`` the
    nodes share an :class:`~plate_saturation.nodes.common.IntraProcessBus`
    (pass ``bus`` to supply your own, e.g. with a recording tap); without it
    every hop goes through DDS.
    """
    from rclpy.parameter import Parameter
    from .nodes.common import IntraProcessBus
    overrides = overrides or {}
    if intra_process and bus is None:
        bus = IntraProcessBus()
    if specs is None:
        specs = [NodeSpec(exe) for exe in exes]
    nodes = {}
    try:
        for spec in specs:
            cls = node_class(spec.exe)
            nodes[spec.key] = cls(
                context=context, use_global_arguments=False,
                cli_args=node_args(params_file, remaps=spec.remaps),
                namespace=spec.namespace,
                parameter_overrides=[Parameter(n, value=v)
                                     for n, v in overrides.get(spec.key, ())],
                intra_process_bus=bus if intra_process else None)
    except Exception:
        for node in nodes.values():
            node.destroy_node()
        raise
    return nodes
