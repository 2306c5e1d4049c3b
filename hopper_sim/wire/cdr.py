"""CDR as the middleware carries it (no rclpy): the encoding's core and the codecs
generated from a type's fields: messages packed from their field values (``packer``: the
tip state, the reading's pose and rotor state, the trial status, the live metrics, the
rotor command, the ASM state), packed from message objects (``encoder``) and read from
bytes (``reader``). Used by the simulator's and the controllers' nodes, by the composed
process's intra-process delivery, by the recorder and the bench. Beside it, in modules of
their own: serialized messages patched in place (``cdr_templates``) and rclpy's
serialization made canonical (``cdr_canonical``).

rclpy's ``publish(msg)`` converts the Python message to C and serializes it at every
call; so the nodes publish bytes (``Publisher.publish(bytes)``, which rclpy passes to the
middleware unchanged).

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

ENCAPSULATION = b"\x00\x01\x00\x00"  # the payload's first four bytes: CDR, little endian
# a std_msgs/Header's fields, as ``field_names`` names them (the start of most messages)
HEADER_FIELDS = ("header.stamp.sec", "header.stamp.nanosec", "header.frame_id")
U32 = struct.Struct("<I")


def message_class(namespaced):
    """The Python class of a rosidl ``NamespacedType``."""
    import importlib

    return getattr(importlib.import_module(".".join(namespaced.namespaces)), namespaced.name)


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
            out += _leaves(message_class(slot), e)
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
        scope = {"_HEADER": ENCAPSULATION, "_cache": {}, "_layout": _layout, "_leaves_of": leaves}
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
    scope = {"_HEADER": ENCAPSULATION, "_cache": {}, "_layout": _layout, "_leaves_of": leaves}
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
