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
The ROS 2 nodes of Chariot: thin adapters around the ROS-free layers below.

The gait node, the sim node, the hardware bridge, chariot-hil's node, the process entry and
the launch helper, with their messages, diagnostics and parameter declarations.  Only this
package imports rclpy and the ROS message packages; it may import every other chariot_*
package.
"""
