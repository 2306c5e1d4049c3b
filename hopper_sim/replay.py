"""Replay a recorded bag onto a live graph, as ``ros2 bag play`` does:
``python -m hopper_sim.replay BAG [--rate R] [--loop] [--topics T,..] [--start-offset S]
[--clock [HZ]] [--wait-for T,..|*]``.

Payloads are published as recorded (serialized CDR, no re-serialization), each topic with
the QoS its publishers offered when it was recorded, at the recorded timing scaled by
``--rate``. ``--clock`` publishes /clock from the bag's time (instead of the recorded
/clock messages) so use_sim_time nodes follow the replay. Before sending, the replay waits
until a subscriber is matched on the ``--wait-for`` topics (default: any replayed topic).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import rclpy
import yaml
from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rosgraph_msgs.msg import Clock

from hopper_sim import qos
from hopper_sim import topics as hopper_topics
from hopper_sim.bag_reader import BagError, ReadReport, read_bag
from hopper_sim.ros_time import to_stamp
from hopper_sim.ros_types import message_class, qos_from_dicts


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("bag", type=Path)
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed factor (> 0)")
    ap.add_argument("--loop", action="store_true", help="play again from the start when done")
    ap.add_argument("--topics", default="", help="comma-separated topics to play (default all)")
    ap.add_argument("--start-offset", type=float, default=0.0, help="skip the first S seconds")
    ap.add_argument(
        "--clock",
        type=float,
        nargs="?",
        const=100.0,
        default=None,
        metavar="HZ",
        help="publish /clock from the bag's time at HZ (default 100)",
    )
    ap.add_argument("--wait-for", default="", help="topics needing a subscriber first; * = all")
    ap.add_argument("--wait-timeout", type=float, default=30.0, help="s to wait for subscribers")
    args = ap.parse_args(argv)
    if not args.rate > 0 or args.start_offset < 0 or (args.clock is not None and args.clock <= 0):
        ap.error("--rate and --clock must be > 0 and --start-offset >= 0")
    return args


def load(bag: Path, wanted: set[str], skip_clock: bool):
    report = ReadReport()
    msgs = [
        m
        for m in read_bag(bag, report)
        if (not wanted or m.topic.name in wanted)
        and not (skip_clock and m.topic.name == hopper_topics.CLOCK)
    ]
    return msgs, report


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    wanted = {t.strip() for t in args.topics.split(",") if t.strip()}
    try:
        msgs, report = load(args.bag, wanted, args.clock is not None)
    except BagError as e:
        print(f"hopper_sim.replay: {e}", file=sys.stderr)
        return 2
    if not report.complete:
        print(f"hopper_sim.replay: warning: {report.describe()}", file=sys.stderr)
    if not msgs:
        print("hopper_sim.replay: nothing to play", file=sys.stderr)
        return 2
    rclpy.init(args=["--ros-args"])
    node = rclpy.create_node("hopper_replay")
    code = 0
    try:
        pubs = {}
        for m in msgs:
            t = m.topic
            if t.name not in pubs:
                offered = yaml.safe_load(t.offered_qos_profiles) if t.offered_qos_profiles else []
                pubs[t.name] = node.create_publisher(
                    message_class(t.type), t.name, qos_from_dicts(offered or [])
                )
        clock_pub = (
            node.create_publisher(Clock, hopper_topics.CLOCK, qos.STREAM)
            if args.clock is not None
            else None
        )
        waits = (
            list(pubs)
            if args.wait_for.strip() == "*"
            else [t.strip() for t in args.wait_for.split(",") if t.strip()]
        )
        if not wait_for_subscribers(node, pubs, waits, args.wait_timeout):
            print(
                f"hopper_sim.replay: no subscriber within {args.wait_timeout} s "
                f"on {waits or 'any replayed topic'}",
                file=sys.stderr,
            )
            return 3
        sent = 0
        while True:
            sent += play(msgs, pubs, clock_pub, args)
            if not args.loop:
                break
        for pub in pubs.values():
            pub.wait_for_all_acked(Duration(seconds=5.0))
        print(f"hopper_sim.replay: published {sent} messages on {len(pubs)} topics")
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except RCLError:
        # SIGINT between two publishes: rclpy's handler shut the context down under us
        if rclpy.ok():
            raise
        code = 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code


def wait_for_subscribers(node, pubs, waits, timeout_s) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        counts = {t: p.get_subscription_count() for t, p in pubs.items()}
        if all(counts.get(t, 0) > 0 for t in waits) if waits else any(counts.values()):
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return False


def play(msgs, pubs, clock_pub, args) -> int:
    t0 = msgs[0].log_time_ns + round(args.start_offset * 1e9)
    wall0 = time.monotonic()
    clock_period = 1.0 / args.clock if clock_pub else None
    next_clock = wall0
    sent = 0
    for m in msgs:
        if m.log_time_ns < t0:
            continue
        due = wall0 + (m.log_time_ns - t0) * 1e-9 / args.rate
        while True:
            now = time.monotonic()
            if clock_pub and now >= next_clock:
                bag_ns = t0 + round((now - wall0) * args.rate * 1e9)
                clock_pub.publish(Clock(clock=to_stamp(min(bag_ns, m.log_time_ns))))
                next_clock += clock_period
            if now >= due:
                break
            time.sleep(min(due - now, 0.002 if clock_pub is None else clock_period / 4))
        if clock_pub:
            clock_pub.publish(Clock(clock=to_stamp(m.log_time_ns)))
        pubs[m.topic.name].publish(m.data)
        sent += 1
    return sent


if __name__ == "__main__":
    sys.exit(main())
