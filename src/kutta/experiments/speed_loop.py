"""The speed loop around a policy (beyond the paper, deviations 47 and 48), one rule for both
of its users: path tracking (:mod:`kutta.experiments.tracking_run`, the lag along the path)
and the constant-heading evaluation (:class:`kutta.experiments.controller_grid.
SpeedLoopController`, the lag in the body frame)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kutta.envs.task import TARGET_SPEED_MAX


def speed_loop_boost(boost: Any, gain: float, lag: Any, reference: Any) -> Any:
    """The boost b after a step: ``b + gain * lag`` kept within [-reference / 2, reference],
    for floats or (B,) arrays.

    ``lag`` [BL] is how far the body fell behind ``reference`` [BL/s] during the step;
    ``gain`` k [1/s].
    """
    return np.clip(boost + gain * lag, -0.5 * reference, reference)


def speed_loop_target(reference: Any, boost: Any) -> Any:
    """The target speed the policy is given, ``reference + boost`` within [0,
    :data:`~kutta.envs.task.TARGET_SPEED_MAX`] (floats or (B,) arrays)."""
    return np.clip(reference + boost, 0.0, TARGET_SPEED_MAX)


#: Largest heading trim [rad] the tracker's heading loop may add to theta_target
#: (deviations 49): ten times the steady heading biases measured on trained policies.
HEADING_TRIM_LIMIT = 0.5


def heading_trim(trim: float, gain: float, heading_error: float, dt: float) -> float:
    """The heading trim c after a step: ``c + gain * heading_error * dt`` within
    +-:data:`HEADING_TRIM_LIMIT` [rad].

    ``heading_error`` [rad] is wrap(theta_target - theta) with the pursuer's own target
    (not the trimmed one), so in steady state the body's mean heading is the pursuer's;
    ``gain`` k_h [1/s]; ``dt`` [s].
    """
    updated = trim + gain * heading_error * dt
    return float(min(max(updated, -HEADING_TRIM_LIMIT), HEADING_TRIM_LIMIT))
