"""The bag writer in a process of its own (no rclpy): a recorder's MCAP writing on
another core.

Why: composed, a trial is one Python process, and its recorder's ``BagWriter`` (the
``mcap`` library's record building, CRCs, chunk compression: ~15-20 us a message, ~19
messages a control period with every stream) ran on the simulator's thread under one GIL
(docs/performance.md). rosbag2 moves its writing off the
receive path onto a thread (its cache consumer); in Python a thread would hold the same
GIL, so this is a child process: the recorder hands it the serialized messages in batches
through a pipe and goes on.

    BagWriterProcess(bag_dir, compression, max_file_bytes, max_file_duration_ns, custom_data)

has ``BagWriter``'s interface (``add_topic``, ``write``, ``flush``, ``close``, ``abandon``,
``counts``, ``dir``) and the same refusals at construction (``FileExistsError`` for a
directory that holds a bag, ``OSError``). What the child writes is what ``BagWriter``
writes in the recorder's own process, byte for byte (tested).

- Batches: ``write`` keeps the message; every ``BATCH_MESSAGES`` messages (or
  ``BATCH_BYTES``), and at each ``flush`` and ``close``, the batch goes to the child in
  one pickled frame. ``flush`` sends the batch and has the child close its open chunk, as
  ``BagWriter.flush`` does, without waiting for it: what the child has taken is in the
  file however the recorder's process ends; what is still in the pipe (at most
  ``PIPE_BYTES``) is lost only if the child itself is killed.
- Errors: an ``OSError`` of the child's writer (a full disk) comes back and is raised by
  the ``write`` or ``flush`` that sends the next batch (and every call after it), or by
  ``close``, as ``BagWriter`` would raise it; the child stops writing and leaves the file
  as it stood (``abandon``). A child that died is ``BrokenPipeError`` on the next send,
  also an ``OSError``. A type whose definition is not installed is a ``LookupError`` of
  ``add_topic``, here in the recorder, as with ``BagWriter``.
- Lifetime: the child ends on ``close`` (footer, metadata.yaml; ``close`` returns once
  the child says they are written) or ``abandon``; if the recorder's process dies first,
  the child reads the end of its pipe, flushes what it was sent and exits (the bag as a
  killed recorder leaves it, with everything it had received: ``hopper-bag recover``). It
  ignores SIGINT and SIGTERM, which reach the recorder's process group: its end is the
  recorder's to decide.
"""

from __future__ import annotations

import errno
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.recording.msg_definitions import full_definition

BATCH_MESSAGES = 256  # messages per frame: ~13 control periods with every stream
BATCH_BYTES = 1 << 20  # ... or fewer, when they hold this much (large messages)
PIPE_BYTES = 1 << 20  # the pipe to the child: ~200 frames of a trial's messages in flight
START_TIMEOUT_S = 30.0  # the child imports mcap and yaml: ~0.3 s here
CLOSE_TIMEOUT_S = 60.0  # the footer and metadata.yaml of a large bag
_LEN = struct.Struct("<I")

# frames: (op, *args), parent -> child
TOPIC, WRITE, FLUSH, CLOSE, ABANDON = "topic", "write", "flush", "close", "abandon"
# replies, child -> parent
READY, ERROR, CLOSED = "ready", "error", "closed"


def _send(fd: int, frame) -> None:
    data = pickle.dumps(frame, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_LEN.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view) :]


def _read(fd: int, n: int) -> bytes:
    """``n`` bytes from ``fd``, fewer only at its end."""
    parts, got = [], 0
    while got < n:
        part = os.read(fd, n - got)
        if not part:
            break
        parts.append(part)
        got += len(part)
    return b"".join(parts)


def _recv(fd: int):
    """One frame from ``fd``; None at its end."""
    head = _read(fd, _LEN.size)
    if len(head) < _LEN.size:
        return None
    (n,) = _LEN.unpack(head)
    body = _read(fd, n)
    return pickle.loads(body) if len(body) == n else None


