"""Exceptions raised by hullnav.

Every error hullnav raises for bad input or unusable geometry is a :class:`HullnavError`, which is
a :class:`ValueError`.  The classes are created by the C++ extension (so the core's status codes
map onto them directly) and re-exported here.
"""

from .._core import (
    DegenerateGeometryError,
    HullnavError,
    InvalidInputError,
    NotConvergedError,
    TooFewPointsError,
    VisibilityError,
)

__all__ = [
    "HullnavError",
    "InvalidInputError",
    "VisibilityError",
    "TooFewPointsError",
    "DegenerateGeometryError",
    "NotConvergedError",
]
