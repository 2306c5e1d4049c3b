"""One campaign at a time in an output directory (no rclpy): ``hold_out_dir`` holds it,
and a second campaign into it is refused (``Busy``) before it writes anything."""

from __future__ import annotations

import fcntl
import os
import threading
from contextlib import contextmanager
from pathlib import Path

from hopper_sim.common.run_layout import LOCK_FILE


class Busy(Exception):
    """Another campaign holds the output directory."""


_held: dict[Path, int] = {}  # output directories this process holds -> how many holds
_held_lock = threading.Lock()


@contextmanager
def hold_out_dir(out: Path):
    """Hold ``out`` for one campaign: an exclusive ``flock`` on ``out/.campaign.lock``,
    which the OS releases when the holder ends, even by SIGKILL (a killed campaign's rerun
    resumes). Raises ``Busy`` at once, having written nothing, while another process holds
    it (the lock file then exists, so opening it creates nothing). Re-entrant within a
    process (run_demo holds it over the campaign and its analysis, ``run_campaign`` too)."""
    key = out.resolve()
    with _held_lock:
        if key in _held:
            _held[key] += 1
            fd = None
        else:
            fd = _lock(out)
            _held[key] = 1
    try:
        yield
    finally:
        with _held_lock:
            _held[key] -= 1
            if not _held[key]:
                del _held[key]
                if fd is not None:
                    os.close(fd)  # releases the flock


def _lock(out: Path) -> int:
    """The locked descriptor of ``out``'s lock file (not inherited by the graphs' nodes)."""
    if (out / LOCK_FILE).exists():
        fd = os.open(out / LOCK_FILE, os.O_RDWR)
    else:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
        os.close(fd)
        raise Busy(
            f"{out} is held by another campaign (pid {holder}): wait for it to end or "
            "choose another --out"
        ) from None
    except BaseException:
        os.close(fd)
        raise
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return fd
