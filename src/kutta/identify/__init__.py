"""Identification of the Chaplygin-sleigh surrogate from forced trajectories (paper eq. 11).

:mod:`kutta.identify.dataset` records the one-step transitions ``(s, tau, s_next)`` of a
swimmer or a sleigh under ``tau = A sin t``; :mod:`kutta.identify.fit` fits the five sleigh
parameters ``(m, I, b, c_u, c_w)`` to them.
"""

from kutta.identify.dataset import (
    BACKENDS,
    DatasetMetadata,
    TransitionDataset,
    build_dataset,
    load_dataset,
    make_sleigh_dataset,
    make_swimmer_dataset,
    save_dataset,
    transitions_from_trajectory,
)
from kutta.identify.fit import (
    METHODS,
    MIN_TRANSITIONS,
    FitResult,
    fit_dataset,
    fit_transitions,
    predict_trajectory,
)

__all__ = [
    "BACKENDS",
    "METHODS",
    "MIN_TRANSITIONS",
    "DatasetMetadata",
    "FitResult",
    "TransitionDataset",
    "build_dataset",
    "fit_dataset",
    "fit_transitions",
    "load_dataset",
    "make_sleigh_dataset",
    "make_swimmer_dataset",
    "predict_trajectory",
    "save_dataset",
    "transitions_from_trajectory",
]
