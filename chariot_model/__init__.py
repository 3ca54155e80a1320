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
The robot model of Chariot 3, ROS-free: the bottom layer every other package stands on.

Geometry from Table 1 (:mod:`.geometry`), leg kinematics (:mod:`.kinematics`), the joint
control law (:mod:`.joint_control`), the URDF (:mod:`.urdf`), the foot-target contract and
wheel kinematics (:mod:`.feet`, :mod:`.wheels`), planar odometry (:mod:`.odometry`), the IMU
model and quaternion angles (:mod:`.imu`), the parameter-file reader and schema
(:mod:`.params_file`, :mod:`.schema`), the installed data files (:mod:`.resources`), and
wheel mode: the URDF's mass properties (:mod:`.mass_properties`), the balance law
(:mod:`.balance`) and the mode machine with the kickstand (:mod:`.modes`).

May import: the standard library, numpy, PyYAML and scipy (:mod:`.balance`'s Riccati
solver).  Never another ``chariot_*`` package, never rclpy.
"""
