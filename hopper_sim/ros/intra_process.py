"""Intra-process delivery for nodes composed into one process (``launch.composed``).

What rclcpp's ``use_intra_process_comms`` does for composed C++ nodes, which rclpy has
not: a message published on one of the composition's topics goes straight to the
subscriptions of the other nodes in the process, not through the middleware. Why: a
trial's graph costs its time per control period (six messages out, a command back, a
wake-up in three processes; docs/performance.md); composed in one process over Fast DDS
the same trial ran 2.84 s against 3.02 s for 30 s, since every message still went through
serialization, the middleware and an executor round.

- Publishers stay real rclpy publishers: the topics are in the ROS graph with their types
  and QoS (the recorder's discovery and ``ros2 topic list`` see them), and a subscriber
  outside the process (a monitor, ``ros2 topic echo``, a Foxglove bridge) gets the
  messages over the middleware. Only while one is matched: sending every message to a
  middleware nobody outside reads cost ~10 % (RTF 15.1-16.0 against 17.3-17.4, a 30 s
  trial). The publisher's matched events keep the count (asking the publisher at each
  message cost ~1.4 %); they are served by the executor, so a subscriber outside gets what
  is published from the executor's next round after it matched (within ~0.25 s of wall
  time in a trial, ``sim_node.SERVE_PERIOD_S``). A transient-local publisher keeps what
  it published unmatched (its last ``depth`` messages) and sends it on that matched
  event, so a late joiner outside gets the history it would get from the middleware (the
  robot description, published before anyone could match).
- Subscriptions inside the process are not middleware entities: a node outside cannot
  drive a composed topic (no outside controller in a composed trial).
- Delivery is deferred to ``flush()``, which the simulator calls where a node of the
  multi-process graph would be waiting for its peers (before it waits for the command,
  around each executor round): what was published by then reaches its subscribers in
  publishing order, what the callbacks publish meanwhile after it, until nothing is left.
  So a reading's messages say what they say in the multi-process graph (its status does
  not yet count the command that answers it), and every run delivers in the same order.
  A message goes to the subscriptions that existed when it was published.
- A raw subscription (the recorder) gets the CDR bytes the middleware would carry: a
  message object is packed by ``wire.cdr.encoder`` (its padding zeroed, its length
  the message's, as Fast DDS sends it), or for a type it cannot pack serialized with
  rclpy's ``serialize_message`` and made canonical (``wire.cdr_canonical.canonical``); bytes
  are passed as they are; a typed one gets the object (bytes are
  deserialized). Transient-local publishers also keep their last ``depth`` messages for
  transient-local subscriptions created later in the process (the recorder's).
"""

from __future__ import annotations

from collections import defaultdict, deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message, serialize_message

from hopper_sim.wire.cdr import encoder
from hopper_sim.wire.cdr_canonical import canonical


@dataclass
class IntraSubscription:
    """A subscription inside the process; ``raw``: the callback takes CDR bytes;
    ``durable``: transient local (it gets what such publishers kept from before it)."""

    topic: str
    msg_type: type
    callback: Callable
    raw: bool
    durable: bool = False

    def deliver(self, msg, data: bytes | None) -> None:
        """``msg`` as published (a message or bytes), ``data`` its CDR bytes if made."""
        if self.raw:
            self.callback(data)
        else:
            self.callback(
                deserialize_message(msg, self.msg_type) if isinstance(msg, bytes) else msg
            )


_NOBODY: tuple[tuple, bool] = ((), False)


def _durable(qos) -> bool:
    return isinstance(qos, QoSProfile) and qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


def _cdr(msg) -> bytes:
    if isinstance(msg, bytes):
        return msg
    fast = encoder(type(msg))  # the same bytes, ~1-2 us against ~10 (wire.cdr)
    return fast(msg) if fast else canonical(serialize_message(msg), type(msg))


class IntraPublisher:
    """Wraps a real publisher: in-process subscribers first, the middleware only when a
    subscriber outside the process has matched."""

    def __init__(self, bus: IntraProcess, publisher):
        self.bus, self.publisher = bus, publisher
        self.topic = publisher.topic_name
        qos = publisher.qos_profile
        durable = _durable(qos)
        self.kept: deque | None = deque(maxlen=max(1, qos.depth)) if durable else None
        # transient local: the CDR bytes published while no outside subscriber matched
        self.unsent: deque | None = deque(maxlen=max(1, qos.depth)) if durable else None
        # middleware subscribers (outside the process only), as the matched events say:
        # asking the publisher at every message cost ~1.4 % of a composed trial
        self.outside = publisher.get_subscription_count()

    def publish(self, msg) -> None:
        data = self.bus.enqueue(self, msg)
        if self.bus.closed:
            return
        if self.outside:
            self.publisher.publish(msg)
        elif self.unsent is not None:
            self.unsent.append(data)

    def on_matched(self, status=None) -> None:
        """An outside subscriber matched (or left): it gets what was published before."""
        if status is not None:
            self.outside = status.current_count
        while self.unsent and not self.bus.closed and self.publisher.get_subscription_count():
            self.publisher.publish(self.unsent.popleft())

    def __getattr__(self, name):  # topic_name, handle, wait_for_all_acked, ...
        return getattr(self.publisher, name)


