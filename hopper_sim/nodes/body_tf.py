"""The body's state as the messages every ROS viewer reads: ``sensor_msgs/JointState`` on
``/joint_states`` and ``tf2_msgs/TFMessage`` on ``/tf`` and ``/tf_static``, so the URDF
on ``/robot_description`` is shown moving (Foxglove's 3D panel, RViz), live or from a bag.

Messages are built once and updated in place (as ``BodyMarkers`` does): only the stamps
and numbers change between samples.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from hopper_sim.body.body_state import BodyState, Frame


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
    """JointState and TFMessage for the body's states, in the joint order ``joint_names``."""

    def __init__(self, joint_names: list[str]):
        self.joints = JointState(name=list(joint_names))
        self.tf = TFMessage()

    def joint_state(self, state: BodyState, stamp: Time) -> JointState:
        m = self.joints
        m.header.stamp = stamp
        m.position, m.velocity, m.effort = state.position, state.velocity, state.effort
        return m

    def transforms(self, state: BodyState, stamp: Time) -> TFMessage:
        if len(self.tf.transforms) != len(state.frames):
            self.tf.transforms = [_transform(f) for f in state.frames]
        for t, f in zip(self.tf.transforms, state.frames, strict=True):
            t.header.stamp = stamp
            _set(t, f)
        return self.tf

    @staticmethod
    def static_transforms(frames: list[Frame], stamp: Time) -> TFMessage:
        msg = TFMessage(transforms=[_transform(f) for f in frames])
        for t in msg.transforms:
            t.header.stamp = stamp
        return msg
