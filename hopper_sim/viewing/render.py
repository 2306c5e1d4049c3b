"""Render the robot in its rest pose with PyBullet's offscreen renderer
(``hopper-render --rest-pose --out robot.png [--model robot.yaml]``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb

from hopper_sim.body.physics import HopperPhysics, sim_physics_dt_s
from hopper_sim.body.robot_params import load_robot_params

VIEWS = {  # (yaw, pitch) of the camera, degrees
    "three-quarter": (-135.0, -25.0),
    "front": (-90.0, -5.0),
}


def render(model: str | None, out: Path, size=(640, 480)) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sim = HopperPhysics(load_robot_params(model), sim_physics_dt_s())
    try:
        sim.settle(4.0, 2.0)  # the rest pose under gravity, as every trial starts
        images = []
        for yaw, pitch in VIEWS.values():
            view = pb.computeViewMatrixFromYawPitchRoll(
                cameraTargetPosition=(-0.05, 0.0, 0.12),
                distance=0.75,
                yaw=yaw,
                pitch=pitch,
                roll=0,
                upAxisIndex=2,
                physicsClientId=sim.cid,
            )
            proj = pb.computeProjectionMatrixFOV(
                45, size[0] / size[1], 0.05, 5.0, physicsClientId=sim.cid
            )
            _, _, rgba, _, _ = pb.getCameraImage(
                *size, view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=sim.cid
            )
            images.append(np.reshape(rgba, (size[1], size[0], 4))[:, :, :3])
    finally:
        sim.close()
    fig, axes = plt.subplots(1, len(images), figsize=(6 * len(images), 4.6))
    for ax, img, name in zip(axes, images, VIEWS, strict=True):
        ax.imshow(img)
        ax.set_title(f"rest pose, {name} view (red: rotating mass, robot's right, -y)")
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
