"""The old home of :func:`analyse`, now :mod:`kutta.analysis`; panel-side code imports it."""

from kutta.analysis.limit_cycle import LimitCycle, analyse

__all__ = ["LimitCycle", "analyse"]
