"""Foxglove live view, the format side (no rclpy): serialized ROS 2 messages (CDR) relayed
as they are to Foxglove's WebSocket protocol, one channel per topic with its full
``ros2msg`` schema (the same text the bags carry), so the Foxglove app decodes them like a
``ros2 bag``'s; nothing is re-serialized. The server is ``foxglove-sdk``'s.

Time: the server advertises Foxglove's ``time`` capability and broadcasts the graph's sim
time (``/clock``), and every message is logged at the sim time it arrived at: the app's
plots and 3D view run in sim time, as a recorded bag of the trial does.

Latched topics (the URDF, the static frames) are sent once by the graph; the relay keeps
their last message and sends it again when a viewer subscribes, so a viewer that connects
mid-trial still shows the robot.
"""

from __future__ import annotations

import logging
import sys
import threading
import time

import foxglove
from foxglove import Channel, Schema
from foxglove.websocket import Capability, ServerListener

from hopper_sim.recording.msg_definitions import full_definition

LOCAL_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
SERVER_NAME = "hopper"
# foxglove-sdk logs through Python's logging under this name, one line per bad request
# item: one subscribe naming 10,000 unknown channels wrote 10,000 lines (730 KB; a client
# repeating it, 13 MB in 20 s). Its lines pass at LOG_BURST at once, then LOG_PER_S.
SDK_LOGGER = "foxglove"
LOG_BURST, LOG_PER_S = 10, 1.0
# The SDK's server.stop() waits for every client's connection to close, which a client
# that stopped reading never lets happen (measured: still waiting after 8 s; the bridge
# had to be SIGKILLed). It runs on a thread of its own, waited for this long.
STOP_WAIT_S = 2.0


class RelayError(RuntimeError):
    """The server could not start (the port taken, a bad host)."""


class RateLimit(logging.Filter):
    """A token bucket over log records: ``burst`` at once, ``per_s`` a second after; the
    next line that passes says how many were left out."""

    def __init__(self, burst: int, per_s: float, clock=time.monotonic):
        super().__init__()
        self.burst, self.per_s, self.clock = burst, per_s, clock
        self.tokens, self.last, self.dropped = float(burst), clock(), 0

    def filter(self, record: logging.LogRecord) -> bool:
        now = self.clock()
        self.tokens = min(self.burst, self.tokens + (now - self.last) * self.per_s)
        self.last = now
        if self.tokens < 1:
            self.dropped += 1
            return False
        self.tokens -= 1
        if self.dropped:
            record.msg = f"{record.getMessage()} ({self.dropped} more lines not shown)"
            record.args, self.dropped = (), 0
        return True


def bound_sdk_log() -> None:
    """The SDK's warnings and errors to stderr as before (Python's last-resort handler
    showed them, bare), rate limited; once per process."""
    sdk = logging.getLogger(SDK_LOGGER)
    if any(isinstance(f, RateLimit) for h in sdk.handlers for f in h.filters):
        return
    handler = logging.StreamHandler(sys.stderr)
    handler.setLevel(logging.WARNING)
    handler.addFilter(RateLimit(LOG_BURST, LOG_PER_S))
    sdk.addHandler(handler)
    sdk.propagate = False


class _Subscriptions(ServerListener):
    """The server's listener: notes which latched topics a viewer just subscribed to (the
    server calls it on its own thread; the re-send happens on the caller's, in
    ``FoxgloveRelay.resend_latched``). Its other callbacks: ``ServerListener``'s, which do
    nothing."""

    def __init__(self):
        self.lock = threading.Lock()
        self.pending: set[str] = set()

    def on_subscribe(self, client, channel) -> None:
        with self.lock:
            self.pending.add(channel.topic)


class FoxgloveRelay:
    """A WebSocket server on ``host``:``port`` (port 0: any free port, see ``port``).
    ``topics`` (topic -> ``pkg/msg/Type``): channels made before the server starts.

    Why before: foxglove-sdk (0.30) sends a new channel's advertisement to a connected
    client before it registers the channel for that client, so a client that subscribes
    at once can be refused ("attempted to subscribe to unknown channel"; seen: the robot
    description never reached a viewer that connected before the bridge had found its
    topic). A client that connects gets the channels that exist already before its first
    message is read, so those are safe; the graph's own topics are made so."""

    def __init__(self, host: str, port: int, topics: dict[str, str] | None = None):
        bound_sdk_log()
        self.listener = _Subscriptions()
        self.channels: dict[str, Channel] = {}
        self.types: dict[str, str] = {}
        self.latched: dict[str, tuple[bytes, int] | None] = {}  # topic -> last (cdr, time)
        for topic, type_name in (topics or {}).items():
            self.add_topic(topic, type_name)
        try:
            self.server = foxglove.start_server(
                name=SERVER_NAME,
                host=host,
                port=port,
                capabilities=[Capability.Time],
                server_listener=self.listener,
            )
        except RuntimeError as e:  # FoxgloveError: bind failures and the like
            for ch in self.channels.values():
                ch.close()
            raise RelayError(f"cannot serve on {host}:{port}: {e}") from None
        self.host = host

    @property
    def port(self) -> int:
        return self.server.port

    @property
    def local_only(self) -> bool:
        return self.host in LOCAL_HOSTS

    def add_topic(self, topic: str, type_name: str, latched: bool = False) -> None:
        """Advertise ``topic`` (``pkg/msg/Type``); LookupError if its .msg is not installed.
        ``latched``: keep its last message for viewers that subscribe later. A topic made
        already with that type keeps its channel."""
        if self.types.get(topic) != type_name:
            schema = Schema(
                name=type_name, encoding="ros2msg", data=full_definition(type_name).encode()
            )
            if topic in self.channels:
                self.channels[topic].close()
            self.channels[topic] = Channel(topic, message_encoding="cdr", schema=schema)
            self.types[topic] = type_name
        if latched:
            self.latched.setdefault(topic, None)

    def relay(self, topic: str, cdr: bytes, log_time_ns: int) -> None:
        data = bytes(cdr)
        if topic in self.latched:
            self.latched[topic] = (data, log_time_ns)
        self.channels[topic].log(data, log_time=log_time_ns)

    def resend_latched(self) -> None:
        """Send the kept message of each latched topic a viewer subscribed to since; a
        topic whose message has not come yet stays pending until it has (a viewer that
        subscribed first would otherwise depend on the order of the two)."""
        with self.listener.lock:
            pending = {t for t in self.listener.pending if t in self.latched}
            topics = {t for t in pending if self.latched[t] is not None}
            self.listener.pending = pending - topics
        for topic in topics:
            kept = self.latched[topic]
            self.channels[topic].log(kept[0], log_time=kept[1])

    def broadcast_time(self, time_ns: int) -> None:
        self.server.broadcast_time(time_ns)

    def close(self) -> bool:
        """Close the channels and stop the server; False if the server was still waiting
        for a client after ``STOP_WAIT_S`` (left to end with the process)."""
        for ch in self.channels.values():
            ch.close()
        stopper = threading.Thread(target=self.server.stop, name="foxglove-stop", daemon=True)
        stopper.start()
        stopper.join(STOP_WAIT_S)
        return not stopper.is_alive()
