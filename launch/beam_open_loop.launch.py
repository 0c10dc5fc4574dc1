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
"""ros2 launch plate_saturation beam_open_loop.launch.py  (thesis ch. 6 beam, full ROS 2).

Starts the five nodes, one process each, with config/beam_open_loop.yaml. The plant
starts stepping once the loop is connected (``autostart``); record with
``ros2 bag record -a`` alongside. ``config:=/path/to/other.yaml`` runs
another experiment file.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

EXECUTABLES = ('plant', 'sensor_filter', 'frequency_estimator', 'saturation_controller',
               'actuator_driver')


def generate_launch_description():
    default = os.path.join(get_package_share_directory('plate_saturation'), 'config',
                           "beam_open_loop.yaml")
    config = LaunchConfiguration('config')
    return LaunchDescription(
        [DeclareLaunchArgument('config', default_value=default,
                               description='experiment parameter file')]
        + [Node(package='plate_saturation', executable=exe, name=exe, parameters=[config],
                output='screen') for exe in EXECUTABLES])
