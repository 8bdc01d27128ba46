"""Path tracking: reference paths (polylines) and the paper's pure pursuit."""

from kutta.tracking.paths import CSV_HEADER, DEFAULT_SPACING, MIN_SEGMENT_LENGTH, Path
from kutta.tracking.pursuit import DEFAULT_SIGHT_HORIZON, PurePursuit, PursuitParams

__all__ = [
    "CSV_HEADER",
    "DEFAULT_SIGHT_HORIZON",
    "DEFAULT_SPACING",
    "MIN_SEGMENT_LENGTH",
    "Path",
    "PurePursuit",
    "PursuitParams",
]
