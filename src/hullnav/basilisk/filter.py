"""Relative-navigation filter: an EKF on Clohessy-Wiltshire relative motion + a multiplicative EKF
(MEKF) on the target's attitude, with the pose sensor's pose and DOP covariance as the measurement.

No filter in Basilisk or a maintained Python library fits this state and measurement (Basilisk's
relative-OD filters estimate translation from unit vectors or pixels, not a 6-D pose with a full
covariance), so this is a small, self-contained one, numpy only.

State (estimate / 12-D error state):

* ``r_H``, ``v_H`` — the chaser's position and velocity relative to the target (chaser minus target),
  Hill frame H of the target's circular orbit (x radial, y along-track, z orbit normal), m and m/s.
  Dynamics: CW with mean motion ``n`` and the known control acceleration ``a_H``; unmodelled
  accelerations as white noise of PSD ``q_acc`` (m^2/s^3).
* ``C_NT`` — the target's attitude, DCM [NT] (target body T to inertial N), with the error
  ``[NT]_true = exp([dtheta_N]x) [NT]_est`` (rad, inertial frame).
* ``omega_T`` — the target's angular velocity relative to N in T components, rad/s, a random walk of
  PSD ``q_omega`` (rad^2/s^3): the tumble of an unknown inertia about a non-principal axis.

Measurement: the pose sensor's t = r_{T/camera} in camera frame C and R = [CT], with the 6x6
covariance of (dt_C, dtheta_C) (``R_true = exp([dtheta_C]x) R_meas``); the chaser's attitude [CN] and
the camera mounting are known.  Innovation: ``[t - t_pred, log(R R_pred^T)]``.
"""

from __future__ import annotations

import math

import numpy as np

from ._rot import expm3, logm3


def cw_matrix(n: float) -> np.ndarray:
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 0], A[3, 4] = 3 * n * n, 2 * n
    A[4, 3] = -2 * n
    A[5, 2] = -n * n
    return A


