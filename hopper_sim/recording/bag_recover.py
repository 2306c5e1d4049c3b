"""Recover a bag (no rclpy): what a killed recorder left (every chunk it flushed, at most
``flush_period_s`` old when it died) written as a complete bag: MCAP with footer and
summary, and metadata.yaml with the right counts. Schemas, QoS and type hashes are taken
from the damaged file itself, not from the installed packages. A bag whose metadata.yaml
is damaged or untrue (``bag_directory.check_metadata``) is recovered the same way, as
``ros2 bag reindex`` would: its metadata.yaml written anew from the MCAP files
(``hopper-bag recover``, ``recording/bag.py``).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from hopper_sim.common.run_layout import PARAMS_DIR
from hopper_sim.recording.bag_reader import BagError, ReadReport, read_bag
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo


def recover(src: str | Path, dst: str | Path, progress: bool = False) -> ReadReport:
    """Rewrite what is readable of ``src`` as a complete bag ``dst`` (the run's custom data
    comes along, from the record at the start of each file, and a run directory's params/).
    On a write error (a full disk) nothing of ``dst`` is left behind, so a retry elsewhere
    or later is not blocked. ``progress``: a bar of the messages written on stderr, when
    that is a terminal."""
    report = ReadReport()
    writer = None
    dst = Path(dst)
    existed, had_params = dst.exists(), (dst / PARAMS_DIR).exists()
    try:
        for m in _counted(read_bag(src, report), progress):
            if writer is None:
                writer = BagWriter(dst, custom_data=report.custom_data)
            t = m.topic
            if t.name not in writer.topics:
                writer.add_topic(
                    TopicInfo(t.name, t.type, t.offered_qos, t.type_hash, t.definition)
                )
            writer.write(t.name, m.data, m.log_time_ns)
        if writer is not None:
            writer.close()
            _copy_params(Path(src), dst)
    except OSError as e:
        if writer is not None:
            writer.abandon()
        _remove_partial(dst, existed, had_params)
        msg = (
            f"{BagWriter.failure(e)} while recovering into {dst}: {e.strerror}; nothing left there"
        )
        raise BagError(msg) from None
    if writer is None:
        raise BagError(f"{src}: no readable message to recover ({report.describe()})")
    return report


def _counted(messages, progress: bool, every: int = 1000):
    """``messages`` as they are, counted on a tqdm bar (``every`` at a time: a bar's
    update a message would cost more than the message; a 250 s trial's 96,262 messages
    recover in ~1 s) where ``progress`` and stderr is a terminal (tqdm's disable=None)."""
    from tqdm import tqdm

    with tqdm(
        desc="recover", unit="msg", unit_scale=True, disable=None if progress else True
    ) as bar:
        n = 0
        for m in messages:
            yield m
            n += 1
            if n % every == 0:
                bar.update(every)
        bar.update(n % every)


def _copy_params(src: Path, dst: Path) -> None:
    """A run directory's params/ into the recovered bag (unless it has one), so that the
    recovered run is one ``check`` can verify: its verdict needs the trial's parameters."""
    if (src / PARAMS_DIR).is_dir() and not (dst / PARAMS_DIR).exists():
        shutil.copytree(src / PARAMS_DIR, dst / PARAMS_DIR)


def _remove_partial(dst: Path, existed: bool, had_params: bool) -> None:
    """Remove what a failed recover wrote: the directory if it made it, else its files
    (and params/, unless it was there before)."""
    if not existed:
        shutil.rmtree(dst, ignore_errors=True)
        return
    for f in [*dst.glob("*.mcap"), dst / "metadata.yaml"]:
        f.unlink(missing_ok=True)
    if not had_params:
        shutil.rmtree(dst / PARAMS_DIR, ignore_errors=True)
