"""Basilisk Python modules of the closed loop: the relative-navigation filter and the approach
guidance + camera-pointing control.

``RelNavFilterModule`` (``sysModel.SysModel``) wraps :class:`hullnav.basilisk.filter.RelNavFilter`.
Inputs: ``relPoseInMsg`` (``InertialFilterMsg`` from :class:`HullnavPoseSensor`), ``chaserStateInMsg``
(the chaser's own attitude and position, assumed known from its own navigation), ``targetStateInMsg``
(used only for the target's orbit: its Hill frame and mean motion, as from ground tracking; never its
relative position or attitude), ``cmdForceInMsg`` (``CmdForceInertialMsg``, the force commanded for
the interval just flown). Outputs: ``filtOutMsg`` (``SmallBodyNavMsg``: ``state`` = [r_H, v_H,
sigma_TN, omega_T], ``covar`` 12x12 of the error state [dr_H, dv_H, dtheta_N, domega_T]) and
``hillStateOutMsg`` (``HillRelStateMsg``: r_DC_H, v_DC_H with deputy = chaser, chief = target).

``ApproachGuidance`` (``sysModel.SysModel``) flies the V-bar approach on the filter's estimate:
reference range rho(t) from ``startRange`` to ``endRange`` (geometric, with a smooth start and stop,
over ``approachTime``, then held), PD + CW feed-forward in the Hill frame -> ``cmdForceOutMsg`` (``CmdForceInertialMsg``); and
points the camera boresight (body +y, the scenario's mounting) at the estimated target (MRP PD on the
chaser's attitude, gains ``K``, ``P``) ->
``cmdTorqueOutMsg`` (``CmdTorqueBodyMsg``).
"""

from __future__ import annotations

import numpy as np
from Basilisk.architecture import messaging, sysModel

from ._rot import dcm_to_mrp, expm3, hill_dcm, logm3, mrp_to_dcm
from .filter import RelNavFilter


def hill_of(target):
    """([HN], mean motion n) from the target's SCStatesMsg payload."""
    r, v = np.asarray(target.r_BN_N, float), np.asarray(target.v_BN_N, float)
    HN = hill_dcm(r, v)
    n = float(np.linalg.norm(np.cross(r, v)) / (r @ r))
    return HN, n


def _mid_dcm(A, B):
    """The DCM halfway between [AN] and [BN] (on the rotation from A to B)."""
    return expm3(0.5 * logm3(B @ A.T)) @ A


def relative_hill(chaser, target):
    """Truth: (r_H, v_H) of the chaser relative to the target in the target's Hill frame."""
    HN, n = hill_of(target)
    r = HN @ (np.asarray(chaser.r_BN_N) - np.asarray(target.r_BN_N))
    v = HN @ (np.asarray(chaser.v_BN_N) - np.asarray(target.v_BN_N)) - np.cross([0.0, 0.0, n], r)
    return r, v


