"""Start and stop a ROS 2 node graph as separate processes (no rclpy import).

Used by ``run_demo.py``, the campaign runner and the tests, so that every graph:
- runs on its own ``ROS_DOMAIN_ID``, leased through a lock file so that graphs started
  by different processes at once never share one;
- limits discovery to this host (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), or, for
  a graph with a controller on another machine, opens it to the subnet (``SUBNET``, the
  user's ``ROS_STATIC_PEERS`` kept);
- stops every child by pid: SIGINT first (rclpy shuts down cleanly and files are
  closed), then SIGTERM, then SIGKILL after a deadline;
- never outlives its parent: each child inherits the read end of a pipe whose write end
  only the parent holds (``PARENT_FD_ENV``); when the parent dies, however it dies, the
  child reads EOF and stops itself (``ros.node_main``), and each child holds the
  domain lease too, so the domain is not handed out again before the last child is gone.
"""

from __future__ import annotations

import enum
import fcntl
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from hopper_sim.common.contract import PARENT_FD_ENV, ExitCode

# Fast DDS on Linux supports domain ids 0..232; with several participants per host the
# port arithmetic stays valid up to 101. 0 is left to the user's own default graph.
DOMAIN_ID_RANGE = range(1, 101)
# What a user may name (``--domain-id``, ``ROS_DOMAIN_ID``): every id whose well-known
# ports fit in 16 bits (7400 + 250 * 232 + 11 + 2 * participants < 65536), as ROS 2's
# own domain id documentation states for Linux.
USER_DOMAIN_IDS = range(0, 233)


class Discovery(enum.Enum):
    """Whom a graph's participants discover (``ROS_AUTOMATIC_DISCOVERY_RANGE``)."""

    LOCALHOST = "localhost"  # this host only: graphs of tests and campaigns stay apart
    SUBNET = "subnet"  # multicast on the subnet plus ROS_STATIC_PEERS: a remote controller

    def __str__(self) -> str:
        return self.value


class DomainTaken(RuntimeError):
    """The asked domain is leased by another graph of this host."""


DOMAIN_LOCK_DIR = Path(os.environ.get("HOPPER_DOMAIN_LOCK_DIR", "/tmp/hopper-domain-locks"))


