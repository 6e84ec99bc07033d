"""hullnav: feature-point selection and DOP for monocular relative navigation.

Picks which feature points a monocular camera should use to estimate the relative pose of a
non-cooperative spacecraft, and says how good that choice is (Ning, Zhang & Wang 2019, and
beyond).  The numerics live in a header-only C++17 core (``cpp/include/hullnav``); this package is a
thin layer over it.
"""

import sys as _sys

from .core import errors
from .core.calibration import calibration_covariance
from .core.camera_io import read_camera, write_camera
from .core.errors import (
    DegenerateGeometryError,
    HullnavError,
    InvalidInputError,
    NotConvergedError,
    TooFewPointsError,
    VisibilityError,
)
from .core.estimate import PoorFitWarning, PoseEstimate, estimate_pose
from .core.hull import convex_hull
from .core.model import Camera, Dop, DopBatch, Pose, Projection, dop, jacobian, project
from .core.select import Criterion, ExchangeStart, Method, Selection, SelectSettings, methods, select, select_settings
from .image.covariance import CornerCovariance, corner_covariance
from .image.pipeline import ImagePose, pose_from_image, select_from_image
from .image.robust import Consensus, reject_outliers

# `hullnav.errors` is the path users import the exceptions from; it is `hullnav.core.errors`.
_sys.modules[__name__ + ".errors"] = errors
del _sys

__version__ = "0.1.0"

__all__ = [
    "Camera",
    "Pose",
    "Projection",
    "Dop",
    "DopBatch",
    "project",
    "jacobian",
    "dop",
    "convex_hull",
    "select",
    "estimate_pose",
    "calibration_covariance",
    "PoseEstimate",
    "PoorFitWarning",
    "read_camera",
    "write_camera",
    "reject_outliers",
    "Consensus",
    "select_from_image",
    "pose_from_image",
    "ImagePose",
    "corner_covariance",
    "CornerCovariance",
    "Selection",
    "SelectSettings",
    "select_settings",
    "Method",
    "Criterion",
    "ExchangeStart",
    "methods",
    "HullnavError",
    "InvalidInputError",
    "VisibilityError",
    "TooFewPointsError",
    "DegenerateGeometryError",
    "NotConvergedError",
]