class RelNavFilterModule(sysModel.SysModel):
    def __init__(self):
        super().__init__()
        self.relPoseInMsg = messaging.InertialFilterMsgReader()
        self.chaserStateInMsg = messaging.SCStatesMsgReader()
        self.targetStateInMsg = messaging.SCStatesMsgReader()
        self.cmdForceInMsg = messaging.CmdForceInertialMsgReader()
        self.filtOutMsg = messaging.SmallBodyNavMsg()
        self.hillStateOutMsg = messaging.HillRelStateMsg()
        self.cameraPos_B = [0.0, 0.0, 0.0]
        self.sigma_CB = [0.0, 0.0, 0.0]
        self.chaserMass = 1.0
        self.qAcc = 1e-9
        self.qOmega = 1e-8
        self.sigmaV0 = 0.05  # m/s, initial velocity uncertainty (velocity starts at 0)
        self.sigmaOmega0 = 0.05  # rad/s, initial rate uncertainty (rate starts at 0)
        self.nisGate = None  # reject updates with NIS above this (None: never)
        self.filter = None
        self.log = []
        self._t_last = None
        self._HN_last = None

    def Reset(self, CurrentSimNanos):
        self.filter, self.log, self._t_last, self._HN_last = None, [], None, None

    def _geometry(self, chaser, target):
        HN, n = hill_of(target)
        C_BN = mrp_to_dcm(chaser.sigma_BN)
        C_CN = mrp_to_dcm(self.sigma_CB) @ C_BN
        return HN, n, C_BN, C_CN

    def _init(self, t, R, cov, HN, n, C_BN, C_CN):
        # t = -C_CN (C_NH r + C_NB r_cam)  ->  r = -C_HN (C_NC t + C_NB r_cam)
        r = -HN @ (C_CN.T @ t + C_BN.T @ np.asarray(self.cameraPos_B, float))
        C_NT = C_CN.T @ R
        P0 = np.zeros((12, 12))
        J = -HN @ C_CN.T
        P0[0:3, 0:3] = J @ cov[0:3, 0:3] @ J.T
        P0[6:9, 6:9] = C_CN.T @ cov[3:6, 3:6] @ C_CN
        P0[0:3, 6:9] = J @ cov[0:3, 3:6] @ C_CN
        P0[6:9, 0:3] = P0[0:3, 6:9].T
        P0[3:6, 3:6] = self.sigmaV0**2 * np.eye(3)
        P0[9:12, 9:12] = self.sigmaOmega0**2 * np.eye(3)
        self.filter = RelNavFilter(n, r, np.zeros(3), C_NT, np.zeros(3), P0, q_acc=self.qAcc, q_omega=self.qOmega)

    def UpdateState(self, CurrentSimNanos):
        tnow = CurrentSimNanos * 1e-9
        chaser, target = self.chaserStateInMsg(), self.targetStateInMsg()
        HN, n, C_BN, C_CN = self._geometry(chaser, target)
        meas = self.relPoseInMsg()
        valid = meas.numObs > 0
        if valid:
            st = np.asarray(meas.state, float)
            t, R = st[:3], mrp_to_dcm(st[3:6]).T  # state carries sigma_TC; R = [CT]
            cov = np.asarray(meas.covar, float).reshape(6, 6)
        rec = {"t": tnow, "updated": False, "nis": float("nan")}
        if self.filter is None:
            if not valid:
                self.log.append(rec)
                return
            self._init(t, R, cov, HN, n, C_BN, C_CN)
            rec["updated"] = "init"
        else:
            dt = tnow - self._t_last
            a_H = np.zeros(3)
            if self.cmdForceInMsg.isLinked() and self.cmdForceInMsg.isWritten():
                # the force was held constant in N over the step; the Hill frame turned by n dt meanwhile:
                # express it in the mid-step Hill frame
                HN_mid = HN if self._HN_last is None else _mid_dcm(self._HN_last, HN)
                a_H = HN_mid @ np.asarray(self.cmdForceInMsg().forceRequestInertial, float) / self.chaserMass
            self.filter.n = n
            self.filter.predict(dt, a_H)
            if valid:
                ok = self.filter.update(t, R, cov, C_CN, HN.T, self.cameraPos_B, C_BN.T, gate=self.nisGate)
                rec["updated"], rec["nis"] = bool(ok), self.filter.last_nis
        self._t_last, self._HN_last = tnow, HN
        f = self.filter
        rec.update(r=f.r.copy(), v=f.v.copy(), C_NT=f.C_NT.copy(), w=f.w.copy(), P=f.P.copy())
        self.log.append(rec)
        p = messaging.SmallBodyNavMsgPayload()
        p.state = list(np.r_[f.r, f.v, dcm_to_mrp(f.C_NT.T), f.w])
        p.covar = f.P.tolist()
        self.filtOutMsg.write(p, CurrentSimNanos, self.moduleID)
        h = messaging.HillRelStateMsgPayload()
        h.r_DC_H, h.v_DC_H = list(f.r), list(f.v)
        self.hillStateOutMsg.write(h, CurrentSimNanos, self.moduleID)


