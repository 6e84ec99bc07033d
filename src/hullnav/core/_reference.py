"""Plain-NumPy reference of the measurement model, for tests and benchmarks only.

This is the "small, clearly named reference" that DEVELOPERS.md allows: it implements the same
formulas as the C++ core (docs/model.md) in vectorised NumPy so the tests can cross-check the core
and the benchmark has a peer.  Library code never calls it.
"""

from __future__ import annotations

import numpy as np


def euler_paper(phi: float, theta: float, psi: float) -> np.ndarray:
    """The paper's target-to-camera DCM, exactly as printed."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [ct * cp, ct * sp, -st],
            [-cf * sp + sf * st * cp, cf * cp + sf * st * sp, sf * ct],
            [sf * sp + cf * st * cp, -sf * cp + cf * st * sp, cf * ct],
        ]
    )


def camera_points(R, t, pts):
    return pts @ np.asarray(R).T + np.asarray(t)


def project(f, R, t, pts):
    """Image coordinates (m, 2), px from the principal point: f (x_c, y_c) / z_c."""
    s = camera_points(R, t, pts)
    return f * s[:, :2] / s[:, 2:3]


def jacobian_paper_partials(f, angles, t, pts):
    """(m, 2, 6) Jacobian built from the paper's scalar partial derivatives (section 2.1),
    with its typos corrected (docs/model.md lists them)."""
    phi, theta, psi = angles
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    R = euler_paper(phi, theta, psi)
    s = camera_points(R, t, pts)
    xc, yc, zc = s[:, 0], s[:, 1], s[:, 2]
    dxc = [np.zeros_like(x), -st * cp * x - st * sp * y - ct * z, -ct * sp * x + ct * cp * y]
    dyc = [
        sf * (sp * x - cp * y) + cf * (st * (cp * x + sp * y) + ct * z),
        sf * (ct * (cp * x + sp * y) - st * z),  # paper: typo (missing cos(theta), sin(phi))
        -cf * (cp * x + sp * y) + sf * st * (-sp * x + cp * y),
    ]  # paper labels it d y_c / d phi
    dzc = [
        cf * (sp * x - cp * y) - sf * (st * (cp * x + sp * y) + ct * z),
        cf * (ct * (cp * x + sp * y) - st * z),  # paper: same typo as d y_c / d theta
        sf * (cp * x + sp * y) + cf * st * (-sp * x + cp * y),
    ]  # paper labels it d z_c / d phi
    m = len(pts)
    H = np.zeros((m, 2, 6))
    g = f / zc**2
    H[:, 0, 0] = f / zc
    H[:, 0, 2] = -g * xc
    H[:, 1, 1] = f / zc
    H[:, 1, 2] = -g * yc
    for k in range(3):
        H[:, 0, 3 + k] = g * (dxc[k] * zc - dzc[k] * xc)
        H[:, 1, 3 + k] = g * (dyc[k] * zc - dzc[k] * yc)
    return H


def jacobian_numeric(f, angles, t, pts, h=1e-6):
    """Central finite differences of ``project`` in (t, phi, theta, psi)."""
    x0 = np.r_[np.asarray(t, float), np.asarray(angles, float)]
    m = len(pts)
    H = np.zeros((m, 2, 6))
    for j in range(6):
        step = h * max(1.0, abs(x0[j]))
        xp, xm = x0.copy(), x0.copy()
        xp[j] += step
        xm[j] -= step
        up = project(f, euler_paper(*xp[3:]), xp[:3], pts)
        um = project(f, euler_paper(*xm[3:]), xm[:3], pts)
        H[:, :, j] = (up - um) / (2 * step)
    return H


def dop(H, weights=None):
    """(pdop, adop, gdop, G) from stacked (m, 2, 6) Jacobian rows, with plain NumPy."""
    A = H.reshape(-1, 6)
    if weights is not None:
        w = np.repeat(np.asarray(weights, float), 2)
        G = np.linalg.inv(A.T @ (A * w[:, None]))
    else:
        G = np.linalg.inv(A.T @ A)
    d = np.diag(G)
    return np.sqrt(d[:3].sum()), np.sqrt(d[3:].sum()), np.sqrt(d.sum()), G


def dop_numpy(f, angles, t, pts, weights=None):
    """The whole pipeline (DCM, projection, Jacobian, DOP) in NumPy: the benchmark's peer."""
    return dop(jacobian_paper_partials(f, angles, t, pts), weights)
