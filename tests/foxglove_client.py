"""A real Foxglove WebSocket client (the ``websockets`` library, Foxglove's protocol) and a
decoder built from the schemas the server advertises (rosbags), for the viewing tests."""

from __future__ import annotations

import asyncio
import json
import struct
import time
from collections import defaultdict
from dataclasses import dataclass, field

import websockets
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg

# The SDK's server speaks foxglove.sdk.v1 and refuses a client offering only the older
# name; the Foxglove app offers both.
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
MESSAGE_DATA = 0x01  # binary opcode: uint8 op, uint32 subscription id, uint64 log time
TIME = 0x02  # binary opcode: uint8 op, uint64 server time (ns)
SEPARATOR = "=" * 80


@dataclass
class Session:
    server_info: dict = field(default_factory=dict)
    channels: dict[str, dict] = field(default_factory=dict)  # topic -> advertised channel
    messages: dict[str, list[tuple[int, bytes]]] = field(
        default_factory=lambda: defaultdict(list)
    )  # topic -> [(log time ns, payload)]
    times: list[int] = field(default_factory=list)  # broadcast server times (ns)


async def _watch(url: str, topics: set[str], want: dict[str, int], timeout_s: float) -> Session:
    s = Session()
    deadline = time.monotonic() + timeout_s
    by_sub: dict[int, str] = {}
    async with websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None) as ws:
        while time.monotonic() < deadline:
            if all(len(s.messages[t]) >= n for t, n in want.items()):
                break
            try:
                raw = await asyncio.wait_for(ws.recv(), max(0.01, deadline - time.monotonic()))
            except TimeoutError:
                break
            if isinstance(raw, bytes):
                if raw[0] == MESSAGE_DATA:
                    sub, log_time = struct.unpack_from("<IQ", raw, 1)
                    s.messages[by_sub[sub]].append((log_time, raw[13:]))
                elif raw[0] == TIME:
                    s.times.append(struct.unpack_from("<Q", raw, 1)[0])
                continue
            msg = json.loads(raw)
            if msg["op"] == "serverInfo":
                s.server_info = msg
            elif msg["op"] == "advertise":
                new = []
                for ch in msg["channels"]:
                    s.channels[ch["topic"]] = ch
                    if ch["topic"] in topics:
                        sub = len(by_sub) + 1
                        by_sub[sub] = ch["topic"]
                        new.append({"id": sub, "channelId": ch["id"]})
                if new:
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
    return s


def watch(port: int, topics, want: dict[str, int], timeout_s: float) -> Session:
    """Connect to ws://127.0.0.1:port, subscribe to ``topics`` as they are advertised,
    collect until ``want`` (topic -> count) is met or ``timeout_s`` passes."""
    return asyncio.run(_watch(f"ws://127.0.0.1:{port}", set(topics), want, timeout_s))


def decoder(channel: dict):
    """A CDR decoder for an advertised channel, from its ``ros2msg`` schema alone."""
    assert channel["encoding"] == "cdr" and channel["schemaEncoding"] == "ros2msg"
    store = get_typestore(Stores.EMPTY)
    name = channel["schemaName"]
    parts = channel["schema"].split(SEPARATOR + "\n")
    types = dict(get_types_from_msg(parts[0], name))
    for part in parts[1:]:
        header, _, text = part.partition("\n")
        dep = header.removeprefix("MSG: ").strip()
        pkg, typ = dep.split("/")
        types.update(get_types_from_msg(text, f"{pkg}/msg/{typ}"))
    store.register(types)
    return lambda payload: store.deserialize_cdr(payload, name)
