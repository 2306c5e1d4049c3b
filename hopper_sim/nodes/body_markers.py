"""The robot's body as a ``visualization_msgs/MarkerArray`` (foot, beam, motor, rotating
mass) so a viewer shows it moving, live or from a bag, without TF.

The message is built once and updated in place: a Jazzy ``Marker`` carries a texture,
a mesh file and a dozen more nested fields, and constructing four of them cost ~0.4 ms
per array here, more than the publishing; only stamps and points change. The simulator
publishes its CDR bytes (``encode``): serializing the array took ~157 us a message (rclpy,
made canonical); its stamps and 18 points packed into the template's bytes as one struct,
~24 us here with the points' transforms (54 us with a pack_into per field and the links
looked up by name in every sample).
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
from hopper_sim.common.contract import WORLD_FRAME

_IDENTITY = (0.0, 0.0, 0.0, 1.0)
# (id, type, points, scale m, rgba): foot bars as line pairs, beam as a strip, balls
_LAYOUT = (
    (0, Marker.LINE_LIST, 6, 0.02, (0.35, 0.35, 0.4, 1.0)),  # G1-G2, G3-G4, the connector
    (1, Marker.LINE_STRIP, 10, 0.012, (0.8, 0.8, 0.85, 1.0)),  # 8 segments, tip, motor
    (2, Marker.SPHERE_LIST, 1, 0.03, (0.15, 0.15, 0.15, 1.0)),  # motor body
    (3, Marker.SPHERE_LIST, 1, 0.016, (0.85, 0.2, 0.1, 1.0)),  # rotating mass
)


class BodyMarkers:
    def __init__(self, robot: RobotParams, physics: HopperPhysics, frame_id: str = WORLD_FRAME):
        self.robot, self.physics = robot, physics
        self._motor_offset, self._rotor_offset = (robot.l_o_m, 0.0, 0.0), (robot.l_r_m, 0.0, 0.0)
        self._links: tuple[list[int], int, int] | None = None  # made at the first poses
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

        from hopper_sim.wire.cdr_canonical import canonical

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

        stamp_at = [offset(st) for st in stamps]
        point_at = [offset(pt) for pt in points]
        # The whole array as one struct (one pack of ~60 values: ~4 us against ~22 for a
        # pack_into per stamp and point): per marker the fixed bytes up to its stamp, the
        # stamp, the fixed bytes up to its points and its points, which follow each other.
        layout, self._fixed, pos, k = "<", [], 0, 0
        for (_, _, n_points, _, _), at in zip(_LAYOUT, stamp_at, strict=True):
            first = point_at[k]
            if point_at[k : k + n_points] != [first + 24 * i for i in range(n_points)]:
                raise RuntimeError("marker template: a marker's points are not contiguous")
            self._fixed.append((data[pos:at], data[at + 8 : first]))
            layout += f"{at - pos}siI{first - at - 8}s{3 * n_points}d"
            pos, k = first + 24 * n_points, k + n_points
        self._tail = data[pos:]
        self._struct = struct.Struct(f"{layout}{len(self._tail)}s")
        assert self._struct.size == len(data)

    def encode(self, stamp_ns: int, poses: list | None = None) -> bytes:
        """The array as CDR bytes, stamped ``stamp_ns`` (ns), for the body in ``poses``
        (``HopperPhysics.link_poses()`` at that instant: a tip sample's; None: now)."""
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        values: list = []
        for (head, gap), points in zip(self._fixed, self._coords(poses), strict=True):
            values += (head, sec, nsec, gap)
            for point in points:
                values += point
        return self._struct.pack(*values, self._tail)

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
        if self._links is None:  # a body lists its links in one order (link_poses)
            self._links = _link_index(poses)
        beam_at, motor_at, rotor_at = self._links
        transform = pb.multiplyTransforms
        foot_pos, foot_orn = poses[0][1], poses[0][2]
        g0, g1, g2, g3 = (transform(foot_pos, foot_orn, p, _IDENTITY)[0] for p in self.g_foot)
        motor, rotor = poses[motor_at], poses[rotor_at]
        motor_body = transform(motor[1], motor[2], self._motor_offset, _IDENTITY)[0]
        rotor_mass = transform(rotor[1], rotor[2], self._rotor_offset, _IDENTITY)[0]
        mid_front = ((g0[0] + g1[0]) / 2, (g0[1] + g1[1]) / 2, (g0[2] + g1[2]) / 2)
        mid_back = ((g2[0] + g3[0]) / 2, (g2[1] + g3[1]) / 2, (g2[2] + g3[2]) / 2)
        return (
            [g0, g1, g2, g3, mid_front, mid_back],
            [*(poses[i][1] for i in beam_at), motor[1], motor_body],
            [motor_body],
            [rotor_mass],
        )


def _link_index(poses: list) -> tuple[list[int], int, int]:
    """Where the beam's segments, the motor and the rotor are in ``link_poses``' list."""
    names = [pose[0] for pose in poses]
    return (
        [i for i, name in enumerate(names) if name.startswith("seg")],
        names.index("motor"),
        names.index("rotor"),
    )
