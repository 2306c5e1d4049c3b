"""CDR as the middleware carries it (no rclpy): messages packed from their field values
(``packer``: the tip state, the reading's pose and rotor state, the trial status, the
live metrics, the rotor command, the ASM state), serialized messages built once and
patched in place where a type holds strings in sequences or sequences of messages
(``JointStateCdr``, ``TFMessageCdr``), made canonical from rclpy's serialization
(``canonical``), packed from and read from message objects and bytes (``encoder``,
``reader``). Used by the simulator's and the controllers' nodes, by the composed
process's intra-process delivery and by the recorder.

rclpy's ``publish(msg)`` converts the Python message to C and serializes it at every
call; for a ``TFMessage`` of ten transforms that costs more than computing the frames.
So the nodes publish bytes (``Publisher.publish(bytes)``, which rclpy passes to the
middleware unchanged): where a message's strings and sequence lengths never change (the
body's joint names and frame pairs), its CDR bytes have a fixed layout, written once
here with only the stamps and numbers patched (``struct.pack_into``).

Encoding: ROS 2's CDR, little endian (encapsulation 00 01 00 00), each primitive aligned
to its size from the start of the payload after those four bytes; strings as a uint32
length (NUL included) and their bytes with a NUL. Alignment padding is written as zeros
(rclpy's serializer leaves whatever its buffer held there; readers skip it). Tested against
``rclpy.serialization.serialize_message`` of the same message: the same length and the
same bytes everywhere but the padding, and rclpy reads back every field.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

_HEADER = b"\x00\x01\x00\x00"
# a std_msgs/Header's fields, as ``field_names`` names them (the start of most messages)
HEADER_FIELDS = ("header.stamp.sec", "header.stamp.nanosec", "header.frame_id")
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")


class CdrTemplate:
    """A CDR payload grown field by field; offsets returned for the parts to patch."""

    def __init__(self):
        self.buf = bytearray(_HEADER)
        self.padding: list[int] = []  # offsets of the alignment bytes

    def _align(self, n: int) -> None:
        pad = -(len(self.buf) - len(_HEADER)) % n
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
        self.buf += _U32.pack(value)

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


# ---------------------------------------------------------------- any message type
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
    pad = -(pos - len(_HEADER)) % n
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
            return pos + 4 + _U32.unpack_from(buf, pos)[0]

        return string
    if isinstance(slot_type, d.NamespacedType):
        return _message_walker(_message_class(slot_type))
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
            n = _U32.unpack_from(buf, pos)[0]
            pos += 4
        if size:  # primitives: one alignment, no gaps between them; none when empty
            return _align(buf, pos, size) + n * size if n else pos
        for _ in range(n):
            pos = each(buf, pos)
        return pos

    return sequence


def _message_class(namespaced):
    import importlib

    return getattr(importlib.import_module(".".join(namespaced.namespaces)), namespaced.name)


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
    end = _message_walker(msg_type)(buf, len(_HEADER))
    if end > len(buf):
        raise ValueError(f"not a CDR payload of {msg_type.__name__}: it ends early")
    del buf[end:]
    buf += bytes(-len(buf) % 4)
    return bytes(buf)


# ---------------------------------------------------------------- fast canonical encoding
# ``canonical(serialize_message(msg))`` costs ~10-30 us a message here (rclpy converts the
# message to C field by field, then the walker above runs in Python): ~0.1 ms a control
# period composed, for messages whose layout is fixed but for their strings' and
# sequences' lengths. ``encoder(cls)`` packs such a message with one ``struct`` call: a
# function generated from the type's fields reads them, and a ``struct.Struct`` per
# combination of those lengths (cached) writes the canonical bytes, padding zeroed.
_STRUCT_CHAR = {
    "boolean": "?", "int8": "b", "uint8": "B", "int16": "h", "uint16": "H", "int32": "i",
    "uint32": "I", "float": "f", "int64": "q", "uint64": "Q", "double": "d",
}  # fmt: skip


def _leaves(cls, expr: str) -> list[tuple]:
    """The fields of ``cls`` in wire order, flattened: (kind, expression, detail)."""
    from rosidl_parser import definition as d

    if not cls.SLOT_TYPES:  # its hidden uint8 (see _message_walker): left to rclpy
        raise TypeError(f"no fast encoding for {cls.__name__}, a type with no fields")
    out = []
    for name, slot in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES, strict=True):
        e = f"{expr}.{name}"
        if isinstance(slot, d.BasicType) and slot.typename in _STRUCT_CHAR:
            out.append(("basic", e, _STRUCT_CHAR[slot.typename]))
        elif isinstance(slot, d.UnboundedString | d.BoundedString):
            out.append(("string", e, None))
        elif isinstance(slot, d.NamespacedType):
            out += _leaves(_message_class(slot), e)
        elif isinstance(slot, d.Array | d.AbstractSequence) and (
            isinstance(slot.value_type, d.BasicType) and slot.value_type.typename in _STRUCT_CHAR
        ):
            char = _STRUCT_CHAR[slot.value_type.typename]
            if isinstance(slot, d.Array):
                out.append(("array", e, (char, slot.size)))
            else:
                out.append(("sequence", e, (char, None)))
        else:
            raise TypeError(f"no fast encoding for {slot!r}")
    return out


def _layout(leaves, lengths) -> struct.Struct:
    """The ``struct`` of a message whose strings (NUL included) and sequences have
    ``lengths``, in the order they come."""
    fmt, pos, it = ["<4s"], 0, iter(lengths)

    def put(char: str, count: int = 1) -> None:
        nonlocal pos
        size = struct.calcsize("<" + char)
        pad = -pos % size
        fmt.append(f"{pad}x{count}{char}" if pad else f"{count}{char}")
        pos += pad + count * size

    for kind, _e, detail in leaves:
        if kind == "basic":
            put(detail)
        elif kind == "string":
            n = next(it)
            put("I")
            fmt.append(f"{n}s")
            pos += n
        elif kind == "array":
            put(detail[0], detail[1])
        else:
            n = next(it)
            put("I")
            if n:
                put(detail[0], n)
    fmt.append(f"{-pos % 4}x")
    return struct.Struct("".join(fmt))


def _encoder_source(leaves, params: str = "m") -> str:
    """Python source of ``encode(<params>)``: reads the fields (the leaves' expressions),
    looks up the layout, packs."""
    lines, args, keys = [f"def encode({params}):"], ["_HEADER"], []
    for i, (kind, e, _detail) in enumerate(leaves):
        if kind == "basic":
            args.append(e)
        elif kind == "string":
            lines.append(f"    s{i} = {e}.encode()")
            keys.append(f"len(s{i}) + 1")
            args += [f"len(s{i}) + 1", f"s{i}"]  # struct pads the NUL
        elif kind == "array":
            args.append(f"*{e}")
        else:
            lines.append(f"    q{i} = {e}")
            keys.append(f"len(q{i})")
            args += [f"len(q{i})", f"*q{i}"]
    key = f"({', '.join(keys)},)" if keys else "()"
    lines += [
        f"    key = {key}",
        "    s = _cache.get(key)",
        "    if s is None:",
        "        s = _cache[key] = _layout(_leaves_of, key)",
        f"    return s.pack({', '.join(args)})",
    ]
    return "\n".join(lines)


_ENCODERS: dict[type, object] = {}


def encoder(cls):
    """``encode(msg) -> bytes``: the canonical CDR of a ``cls`` message, or None if its
    type has fields this does not pack (sequences of messages, wide strings, bytes):
    those go through ``canonical(serialize_message(msg), cls)``."""
    if cls not in _ENCODERS:
        try:
            leaves = _leaves(cls, "m")
        except TypeError:
            _ENCODERS[cls] = None
            return None
        scope = {"_HEADER": _HEADER, "_cache": {}, "_layout": _layout, "_leaves_of": leaves}
        exec(_encoder_source(leaves), scope)  # noqa: S102 - source built from the type's fields
        _ENCODERS[cls] = scope["encode"]
    return _ENCODERS[cls]


def packer(cls, fields: Sequence[str]):
    """``pack(*values) -> bytes``: the canonical CDR of a ``cls`` message (as ``encoder``
    makes it) from its field values, without building the message: ~0.3 us for a
    TrialStatus, against ~6 us to build the object and pack it; ~0.5 us for a TipState,
    against ~1 us patching a template. ``fields``: the dotted names the caller passes the
    values in, which must be ``field_names(cls)`` (RuntimeError if the type's definition
    changed under its callers). Strings as str, arrays and sequences as sequences of
    numbers. ``struct`` refuses an integer out of its type's range (``struct.error``); what
    rclpy's setters check and this does not: a bool field takes any value's truth, a float
    field an int, and the bounds of bounded strings and sequences. TypeError for a type
    ``encoder`` cannot pack."""
    leaves = _leaves(cls, "m")
    if list(fields) != _names(leaves):
        raise RuntimeError(f"{cls.__name__}'s fields are {_names(leaves)}, not {list(fields)}")
    params = [f"v{i}" for i in range(len(leaves))]
    by_value = [(kind, v, detail) for (kind, _e, detail), v in zip(leaves, params, strict=True)]
    scope = {"_HEADER": _HEADER, "_cache": {}, "_layout": _layout, "_leaves_of": leaves}
    exec(_encoder_source(by_value, ", ".join(params)), scope)  # noqa: S102 - from the type
    return scope["encode"]


def _reader_source(leaves, wanted: list[str]) -> str:
    """Python source of ``read(d)``: walks the payload up to the last wanted field."""
    where = {name: i for i, name in enumerate(_names(leaves))}
    missing = [w for w in wanted if w not in where]
    if missing:
        raise KeyError(f"no field(s) {missing}")
    last = max(where[w] for w in wanted)
    lines = ["def read(d):", "    pos = 4"]
    names = {where[w]: f"v{where[w]}" for w in wanted}

    def align(size: int) -> None:
        if size > 1:
            lines.append(f"    pos += -(pos - 4) % {size}")

    for i, (kind, _e, detail) in enumerate(leaves[: last + 1]):
        if kind == "basic":
            size = struct.calcsize("<" + detail)
            align(size)
            if i in names:
                lines.append(f"    {names[i]} = _unpack('<{detail}', d, pos)[0]")
            lines.append(f"    pos += {size}")
        elif kind == "string":
            align(4)
            lines.append("    n = _unpack('<I', d, pos)[0]")
            if i in names:
                # as rclpy reads it: up to the first NUL, bad UTF-8 replaced (a stranger's
                # name must not raise in a subscription's callback)
                lines.append(
                    f"    {names[i]} = bytes(d[pos + 4 : pos + 3 + n])"
                    ".split(b'\\0', 1)[0].decode(errors='replace')"
                )
            lines.append("    pos += 4 + n")
        elif kind == "array":
            char, n = detail
            size = struct.calcsize("<" + char)
            align(size)
            if i in names:
                lines.append(f"    {names[i]} = _unpack('<{n}{char}', d, pos)")
            lines.append(f"    pos += {n * size}")
        else:
            size = struct.calcsize("<" + detail[0])
            align(4)
            lines.append("    n = _unpack('<I', d, pos)[0]")
            lines.append("    pos += 4")
            lines.append(f"    if n: pos += -(pos - 4) % {size}")
            if i in names:
                lines.append(f"    {names[i]} = _unpack(f'<{{n}}{detail[0]}', d, pos)")
            lines.append(f"    pos += n * {size}")
    lines.append(f"    return ({', '.join(names[where[w]] for w in wanted)},)")
    return "\n".join(lines)


def field_names(cls) -> list[str]:
    """The dotted names of ``cls``'s basic, string, array and sequence fields, in the
    order CDR carries them (what ``reader`` can read)."""
    return _names(_leaves(cls, "m"))


def _names(leaves) -> list[str]:
    return [e.removeprefix("m.") for _kind, e, _detail in leaves]


def reader(cls, fields: Sequence[str]):
    """``read(data) -> tuple``: the values of ``fields`` (dotted names of ``cls``'s basic
    fields, e.g. ``header.stamp.sec``) from its CDR bytes, reading nothing past the last
    of them: ~1 us against ~10 us for ``deserialize_message`` (which builds the whole
    message object). Strings as str, arrays and sequences as tuples."""
    leaves = _leaves(cls, "m")  # TypeError for a type it cannot walk
    scope = {"_unpack": struct.unpack_from}
    exec(_reader_source(leaves, list(fields)), scope)  # noqa: S102 - built from the type
    return scope["read"]