class IntraProcess:
    """The composition's topics and their in-process subscriptions."""

    def __init__(self, topics: Iterable[str]):
        self.topics = frozenset(topics)
        self.subscriptions: dict[str, list[IntraSubscription]] = defaultdict(list)
        self.publishers: dict[str, list[IntraPublisher]] = defaultdict(list)
        self._queue: deque = deque()
        # topic -> (its subscriptions now, whether one takes bytes): made at subscribe()
        self._route: dict[str, tuple[tuple[IntraSubscription, ...], bool]] = {}
        self._delivering = False
        # Set once the process is stopping (the context may be gone): the last flush still
        # delivers inside the process, nothing goes to the middleware any more.
        self.closed = False

    def wires(self, topic: str) -> bool:
        return topic in self.topics

    def publisher(self, publisher) -> IntraPublisher:
        pub = IntraPublisher(self, publisher)
        self.publishers[pub.topic].append(pub)
        return pub

    def subscribe(
        self, topic: str, msg_type, callback: Callable, raw: bool, qos=None
    ) -> IntraSubscription:
        sub = IntraSubscription(topic, msg_type, callback, raw, _durable(qos))
        self.subscriptions[topic].append(sub)
        subs = tuple(self.subscriptions[topic])
        self._route[topic] = (subs, any(s.raw for s in subs))
        for pub in self.publishers.get(topic, ()) if sub.durable else ():
            for _msg, data in pub.kept or ():  # what transient-local publishers kept, as
                sub.deliver(data, data)  # it was: its bytes (enqueue makes them for these)
        return sub

    def enqueue(self, pub: IntraPublisher, msg) -> bytes | None:
        """A message published: its bytes made now (a publisher may reuse the object, the
        body markers do), delivered at the next ``flush``; returns the bytes if made."""
        subs, raw = self._route.get(pub.topic, _NOBODY)
        data = _cdr(msg) if raw or pub.kept is not None else None
        if pub.kept is not None:
            pub.kept.append((msg, data))
        if subs:
            self._queue.append((subs, msg, data))
        return data

    def flush(self) -> None:
        """Deliver everything published so far, and what that publishes, in order."""
        if self._delivering:
            return  # called from a callback: the outer flush goes on
        self._delivering = True
        try:
            while self._queue:
                subs, msg, data = self._queue.popleft()
                for sub in subs:
                    if sub.raw:  # the recorder: its bytes, without deliver's frame
                        sub.callback(data)
                    else:
                        sub.deliver(msg, data)
        finally:
            self._delivering = False


class ComposableNode(Node):
    """A ``Node`` whose publishers and subscriptions on the composition's topics go
    through ``intra`` (``IntraProcess``) when it is given; without it, a plain ``Node``."""

    def __init__(self, node_name: str, *, intra: IntraProcess | None = None, **kwargs):
        self._intra = intra  # before Node.__init__: it creates publishers already
        super().__init__(node_name, **kwargs)

    def composes(self, topic: str) -> bool:
        """Whether ``topic`` is delivered inside the process (one of the composition's)."""
        intra = getattr(self, "_intra", None)
        return intra is not None and intra.wires(self.resolve_topic_name(topic))

    def create_publisher(self, msg_type, topic, qos_profile, **kwargs):
        intra = self._intra
        composed = self.composes(topic)
        made: list[IntraPublisher] = []
        if composed:  # the matched events keep the count of outside subscribers
            events = kwargs.get("event_callbacks") or PublisherEventCallbacks()
            theirs = events.matched

            def matched(status) -> None:
                if made:
                    made[0].on_matched(status)
                if theirs is not None:
                    theirs(status)

            events.matched = matched
            kwargs["event_callbacks"] = events
        pub = super().create_publisher(msg_type, topic, qos_profile, **kwargs)
        if not composed:
            return pub
        made.append(intra.publisher(pub))
        return made[0]

    def create_subscription(self, msg_type, topic, callback, qos_profile, *, raw=False, **kwargs):
        if self.composes(topic):
            name = self.resolve_topic_name(topic)
            return self._intra.subscribe(name, msg_type, callback, raw, qos_profile)
        return super().create_subscription(
            msg_type, topic, callback, qos_profile, raw=raw, **kwargs
        )
