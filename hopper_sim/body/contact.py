"""Ground contact model of the paper, Eqs. 2-7 (Table 2 coefficients), per contact point.

While a point is on or below the ground (z <= 0):
    f_x = -k_x (x - x0) - d_x xdot                      (Eq. 2)
    f_y = -k_y (y - y0) - d_y ydot                      (Eq. 3)
    f_z = max(0, -k_z z - d_z zdot)                     (Eqs. 4, 6, 7; the ground never pulls)
with (x0, y0) the point where it touched down, reset at every new touchdown. Above the
ground no force acts (Eq. 5: only gravity, which the physics engine applies itself).

Plain Python floats on purpose: for four points this is several times faster than numpy,
and it runs at every physics step.
"""

from __future__ import annotations

from hopper_sim.body.robot_params import GroundParams


class GroundContact:
    def __init__(self, ground: GroundParams, n_points: int = 4):
        self.kx, self.ky, self.kz = ground.k_x_n_per_m, ground.k_y_n_per_m, ground.k_z_n_per_m
        self.dx, self.dy, self.dz = ground.d_x_n_s_per_m, ground.d_y_n_s_per_m, ground.d_z_n_s_per_m
        self.n = n_points
        self.reset()

    def reset(self) -> None:
        self.in_contact = [False] * self.n
        self.anchor_x = [0.0] * self.n
        self.anchor_y = [0.0] * self.n

    def force(self, i: int, x: float, y: float, z: float, vx: float, vy: float, vz: float):
        """Force (fx, fy, fz) on contact point ``i`` at position (x, y, z), velocity v."""
        if z > 0.0:
            self.in_contact[i] = False
            return 0.0, 0.0, 0.0
        if not self.in_contact[i]:  # touchdown: anchor the tangential spring here
            self.in_contact[i] = True
            self.anchor_x[i] = x
            self.anchor_y[i] = y
        fx = -self.kx * (x - self.anchor_x[i]) - self.dx * vx
        fy = -self.ky * (y - self.anchor_y[i]) - self.dy * vy
        fz = -self.kz * z - self.dz * vz
        return fx, fy, (fz if fz > 0.0 else 0.0)