class DomainLease:
    """An exclusive ROS_DOMAIN_ID for this process, held until ``release()``."""

    def __init__(self, domain_id: int | None = None):
        DOMAIN_LOCK_DIR.mkdir(parents=True, exist_ok=True)
        candidates = [domain_id] if domain_id is not None else self._order()
        for cand in candidates:
            fd = os.open(DOMAIN_LOCK_DIR / f"{cand}.lock", os.O_CREAT | os.O_RDWR, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                continue
            self.domain_id = cand
            self.fd = fd
            return
        if domain_id is not None:
            raise DomainTaken(f"ROS_DOMAIN_ID {domain_id} is in use by another hopper graph")
        raise RuntimeError(f"no free ROS_DOMAIN_ID in {DOMAIN_ID_RANGE}")

    @staticmethod
    def _order() -> list[int]:
        # Start at a pid-dependent place so concurrent allocators rarely collide on the lock.
        ids = list(DOMAIN_ID_RANGE)
        k = os.getpid() % len(ids)
        return ids[k:] + ids[:k]

    def release(self) -> None:
        """Close this process's hold (children that inherited the lock keep it)."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


def ros_env(
    domain_id: int,
    base: dict[str, str] | None = None,
    discovery: Discovery = Discovery.LOCALHOST,
) -> dict[str, str]:
    """Environment for a node of the graph on ``domain_id``: discovery limited to this
    host (the user's static peers dropped), or open to the subnet (theirs kept)."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery.name
    if discovery is Discovery.LOCALHOST:
        env.pop("ROS_STATIC_PEERS", None)
    env["PYTHONUNBUFFERED"] = "1"
    # Line-buffered node logs so a failing node's last words reach its log file.
    env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "1")
    # A node that dies on a signal (a crash in a native library) leaves the Python stack
    # of every thread in its log.
    env.setdefault("PYTHONFAULTHANDLER", "1")
    return env


@dataclass
class NodeProcess:
    name: str
    argv: list[str]
    log_path: Path
    popen: subprocess.Popen = field(repr=False)

    @property
    def pid(self) -> int:
        return self.popen.pid

    def returncode(self) -> int | None:
        return self.popen.poll()

    def log_tail(self, lines: int = 20) -> str:
        return log_tail(self.log_path, lines)


def log_path(log_dir: Path, name: str) -> Path:
    """Where the process ``name`` of a graph logging into ``log_dir`` writes its log."""
    return Path(log_dir) / f"{name}.log"


def log_tail(path: Path, lines: int = 20) -> str:
    """The last ``lines`` lines of the log at ``path`` ("" if there is none)."""
    try:
        text = Path(path).read_text(errors="replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-lines:])


class Graph:
    """A set of node processes sharing one leased ROS domain."""

    def __init__(
        self,
        log_dir: Path,
        domain_id: int | None = None,
        env: dict | None = None,
        prefix: Sequence[str] = (),
        discovery: Discovery = Discovery.LOCALHOST,
        lease: DomainLease | None = None,
    ):
        """``prefix``: a command put before each node's interpreter (as ``ros2 run
        --prefix``), e.g. a profiler or valgrind; it must exec or run the command it is
        given in the same process for the graph's stop by pid to reach the node.
        ``domain_id``: that domain (DomainTaken if another graph holds it), else a free
        one of ``DOMAIN_ID_RANGE``; ``lease``: one already taken (instead of ``domain_id``)."""
        self.prefix = list(prefix)
        self.lease = lease or DomainLease(domain_id)
        self.domain_id = self.lease.domain_id
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        # Parent-liveness pipe: the children get the read end, only we hold the write end.
        self._life_r, self._life_w = os.pipe()
        self.discovery = discovery
        self.env = ros_env(self.domain_id, env, discovery)
        self.nodes: list[NodeProcess] = []

    # -- starting -----------------------------------------------------------------
    def start(
        self, name: str, argv: list[str], cwd: Path | None = None, pipes: bool = False
    ) -> NodeProcess:
        """``pipes``: the child's stdin and stdout are pipes to this process (a campaign's
        worker takes its requests and gives its replies there), its stderr the log."""
        path = log_path(self.log_dir, name)
        log = open(path, "ab")
        try:
            popen = subprocess.Popen(
                argv,
                # only the graph's own children get the pipe (not every user of self.env)
                env={**self.env, PARENT_FD_ENV: str(self._life_r)},
                cwd=cwd,
                stdin=subprocess.PIPE if pipes else subprocess.DEVNULL,
                stdout=subprocess.PIPE if pipes else log,
                stderr=log if pipes else subprocess.STDOUT,
                # Own process group: a Ctrl-C at the terminal reaches only run_demo, which
                # then stops the children in order and by pid.
                start_new_session=True,
                # The children hold the domain lease and the liveness pipe's read end.
                pass_fds=(self.lease.fd, self._life_r),
            )
        finally:
            log.close()
        node = NodeProcess(name, list(argv), path, popen)
        self.nodes.append(node)
        return node

    def start_module(
        self, name: str, module: str, args: Iterable[str] = (), pipes: bool = False
    ) -> NodeProcess:
        """Start ``python -m module args...`` with this interpreter (after the prefix)."""
        return self.start(name, [*self.prefix, sys.executable, "-m", module, *args], pipes=pipes)

    # -- watching -----------------------------------------------------------------
    def failed(self) -> list[NodeProcess]:
        """Nodes that exited with a non-zero code."""
        return [n for n in self.nodes if n.returncode() not in (None, ExitCode.OK)]

    def exited(self) -> list[NodeProcess]:
        return [n for n in self.nodes if n.returncode() is not None]

    def alive(self) -> list[NodeProcess]:
        return [n for n in self.nodes if n.returncode() is None]

    # -- stopping -----------------------------------------------------------------
    def stop_node(self, node: NodeProcess, timeout_s: float = 5.0) -> int:
        return _stop_processes([node], timeout_s)[node.name]

    def stop(
        self,
        timeout_s: float = 5.0,
        order: list[str] | None = None,
        timeouts: dict[str, float] | None = None,
    ) -> dict[str, int]:
        """Stop all nodes (those named in ``order`` first, in that order); return exit codes.
        ``timeouts``: a longer deadline for some nodes (the recorder drains its backlog)."""
        codes: dict[str, int] = {}
        first = [n for name in (order or []) for n in self.nodes if n.name == name]
        rest = [n for n in self.nodes if n not in first]
        for group in [[n] for n in first] + [rest]:
            longest = max([timeout_s, *((timeouts or {}).get(n.name, 0.0) for n in group)])
            codes.update(_stop_processes(group, longest))
        self.lease.release()
        for fd in (self._life_r, self._life_w):
            if fd is not None:
                os.close(fd)
        self._life_r = self._life_w = None
        return codes

    def __enter__(self) -> Graph:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _stop_processes(nodes: list[NodeProcess], timeout_s: float) -> dict[str, int]:
    """SIGINT, then SIGTERM, then SIGKILL, each with a share of the deadline; by pid only."""
    for sig, share in ((signal.SIGINT, 0.7), (signal.SIGTERM, 0.2), (signal.SIGKILL, None)):
        live = [n for n in nodes if n.popen.poll() is None]
        if not live:
            break
        for n in live:
            try:
                os.kill(n.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + (timeout_s * share if share else 5.0)
        wait_until(lambda group=live: all(n.popen.poll() is not None for n in group), deadline)
    for n in nodes:
        if n.popen.poll() is None:
            n.popen.wait(5.0)
    return {n.name: n.popen.returncode for n in nodes}


def wait_until(predicate: Callable[[], bool], deadline: float, poll_s: float = 0.02) -> bool:
    """Poll ``predicate`` until it holds or ``deadline`` (time.monotonic) passes."""
    while True:
        if predicate():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(poll_s)
