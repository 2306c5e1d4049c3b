"""Trials read back from their bags alone (no ROS graph, no rclpy): the messages of each
topic, decoded with the schemas stored in the bag (mcap_ros2), fed through the same
``TrialMetrics`` the live recorder runs, so the numbers are the live ones; a trial's
summary row; the cells of a grid campaign; a characterization run's row."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from hopper_sim.analysis.characterization import characterization_row
from hopper_sim.analysis.trial_metrics import TrialMetrics
from hopper_sim.common import contract
from hopper_sim.common.cells import write_rows
from hopper_sim.common.ros_time import NS_PER_S, seconds
from hopper_sim.recording.bag_reader import ReadReport, read_bag

SUMMARY_COLUMNS = [
    "sigma",
    "trial",
    "seed",
    "unstable",
    "unstable_time_s",
    "mean_distance_m",
    "min_distance_m",
    "final_distance_m",
    "switches",
    "duration_s",
    "min_distance_time_s",
    "bag",
]


@dataclass
class Trial:
    bag: Path
    report: ReadReport
    custom: dict
    metrics: TrialMetrics = field(default_factory=TrialMetrics)
    t_d: list = field(default_factory=list)  # s, one per counted reading
    d: list = field(default_factory=list)  # m
    # rad, the bearing of each counted reading; NaN from a bag recorded before GoalDistance
    # carried it (decoded with the bag's own schema, which has no bearing_rad)
    bearing: list = field(default_factory=list)
    t_w: list = field(default_factory=list)  # s, AsmState stamps
    omega: list = field(default_factory=list)  # rad/s
    activity: list = field(default_factory=list)
    attractors: list = field(default_factory=list)
    goal: tuple[float, float] | None = None  # m, as every GoalDistance carries it
    t_pose: list = field(default_factory=list)
    xy: list = field(default_factory=list)
    heading: list = field(default_factory=list)
    t_cmd: list = field(default_factory=list)
    cmd: list = field(default_factory=list)
    t_tip: list = field(default_factory=list)  # only with load_trial(..., tip=True)
    tip: list = field(default_factory=list)

    def number(self, key: str, default=math.nan) -> float:
        try:
            return float(self.custom[key])
        except (KeyError, TypeError, ValueError):
            return default

    @property
    def label(self) -> str:
        return self.bag.name

    # The feed, one method a topic, from the values of a message (its stamp as sec and
    # nanosec): the bag's messages decoded with its own schemas (``load_trial``) and the
    # bytes a recorder wrote, read as they were written (a campaign's worker) go through
    # the same lines, so both give the same trial to the last bit.
    def on_goal(self, sec, nsec, distance_m, goal_x, goal_y, bearing_rad=math.nan) -> None:
        self.goal = (goal_x, goal_y)
        if self.metrics.on_distance(sec * NS_PER_S + nsec, distance_m):
            self.t_d.append(seconds(sec, nsec))
            self.d.append(distance_m)
            self.bearing.append(bearing_rad)

    def on_asm(self, sec, nsec, basin, omega_rad_s, activity, attractors_rad_s) -> None:
        self.metrics.on_basin(sec * NS_PER_S + nsec, basin)
        self.t_w.append(seconds(sec, nsec))
        self.omega.append(omega_rad_s)
        self.activity.append(activity)
        self.attractors = list(attractors_rad_s)

    def on_status(self, sec, nsec, phase) -> None:
        self.metrics.on_status(phase, sec * NS_PER_S + nsec)

    def on_pose(self, sec, nsec, x, y, qz, qw) -> None:
        t = seconds(sec, nsec)
        if not self.t_pose or t > self.t_pose[-1]:
            self.t_pose.append(t)
            self.xy.append((x, y))
            self.heading.append(2 * math.atan2(qz, qw))

    def on_command(self, sec, nsec, omega_rad_s) -> None:
        self.t_cmd.append(seconds(sec, nsec))
        self.cmd.append(omega_rad_s)

    def on_tip(self, sec, nsec, x, y, z) -> None:
        self.t_tip.append(seconds(sec, nsec))
        self.tip.append((x, y, z))


def decoded_messages(bag: str | Path, wanted: set[str], report: ReadReport):
    """(topic, message) of every readable message of ``wanted`` topics, in log-time order,
    decoded with the bag's own schemas; an undecodable payload ends the usable part
    (``report`` says so)."""
    factory = DecoderFactory()
    decoders: dict[str, object] = {}
    for m in read_bag(bag, report):
        name = m.topic.name
        if name not in wanted:
            continue
        dec = decoders.get(name)
        if dec is None:
            schema = Schema(
                id=len(decoders) + 1,
                name=m.topic.type,
                encoding="ros2msg",
                data=m.topic.definition.encode(),
            )
            dec = decoders[name] = factory.decoder_for("cdr", schema)
        try:
            msg = dec(m.data)
        except Exception as e:  # a payload that does not decode ends the usable part
            report.complete = False
            report.problems.append(f"{name}: undecodable payload ({type(e).__name__})")
            return
        yield name, msg


# The topics a trial's summary and figures read (``load_trial``; a campaign's recorder
# keeps their bytes for ``launch.live_summary``)
SUMMARY_TOPICS = frozenset({contract.GOAL_DISTANCE, contract.ASM_STATE, contract.TRIAL_STATUS,
                            contract.POSE, contract.ROTOR_COMMAND})  # fmt: skip
# A row stored in a run's outcome.yaml as its trial ended is used again only if it was made
# by this version of the summary: bump it when TrialMetrics or ``summary_row`` change
SUMMARY_VERSION = 1


def stored_summary(outcome: dict) -> dict | None:
    """The summary row an outcome stored as its trial ended (without its bag's path), if
    this code would write the same one: the same version and columns; None otherwise (the
    bag is read again)."""
    row = outcome.get("summary")
    if outcome.get("summary_version") != SUMMARY_VERSION or not isinstance(row, dict):
        return None
    return row if set(row) | {"bag"} == set(SUMMARY_COLUMNS) else None


def load_trial(bag: str | Path, tip: bool = False) -> Trial:
    """Read one trial's bag; a damaged bag gives a partial trial (report says so).
    ``tip`` also decodes the 100 Hz tip states (for the characterization FFT)."""
    report = ReadReport()
    wanted = set(SUMMARY_TOPICS) | ({contract.TIP_STATE} if tip else set())
    trial = Trial(Path(bag), report, {})
    for name, msg in decoded_messages(bag, wanted, report):
        _feed(trial, name, msg)
    trial.custom = report.custom_data
    return trial


def _feed(trial: Trial, name: str, msg) -> None:
    """One decoded message of the bag into ``trial`` (its values: ``Trial``'s feed)."""
    sec, nsec = msg.header.stamp.sec, msg.header.stamp.nanosec
    if name == contract.GOAL_DISTANCE:
        bearing = getattr(msg, "bearing_rad", math.nan)
        trial.on_goal(sec, nsec, msg.distance_m, msg.goal.x, msg.goal.y, bearing)
    elif name == contract.ASM_STATE:
        trial.on_asm(
            sec, nsec, msg.nearest_attractor, msg.omega_rad_s, msg.activity, msg.attractors_rad_s
        )
    elif name == contract.TRIAL_STATUS:
        trial.on_status(sec, nsec, msg.phase)
    elif name == contract.POSE:
        p, q = msg.pose.position, msg.pose.orientation
        trial.on_pose(sec, nsec, p.x, p.y, q.z, q.w)
    elif name == contract.ROTOR_COMMAND:
        trial.on_command(sec, nsec, msg.omega_rad_s)
    elif name == contract.TIP_STATE:
        trial.on_tip(sec, nsec, msg.position.x, msg.position.y, msg.position.z)


# A run directory's Fig. 10 series, saved as its trial ended (a campaign's worker, from
# what its recorder wrote): the campaign's figures are drawn from them without the bag
SERIES_FILE = "trial_series.npz"
SERIES = ("t_d", "d", "t_w", "omega")


def save_series(trial: Trial, run_dir: Path) -> Path:
    """``trial``'s Fig. 10 series into ``run_dir`` (float64, every value as it was)."""
    path = Path(run_dir) / SERIES_FILE
    np.savez(path, **{k: np.asarray(getattr(trial, k), dtype=np.float64) for k in SERIES})
    return path


def known_trial(bag: Path, custom: dict) -> Trial:
    """A trial analysed as it ended: its custom data and its Fig. 10 series
    (``save_series``), its bag not read."""
    trial = Trial(Path(bag), ReadReport(), dict(custom))
    with np.load(Path(bag) / SERIES_FILE) as saved:
        for k in SERIES:
            setattr(trial, k, saved[k].tolist())
    return trial


def summary_row(trial: Trial) -> dict:
    m = trial.metrics
    return {
        "sigma": trial.number("sigma"),
        "trial": int(trial.number("trial", -1)),
        "seed": int(trial.number("seed", -1)),
        "unstable": int(m.unstable),
        "unstable_time_s": m.unstable_time_s,
        "mean_distance_m": m.mean_distance_m,
        "min_distance_m": m.min_distance_m,
        "final_distance_m": m.distance_m,
        "switches": m.switches,
        "duration_s": trial.t_d[-1] if trial.t_d else math.nan,
        "min_distance_time_s": m.min_distance_time_s,
        "bag": str(trial.bag) + ("" if trial.report.complete else " (partial)"),
    }


def write_summary(rows: list[dict], path: Path, extra_columns: list[str] | None = None) -> None:
    """``summary.csv``: a row a trial, ``SUMMARY_COLUMNS`` and the ``extra_columns``."""
    write_rows(path, rows, SUMMARY_COLUMNS + (extra_columns or []))


# ---------------------------------------------------------------------------- figures


def find_bags(path: Path) -> list[Path]:
    """A bag directory, a bare .mcap, or a directory whose subdirectories are bags."""
    if path.is_file() or (path / "metadata.yaml").is_file() or any(path.glob("*.mcap")):
        return [path]
    return sorted(
        p
        for p in path.iterdir()
        if p.is_dir() and ((p / "metadata.yaml").is_file() or any(p.glob("*.mcap")))
    )


GRID_COLUMNS = [
    "trials",
    "mean_distance_m",
    "std_mean_distance_m",
    "min_distance_m",
    "unstable_pct",
]


def grid_cells(rows: list[dict], names: list[str]) -> list[dict]:
    """Per (sigma, grid setting): the trials' mean of the average and of the minimum
    distance, and the % unstable (Fig. 9's three criteria). ``rows`` carry the grid
    parameters as columns; best first (lowest average distance, the paper's criterion)."""
    cells: dict[tuple, list[dict]] = {}
    for r in rows:
        cells.setdefault((r["sigma"], *(r[n] for n in names)), []).append(r)
    out = []
    for key, rs in cells.items():
        mean_d = [r["mean_distance_m"] for r in rs]
        out.append(
            {
                "sigma": key[0],
                **dict(zip(names, key[1:], strict=True)),
                "trials": len(rs),
                "mean_distance_m": float(np.mean(mean_d)),
                "std_mean_distance_m": float(np.std(mean_d)),
                "min_distance_m": float(np.mean([r["min_distance_m"] for r in rs])),
                "unstable_pct": 100.0 * float(np.mean([r["unstable"] for r in rs])),
            }
        )
    return sorted(out, key=lambda c: (c["mean_distance_m"], c["min_distance_m"]))


def characterization_rows(trials: list[Trial]) -> list[dict]:
    rows = []
    for t in sorted(trials, key=lambda t: t.number("omega_rad_s")):
        row = characterization_row(
            t.number("omega_rad_s"), t.t_pose, t.xy, t.heading, t.t_tip, t.tip, t.metrics.unstable
        )
        row["trajectory"] = np.array(t.xy)
        rows.append(row)
    return rows