def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (small, well-scaled matrices)."""
    nrm = np.linalg.norm(M, 1)
    s = max(0, int(math.ceil(math.log2(nrm))) + 1) if nrm > 0.5 else 0
    A = M / 2**s
    E, term = np.eye(len(M)), np.eye(len(M))
    for i in range(1, 18):
        term = term @ A / i
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def cw_discrete(n: float, dt: float, q_acc: float):
    """(Phi 6x6, Gamma 6x3, Q 6x6) of CW over dt: x+ = Phi x + Gamma a + w, w ~ N(0, Q) (Van Loan)."""
    A = cw_matrix(n)
    B = np.zeros((6, 3))
    B[3:6] = np.eye(3)
    M = np.zeros((9, 9))
    M[:6, :6] = A
    M[:6, 6:] = B
    E = _expm(M * dt)
    Phi, Gam = E[:6, :6], E[:6, 6:]
    Qc = q_acc * B @ B.T
    V = np.zeros((12, 12))
    V[:6, :6] = -A
    V[:6, 6:] = Qc
    V[6:, 6:] = A.T
    F = _expm(V * dt)
    Q = Phi @ F[:6, 6:]
    return Phi, Gam, 0.5 * (Q + Q.T)


class RelNavFilter:
    """EKF (CW) + MEKF (attitude, rate) for the relative pose; see the module docstring."""

    def __init__(
        self, n: float, r_H, v_H, C_NT, omega_T, P0, *, q_acc: float = 1e-8, q_omega: float = 1e-9, q_theta: float = 0.0
    ):
        self.n = float(n)
        self.r = np.asarray(r_H, float).copy()
        self.v = np.asarray(v_H, float).copy()
        self.C_NT = np.asarray(C_NT, float).copy()
        self.w = np.asarray(omega_T, float).copy()
        self.P = np.array(P0, float).reshape(12, 12)
        self.q_acc, self.q_omega, self.q_theta = float(q_acc), float(q_omega), float(q_theta)
        self.last_nis = float("nan")
        self.last_innovation = np.full(6, np.nan)
        self.last_S = np.full((6, 6), np.nan)

    # -- propagation ------------------------------------------------------------------------------
    def predict(self, dt: float, a_H=(0.0, 0.0, 0.0)) -> None:
        if dt <= 0:
            return
        Phi, Gam, Qt = cw_discrete(self.n, dt, self.q_acc)
        x = Phi @ np.r_[self.r, self.v] + Gam @ np.asarray(a_H, float)
        self.r, self.v = x[:3], x[3:]
        C0 = self.C_NT
        C1 = C0 @ expm3(self.w * dt)
        Cm = C0 @ expm3(self.w * dt / 2)  # mid-step attitude for the error coupling
        self.C_NT = C1
        F = np.eye(12)
        F[:6, :6] = Phi
        F[6:9, 9:12] = Cm * dt
        Q = np.zeros((12, 12))
        Q[:6, :6] = Qt
        qo = self.q_omega
        Q[6:9, 6:9] = (qo * dt**3 / 3 + self.q_theta * dt) * np.eye(3)
        Q[6:9, 9:12] = qo * dt**2 / 2 * Cm
        Q[9:12, 6:9] = Q[6:9, 9:12].T
        Q[9:12, 9:12] = qo * dt * np.eye(3)
        self.P = F @ self.P @ F.T + Q
        self.P = 0.5 * (self.P + self.P.T)

    # -- measurement --------------------------------------------------------------------------------
    def predicted_pose(self, C_CN, C_NH, r_cam_B, C_NB):
        """(t_C, R = [CT]) the filter expects the sensor to measure."""
        r_cam_rel_N = C_NH @ self.r + C_NB @ np.asarray(r_cam_B, float)  # camera relative to the target, N
        return -C_CN @ r_cam_rel_N, C_CN @ self.C_NT

    def update(self, t_meas, R_meas, Rcov, C_CN, C_NH, r_cam_B, C_NB, *, gate: float | None = None) -> bool:
        """One pose update.  Returns False (and changes nothing) if ``gate`` (a NIS bound) rejects it."""
        t_pred, R_pred = self.predicted_pose(C_CN, C_NH, r_cam_B, C_NB)
        y = np.r_[np.asarray(t_meas, float) - t_pred, logm3(np.asarray(R_meas, float) @ R_pred.T)]
        H = np.zeros((6, 12))
        H[0:3, 0:3] = -C_CN @ C_NH
        H[3:6, 6:9] = C_CN
        S = H @ self.P @ H.T + np.asarray(Rcov, float)
        S = 0.5 * (S + S.T)
        Si = np.linalg.inv(S)
        nis = float(y @ Si @ y)
        self.last_nis, self.last_innovation, self.last_S = nis, y, S
        if gate is not None and nis > gate:
            return False
        K = self.P @ H.T @ Si
        dx = K @ y
        I_KH = np.eye(12) - K @ H
        self.P = I_KH @ self.P @ I_KH.T + K @ Rcov @ K.T  # Joseph form
        self.P = 0.5 * (self.P + self.P.T)
        self.r = self.r + dx[0:3]
        self.v = self.v + dx[3:6]
        self.C_NT = expm3(dx[6:9]) @ self.C_NT
        self.w = self.w + dx[9:12]
        # reset of the attitude error: the covariance of the new error is unchanged to first order
        return True

    # -- consistency --------------------------------------------------------------------------------
    def errors(self, r_true_H, v_true_H, C_NT_true, omega_true_T) -> np.ndarray:
        """12-D error (truth minus estimate), attitude as the inertial rotation vector."""
        return np.r_[
            np.asarray(r_true_H) - self.r,
            np.asarray(v_true_H) - self.v,
            logm3(np.asarray(C_NT_true) @ self.C_NT.T),
            np.asarray(omega_true_T) - self.w,
        ]

    def nees(self, err: np.ndarray) -> dict:
        out = {}
        for name, sl in (
            ("position", slice(0, 3)),
            ("velocity", slice(3, 6)),
            ("attitude", slice(6, 9)),
            ("rate", slice(9, 12)),
        ):
            e = err[sl]
            out[name] = float(e @ np.linalg.solve(self.P[sl, sl], e))
        return out


def _gammp(a: float, x: float) -> float:
    """Regularised lower incomplete gamma P(a, x) (series / continued fraction, Numerical Recipes)."""
    if x <= 0:
        return 0.0
    gln = math.lgamma(a)
    if x < a + 1:
        ap, s, d = a, 1.0 / a, 1.0 / a
        for _ in range(100000):
            ap += 1
            d *= x / ap
            s += d
            if abs(d) < abs(s) * 1e-15:
                break
        return s * math.exp(-x + a * math.log(x) - gln)
    b, c, d = x + 1 - a, 1e300, 1.0 / (x + 1 - a)
    h = d
    for i in range(1, 100000):
        an = -i * (i - a)
        b += 2
        d = an * d + b
        d = 1e-300 if abs(d) < 1e-300 else d
        c = b + an / c
        c = 1e-300 if abs(c) < 1e-300 else c
        d = 1.0 / d
        h *= d * c
        if abs(d * c - 1) < 1e-15:
            break
    return 1.0 - math.exp(-x + a * math.log(x) - gln) * h


def chi2_ppf(p: float, dof: float) -> float:
    """Chi-square quantile (bisection on the exact CDF; numpy/scipy-free)."""
    lo, hi = 0.0, max(10.0, dof + 20 * math.sqrt(2 * dof))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _gammp(dof / 2.0, mid / 2.0) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


def nees_bounds(dof: int, runs: int, level: float = 0.95) -> tuple[float, float]:
    """Two-sided bounds on the average over ``runs`` of a dof-dimensional NEES (chi2(dof*runs)/runs)."""
    a = (1 - level) / 2
    N = dof * runs
    return chi2_ppf(a, N) / runs, chi2_ppf(1 - a, N) / runs
