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
The two-leg-returning free gait of Sec. 2 and its creep baseline, ROS-free.

Gait settings (:mod:`.config`), the gait controller (:mod:`.gait`) and its equations
(:mod:`.trajectory`, :mod:`.timing`, :mod:`.restriction`, :mod:`.stability`).  Time and
parameters are passed in; nothing here reads a clock.

May import: the standard library and :mod:`chariot_model` (the robot geometry).  Never
chariot_sim, chariot_hw, chariot_hil, chariot_ros or rclpy.
"""
