"""Parameter specifications of the recorder node (values: config/recorder_node.yaml)."""

import re

from hopper_sim.common.contract import GRAPH_TOPICS, ROS_OWN_TOPICS
from hopper_sim.common.param_spec import Spec, values
from hopper_sim.recording.bag_writer import Compression

RECORDER_SPECS = [
    Spec("bag_path", str),
    Spec("topics", list, length=(0, 1000), item=str),
    Spec("record_all", bool),
    Spec("topics_regex", str),
    Spec("exclude_regex", str),
    Spec("compression", str, choices=values(Compression)),
    Spec("flush_period_s", float, 0.01, 60.0, unit="s"),
    Spec("max_bag_size_bytes", int, 0, 2**50, unit="bytes"),
    Spec("max_bag_duration_s", float, 0.0, 1e7, unit="s"),
    Spec("discovery_period_s", float, 0.01, 60.0, unit="s"),
    Spec("publish_metrics", bool),
    Spec("custom_data", list, length=(0, 1000), item=str),
]


class TopicFilter:
    """Which topics the recorder takes: ``topics`` (a list) if given; else the graph's own
    contract topics, or with ``record_all`` any topic; of those, the ones matching
    ``topics_regex`` and not ``exclude_regex`` (as ros2 bag record --topics / --all /
    --regex / --exclude). A stranger's topic on the domain is not recorded by default."""

    def __init__(
        self, topics: list[str], topics_regex: str, exclude_regex: str, record_all: bool = False
    ):
        self.listed = {t.strip() for t in topics if t.strip()}
        self.record_all = record_all
        self.include = re.compile(topics_regex)  # re.error for a bad pattern
        self.exclude = re.compile(exclude_regex) if exclude_regex else None

    @classmethod
    def from_params(cls, p: dict) -> "TopicFilter":
        return cls(p["topics"], p["topics_regex"], p["exclude_regex"], p["record_all"])

    @property
    def takes_everything(self) -> bool:
        return (
            self.record_all
            and not self.listed
            and not self.exclude
            and self.include.pattern in (".*", "")
        )

    def __call__(self, topic: str) -> bool:
        if topic in ROS_OWN_TOPICS or (self.exclude and self.exclude.search(topic)):
            return False
        if self.listed:
            return topic in self.listed
        if not self.record_all and topic not in GRAPH_TOPICS:
            return False
        return bool(self.include.search(topic))
