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
The hardware side of Chariot 3, ROS-free: CAN protocol, codec, control cycle, board emulator.

The DBC protocol and its pure codec, the bridge's control cycle and fault logic, the control
thread and an emulator of the joint boards.  May import: the standard library, numpy,
python-can, cantools and :mod:`chariot_model`.  Never chariot_gait, chariot_sim, chariot_hil,
chariot_ros or rclpy.
"""
