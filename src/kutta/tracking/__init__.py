"""Path tracking: reference paths (polylines), the paper's pure pursuit, the pursuit-geometry
floor (the ideal pursuer), progress along a path, and station keeping."""

from kutta.tracking.ideal import IdealPursuit, ideal_pursuit
from kutta.tracking.paths import (
    CSV_HEADER,
    DEFAULT_SPACING,
    LEMNISCATE_PERIMETER,
    MIN_SEGMENT_LENGTH,
    Path,
)
from kutta.tracking.progress import (
    PROGRESS_SPEED_WINDOW,
    PROGRESS_WINDOW,
    ProgressSpeed,
    progress_along,
    progress_speed,
)
from kutta.tracking.pursuit import DEFAULT_SIGHT_HORIZON, PurePursuit, PursuitParams
from kutta.tracking.station import (
    StationKeeping,
    StationParams,
    ideal_station,
    station_metrics,
)

__all__ = [
    "CSV_HEADER",
    "DEFAULT_SIGHT_HORIZON",
    "DEFAULT_SPACING",
    "LEMNISCATE_PERIMETER",
    "MIN_SEGMENT_LENGTH",
    "PROGRESS_SPEED_WINDOW",
    "PROGRESS_WINDOW",
    "IdealPursuit",
    "Path",
    "ProgressSpeed",
    "PurePursuit",
    "PursuitParams",
    "StationKeeping",
    "StationParams",
    "ideal_pursuit",
    "ideal_station",
    "progress_along",
    "progress_speed",
    "station_metrics",
]
