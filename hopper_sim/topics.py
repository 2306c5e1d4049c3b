"""The graph's topic names, in one place (see README "Topic contract"); their QoS is in
``hopper_sim.qos``. No rclpy import: the graph runner uses these too."""

CLOCK = "/clock"
POSE = "/hopper/pose"  # geometry_msgs/PoseStamped: J (beam-foot point), foot heading
TIP_STATE = "/hopper/tip_state"  # hopper_interfaces_msgs/TipState, tip_rate_hz
ROTOR_STATE = "/hopper/rotor_state"  # hopper_interfaces_msgs/RotorState, once per control period
GOAL_DISTANCE = (
    "/hopper/goal_distance"  # hopper_interfaces_msgs/GoalDistance, once per control period
)
TRIAL_STATUS = "/hopper/trial_status"  # hopper_interfaces_msgs/TrialStatus, once per control period
ROTOR_COMMAND = "/hopper/rotor_command"  # hopper_interfaces_msgs/RotorCommand, controller -> sim
ASM_STATE = "/hopper/asm_state"  # hopper_interfaces_msgs/AsmState, once per control step
TRIAL_METRICS = "/hopper/trial_metrics"  # hopper_interfaces_msgs/TrialMetrics, recorder
MARKERS = "/hopper/markers"  # visualization_msgs/MarkerArray, ~25 Hz sim time
ROBOT_DESCRIPTION = "/robot_description"  # std_msgs/String (URDF), transient local
GRAPH_TOPICS = (
    CLOCK,
    POSE,
    TIP_STATE,
    ROTOR_STATE,
    GOAL_DISTANCE,
    TRIAL_STATUS,
    ROTOR_COMMAND,
    ASM_STATE,
    TRIAL_METRICS,
    MARKERS,
    ROBOT_DESCRIPTION,
)


def expected_counts(
    duration_s: float, control_dt_s: float, tip_rate_hz: float, marker_rate_hz: float
) -> dict[str, int]:
    """What the lockstep simulator and its controller publish in a trial that runs its
    whole duration (README "Topic contract"): readings at t_0 .. t_N (N = duration /
    control period) with their clock, pose and rotor state; a command answering each; the
    tip samples of the N periods and every (tip_rate / marker_rate)-th a marker array.
    A bag short of these lost messages (``python -m hopper_sim.bag check``)."""
    steps = round(duration_s / control_dt_s)
    tips = steps * round(tip_rate_hz * control_dt_s)
    out = dict.fromkeys((CLOCK, GOAL_DISTANCE, POSE, ROTOR_STATE, ROTOR_COMMAND), steps + 1)
    out[TIP_STATE] = tips
    if marker_rate_hz > 0:
        out[MARKERS] = tips // max(1, round(tip_rate_hz / marker_rate_hz))
    return out
