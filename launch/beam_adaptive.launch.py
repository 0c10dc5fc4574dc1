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
"""ros2 launch plate_saturation beam_adaptive.launch.py [config:=FILE].

Starts config/beam_adaptive.yaml.

One process per node, namespaces and remappings as the config's graph says;
the plant starts once the loop is connected. Record with ros2 bag record -a.
"""

from plate_saturation.launch_description import experiment_launch_description


def generate_launch_description():
    return experiment_launch_description('beam_adaptive')