class ApproachGuidance(sysModel.SysModel):
    def __init__(self):
        super().__init__()
        self.filterModule = None  # the RelNavFilterModule whose estimate is flown
        self.chaserStateInMsg = messaging.SCStatesMsgReader()
        self.targetStateInMsg = messaging.SCStatesMsgReader()
        self.cmdForceOutMsg = messaging.CmdForceInertialMsg()
        self.cmdTorqueOutMsg = messaging.CmdTorqueBodyMsg()
        self.startRange = 50.0
        self.endRange = 2.0
        self.approachTime = 240.0
        self.startTime = 0.0
        self.omegaC = 0.05  # rad/s, translational loop bandwidth
        self.zeta = 1.0
        self.maxAccel = 0.05  # m/s^2 per axis
        self.chaserMass = 1.0
        self.K = 1.0
        self.P = 10.0
        self.pointing = True

    def reference(self, t):
        """(r_ref, v_ref, a_ref) in H: rho = startRange * (endRange/startRange)**u(s), s = t/approachTime,
        u = 3 s^2 - 2 s^3 (starts and stops at rest), held at endRange after approachTime."""
        T = self.approachTime
        s = float(np.clip((t - self.startTime) / T, 0.0, 1.0))
        L = np.log(self.endRange / self.startRange)
        u, du, ddu = 3 * s * s - 2 * s**3, (6 * s - 6 * s * s) / T, (6 - 12 * s) / T**2
        if s >= 1.0 or s <= 0.0:
            du = ddu = 0.0
        rho = self.startRange * np.exp(L * u)
        rd = rho * L * du
        rdd = rho * (L * L * du * du + L * ddu)
        return np.array([0.0, -rho, 0.0]), np.array([0.0, -rd, 0.0]), np.array([0.0, -rdd, 0.0])

    def Reset(self, CurrentSimNanos):
        self.cmdForceOutMsg.write(messaging.CmdForceInertialMsgPayload(), CurrentSimNanos, self.moduleID)
        self.cmdTorqueOutMsg.write(messaging.CmdTorqueBodyMsgPayload(), CurrentSimNanos, self.moduleID)

    def UpdateState(self, CurrentSimNanos):
        t = CurrentSimNanos * 1e-9
        chaser, target = self.chaserStateInMsg(), self.targetStateInMsg()
        HN, n = hill_of(target)
        f = None if self.filterModule is None else self.filterModule.filter
        force = messaging.CmdForceInertialMsgPayload()
        torque = messaging.CmdTorqueBodyMsgPayload()
        if f is not None:
            r, v = f.r, f.v
            r_ref, v_ref, a_ref = self.reference(t)
            wc = self.omegaC
            a = a_ref - wc**2 * (r - r_ref) - 2 * self.zeta * wc * (v - v_ref)
            a -= np.array([3 * n * n * r[0] + 2 * n * v[1], -2 * n * v[0], -n * n * r[2]])  # cancel CW
            a = np.clip(a, -self.maxAccel, self.maxAccel)
            force.forceRequestInertial = list(HN.T @ a * self.chaserMass)
            los_H = -r / np.linalg.norm(r)  # chaser -> target, Hill frame
        else:
            los_H = np.array([0.0, 1.0, 0.0])
        if self.pointing:
            # reference R: boresight (body +y) on the line of sight, body z as close to the orbit normal
            y = HN.T @ los_H
            z = HN.T @ np.array([0.0, 0.0, 1.0])
            z = z - (z @ y) * y
            z /= np.linalg.norm(z)
            x = np.cross(y, z)
            C_RN = np.vstack([x, y, z])
            C_BN = mrp_to_dcm(chaser.sigma_BN)
            sigma_BR = dcm_to_mrp(C_BN @ C_RN.T)
            omega_RN_B = C_BN @ (HN.T @ np.array([0.0, 0.0, n]))
            w = np.asarray(chaser.omega_BN_B, float)
            torque.torqueRequestBody = list(-self.K * sigma_BR - self.P * (w - omega_RN_B))
        self.cmdForceOutMsg.write(force, CurrentSimNanos, self.moduleID)
        self.cmdTorqueOutMsg.write(torque, CurrentSimNanos, self.moduleID)
