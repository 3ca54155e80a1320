# Copyright 2026 Chariot contributors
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


"""
The simulated Chariot 3, ROS-free: PyBullet physics, terrain, the scenario runner and plots.

Wheel mode on the physics (the shared mode machine and balance law): :mod:`.wheel_mode`.

May import: the standard library, numpy, pybullet, matplotlib, :mod:`chariot_model` and
:mod:`chariot_gait` (the scenario runner runs the gait).  Never chariot_hw, chariot_hil,
chariot_ros or rclpy.
"""
