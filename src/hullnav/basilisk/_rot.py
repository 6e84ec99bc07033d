"""Small rotation helpers (numpy only), in Basilisk's conventions.

* A DCM ``[AB]`` maps B-frame components to A-frame components: ``v_A = [AB] v_B``.
* MRPs ``sigma_AB`` give ``[AB]`` by Basilisk's ``MRP2C`` (shadow set switched at |sigma| > 1).
* ``expm3(a)`` is the rotation ``exp([a]x)`` (Rodrigues); ``logm3`` its inverse.
Checked against ``Basilisk.utilities.RigidBodyKinematics`` in tests/test_basilisk.py.
"""

from __future__ import annotations

import numpy as np


def skew(v) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def mrp_to_dcm(sigma) -> np.ndarray:
    """[AB] from sigma_AB (Basilisk ``MRP2C``)."""
    s = np.asarray(sigma, float).reshape(3)
    s2 = s @ s
    S = skew(s)
    return np.eye(3) + (8.0 * S @ S - 4.0 * (1.0 - s2) * S) / (1.0 + s2) ** 2


def dcm_to_mrp(C) -> np.ndarray:
    """sigma_AB from [AB], the set with |sigma| <= 1 (Basilisk ``C2MRP``)."""
    C = np.asarray(C, float)
    # via the quaternion (Shepperd's method)
    tr = np.trace(C)
    b2 = np.array([(1 + tr) / 4, (1 + 2 * C[0, 0] - tr) / 4, (1 + 2 * C[1, 1] - tr) / 4, (1 + 2 * C[2, 2] - tr) / 4])
    i = int(np.argmax(b2))
    b = np.zeros(4)
    b[i] = np.sqrt(b2[i])
    if i == 0:
        b[1] = (C[1, 2] - C[2, 1]) / (4 * b[0])
        b[2] = (C[2, 0] - C[0, 2]) / (4 * b[0])
        b[3] = (C[0, 1] - C[1, 0]) / (4 * b[0])
    elif i == 1:
        b[0] = (C[1, 2] - C[2, 1]) / (4 * b[1])
        b[2] = (C[0, 1] + C[1, 0]) / (4 * b[1])
        b[3] = (C[2, 0] + C[0, 2]) / (4 * b[1])
    elif i == 2:
        b[0] = (C[2, 0] - C[0, 2]) / (4 * b[2])
        b[1] = (C[0, 1] + C[1, 0]) / (4 * b[2])
        b[3] = (C[1, 2] + C[2, 1]) / (4 * b[2])
    else:
        b[0] = (C[0, 1] - C[1, 0]) / (4 * b[3])
        b[1] = (C[2, 0] + C[0, 2]) / (4 * b[3])
        b[2] = (C[1, 2] + C[2, 1]) / (4 * b[3])
    if b[0] < 0:
        b = -b
    return b[1:] / (1.0 + b[0])


def expm3(a) -> np.ndarray:
    a = np.asarray(a, float).reshape(3)
    th = float(np.linalg.norm(a))
    K = skew(a)
    if th < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K


def logm3(R) -> np.ndarray:
    R = np.asarray(R, float)
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    th = float(np.arccos(c))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-6:
        return 0.5 * w
    if np.pi - th < 1e-4:  # near pi: from the symmetric part
        A = (R + np.eye(3)) / 2.0
        i = int(np.argmax(np.diag(A)))
        v = A[:, i] / np.sqrt(max(A[i, i], 1e-300))
        if v @ w < 0:
            v = -v
        return th * v
    return th / (2 * np.sin(th)) * w


def hill_dcm(r_N, v_N) -> np.ndarray:
    """[HN] of the Hill (LVLH) frame: x radial, y along-track, z orbit normal."""
    r, v = np.asarray(r_N, float), np.asarray(v_N, float)
    x = r / np.linalg.norm(r)
    z = np.cross(r, v)
    z /= np.linalg.norm(z)
    return np.vstack([x, np.cross(z, x), z])
