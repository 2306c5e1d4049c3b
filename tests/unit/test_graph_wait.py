"""When a trial may start (hopper_sim.ros.graph_wait) on a stand-in graph: a stranger's
command publisher never stands in for the named controller, the controller needs its
reading subscription unless the readings are composed, the asked subscribers."""

from __future__ import annotations

from types import SimpleNamespace

from hopper_sim.common import contract
from hopper_sim.ros import graph_wait

CMD, GOAL = contract.ROTOR_COMMAND, contract.GOAL_DISTANCE


class Graph:
    """Topic -> publishing and subscribed node names, queried as a node queries."""

    def __init__(self, pubs=None, subs=None):
        self.pubs, self.subs = pubs or {}, subs or {}

    def get_publishers_info_by_topic(self, t):
        return [SimpleNamespace(node_name=n) for n in self.pubs.get(t, ())]

    def get_subscriptions_info_by_topic(self, t):
        return [SimpleNamespace(node_name=n) for n in self.subs.get(t, ())]

    def count_publishers(self, t):
        return len(self.pubs.get(t, ()))

    def get_topic_names_and_types(self):
        return [(t, ["x"]) for t in {*self.pubs, *self.subs, "/rosout"}]


def lockstep(graph, controller="hopper_asm", composed=False, nodes=(), topics=()):
    return graph_wait.missing(graph, lockstep=True, controller=controller,
                              readings_composed=composed, wait_nodes=list(nodes),
                              wait_topics=list(topics))  # fmt: skip


def test_a_strangers_publisher_does_not_start_a_named_controllers_trial():
    stranger = Graph({CMD: ["stranger"]}, {GOAL: ["stranger"]})
    assert lockstep(stranger) == f"'hopper_asm' publishing {CMD}"
    assert lockstep(stranger, controller="") == ""  # unnamed: any publisher will do
    assert lockstep(Graph(), controller="") == f"a controller publishing {CMD}"


def test_the_controller_needs_its_reading_subscription_unless_composed():
    half = Graph({CMD: ["stranger", "hopper_asm"]})
    assert lockstep(half) == f"'hopper_asm' subscribed to {GOAL}"
    assert lockstep(half, composed=True) == ""
    assert lockstep(Graph({CMD: ["hopper_asm"]}, {GOAL: ["hopper_asm"]})) == ""


def test_real_time_waits_for_no_controller_but_for_the_asked_subscribers():
    g = Graph({"/pose": ["hopper_sim"]}, {"/pose": ["viewer"]})
    ask = {"wait_nodes": ["rec", "viewer"], "wait_topics": ["*", "/pose"]}
    ask.update(lockstep=False, controller="hopper_asm", readings_composed=False)
    assert graph_wait.missing(g, **ask) == "subscription of 'rec' to /pose"
    g.subs["/pose"].append("rec")
    assert graph_wait.missing(g, **ask) == ""
