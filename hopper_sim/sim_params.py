"""Parameter specifications of the simulator node (values: config/sim_node.yaml)."""

from hopper_sim.param_spec import Spec

SIM_SPECS = [
    Spec("model_file", str),
    Spec("goal_x_m", float, -1e3, 1e3, unit="m"),
    Spec("goal_y_m", float, -1e3, 1e3, unit="m"),
    Spec("duration_s", float, 0.05, 1e6, unit="s"),
    Spec("control_dt_s", float, 1e-3, 10.0, unit="s"),
    Spec("physics_dt_s", float, 1e-5, 2e-3, unit="s"),
    Spec("tip_rate_hz", float, 1.0, 10000.0, unit="Hz"),
    Spec("marker_rate_hz", float, 0.0, 1000.0, unit="Hz"),
    Spec("gravity_ramp_s", float, 0.0, 60.0, unit="s"),
    Spec("settle_s", float, 0.0, 60.0, unit="s"),
    Spec("mode", str, choices=("lockstep", "realtime")),
    Spec("real_time_factor", float, 0.01, 100.0),
    Spec("omega_min_rad_s", float, -1000.0, 1000.0, unit="rad/s"),
    Spec("omega_max_rad_s", float, 0.0, 1000.0, unit="rad/s"),
    Spec("command_timeout_s", float, 0.01, 60.0, unit="s"),
    # Comma-separated "node@topic" or "node@*" (every topic published in the graph): the
    # simulator starts only once each named node subscribes there, so nothing is missed.
    Spec("wait_for_subscriptions", str),
    Spec("startup_timeout_s", float, 0.1, 3600.0, unit="s"),
]
