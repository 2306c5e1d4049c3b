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


async def _unknown_channels(url: str, ids: int, timeout_s: float) -> int:
    """One subscribe naming ``ids`` channels that do not exist; the status replies read
    until all came or the server closed the connection (it drops a client whose control
    queue fills); how many came."""
    got = 0
    deadline = time.monotonic() + timeout_s
    subs = [{"id": i, "channelId": 1_000_000 + i} for i in range(ids)]
    async with websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None) as ws:
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        while got < ids and time.monotonic() < deadline:
            try:
                raw = await asyncio.wait_for(ws.recv(), max(0.01, deadline - time.monotonic()))
            except (TimeoutError, websockets.ConnectionClosed):
                break
            got += isinstance(raw, str) and json.loads(raw)["op"] == "status"
    return got


def subscribe_unknown(port: int, rounds: int, ids: int, timeout_s: float = 30.0) -> int:
    """``rounds`` connections, each subscribing to ``ids`` unknown channels: the status
    replies received in all."""
    url = f"ws://127.0.0.1:{port}"
    return sum(asyncio.run(_unknown_channels(url, ids, timeout_s)) for _ in range(rounds))


class NonReader:
    """A client that subscribes to ``topic`` and then never reads again (its event loop
    is not run after the subscription): its socket's receive window fills and closes."""

    def __init__(self, port: int, topic: str):
        self.loop = asyncio.new_event_loop()
        self.ws = self.loop.run_until_complete(self._subscribe(f"ws://127.0.0.1:{port}", topic))
        self.sock = self.ws.transport.get_extra_info("socket")

    @staticmethod
    async def _subscribe(url: str, topic: str):
        ws = await websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None, max_queue=1)
        while True:
            msg = json.loads(await ws.recv())
            if msg["op"] == "advertise":
                ch = next(c for c in msg["channels"] if c["topic"] == topic)
                sub = {"op": "subscribe", "subscriptions": [{"id": 1, "channelId": ch["id"]}]}
                await ws.send(json.dumps(sub))
                return ws

    def unread_bytes(self) -> int:
        import fcntl
        import termios

        return struct.unpack("i", fcntl.ioctl(self.sock.fileno(), termios.FIONREAD, b"\0" * 4))[0]

    def server_backlog_bytes(self) -> int:
        """What the server's end of this connection has queued and not had acknowledged
        (``tx_queue`` of its row in /proc/net/tcp)."""
        here, there = self.sock.getsockname()[1], self.sock.getpeername()[1]
        for line in open("/proc/net/tcp").read().splitlines()[1:]:
            f = line.split()
            if int(f[1].split(":")[1], 16) == there and int(f[2].split(":")[1], 16) == here:
                return int(f[4].split(":")[0], 16)
        return 0

    def close(self) -> None:
        self.ws.transport.abort()  # the connection's tasks then end on the loop
        self.loop.run_until_complete(asyncio.wait_for(self.ws.wait_closed(), 10))
        self.loop.close()
