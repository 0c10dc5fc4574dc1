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

__all__ = ['EXECUTABLES', 'node_class', 'node_args', 'create_nodes', 'LOOP_TOPICS']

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
                 intra_process=True, bus=None):
    """Instantiate the nodes in ``context``; return {exe: node}.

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
    nodes = {}
    try:
        for exe in exes:
            cls = node_class(exe)
            nodes[exe] = cls(context=context, use_global_arguments=False,
                             cli_args=node_args(params_file),
                             parameter_overrides=[Parameter(n, value=v)
                                                  for n, v in overrides.get(exe, ())],
                             intra_process_bus=bus if intra_process else None)
    except Exception:
        for node in nodes.values():
            node.destroy_node()
        raise
    return nodes
