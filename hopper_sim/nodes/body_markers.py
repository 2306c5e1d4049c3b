"""The robot's body as a ``visualization_msgs/MarkerArray`` (foot, beam, motor, rotating
mass) so a viewer shows it moving, live or from a bag, without TF.

The message is built once and updated in place: a Jazzy ``Marker`` carries a texture,
a mesh file and a dozen more nested fields, and constructing four of them cost ~0.4 ms
per array here, more than the publishing; only stamps and points change. The simulator
publishes its CDR bytes (``encode``): serializing the array took ~157 us a message (rclpy,
made canonical), patching its stamps and 18 points into a template a few us.
"""

from __future__ import annotations

import struct

import pybullet as pb
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Vector3
from visualization_msgs.msg import Marker, MarkerArray

from hopper_sim.body.physics import HopperPhysics
from hopper_sim.body.robot_description import contact_points_foot_frame
from hopper_sim.body.robot_params import RobotParams

_IDENTITY = (0.0, 0.0, 0.0, 1.0)
# (id, type, points, scale m, rgba): foot bars as line pairs, beam as a strip, balls
_LAYOUT = (
    (0, Marker.LINE_LIST, 6, 0.02, (0.35, 0.35, 0.4, 1.0)),  # G1-G2, G3-G4, the connector
    (1, Marker.LINE_STRIP, 10, 0.012, (0.8, 0.8, 0.85, 1.0)),  # 8 segments, tip, motor
    (2, Marker.SPHERE_LIST, 1, 0.03, (0.15, 0.15, 0.15, 1.0)),  # motor body
    (3, Marker.SPHERE_LIST, 1, 0.016, (0.85, 0.2, 0.1, 1.0)),  # rotating mass
)


class BodyMarkers:
    def __init__(self, robot: RobotParams, physics: HopperPhysics, frame_id: str = "world"):
        self.robot, self.physics = robot, physics
        self.g_foot = [tuple(map(float, g)) for g in contact_points_foot_frame(robot)]
        self.msg = MarkerArray()
        markers = []
        for mid, mtype, n_points, scale, rgba in _LAYOUT:
            m = Marker(id=mid, type=mtype, action=Marker.ADD, ns="hopper")
            m.header.frame_id = frame_id
            m.pose.orientation.w = 1.0
            m.scale = Vector3(x=scale, y=scale, z=scale)
            m.color.r, m.color.g, m.color.b, m.color.a = rgba
            m.points = [Point() for _ in range(n_points)]
            markers.append(m)
        self.msg.markers = markers
        self._points = [m.points for m in markers]
        self._template()

    def _template(self) -> None:
        """The array's canonical CDR bytes and where its stamps and points are in them: each
        stamp and point set to a value of its own, serialized, and looked up (once each)."""
        from rclpy.serialization import serialize_message

        from hopper_sim.common.cdr import canonical

        stamps, points = [], []
        for i, m in enumerate(self.msg.markers):
            m.header.stamp = Time(sec=2_000_000_000 + i, nanosec=999_000_000 + i)
            stamps.append(struct.pack("<iI", m.header.stamp.sec, m.header.stamp.nanosec))
            for p in m.points:
                k = len(points) + 1
                p.x, p.y, p.z = 1e300 / k, -1e299 / k, 3e298 / k
                points.append(struct.pack("<3d", p.x, p.y, p.z))
        data = canonical(serialize_message(self.msg), MarkerArray)

        def offset(pattern: bytes) -> int:
            at = data.find(pattern)
            if at < 0 or data.find(pattern, at + 1) >= 0:
                raise RuntimeError("marker template: a patched field is not where it is unique")
            return at

        self._stamp_at = [offset(st) for st in stamps]
        self._point_at = [offset(pt) for pt in points]
        self._buf = bytearray(data)

    def encode(self, stamp_ns: int, poses: list | None = None) -> bytes:
        """The array as CDR bytes, stamped ``stamp_ns`` (ns), for the body in ``poses``
        (``HopperPhysics.link_poses()`` at that instant: a tip sample's; None: now)."""
        buf, pack = self._buf, struct.pack_into
        sec_nsec = divmod(stamp_ns, 1_000_000_000)
        for at in self._stamp_at:
            pack("<iI", buf, at, *sec_nsec)
        xyz = (p for points in self._coords(poses) for p in points)
        for at, (x, y, z) in zip(self._point_at, xyz, strict=True):
            pack("<3d", buf, at, x, y, z)
        return bytes(buf)

    def update(self, stamp: Time, poses: list | None = None) -> MarkerArray:
        """The array stamped ``stamp`` for the body in ``poses`` (None: now)."""
        coords = self._coords(poses)
        for m, points, xyz in zip(self.msg.markers, self._points, coords, strict=True):
            m.header.stamp = stamp
            for p, (x, y, z) in zip(points, xyz, strict=True):
                p.x, p.y, p.z = float(x), float(y), float(z)
        return self.msg

    def _coords(self, poses: list | None) -> tuple[list, ...]:
        """Each marker's points (m, world frame) for the body in ``poses`` (None: now)."""
        poses = self.physics.link_poses() if poses is None else poses
        foot_pos, foot_orn = poses[0][1], poses[0][2]
        g = [pb.multiplyTransforms(foot_pos, foot_orn, p, _IDENTITY)[0] for p in self.g_foot]
        beam = [pose[1] for pose in poses if pose[0].startswith("seg")]
        motor = next(pose for pose in poses if pose[0] == "motor")
        rotor = next(pose for pose in poses if pose[0] == "rotor")
        motor_body = pb.multiplyTransforms(
            motor[1], motor[2], (self.robot.l_o_m, 0.0, 0.0), _IDENTITY
        )[0]
        rotor_mass = pb.multiplyTransforms(
            rotor[1], rotor[2], (self.robot.l_r_m, 0.0, 0.0), _IDENTITY
        )[0]
        mid_front = [(a + b) / 2 for a, b in zip(g[0], g[1], strict=True)]
        mid_back = [(a + b) / 2 for a, b in zip(g[2], g[3], strict=True)]
        return (
            [g[0], g[1], g[2], g[3], mid_front, mid_back],
            [*beam, motor[1], motor_body],
            [motor_body],
            [rotor_mass],
        )
