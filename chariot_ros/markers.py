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


"""``foot_markers`` for RViz: feet coloured by phase, workspace sectors, support polygon."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from chariot_gait.gait import GaitOutput, Phase
from chariot_gait.stability import convex_hull
from chariot_model.frames import BASE_FRAME
from chariot_model.geometry import RobotGeometry, Workspace

PHASE_COLOURS = {
    Phase.SUPPORT: (0.1, 0.8, 0.1),
    Phase.LIFT: (1.0, 0.8, 0.0),
    Phase.SWING: (0.9, 0.1, 0.1),
    Phase.PLACE: (0.2, 0.4, 1.0),
}
ARC_POINTS = 12
MODE_TEXT_HEIGHT = 0.5      # [m] above base_link: the mode's name
MODE_COLOURS = {'leg_wheel': (0.1, 0.8, 0.1), 'wheel': (0.2, 0.4, 1.0),
                'to_wheel': (1.0, 0.8, 0.0), 'to_leg_wheel': (1.0, 0.8, 0.0)}


def _colour(rgb: tuple[float, float, float], alpha: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=rgb[0], g=rgb[1], b=rgb[2], a=alpha)


def sector_outline(ws: Workspace, z: float) -> list[Point]:
    """Return the closed outline of a sector: outer arc, inner arc back, first point."""
    points = []
    for radius, forward in ((ws.r_max, True), (ws.r_min, False)):
        for k in range(ARC_POINTS + 1):
            frac = k / ARC_POINTS if forward else 1.0 - k / ARC_POINTS
            a = ws.a_min + frac * (ws.a_max - ws.a_min)
            phi = ws.zero_angle + ws.turn * a
            points.append(Point(x=ws.base_x + radius * math.cos(phi),
                                y=ws.base_y + radius * math.sin(phi), z=z))
    points.append(points[0])
    return points


class MarkerBuilder:
    """Build the MarkerArray of one gait cycle; the sector outlines are computed once."""

    def __init__(self, robot: RobotGeometry, frame: str = BASE_FRAME) -> None:
        """Precompute the static parts for ``robot``; every marker is in ``frame``."""
        self.robot = robot
        self.frame = frame
        self.ground = -robot.wheel_radius
        self._sectors = []
        for i, leg in enumerate(robot.legs):
            sector = self._marker('workspace', i, Marker.LINE_STRIP, Time())
            sector.scale.x = 0.005
            sector.color = _colour((0.6, 0.6, 0.6), 0.8)
            sector.points = sector_outline(leg.workspace, self.ground)
            self._sectors.append(sector)
        self._wheels = [(0.0, 0.5 * robot.tread), (0.0, -0.5 * robot.tread)]

    def build(self, out: GaitOutput, stamp: Time, mode: str | None = None) -> MarkerArray:
        """
        Markers of ``out``: namespaces ``feet``, ``workspace``, ``support_polygon``.

        With ``mode`` (the locomotion mode) also ``mode``: its name as text above the body.
        """
        markers = []
        for i, leg in enumerate(out.legs):
            foot = self._marker('feet', i, Marker.SPHERE, stamp)
            foot.pose.position = Point(x=leg.x, y=leg.y, z=leg.z + self.ground)
            foot.scale.x = foot.scale.y = foot.scale.z = 0.06
            foot.color = _colour(PHASE_COLOURS[leg.phase])
            markers.append(foot)
        for sector in self._sectors:       # static: built once, only the stamp changes
            sector.header.stamp = stamp
            markers.append(sector)
        support = list(self._wheels) + [(leg.x, leg.y) for leg in out.legs
                                        if leg.phase is Phase.SUPPORT]
        hull = convex_hull(support)
        polygon = self._marker('support_polygon', 0, Marker.LINE_STRIP, stamp)
        polygon.scale.x = 0.01
        polygon.color = _colour((0.0, 0.8, 0.8))
        polygon.points = [Point(x=float(x), y=float(y), z=self.ground) for x, y in hull]
        if polygon.points:
            polygon.points.append(polygon.points[0])
        markers.append(polygon)
        if mode is not None:
            text = self._marker('mode', 0, Marker.TEXT_VIEW_FACING, stamp)
            text.pose.position = Point(x=0.0, y=0.0, z=MODE_TEXT_HEIGHT)
            text.scale.z = 0.08
            text.color = _colour(MODE_COLOURS.get(mode, (1.0, 1.0, 1.0)))
            text.text = mode
            markers.append(text)
        return MarkerArray(markers=markers)

    def _marker(self, ns: str, marker_id: int, kind: int, stamp: Time) -> Marker:
        marker = Marker()
        marker.header.frame_id = self.frame
        marker.header.stamp = stamp
        marker.ns = ns
        marker.id = marker_id
        marker.type = kind
        marker.action = Marker.ADD
        marker.pose.orientation.w = 1.0
        marker.frame_locked = True
        return marker
