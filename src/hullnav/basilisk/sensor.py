"""``HullnavPoseSensor``: a Basilisk Python module (``sysModel.SysModel``) that measures the target's
relative pose from its feature points each camera frame with hullnav's chain.

Frames (Basilisk's notation; a DCM [AB] maps B components to A components):

* N — inertial; B — the chaser's body frame (its ``SCStatesMsg``: ``r_BN_N``, ``sigma_BN``);
* C — the camera frame, fixed in B: origin ``cameraPos_B`` (m, B components), orientation
  ``sigma_CB`` (MRP, the names of Basilisk's ``CameraConfigMsgPayload``); z_C along the optical axis,
  x_C along image rows, y_C along image columns (hullnav's camera frame);
* T — the target's body frame (its ``SCStatesMsg``); the feature model is given in T.

The measured pose is hullnav's: t = r_{T/C} (the target origin relative to the camera, C components)
and R = [CT], so a feature point S^t maps to S^c = R S^t + t.

Input messages: ``chaserStateInMsg``, ``targetStateInMsg`` (``SCStatesMsg``).

Output messages (written every call; ``numObs = 0`` / ``timeTag`` of the frame when no pose):

* ``relPoseOutMsg`` (``InertialFilterMsg``, the Basilisk payload with a 6-vector and a 6x6
  covariance): ``state = [t (m, C), sigma_TC (MRP of [TC] = R^T)]``, ``covar`` (row-major 6x6) =
  the DOP covariance sigma_px^2 (H^T H)^-1 of (dt_C, dtheta_C) at the estimated pose, where dtheta_C is
  the rotation vector in C with R_true = exp([dtheta_C]x) R_est; ``numObs`` = feature points used.
* ``relTransOutMsg`` (``NavTransMsg``): ``r_BN_N`` = the measured r_{T/C} in N components.
* ``relAttOutMsg`` (``NavAttMsg``): ``sigma_BN`` = the measured sigma_TN (target attitude, using the
  chaser's attitude from ``chaserStateInMsg``).

Settings are ordinary attributes (Basilisk style): ``camera`` (hullnav.Camera), ``features``
(FeatureModel), ``cameraPos_B``, ``sigma_CB``, ``method``, ``k``, ``sigmaPx``, ``outlierFraction``,
``thresholdPx``, ``frameBudget`` (s, select + estimate; also the ``time_limit`` of budgeted methods
such as ``optimal`` and ``exchange`` unless ``budgetLimitsSearch`` is False: then it is only
accounted, and the choice no longer depends on the machine's load), ``minPoints``, ``seed``,
``runId``.  Noise of frame f is drawn from ``numpy.random.default_rng([runId, f, seed])``, so runs
with different methods share their noise.  ``frames`` keeps one record per frame (truth, estimate,
timings) for analysis.

``method`` is a spec ``"method[:criterion][@points]"`` (:func:`hullnav.core.spec.parse_spec`), e.g.
``"exchange:gdop"`` or ``"hull@predicted"``.  The suffix is the one way to say which points the
selection sees: ``@measured`` (the default) the measured image points, ``@predicted`` the inliers'
model points projected at the consensus pose (see :func:`hullnav.basilisk.frame.measure`).  It is
part of the spec because it is part of what a Monte Carlo arm compares: ``["hull",
"hull@predicted"]`` fly the same noise in one campaign, and the tables name the arms so.  The
``selectOn`` attribute, which said the same, is deprecated (a DeprecationWarning when set; until it
goes, it is the default of a spec without a suffix).
"""

from __future__ import annotations

import warnings

import numpy as np
from Basilisk.architecture import messaging, sysModel

import hullnav

from ..core.spec import parse_spec
from ._rot import dcm_to_mrp, mrp_to_dcm
from .features import FeatureModel
from .frame import measure


def camera_geometry(chaser, cameraPos_B, sigma_CB):
    """([CN], r_CN_N camera position) from the chaser's SCStatesMsg payload."""
    C_BN = mrp_to_dcm(chaser.sigma_BN)
    C_CB = mrp_to_dcm(sigma_CB)
    r_cam_N = np.asarray(chaser.r_BN_N, float) + C_BN.T @ np.asarray(cameraPos_B, float)
    return C_CB @ C_BN, r_cam_N, C_BN


def true_pose(chaser, target, cameraPos_B, sigma_CB) -> hullnav.Pose:
    """The true relative pose (t = r_{T/C} in C, R = [CT]) from the two SCStatesMsg payloads."""
    C_CN, r_cam_N, _ = camera_geometry(chaser, cameraPos_B, sigma_CB)
    C_TN = mrp_to_dcm(target.sigma_BN)
    t = C_CN @ (np.asarray(target.r_BN_N, float) - r_cam_N)
    return hullnav.Pose.from_matrix(t, C_CN @ C_TN.T)


