"""A real-time control loop for a robot: sensors in, torque out (docs/robot.md).

``control_loop`` is what runs on the robot's computer: every ``policy.dt`` seconds it
reads (u, omega, x, y, theta), lets pure pursuit turn the position into the heading error
theta_e, asks the policy for the torque and sends it to the rotor. ``SimulatedRobot``
stands in for the hardware here (the policy's own training environment), so that
``tests/unit/test_policy_docs.py`` runs the loop as written.
"""

from __future__ import annotations

import time

import numpy as np

import kutta
from kutta.envs.spec import EnvironmentSpec
from kutta.tracking import Path, PurePursuit


def control_loop(robot, policy, path, speed, steps, realtime=False):
    """Track ``path`` at ``speed`` [BL/s] for at most ``steps`` control intervals."""
    pursuit = PurePursuit(path, sight_horizon=10.0)  # the paper's d = 10 BL
    tick = time.monotonic()
    for _ in range(steps):
        u, omega, x, y, theta = robot.read_sensors()  # BL/s, rad/s, BL, BL, rad
        theta_e = pursuit.heading_error(x, y, theta)  # wrap(theta_target - theta) [rad]
        torque = float(policy.torque([u, omega, theta_e, speed])[0])  # |torque| <= tau_m
        robot.apply_torque(torque)  # held for policy.dt seconds
        if pursuit.finished:
            break
        if realtime:  # on hardware: keep the training's control interval
            tick += policy.dt
            time.sleep(max(0.0, tick - time.monotonic()))
    return pursuit.fraction_completed


class SimulatedRobot:
    """The policy's training environment (the paper's low-speed sleigh if unrecorded)."""

    def __init__(self, policy):
        spec = policy.environment or EnvironmentSpec.sleigh()
        self.body = spec.make_backend(1)
        self.body.reset(np.zeros((1, 5)))  # at rest at the origin, heading along +x

    def read_sensors(self):
        return tuple(float(v) for v in self.body.kinematics()[0])

    def apply_torque(self, torque):
        self.body.step(np.array([torque]))


if __name__ == "__main__":
    policy = kutta.Policy.load("policies/quick-low-speed")
    done = control_loop(SimulatedRobot(policy), policy, Path.line(length=50.0), 1.0, 600)
    print(f"{100 * done:.0f} % of the path tracked")