class BagWriterProcess:
    """``BagWriter`` in a child process; see the module's docstring."""

    failure = staticmethod(BagWriter.failure)

    def __init__(
        self,
        bag_dir: str | Path,
        compression: str = "zstd",
        max_file_bytes: int = 0,
        max_file_duration_ns: int = 0,
        custom_data: dict[str, str] | None = None,
    ):
        self.dir = Path(bag_dir)
        self.counts: dict[str, int] = {}
        self._batch: list[tuple[str, bytes, int]] = []
        self._batch_bytes = 0
        self._error: OSError | None = None
        self._proc = subprocess.Popen(
            [sys.executable, "-m", __name__],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            bufsize=0,
            close_fds=True,
        )
        self._out, self._in = self._proc.stdin.fileno(), self._proc.stdout.fileno()
        try:
            import fcntl

            fcntl.fcntl(self._out, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        except OSError:
            pass  # the system's limit (pipe-max-size) is lower: the default pipe works
        args = (str(bag_dir), compression, max_file_bytes, max_file_duration_ns, custom_data)
        try:
            reply = self._request(("open", *args), START_TIMEOUT_S)
        except OSError:
            self._reap()
            raise
        if reply[0] != READY:
            self._reap()
            kind, err, text = reply[1:]
            raise (FileExistsError(text) if kind == "exists" else OSError(err, text))

    # ------------------------------------------------------------------ BagWriter's API
    def add_topic(self, info: TopicInfo) -> None:
        """As BagWriter's: LookupError here, in the recorder, for a type whose definition
        is not installed (the recorder then leaves the topic out)."""
        if info.definition is None:
            info = replace(info, definition=full_definition(info.type))
        self._send_batch()  # the messages before it first: the file's records in order
        self._send((TOPIC, info))
        self.counts.setdefault(info.name, 0)

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        if self._error is not None:
            raise self._error
        self.counts[topic] += 1  # KeyError for a topic never added, as BagWriter's
        data = bytes(data)
        self._batch.append((topic, data, log_time_ns))
        self._batch_bytes += len(data)
        if len(self._batch) >= BATCH_MESSAGES or self._batch_bytes >= BATCH_BYTES:
            self._send_batch()

    def flush(self) -> None:
        self._raise_error()
        self._send_batch()
        self._send((FLUSH,))

    def close(self) -> Path:
        """The bag finished (footer, metadata.yaml) once the child says so; OSError if
        it could not be (the recorder then reports the failed write); the child reaped
        either way."""
        try:
            self._raise_error()
            self._send_batch()
            reply = self._request((CLOSE,), CLOSE_TIMEOUT_S)
        finally:
            self._reap()
        if reply[0] == ERROR:
            raise OSError(reply[1], reply[2])
        return self.dir

    def abandon(self) -> None:
        try:
            self._send((ABANDON,))
        except OSError:
            pass
        self._reap()

    # ------------------------------------------------------------------ the pipe
    def _send(self, frame) -> None:
        _send(self._out, frame)

    def _send_batch(self) -> None:
        """The batch to the child; first, the error it may have sent since the last one
        (a look at the pipe per batch: per message it cost ~4 % of a composed trial)."""
        self._raise_error()
        if self._batch:
            batch, self._batch, self._batch_bytes = self._batch, [], 0
            self._send((WRITE, batch))

    def _raise_error(self) -> None:
        """The child's write error, if it sent one: raised here, as BagWriter raises it."""
        if self._error is None and select.select([self._in], [], [], 0)[0]:
            reply = _recv(self._in)
            if reply is None:
                self._error = BrokenPipeError(32, "the bag writer process ended")
            elif reply[0] == ERROR:
                self._error = OSError(reply[1], reply[2])
        if self._error is not None:
            raise self._error

    def _request(self, frame, timeout_s: float):
        """Send ``frame``, wait for the reply that is not an earlier write error."""
        self._send(frame)
        while True:
            if not select.select([self._in], [], [], timeout_s)[0]:
                raise OSError(62, f"the bag writer process did not answer in {timeout_s:g} s")
            reply = _recv(self._in)
            if reply is None:
                raise BrokenPipeError(32, "the bag writer process ended")
            if reply[0] != ERROR or frame[0] in ("open", CLOSE):
                return reply

    def _reap(self) -> None:
        """Close the pipe (the child's end of input) and wait for it, by pid."""
        try:
            self._proc.stdin.close()
        except OSError:
            pass
        try:
            self._proc.wait(timeout=CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._proc.stdout.close()


# ---------------------------------------------------------------------- the child
def _open(args, reply) -> BagWriter | None:
    try:
        return BagWriter(args[0], args[1], args[2], args[3], args[4])
    except FileExistsError as e:
        reply((ERROR, "exists", 0, str(e)))
    except OSError as e:
        reply((ERROR, "os", e.errno, e.strerror or str(e)))
    return None


def _serve(inp: int, out: int) -> int:
    def reply(frame) -> None:
        _send(out, frame)

    first = _recv(inp)
    writer = _open(first[1:], reply) if first and first[0] == "open" else None
    if writer is None:
        return 0
    reply((READY,))
    failed = False
    while (frame := _recv(inp)) is not None:
        op = frame[0]
        if op == ABANDON:
            writer.abandon()
            return 0
        if failed and op != CLOSE:
            continue  # the error was sent: what comes after it is not written
        try:
            if op == TOPIC:
                writer.add_topic(frame[1])
            elif op == WRITE:
                for topic, data, t in frame[1]:
                    writer.write(topic, data, t)
            elif op == FLUSH:
                writer.flush()
            elif op == CLOSE:
                if failed:
                    reply((ERROR, 0, "the bag was abandoned after a write error"))
                    return 0
                writer.close()
                reply((CLOSED,))
                return 0
        except OSError as e:
            failed = True
            writer.abandon()
            reply((ERROR, e.errno, e.strerror or str(e)))
        except Exception as e:  # noqa: BLE001 - anything else: one line to the recorder
            failed = True
            writer.abandon()
            reply((ERROR, errno.EIO, f"the bag writer failed: {type(e).__name__}: {e}"))
    # the recorder's process ended without closing: keep what it sent, as a flush would
    if not failed:
        try:
            writer.flush()
        except OSError:
            pass
        writer.abandon()
    return 0


def main() -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    out = os.dup(1)  # the replies' pipe; anything printed goes to stderr, not into it
    os.dup2(2, 1)
    return _serve(0, out)


if __name__ == "__main__":
    sys.exit(main())
