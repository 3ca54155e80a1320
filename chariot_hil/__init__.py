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
HIL wiring, ROS-free: the simulated robot behind emulated joint boards on one clock.

:mod:`.lockstep` steps :mod:`chariot_sim`'s physics and :mod:`chariot_hw`'s board emulator
together.  May import chariot_model, chariot_sim and chariot_hw; never chariot_ros or rclpy.
"""
