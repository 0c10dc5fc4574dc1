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
"""``ros2 launch`` support: one LaunchDescription per experiment config.

Needs ``launch`` and ``launch_ros`` (full ROS 2 installs; they are not on
PyPI). Each node of the experiment's graph (:func:`plate_saturation.graph.graph_specs`:
namespaces and remappings included) becomes a ``launch_ros`` Node in its own
process with the config as its parameter file.
"""

import os

__all__ = ['experiment_launch_description']


def experiment_launch_description(experiment: str):
    """LaunchDescription for ``config/EXPERIMENT.yaml`` (``config:=FILE`` overrides)."""
    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node
    import yaml
    from .graph import graph_specs
    default = os.path.join(get_package_share_directory('plate_saturation'), 'config',
                           f'{experiment}.yaml')
    with open(default) as f:
        specs = graph_specs(yaml.safe_load(f))
    config = LaunchConfiguration('config')
    nodes = []
    for spec in specs:
        remaps = [tuple(r.split(':=')) for r in spec.remaps]
        nodes.append(Node(package='plate_saturation', executable=spec.exe, name=spec.exe,
                          namespace=spec.namespace, parameters=[config],
                          remappings=remaps, output='screen'))
    return LaunchDescription(
        [DeclareLaunchArgument('config', default_value=default,
                               description='experiment parameter file')] + nodes)