class HullnavPoseSensor(sysModel.SysModel):
    def __init__(self):
        super().__init__()
        self.chaserStateInMsg = messaging.SCStatesMsgReader()
        self.targetStateInMsg = messaging.SCStatesMsgReader()
        self.relPoseOutMsg = messaging.InertialFilterMsg()
        self.relTransOutMsg = messaging.NavTransMsg()
        self.relAttOutMsg = messaging.NavAttMsg()
        self.camera = hullnav.Camera.paper()
        self.features = FeatureModel.box()
        self.cameraPos_B = [0.0, 0.0, 0.0]
        self.sigma_CB = [0.0, 0.0, 0.0]
        self.method = "hull"
        self.k = None
        self.sigmaPx = 0.5
        self.outlierFraction = 0.0
        self.thresholdPx = 3.0
        self.frameBudget = None
        self.budgetLimitsSearch = True
        self.seed = 0
        self.runId = 0
        self.minPoints = 8
        self._select_on = "measured"  # the deprecated selectOn
        self.frames = []
        self._count = 0
        self._last_pose = None

    @property
    def selectOn(self) -> str:
        """Deprecated: say it in the spec, ``method = "hull@predicted"`` (or ``"@measured"``)."""
        return self._select_on

    @selectOn.setter
    def selectOn(self, value: str) -> None:
        warnings.warn(
            "HullnavPoseSensor.selectOn is deprecated and will be removed in the next release; "
            "put the points in the method spec: method = 'hull@predicted' (or 'hull@measured')",
            DeprecationWarning,
            stacklevel=2,
        )
        self._select_on = value

    def Reset(self, CurrentSimNanos):
        for name in ("chaserStateInMsg", "targetStateInMsg"):
            if not getattr(self, name).isLinked():
                self.bskLogger.error(f"HullnavPoseSensor.{name} is not linked.")
        if not isinstance(self.features, FeatureModel):
            raise hullnav.InvalidInputError("HullnavPoseSensor.features must be a hullnav.basilisk.FeatureModel")
        parse_spec(self.method, points=True)
        self.frames = []
        self._count = 0
        self._last_pose = None
        self._write_invalid(CurrentSimNanos)

    def _write_invalid(self, nanos):
        p = messaging.InertialFilterMsgPayload()
        p.timeTag = nanos * 1e-9
        p.numObs = 0
        self.relPoseOutMsg.write(p, nanos, self.moduleID)
        self.relTransOutMsg.write(messaging.NavTransMsgPayload(), nanos, self.moduleID)
        self.relAttOutMsg.write(messaging.NavAttMsgPayload(), nanos, self.moduleID)

    def UpdateState(self, CurrentSimNanos):
        chaser, target = self.chaserStateInMsg(), self.targetStateInMsg()
        truth = true_pose(chaser, target, self.cameraPos_B, self.sigma_CB)
        f = self._count
        self._count += 1
        rng = np.random.default_rng([int(self.runId), f, int(self.seed)])
        m, crit, points = parse_spec(self.method, points=True)
        res = measure(
            self.camera,
            self.features,
            truth,
            rng,
            method=m,
            criterion=crit,
            k=self.k,
            sigma_px=self.sigmaPx,
            outlier_fraction=self.outlierFraction,
            threshold_px=self.thresholdPx,
            time_budget=self.frameBudget if self.budgetLimitsSearch else None,
            seed=f,
            min_points=self.minPoints,
            prior=self._last_pose,
            select_on=points or self._select_on,
        )
        if res.valid:
            self._last_pose = res.pose
        rec = {
            "t": CurrentSimNanos * 1e-9,
            "frame": f,
            "truth": truth,
            "result": res,
            "range": float(np.linalg.norm(truth.position)),
        }
        if self.frameBudget is not None and res.valid:
            rec["in_budget"] = bool(res.seconds["select_estimate"] <= self.frameBudget)
        self.frames.append(rec)
        if not res.valid:
            self._write_invalid(CurrentSimNanos)
            return
        R, t = np.asarray(res.pose.rotation), np.asarray(res.pose.position)
        C_CN, _, _ = camera_geometry(chaser, self.cameraPos_B, self.sigma_CB)
        p = messaging.InertialFilterMsgPayload()
        p.timeTag = CurrentSimNanos * 1e-9
        p.state = list(np.r_[t, dcm_to_mrp(R.T)])
        p.covar = list(np.asarray(res.covariance).reshape(-1))
        p.numObs = res.k
        self.relPoseOutMsg.write(p, CurrentSimNanos, self.moduleID)
        pt = messaging.NavTransMsgPayload()
        pt.timeTag = p.timeTag
        pt.r_BN_N = list(C_CN.T @ t)
        self.relTransOutMsg.write(pt, CurrentSimNanos, self.moduleID)
        pa = messaging.NavAttMsgPayload()
        pa.timeTag = p.timeTag
        pa.sigma_BN = list(dcm_to_mrp(R.T @ C_CN))  # [TN] = [TC][CN]
        self.relAttOutMsg.write(pa, CurrentSimNanos, self.moduleID)
