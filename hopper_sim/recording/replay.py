"""Replay a recorded bag onto a live graph, as ``ros2 bag play`` does:
``hopper-replay BAG [-r R] [-l] [--topics T ...] [--exclude-topics T ...]
[--start-offset S] [--playback-duration S] [-d S] [-p] [--clock [HZ]]
[--wait-for T ...|*] [--wait-timeout S]``. The command line: it parses into ``PlayOptions``
(``playback.py``) and calls ``replay_session.replay``, whose ``Player``
(``player.py``) does the work.

It plays at once, as ``ros2 bag play``: a subscriber that is not there yet misses what
is sent before it comes (a latched topic, transient local, is kept for it).
``--wait-for`` holds the first message until each named topic has a subscriber (one line
says so; ``--wait-timeout`` gives up, exit 3; for ever by default). ``--start-paused``
holds it until the ``/hopper_replay/resume`` service (std_srvs/srv/Trigger) is called.

Payloads are published as recorded (serialized CDR, no re-serialization), each topic with
the QoS its publishers offered when it was recorded, at the recorded timing scaled by
``--rate``, streamed from the bag through a bounded read-ahead queue (memory does not grow
with the bag). The timing is the bag's log time, as ``ros2 bag play``'s: ``--start-offset
S`` starts S seconds of log time after the first played message, whatever the messages'
header stamps (a recorder of a multi-process graph logs a message at its own clock when
it takes it: -0.3 to +0.65 s from the stamp, measured in 3 s trials). ``--clock``
publishes /clock from the bag's time (instead of the recorded /clock messages) so
use_sim_time nodes follow the replay.

SIGINT and SIGTERM stop it within ``STOP_POLL_S`` wherever it is (reading the bag,
waiting for a subscriber or a resume, between two messages however far apart, waiting
for the last acks): exit 130 (``ExitCode.INTERRUPTED``, as a shell's Ctrl-C), one line
saying how far it got. Before, ``--rate 1e-6`` waited between two messages through
SIGTERM (alive 16 s after ``timeout 8``).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from hopper_sim.common.cli import OneLineParser, float_in, int_in, positive_float
from hopper_sim.recording.playback import MAX_OFFSET_S, READ_AHEAD, PlayOptions
from hopper_sim.recording.player import PROG, RESUME_SERVICE
from hopper_sim.recording.replay_session import replay


def seconds_or_forever(text: str) -> float:
    """A time in s > 0, or 'inf' / 0 / a negative number: for ever (as ros2 bag play's
    -1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (or inf)") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (or inf)")
    return math.inf if value <= 0 else value


