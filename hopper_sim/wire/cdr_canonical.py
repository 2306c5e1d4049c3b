"""rclpy's serialization made canonical (no rclpy): ``canonical`` turns the bytes of
``serialize_message`` of any message type into what the middleware carries (``cdr``'s
encoding), for the composed process's intra-process delivery, the markers and the tests.
"""

from __future__ import annotations

from hopper_sim.wire.cdr import ENCAPSULATION, U32, message_class

# rclpy's ``serialize_message`` (rmw_serialize) differs from what the middleware carries
# in two ways: its buffer is sized by an estimate that counts the alignment an empty
# sequence of 8-byte values could need, so it can end in up to 8 bytes past the message
# per such sequence, and alignment gaps keep whatever the buffer held. Fast DDS sends the
# message's own length, zero-padded to a multiple of 4. ``canonical`` turns the first into
# the second by walking the payload with the type's layout (rosidl's SLOT_TYPES).
# (wchar, wstring, long double: no layout here; no type of the graph has them)
_BASIC_SIZE = {
    "boolean": 1, "octet": 1, "char": 1, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "float": 4, "int64": 8, "uint64": 8, "double": 8,
}  # fmt: skip
_ZEROS = bytes(8)


def _align(buf: bytearray, pos: int, n: int) -> int:
    pad = -(pos - len(ENCAPSULATION)) % n
    if pad:
        buf[pos : pos + pad] = _ZEROS[:pad]
    return pos + pad


def _walker(slot_type):
    """fn(buf, pos) -> pos after the value of ``slot_type`` at ``pos``, its gaps zeroed."""
    from rosidl_parser import definition as d

    if isinstance(slot_type, d.BasicType) and slot_type.typename in _BASIC_SIZE:
        size = _BASIC_SIZE[slot_type.typename]
        return lambda buf, pos: _align(buf, pos, size) + size
    if isinstance(slot_type, d.AbstractString):

        def string(buf, pos):
            pos = _align(buf, pos, 4)
            return pos + 4 + U32.unpack_from(buf, pos)[0]

        return string
    if isinstance(slot_type, d.NamespacedType):
        return _message_walker(message_class(slot_type))
    if isinstance(slot_type, d.Array | d.AbstractSequence):
        return _sequence_walker(slot_type, isinstance(slot_type, d.Array))
    raise TypeError(f"no CDR layout for {slot_type!r}")


def _sequence_walker(slot_type, fixed: bool):
    from rosidl_parser import definition as d

    value = slot_type.value_type
    size = _BASIC_SIZE.get(value.typename) if isinstance(value, d.BasicType) else None
    each = None if size else _walker(value)  # TypeError for a type with no layout here

    def sequence(buf, pos):
        if fixed:
            n = slot_type.size
        else:
            pos = _align(buf, pos, 4)
            n = U32.unpack_from(buf, pos)[0]
            pos += 4
        if size:  # primitives: one alignment, no gaps between them; none when empty
            return _align(buf, pos, size) + n * size if n else pos
        for _ in range(n):
            pos = each(buf, pos)
        return pos

    return sequence


_WALKERS: dict[type, object] = {}


def _message_walker(cls):
    if cls not in _WALKERS:
        # a type with no fields (std_msgs/Empty) carries one uint8: rosidl's
        # structure_needs_at_least_one_member, which its Python class does not list
        members = [_walker(t) for t in cls.SLOT_TYPES] or [lambda buf, pos: pos + 1]

        def message(buf, pos):
            for member in members:
                pos = member(buf, pos)
            return pos

        _WALKERS[cls] = message
    return _WALKERS[cls]


def canonical(data: bytes, msg_type) -> bytes:
    """``data`` (a CDR payload of ``msg_type``) as the middleware carries it: alignment
    gaps zeroed, cut at the message's end and zero-padded to a multiple of 4."""
    buf = bytearray(data)
    end = _message_walker(msg_type)(buf, len(ENCAPSULATION))
    if end > len(buf):
        raise ValueError(f"not a CDR payload of {msg_type.__name__}: it ends early")
    del buf[end:]
    buf += bytes(-len(buf) % 4)
    return bytes(buf)
