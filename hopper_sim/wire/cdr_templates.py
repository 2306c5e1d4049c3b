"""Serialized messages built once and patched in place (no rclpy): where a type holds
strings in sequences or sequences of messages (``JointStateCdr``, ``TFMessageCdr``), for
the simulator's stream topics.

For a ``TFMessage`` of ten transforms rclpy's ``publish(msg)`` costs more than computing
the frames. Where a message's strings and sequence lengths never change (the body's joint
names and frame pairs), its CDR bytes have a fixed layout (``cdr``'s encoding), written
once here with only the stamps and numbers patched (``struct.pack_into``).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from hopper_sim.wire.cdr import ENCAPSULATION, U32

_STAMP = struct.Struct("<iI")


class CdrTemplate:
    """A CDR payload grown field by field; offsets returned for the parts to patch."""

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION)
        self.padding: list[int] = []  # offsets of the alignment bytes

    def _align(self, n: int) -> None:
        pad = -(len(self.buf) - len(ENCAPSULATION)) % n
        self.padding.extend(range(len(self.buf), len(self.buf) + pad))
        self.buf += bytes(pad)

    def stamp(self) -> int:
        """A builtin_interfaces/Time (int32 sec, uint32 nanosec): its offset."""
        self._align(4)
        off = len(self.buf)
        self.buf += bytes(_STAMP.size)
        return off

    def uint32(self, value: int) -> None:
        self._align(4)
        self.buf += U32.pack(value)

    def string(self, text: str) -> None:
        data = text.encode() + b"\x00"
        self.uint32(len(data))
        self.buf += data

    def float64s(self, n: int) -> int:
        """``n`` >= 1 consecutive float64 (one or more structs of doubles): their offset.
        (Empty sequences are not supported: ROS 2's serializer pads around them in a way
        these templates do not reproduce, and nothing here publishes one.)"""
        if n < 1:
            raise ValueError("CDR templates hold no empty float64 sequences")
        self._align(8)
        off = len(self.buf)
        self.buf += bytes(8 * n)
        return off

    def float64_sequence(self, n: int) -> int:
        self.uint32(n)
        return self.float64s(n)


def _set_stamp(buf: bytearray, off: int, stamp_ns: int) -> None:
    _STAMP.pack_into(buf, off, *divmod(stamp_ns, 1_000_000_000))


class JointStateCdr:
    """sensor_msgs/JointState with fixed joint ``names`` (position rad, velocity rad/s,
    effort N m)."""

    def __init__(self, names: Sequence[str], frame_id: str = ""):
        t = CdrTemplate()
        self._stamp = t.stamp()
        t.string(frame_id)
        t.uint32(len(names))
        for name in names:
            t.string(name)
        self._offsets = [t.float64_sequence(len(names)) for _ in range(3)]
        self._pack = struct.Struct(f"<{len(names)}d").pack_into
        self.buf, self.padding = t.buf, t.padding

    def encode(self, stamp_ns: int, position, velocity, effort) -> bytes:
        _set_stamp(self.buf, self._stamp, stamp_ns)
        for off, values in zip(self._offsets, (position, velocity, effort), strict=True):
            self._pack(self.buf, off, *values)
        return bytes(self.buf)


class TFMessageCdr:
    """tf2_msgs/TFMessage of fixed (parent, child) frame pairs; each transform's
    translation (m) and rotation (quaternion x, y, z, w) patched."""

    def __init__(self, pairs: Sequence[tuple[str, str]]):
        if not pairs:
            raise ValueError("a TFMessage template needs at least one frame pair")
        t = CdrTemplate()
        t.uint32(len(pairs))
        offsets = []
        for parent, child in pairs:
            stamp = t.stamp()
            t.string(parent)
            t.string(child)
            offsets.append((stamp, t.float64s(7)))
        self.buf, self.padding = t.buf, t.padding
        # Everything from the first stamp on as one struct: per transform its stamp, the
        # fixed bytes up to its numbers (the frame ids, the padding) and its 7 numbers
        # (one pack of ~100 values: ten transforms in ~2.7 us, ~3.1 with two packs each).
        self._head = bytes(t.buf[: offsets[0][0]])
        self._fixed = [bytes(t.buf[stamp + _STAMP.size : values]) for stamp, values in offsets]
        layout = "".join(f"iI{len(f)}s7d" for f in self._fixed)
        self._struct = struct.Struct("<" + layout)
        assert len(self._head) + self._struct.size == len(t.buf)

    def encode(self, stamp_ns: int, transforms) -> bytes:
        """``transforms``: per pair, in the pairs' order, anything with its translation as
        ``xyz`` and its rotation as ``quat`` (``body.body_state.Frame``)."""
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        values: list = []
        for fixed, t in zip(self._fixed, transforms, strict=True):
            values += (sec, nsec, fixed, *t.xyz, *t.quat)
        return self._head + self._struct.pack(*values)