class _Words(argparse.Action):
    """``nargs="+"`` words extending a list (``--topics a b --topics c``), each use
    remembered in order: a bag given after one is taken back from its words
    (``_take_bag``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, [*(getattr(namespace, self.dest) or []), *values])
        uses = getattr(namespace, "word_uses", None) or []
        namespace.word_uses = [*uses, (self.dest, option_string, len(values))]


def _take_bag(ap: argparse.ArgumentParser, a: argparse.Namespace) -> None:
    """``--topics /a /b BAG``: the list option took the bag as its last word. The bag is
    the last word of the latest use whose last word is an existing path, else of the
    latest one whose last word is not an absolute topic name, else of the latest use;
    what is left of that use must hold a word."""
    uses = getattr(a, "word_uses", None) or []
    if a.bag is not None or not uses:
        return
    ends, pick = [], None
    at = {dest: 0 for dest, _, _ in uses}
    for dest, _opt, n in uses:
        at[dest] += n
        ends.append(at[dest] - 1)  # the index of this use's last word in its list
    last_words = [getattr(a, dest)[end] for (dest, _, _), end in zip(uses, ends, strict=True)]
    for looks_like_bag in (lambda w: Path(w).exists(), lambda w: not w.startswith("/")):
        pick = next((i for i in reversed(range(len(uses))) if looks_like_bag(last_words[i])), pick)
        if pick is not None:
            break
    pick = len(uses) - 1 if pick is None else pick
    dest, opt, n = uses[pick]
    words = getattr(a, dest)
    a.bag = Path(words.pop(ends[pick]))
    if n == 1:
        ap.error(f"{opt} needs at least one word before the bag {a.bag}")


def parser() -> argparse.ArgumentParser:
    ap = OneLineParser(
        prog=PROG,
        description="Replay a recorded bag onto a live graph, as ros2 bag play.",
    )
    ap.add_argument(
        "bag",
        nargs="?",
        type=Path,
        help="bag directory or .mcap (before or after the options)",
    )
    ap.add_argument(
        "-r", "--rate", type=positive_float, default=1.0, help="playback speed factor (> 0)"
    )
    ap.add_argument("-l", "--loop", action="store_true", help="play again from the start when done")
    words = dict(nargs="+", action=_Words, default=[], metavar="TOPIC")
    ap.add_argument("--topics", help="topics to play ([]: all)", **words)
    ap.add_argument("--exclude-topics", help="topics never played", **words)
    _timing_options(ap)
    _start_options(ap, words)
    return ap


def _timing_options(ap: argparse.ArgumentParser) -> None:
    ap.add_argument(
        "--start-offset",
        type=float_in(0.0, MAX_OFFSET_S, "s"),
        default=0.0,
        metavar="S",
        help="start this many s of log time after the first played message",
    )
    ap.add_argument(
        "--playback-duration",
        type=seconds_or_forever,
        default=math.inf,
        metavar="S",
        help="play this many s of log time (inf, 0 or < 0: to the end)",
    )
    ap.add_argument(
        "-d",
        "--delay",
        type=float_in(0.0, 1e6, "s"),
        default=0.0,
        metavar="S",
        help="s of wall time to sleep before each pass",
    )
    ap.add_argument(
        "--read-ahead-queue-size",
        type=int_in(1, 10**7),
        default=READ_AHEAD,
        metavar="N",
        help="messages read ahead of the player",
    )


def _start_options(ap: argparse.ArgumentParser, words: dict) -> None:
    """What the replay waits for before its first message, and its /clock."""
    ap.add_argument(
        "-p",
        "--start-paused",
        action="store_true",
        help=f"wait for the {RESUME_SERVICE} service (std_srvs/srv/Trigger) first",
    )
    ap.add_argument(
        "--clock",
        type=positive_float,
        nargs="?",
        const=100.0,
        default=None,
        metavar="HZ",
        help="publish /clock from the bag's time at HZ (100 if "
        "given without HZ; none: the recorded /clock is played)",
    )
    ap.add_argument(
        "--wait-for",
        help="topics needing a subscriber before the first message "
        "(*: every played topic; []: no wait)",
        **words,
    )
    ap.add_argument(
        "--wait-timeout",
        type=seconds_or_forever,
        default=math.inf,
        metavar="S",
        help="s to wait for --wait-for's subscribers, then exit 3 (inf, 0 or < 0: for ever)",
    )


def parse_args(argv) -> tuple[Path, PlayOptions]:
    ap = parser()
    a = ap.parse_args(argv)
    _take_bag(ap, a)
    if a.bag is None:
        ap.error("the following arguments are required: bag")
    opts = PlayOptions(
        rate=a.rate,
        loop=a.loop,
        topics=tuple(a.topics),
        exclude_topics=tuple(a.exclude_topics),
        start_offset_s=a.start_offset,
        playback_duration_s=a.playback_duration,
        clock_hz=a.clock,
        wait_for=tuple(a.wait_for),
        wait_timeout_s=a.wait_timeout,
        delay_s=a.delay,
        start_paused=a.start_paused,
        read_ahead=a.read_ahead_queue_size,
    )
    try:
        opts.check()
    except ValueError as e:
        ap.error(str(e))
    return Path(a.bag), opts


def main(argv=None) -> int:
    bag, opts = parse_args(sys.argv[1:] if argv is None else argv)
    return replay(bag, opts)


if __name__ == "__main__":
    sys.exit(main())
