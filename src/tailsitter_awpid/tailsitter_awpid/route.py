"""A waypoint route as a flyable path: straight legs joined by circular arcs (fillets).

Horizontal NED (north, east) in m; courses chi in rad from north toward east. A corner at
waypoint i with turn angle Delta (the change of course, + right) and radius R becomes an arc
tangent to both legs, starting R tan(|Delta| / 2) before the waypoint and ending as far after
it. :func:`route_problems` says why a route cannot be flown (a turn tighter than the bank
limit allows: R < V^2 / (g tan(bank_max)); corners whose arcs overlap; a reversal at one
point); :class:`PathTracker` follows the path segment by segment and gives, at each
position, the cross-track error, the path's course and curvature and the distance to go.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .attitude import wrap_angle


@dataclass(frozen=True)
class Segment:
    """A line from ``start`` along ``course`` (rad), or an arc about ``center`` of ``radius``
    turning ``sign`` (+1 right, -1 left) from the radial angle ``angle0``; ``length`` m."""

    kind: str  # "line" | "arc"
    start: tuple[float, float]
    course: float
    length: float
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    sign: float = 0.0
    angle0: float = 0.0  # rad, atan2(east, north) of start - center


@dataclass(frozen=True)
class PathPoint:
    """Where the vehicle is relative to the path: ``cross_track`` (m, + right of the path),
    ``along`` (m from the segment's start), ``course`` and ``curvature`` (1/m, + right) of the
    path there, ``nearest`` the nearest path point (NED north, east)."""

    cross_track: float
    along: float
    course: float
    curvature: float
    nearest: tuple[float, float]


def _course(a, b) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _corners(points, radii):
    """(turn angle, tangent distance) at each interior point."""
    out = []
    for i in range(1, len(points) - 1):
        delta = wrap_angle(_course(points[i], points[i + 1]) - _course(points[i - 1], points[i]))
        out.append((delta, radii[i] * math.tan(abs(delta) / 2.0) if abs(delta) < math.radians(179.0) else math.inf))
    return out


def route_problems(waypoints, airspeed_mps: float, max_bank_rad: float, gravity: float, where: str) -> list[str]:
    """Why the route ``waypoints`` (config.Waypoint) cannot be flown at ``airspeed_mps`` with a
    bank limit ``max_bank_rad``; each message names the item under ``where``."""
    points = [(w.pn, w.pe) for w in waypoints]
    radii = [w.turn_radius_m for w in waypoints]
    problems = []
    for i in range(len(points) - 1):
        if math.dist(points[i], points[i + 1]) < 1e-6:
            return [f"{where}.waypoints.{i + 1}: same point as waypoint {i} (a leg of zero length)"]
    for i in (0, len(points) - 1):
        if radii[i] != 0.0:
            problems.append(f"{where}.waypoints.{i}.turn_radius_m: {radii[i]} m, but the route is not turned at its ends (0)")
    r_min = airspeed_mps**2 / (gravity * math.tan(max_bank_rad))
    corners = _corners(points, radii)
    for i, (delta, tangent) in enumerate(corners, start=1):
        if abs(delta) < 1e-9:
            continue
        if radii[i] < r_min:
            problems.append(f"{where}.waypoints.{i}.turn_radius_m: {radii[i]} m is tighter than the bank limit allows: "
                            f"V^2 / (g tan(max_bank_rad)) = {r_min:.2f} m at {airspeed_mps} m/s")
        if math.isinf(tangent):
            problems.append(f"{where}.waypoints.{i}: a {math.degrees(abs(delta)):.0f} deg reversal at one point; "
                            "split the turn over two waypoints")
    tangents = [0.0, *(t for _, t in corners), 0.0]
    for i in range(len(points) - 1):
        leg = math.dist(points[i], points[i + 1])
        if tangents[i] + tangents[i + 1] > leg + 1e-9:
            problems.append(f"{where}.waypoints.{i + 1}: the leg from waypoint {i} is {leg:.1f} m, shorter than its "
                            f"turns need ({tangents[i] + tangents[i + 1]:.1f} m): the arcs overlap")
    return problems


def build_path(waypoints) -> list[Segment]:
    """The segments (lines and arcs) of a route that :func:`route_problems` accepts."""
    points = [(w.pn, w.pe) for w in waypoints]
    corners = [(0.0, 0.0), *_corners(points, [w.turn_radius_m for w in waypoints]), (0.0, 0.0)]
    segments: list[Segment] = []
    for i in range(len(points) - 1):
        course = _course(points[i], points[i + 1])
        dn, de = math.cos(course), math.sin(course)
        t_in, t_out = corners[i][1], corners[i + 1][1]
        start = (points[i][0] + t_in * dn, points[i][1] + t_in * de)
        length = math.dist(points[i], points[i + 1]) - t_in - t_out
        segments.append(Segment("line", start, course, length))
        delta = corners[i + 1][0]
        if i + 1 < len(points) - 1 and abs(delta) > 1e-9:
            radius = waypoints[i + 1].turn_radius_m
            sign = 1.0 if delta > 0 else -1.0
            arc_start = (start[0] + length * dn, start[1] + length * de)
            center = (arc_start[0] - sign * de * radius, arc_start[1] + sign * dn * radius)  # right normal (-de, dn)
            angle0 = math.atan2(arc_start[1] - center[1], arc_start[0] - center[0])
            segments.append(Segment("arc", arc_start, course, radius * abs(delta), center, radius, sign, angle0))
    return segments


def locate(segment: Segment, p_ne: tuple[float, float]) -> PathPoint:
    """The position ``p_ne`` relative to one segment."""
    if segment.kind == "line":
        dn, de = math.cos(segment.course), math.sin(segment.course)
        rn, re = p_ne[0] - segment.start[0], p_ne[1] - segment.start[1]
        along = rn * dn + re * de
        return PathPoint(-rn * de + re * dn, along, segment.course, 0.0,
                         (segment.start[0] + along * dn, segment.start[1] + along * de))
    rn, re = p_ne[0] - segment.center[0], p_ne[1] - segment.center[1]
    dist = max(math.hypot(rn, re), 1e-9)
    angle = math.atan2(re, rn)
    along = segment.radius * segment.sign * wrap_angle(angle - segment.angle0)
    course = angle + segment.sign * math.pi / 2.0
    nearest = (segment.center[0] + segment.radius * rn / dist, segment.center[1] + segment.radius * re / dist)
    return PathPoint(segment.sign * (segment.radius - dist), along, course, segment.sign / segment.radius, nearest)


class PathTracker:
    """Follows a path segment by segment: :meth:`update` moves to the next segment once the
    position is past the current one's end and returns where the vehicle is on it."""

    def __init__(self, segments: list[Segment]) -> None:
        self.segments = segments
        self.index = 0
        self._after = [sum(s.length for s in segments[i + 1:]) for i in range(len(segments))]
        self.to_go_m = sum(s.length for s in segments)  # m along the path to its end

    @property
    def segment(self) -> Segment:
        return self.segments[self.index]

    def update(self, p_ne: tuple[float, float]) -> PathPoint:
        point = locate(self.segment, p_ne)
        while point.along >= self.segment.length and self.index < len(self.segments) - 1:
            self.index += 1
            point = locate(self.segment, p_ne)
        self.to_go_m = self.segment.length - point.along + self._after[self.index]
        return point
