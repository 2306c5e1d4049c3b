"""The body's state as the messages every ROS viewer reads: ``sensor_msgs/JointState`` on
``/joint_states`` and ``tf2_msgs/TFMessage`` on ``/tf`` and ``/tf_static``, so the URDF
on ``/robot_description`` is shown moving (Foxglove's 3D panel, RViz), live or from a bag.

The high-rate messages are built once as CDR bytes and patched in place: only the stamps
and numbers change between samples.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from hopper_sim.body.body_state import BodyState, Frame
from hopper_sim.wire.cdr_templates import JointStateCdr, TFMessageCdr


def _transform(frame: Frame) -> TransformStamped:
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = frame.parent, frame.child
    _set(t, frame)
    return t


def _set(t: TransformStamped, frame: Frame) -> None:
    tr, rot = t.transform.translation, t.transform.rotation
    tr.x, tr.y, tr.z = frame.xyz
    rot.x, rot.y, rot.z, rot.w = frame.quat


class BodyStateMessages:
    """JointState and TFMessage for the body's states, in the joint order ``joint_names``
    and the frame order ``frame_pairs`` (``BodyFrames``' (parent, child) pairs), as CDR
    bytes to publish (``wire.cdr``: the names and frame pairs never change, so only
    the numbers are written; byte for byte what rclpy would serialize)."""

    def __init__(self, joint_names: list[str], frame_pairs: list[tuple[str, str]]):
        self.joints = JointStateCdr(joint_names)
        self.tf = TFMessageCdr(frame_pairs)

    def joint_state(self, state: BodyState) -> bytes:
        return self.joints.encode(state.stamp_ns, state.position, state.velocity, state.effort)

    def transforms(self, state: BodyState) -> bytes:
        """``state``'s frames, which are ``frame_pairs``' (tested: checking the pairs at
        every state cost ~1.5 us of ~6)."""
        return self.tf.encode(state.stamp_ns, state.frames)

    @staticmethod
    def static_transforms(frames: list[Frame], stamp: Time) -> TFMessage:
        msg = TFMessage(transforms=[_transform(f) for f in frames])
        for t in msg.transforms:
            t.header.stamp = stamp
        return msg
