"""hullnav inside Basilisk: a pose-sensor module, a relative-navigation filter and a closed-loop
approach (``pip install 'hullnav[basilisk]'``; docs/basilisk.md).

* :class:`HullnavPoseSensor` — Basilisk Python module (``sysModel.SysModel``): chaser + target
  ``SCStatesMsg`` in; feature points, noise, mismatches, outlier rejection, selection and pose
  estimation each frame; measured relative pose + DOP covariance out.
* :class:`RelNavFilter` — EKF (Clohessy-Wiltshire) + MEKF (attitude, rate), numpy only;
  :class:`RelNavFilterModule` runs it in Basilisk.
* :class:`ApproachGuidance` — V-bar approach guidance and camera pointing on the filter's estimate.
* :func:`run_approach` / :class:`ScenarioConfig` — the closed-loop scenario; :func:`consistency` its
  NEES/NIS statistics.

The numpy-only parts (:mod:`.filter`, :mod:`.features`, :mod:`.frame`) import without Basilisk; the
modules and the scenario need it (``Basilisk`` from the ``bsk`` package).
"""

from __future__ import annotations

from .features import FeatureModel
from .filter import RelNavFilter, nees_bounds
from .frame import FrameResult, measure

_NEEDS_BSK = {
    "HullnavPoseSensor": ".sensor",
    "RelNavFilterModule": ".modules",
    "ApproachGuidance": ".modules",
    "ScenarioConfig": ".scenario",
    "run_approach": ".scenario",
    "consistency": ".scenario",
    "summarize": ".scenario",
}

__all__ = ["FeatureModel", "RelNavFilter", "nees_bounds", "FrameResult", "measure", "available", *_NEEDS_BSK]


def available() -> bool:
    """True when Basilisk can be imported."""
    try:
        import Basilisk.architecture.sysModel  # noqa: F401
    except ImportError:
        return False
    return True


def __getattr__(name):
    if name in _NEEDS_BSK:
        try:
            import Basilisk.architecture.sysModel  # noqa: F401
        except ImportError as exc:
            raise ImportError(
                f"hullnav.basilisk.{name} needs Basilisk: pip install 'hullnav[basilisk]' ({exc})"
            ) from None
        import importlib

        return getattr(importlib.import_module(_NEEDS_BSK[name], __name__), name)
    raise AttributeError(f"module 'hullnav.basilisk' has no attribute {name!r}")
