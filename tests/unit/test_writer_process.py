"""The bag writer in a child process against the one in the recorder's own: the same
files, the same refusals, errors raised where BagWriter raises them, a child that ends
with its parent and leaves what it was sent."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap

import pytest
from conftest import wait_for
from process_helpers import alive

from hopper_sim.recording import writer_process
from hopper_sim.recording.bag_reader import ReadReport, read_bag
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.recording.writer_process import BagWriterProcess

TOPICS = [
    TopicInfo("/a", "std_msgs/msg/String", [{"depth": 1}], "RIHS01_a"),
    TopicInfo("/b", "std_msgs/msg/String", [], "RIHS01_b"),
]


def cdr_string(text: str) -> bytes:
    data = text.encode() + b"\0"
    body = len(data).to_bytes(4, "little") + data
    return b"\0\1\0\0" + body + bytes(-len(body) % 4)


def write_some(w, n: int = 700) -> None:
    """Two topics, a flush every 100 messages, a topic added after the first flush, the
    last messages after the last flush (they reach the file at close)."""
    w.add_topic(TOPICS[0])
    for k in range(n):
        if k == 150:
            w.add_topic(TOPICS[1])
        topic = "/b" if k > 150 and k % 3 == 0 else "/a"
        w.write(topic, cdr_string(f"m{k}"), 1_000 + k * 5_000_000)
        if k % 100 == 99:
            w.flush()


def test_the_child_writes_the_files_the_recorders_own_writer_writes(tmp_path):
    kw = {"max_file_bytes": 2_000, "custom_data": {"seed": "7"}}  # several files
    a, b = tmp_path / "inline" / "bag", tmp_path / "child" / "bag"  # the same names inside
    inline, child = BagWriter(a, **kw), BagWriterProcess(b, **kw)
    for w in (inline, child):
        write_some(w)
        w.close()
    assert child.counts == inline.counts and sum(child.counts.values()) == 700
    names = sorted(p.name for p in a.iterdir())
    assert len(names) > 3 and sorted(p.name for p in b.iterdir()) == names
    for name in names:
        assert (b / name).read_bytes() == (a / name).read_bytes(), name


def test_the_child_refuses_what_bag_writer_refuses(tmp_path):
    BagWriter(tmp_path / "bag").close()
    with pytest.raises(FileExistsError, match="already holds a bag"):
        BagWriterProcess(tmp_path / "bag")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError):
        BagWriterProcess(tmp_path / "file" / "bag")  # under a file: no directory there


def test_a_child_that_died_is_an_os_error_on_the_next_write(tmp_path):
    w = BagWriterProcess(tmp_path / "bag")
    w.add_topic(TOPICS[0])
    os.kill(w._proc.pid, signal.SIGKILL)
    w._proc.wait()
    with pytest.raises(OSError):
        for k in range(writer_process.BATCH_MESSAGES * 2):
            w.write("/a", cdr_string("x"), k)
        w.flush()
    w.abandon()  # no error, nothing left running
    assert w._proc.returncode is not None


def test_the_child_ignores_stop_signals_and_ends_with_its_parent(tmp_path):
    """A parent killed after a flush and one more batch: the child, sent SIGINT and SIGTERM
    first (they reach a process group), keeps going; at its parent's end it writes what it
    was sent, the unflushed batch too, and exits; the bag reads back all of it, without its
    footer (as a killed recorder's)."""
    bag = tmp_path / "bag"
    parent = textwrap.dedent(f"""
        import os, signal, sys
        from hopper_sim.recording.writer_process import BagWriterProcess
        from hopper_sim.recording.bag_writer import TopicInfo
        w = BagWriterProcess({str(bag)!r})
        w.add_topic(TopicInfo("/a", "std_msgs/msg/String", [], ""))
        for k in range(300):
            w.write("/a", b"\\0\\1\\0\\0" + (2).to_bytes(4, "little") + b"x\\0\\0\\0", k)
        w.flush()
        os.kill(w._proc.pid, signal.SIGINT)
        os.kill(w._proc.pid, signal.SIGTERM)
        for k in range(300, 300 + {writer_process.BATCH_MESSAGES}):  # one batch, unflushed
            w.write("/a", b"\\0\\1\\0\\0" + (2).to_bytes(4, "little") + b"x\\0\\0\\0", k)
        print(w._proc.pid, flush=True)
        sys.stdin.readline()
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    proc = subprocess.Popen(
        [sys.executable, "-c", parent], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    child = int(proc.stdout.readline())
    assert alive(child)  # after SIGINT and SIGTERM, and it took the batch after them
    proc.stdin.write("\n")
    proc.stdin.flush()
    assert proc.wait(timeout=30) == -signal.SIGKILL
    wait_for(lambda: not alive(child), 10, "the writer process to end with its parent")
    report = ReadReport()
    assert sum(1 for _ in read_bag(bag, report)) == 300 + writer_process.BATCH_MESSAGES
    assert not report.complete


def test_a_type_with_no_definition_is_refused_in_the_recorder_and_writing_goes_on(tmp_path):
    w = BagWriterProcess(tmp_path / "bag")
    w.add_topic(TOPICS[0])
    with pytest.raises(LookupError):
        w.add_topic(TopicInfo("/x", "no_such_pkg/msg/Nothing", [], ""))
    w.write("/a", cdr_string("still"), 1)
    with pytest.raises(KeyError):
        w.write("/x", cdr_string("x"), 2)  # never added, as BagWriter
    w.close()
    assert [m.topic.name for m in read_bag(tmp_path / "bag")] == ["/a"]


def test_a_write_error_found_at_close_is_raised_and_the_child_reaped(tmp_path):
    """The child fails on a file it cannot open (the bag's directory gone when the bag
    splits): close raises it as an OSError, and nothing is left running."""
    bag = tmp_path / "bag"
    w = BagWriterProcess(bag, max_file_bytes=600)
    w.add_topic(TOPICS[0])
    w.write("/a", cdr_string("first"), 1)
    w.flush()
    shutil.rmtree(bag)
    for k in range(40):
        w.write("/a", cdr_string("x" * 40), 2 + k)
    with pytest.raises(OSError):
        w.close()
    assert w._proc.returncode is not None
