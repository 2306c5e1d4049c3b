"""When a trial may start: what the simulator waits for on the ROS graph before step 0.

``missing(graph, ...)`` reads the graph through a node's own queries
(``get_publishers_info_by_topic``, ``get_subscriptions_info_by_topic``,
``get_topic_names_and_types``, ``count_publishers``) and says what is not there yet
("" once nothing is), so the rules are tested on a stand-in graph without rclpy.

- **Lockstep needs its controller.** With a named controller (sim_node.yaml
  ``controller_node``, what run_demo sets) that is its own command publisher and, where the
  readings go over the middleware, its reading subscription: any other publisher of the
  command (a stranger on the domain) would start the trial before the controller is up,
  and a step answered only by strangers fails after the give-up time. Unnamed, any
  command publisher will do.
- **Subscribers asked for** (``wait_for_nodes`` paired with ``wait_for_topics``): each node
  subscribed to its topic; the topic ``*`` stands for every topic with a publisher except
  ROS's own.
"""

from __future__ import annotations

from hopper_sim.common import contract


def _names(infos) -> set[str]:
    return {i.node_name for i in infos}


def controller_missing(graph, controller: str, readings_composed: bool) -> str:
    """What the lockstep trial's controller still lacks on ``graph``, or ""."""
    cmd = contract.ROTOR_COMMAND
    if not controller:
        return "" if graph.count_publishers(cmd) >= 1 else f"a controller publishing {cmd}"
    if controller not in _names(graph.get_publishers_info_by_topic(cmd)):
        return f"'{controller}' publishing {cmd}"
    if readings_composed:  # delivered inside the process: no subscription on the graph
        return ""
    if controller not in _names(graph.get_subscriptions_info_by_topic(contract.GOAL_DISTANCE)):
        return f"'{controller}' subscribed to {contract.GOAL_DISTANCE}"
    return ""


def subscribers_missing(graph, nodes: list[str], topics: list[str]) -> str:
    """The first of the asked subscriptions (``nodes[i]`` to ``topics[i]``) not on
    ``graph``, or ""."""
    for node_name, topic in zip(nodes, topics, strict=True):
        if topic == "*":
            wanted = [
                t
                for t, _ in graph.get_topic_names_and_types()
                if t not in contract.ROS_OWN_TOPICS and graph.get_publishers_info_by_topic(t)
            ]
        else:
            wanted = [topic]
        for t in wanted:
            if node_name not in _names(graph.get_subscriptions_info_by_topic(t)):
                return f"subscription of '{node_name}' to {t}"
    return ""


def missing(graph, *, lockstep: bool, controller: str, readings_composed: bool,
            wait_nodes: list[str], wait_topics: list[str]) -> str:  # fmt: skip
    """What the trial still waits for on ``graph`` ("" when it may start)."""
    if lockstep:
        what = controller_missing(graph, controller, readings_composed)
        if what:
            return what
    return subscribers_missing(graph, wait_nodes, wait_topics)
