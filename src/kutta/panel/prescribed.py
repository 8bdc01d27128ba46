"""Prescribed motion: a foil that heaves, pitches and surges in still water or a stream.

World frame: the stream flows along +x. The foil is given in its chord frame (leading
edge at x = 0, trailing edge at x = 1, upper surface y > 0); its body frame is the chord
frame with the origin moved to the pitch axis. A nose-up pitch angle alpha is a heading of
-alpha (clockwise), so the lift of a positive angle of attack points along +y.

Coefficients use the reference speed U_ref (the stream, or 1 BL/s in still water) and the
chord c = 1: CL = F_y / (rho U_ref^2 c / 2), CT = -F_x / (...) (thrust positive),
CM = M / (rho U_ref^2 c^2 / 2) about the pitch axis, counter-clockwise positive (a
nose-up moment is negative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.frames import rotation
from kutta.panel.flow import UnsteadyFlow
from kutta.panel.geometry import Contour
from kutta.panel.solver import BodySolver, SolverOptions


@dataclass(frozen=True)
class HarmonicMotion:
    """Heave h sin(f t), pitch alpha0 + a sin(f t + phase), surge s sin(f t), in a stream.

    Attributes:
        free_stream: U, stream speed along +x [BL/s] (0: still water).
        mean_angle: alpha0, mean nose-up pitch [rad].
        heave_amplitude: h [BL]; pitch_amplitude: a [rad]; surge_amplitude: s [BL].
        frequency: f [rad/s] (0 with all amplitudes 0: an impulsive start at alpha0).
        pitch_phase: phase of the pitch ahead of the heave [rad].
        pitch_axis: pivot, as a fraction of the chord from the leading edge.
    """

    free_stream: float = 1.0
    mean_angle: float = 0.0
    heave_amplitude: float = 0.0
    pitch_amplitude: float = 0.0
    surge_amplitude: float = 0.0
    frequency: float = 0.0
    pitch_phase: float = 0.5 * math.pi
    pitch_axis: float = 0.25

    def __post_init__(self) -> None:
        for name in (
            "free_stream",
            "heave_amplitude",
            "pitch_amplitude",
            "surge_amplitude",
            "frequency",
        ):
            object.__setattr__(self, name, checks.non_negative(name, getattr(self, name)))
        for name in ("mean_angle", "pitch_phase", "pitch_axis"):
            object.__setattr__(self, name, checks.finite(name, getattr(self, name)))

    def kinematics(self, time: float) -> tuple[np.ndarray, float, np.ndarray, float]:
        """Pivot position (2,) [BL], heading [rad], pivot velocity (2,) [BL/s] (world frame)
        and yaw rate [rad/s] at ``time`` [s]."""
        f = self.frequency
        s, c = math.sin(f * time), math.cos(f * time)
        sp, cp = math.sin(f * time + self.pitch_phase), math.cos(f * time + self.pitch_phase)
        position = np.array([self.surge_amplitude * s, self.heave_amplitude * s])
        velocity = np.array([self.surge_amplitude * f * c, self.heave_amplitude * f * c])
        heading = -(self.mean_angle + self.pitch_amplitude * sp)
        return position, heading, velocity, -self.pitch_amplitude * f * cp


@dataclass(frozen=True)
class PrescribedResult:
    """Histories of a prescribed-motion run, one entry per step (times t_k = k dt, k >= 1).

    Attributes:
        time: (T,) [s]; lift_coefficient, thrust_coefficient, moment_coefficient: (T,).
        force_world: (T, 2) fluid force on the body [mass BL / s^2].
        bound_circulation: (T,) gamma L [BL^2/s]; total_circulation: (T,) bound + wake.
        wake_positions: (M, 2) world [BL] and wake_circulations (M,) at the end.
        reference_speed: U_ref [BL/s].
    """

    time: np.ndarray
    lift_coefficient: np.ndarray
    thrust_coefficient: np.ndarray
    moment_coefficient: np.ndarray
    force_world: np.ndarray
    bound_circulation: np.ndarray
    total_circulation: np.ndarray
    wake_positions: np.ndarray
    wake_circulations: np.ndarray
    reference_speed: float


def simulate_prescribed(
    contour: Contour,
    motion: HarmonicMotion,
    duration: float,
    dt: float,
    options: SolverOptions | None = None,
    body: BodySolver | None = None,
) -> PrescribedResult:
    """Run the unsteady panel method for a foil following ``motion`` from rest.

    Args:
        contour: the foil in its chord frame (LE at 0, TE at 1).
        motion: the prescribed kinematics and stream.
        duration: simulated time [s]; ``round(duration / dt)`` steps.
        dt: time step [s].
        options: solver settings (ignored when ``body`` is given).
        body: a prebuilt solver of ``contour`` moved to the pitch axis (to reuse the LU).
    """
    dt = checks.positive("dt", dt)
    steps = round(checks.positive("duration", duration) / dt)
    if steps < 1:
        raise ParameterError(f"duration must be at least one dt ({dt}), got {duration!r}")
    if body is None:
        body = BodySolver(contour.moved(np.array([motion.pitch_axis, 0.0]), 0.0), options)
    flow = UnsteadyFlow(body)
    flow.reset()
    stream = np.array([motion.free_stream, 0.0])
    u_ref = motion.free_stream if motion.free_stream > 0.0 else 1.0
    dynamic = 0.5 * body.options.density * u_ref**2
    names = ("time", "lift_coefficient", "thrust_coefficient", "moment_coefficient")
    out = {name: np.empty(steps) for name in (*names, "bound_circulation", "total_circulation")}
    forces = np.empty((steps, 2))
    for k in range(steps):
        t = (k + 1) * dt
        position, heading, velocity_world, yaw_rate = motion.kinematics(t)
        velocity = np.append(rotation(heading).T @ velocity_world, yaw_rate)
        system = flow.prepare(position, heading, velocity, stream, dt)
        solution = system.evaluate(velocity)
        system.check(solution, velocity, k + 1)
        flow.commit(system, solution, position, heading, stream, velocity)
        forces[k] = rotation(heading) @ solution.force
        coefficients = (forces[k, 1], -forces[k, 0], solution.moment)
        for name, value in zip(names, (t, *(c / dynamic for c in coefficients)), strict=True):
            out[name][k] = value
        out["bound_circulation"][k] = flow.bound_circulation
        out["total_circulation"][k] = flow.total_circulation
    wake = flow.wake
    return PrescribedResult(
        **out,
        force_world=forces,
        wake_positions=wake.positions.copy(),
        wake_circulations=wake.circulations.copy(),
        reference_speed=u_ref,
    )
