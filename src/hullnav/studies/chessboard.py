"""Why sigma.DOP is over-confident on DOP-optimal subsets of real detections (issue #23, item 5).

On OpenCV's 13 chessboard calibration photographs (examples/data/opencv-chessboard; 9 x 6 inner
corners, 25 mm squares assumed, as docs/cameras.md), with the reference of the existing study
(examples/real_images.py): there is no ground truth, so a subset's pose x_S is compared with the
all-corner pose x_all of the same view, and the predicted covariance of d = x_S - x_all is

    Cov(d) = (A_S - A_all) Sigma (A_S - A_all)^T,    A_S = (H_S^T W_S H_S)^-1 H_S^T W_S  (zero
    outside S),

for the estimator the subset pose is computed with (weights W) and the noise model Sigma under test
(2m x 2m: the pixel noise, plus correlations, plus J_c Sigma_c J_c^T for the calibration).  With W
= Sigma^-1 block-diagonal this is exactly G_S - G_all (the existing study's sigma^2 (G_S - G_all)).
NEES = d^T Cov(d)^-1 d averages 3 (position) when the model holds.

Every view is scored with a **leave-one-view-out** calibration (``cv2.calibrateCameraExtended`` on
the 12 other views), so a view's residuals are not fitted by its own calibration.

Measurements (``run``): the residuals of the all-corner fit per image position (radius bins,
board border vs interior), the correlation of neighbouring corners' residuals, the detection noise
predicted from the image (structure tensor and the image's noise level) and measured by
re-detection on re-noised images, against the residual sigma; the calibration's uncertainty; and
the NEES of DOP-optimal, hull and random subsets under each noise model:

  (i)   ``scalar``: sigma from each view's all-corner residuals, iid (today's model);
  (ii)  ``point_cov``: per-point 2 x 2 covariances from the image (``hullnav.corner_covariance``,
        cornerSubPix linearised, with the image's noise level); ``point_cov_scaled``: their shape
        scaled to the view's residual level;
  (iii) ``+calib``: the model before plus the calibration covariance J_c Sigma_c J_c^T;
  (iv)  ``field``: a spatially correlated residual field (the lens-model/board error common to
        neighbouring corners) with white detection noise, fitted on half of the views and tested on
        the other half.
  (v)   ``board``: the scalar model on the board's real geometry (each corner's 3-D offset from the
        nominal grid, :func:`refine_board`) and its calibration, both estimated from the other views;
        ``board+field``: with a field fitted on the corrected residuals.

Finding (docs/uncertainty.md): the residuals are ~100x the detector's noise and come from the board's
geometry; (v) puts the DOP-optimal subsets' NEES inside the band, (i)-(iv) do not.

Needs OpenCV (``pip install opencv-python-headless``).  Numbers only; docs/uncertainty.md has the
tables.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from ..core.calibration import intrinsics_jacobian
from ..core.errors import InvalidInputError
from ..core.model import Camera, Pose, jacobian, project
from ..image.covariance import corner_covariance

PATTERN = (9, 6)  # inner corners (columns, rows)
SQUARE_M = 0.025  # assumed (left_intrinsics.yml's square_size)
BORDER = np.array([i % PATTERN[0] in (0, PATTERN[0] - 1) or i // PATTERN[0] in (0, PATTERN[1] - 1) for i in range(54)])
SUBPIX_WIN = 7  # cornerSubPix half window (docs/cameras.md: 7, not OpenCV's sample's 11)
N_INTR = 9  # the intrinsics calibrateCamera fits by default: fx fy cx cy k1 k2 p1 p2 k3


def default_data() -> Path:
    """The shipped photographs: they live in the source tree (examples/data/opencv-chessboard), not in
    the wheel.  Looked for in $HULLNAV_CHESSBOARD_DATA, then beside an editable install's source, then
    under the current directory (a checkout's root); the first that holds left*.jpg wins."""
    import os

    sub = Path("examples") / "data" / "opencv-chessboard"
    cands = []
    if os.environ.get("HULLNAV_CHESSBOARD_DATA"):
        cands.append(Path(os.environ["HULLNAV_CHESSBOARD_DATA"]))
    cands += [Path(__file__).resolve().parents[3] / sub, Path.cwd() / sub]
    for c in cands:
        if any(c.glob("left[0-9]*.jpg")):
            return c
    return cands[0]


def _cv2():
    try:
        import cv2
    except ImportError:  # pragma: no cover - depends on the environment
        raise InvalidInputError("the chessboard study needs OpenCV: pip install opencv-python-headless") from None
    return cv2


def board_points(square: float = SQUARE_M) -> np.ndarray:
    """The board's inner corners in OpenCV's detection order (x along the 9 columns first), metres."""
    i, j = np.meshgrid(np.arange(PATTERN[0]), np.arange(PATTERN[1]))
    return np.c_[i.ravel() * square, j.ravel() * square, np.zeros(i.size)].astype(np.float64)


def refine_corners(gray: np.ndarray, corners: np.ndarray, win: int = SUBPIX_WIN) -> np.ndarray:
    cv2 = _cv2()
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
    c = cv2.cornerSubPix(gray, corners.astype(np.float32).reshape(-1, 1, 2).copy(), (win, win), (-1, -1), crit)
    return c.reshape(-1, 2).astype(np.float64)


def load_views(data: Path | None = None, win: int = SUBPIX_WIN):
    """(names, grey images, corners (n, 54, 2) in OpenCV pixels) of every left*.jpg with a board."""
    cv2 = _cv2()
    data = Path(data) if data is not None else default_data()
    files = sorted(data.glob("left[0-9]*.jpg"))
    if len(files) < 4:
        raise InvalidInputError(f"need at least 4 left*.jpg chessboard views in {data}, found {len(files)}")
    names, grays, dets = [], [], []
    for f in files:
        g = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        if g is None:
            raise InvalidInputError(f"cannot read {f}")
        ok, c = cv2.findChessboardCorners(g, PATTERN, flags=cv2.CALIB_CB_ADAPTIVE_THRESH + cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not ok:
            continue
        names.append(f.name)
        grays.append(g)
        dets.append(refine_corners(g, c.reshape(-1, 2), win))
    return names, grays, np.array(dets)


def _pose(cv2, rvec, tvec) -> Pose:
    return Pose.from_matrix(np.asarray(tvec, dtype=float).ravel(), cv2.Rodrigues(np.asarray(rvec, dtype=float))[0])


def calibrate(board: np.ndarray, dets: np.ndarray, size, views=None) -> dict:
    """``cv2.calibrateCameraExtended`` (default flags) on the views ``views`` (default all).

    Returns the camera, OpenCV's ``stdDeviationsIntrinsics`` (18,), the RMS, each view's pose, and
    the full 9 x 9 covariance of (fx fy cx cy k1 k2 p1 p2 k3) from the calibration's normal
    equations, sigma^2 (J^T J)^-1 with sigma^2 = SSR / (N - P) (the marginal of the intrinsics over
    every view's pose; OpenCV's stds are the square roots of its diagonal)."""
    cv2 = _cv2()
    views = list(range(len(dets))) if views is None else list(views)
    obj = [board.astype(np.float32)] * len(views)
    img = [dets[v].astype(np.float32).reshape(-1, 1, 2) for v in views]
    rms, K, dist, rvecs, tvecs, std_i, _std_e, per_view = cv2.calibrateCameraExtended(obj, img, size, None, None)
    cam = Camera.from_opencv(K, dist.ravel(), size)
    poses = [_pose(cv2, r, t) for r, t in zip(rvecs, tvecs)]
    n = len(views)
    m = len(board)
    J = np.zeros((2 * m * n, N_INTR + 6 * n))
    ssr = 0.0
    for q, (v, p) in enumerate(zip(views, poses)):
        rows = slice(2 * m * q, 2 * m * (q + 1))
        J[rows, :N_INTR] = intrinsics_jacobian(cam, p, board).reshape(-1, 12)[:, :N_INTR]
        J[rows, N_INTR + 6 * q : N_INTR + 6 * q + 6] = jacobian(cam, p, board, attitude="rotvec").reshape(-1, 6)
        ssr += float(np.sum((dets[v] - project(cam, p, board, pixels="opencv").xy) ** 2))
    dof = J.shape[0] - J.shape[1]
    s2 = ssr / dof
    # scale the columns before inverting (pixels, unitless distortion, metres and radians)
    c = np.sqrt(np.sum(J * J, axis=0))
    Ni = np.linalg.inv((J / c).T @ (J / c)) / np.outer(c, c)
    cov = s2 * Ni[:N_INTR, :N_INTR]
    return {
        "views": views,
        "camera": cam,
        "rms_px": float(rms),
        "std_intrinsics": np.asarray(std_i, dtype=float).ravel(),
        "cov_intrinsics": 0.5 * (cov + cov.T),
        "sigma_px": float(np.sqrt(s2)),
        "poses": poses,
        "per_view_rms_px": np.asarray(per_view, dtype=float).ravel(),
    }


# ---------------------------------------------------------------------------------------------
# the estimator with 2 x 2 weights per point (Gauss-Newton in the rotation-vector chart)


def _expm(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    Kx = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + Kx
    return np.eye(3) + np.sin(th) / th * Kx + (1.0 - np.cos(th)) / th**2 * (Kx @ Kx)


def rotvec(R: np.ndarray) -> np.ndarray:
    """log(R) as a rotation vector (rad)."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    ang = np.arccos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return 0.5 * w if ang < 1e-7 else ang / (2.0 * np.sin(ang)) * w


def pose_diff(a: Pose, b: Pose) -> np.ndarray:
    """(t_a - t_b, log(C_a C_b^T)): the rotation-vector chart of attitude="rotvec", m and rad."""
    Ra, Rb = np.asarray(a.rotation), np.asarray(b.rotation)
    return np.r_[np.asarray(a.position) - np.asarray(b.position), rotvec(Ra @ Rb.T)]


def refine(cam: Camera, board: np.ndarray, uv: np.ndarray, pose: Pose, W: np.ndarray, idx=None, iters: int = 30):
    """Weighted least squares sum r_i^T W_i r_i over the points idx (default all), Gauss-Newton from
    ``pose`` (close to the optimum here: the all-corner pose).  W: (m, 2, 2)."""
    idx = np.arange(len(board)) if idx is None else np.asarray(idx)
    P, U, Wi = board[idx], uv[idx], W[idx]
    for _ in range(iters):
        r = U - project(cam, pose, P, pixels="opencv").xy  # (k, 2)
        H = jacobian(cam, pose, P, attitude="rotvec")  # (k, 2, 6)
        HW = np.einsum("kai,kab->kib", H, Wi)  # H^T W per point: (k, 6, 2)
        N = np.einsum("kib,kbj->ij", HW, H)
        g = np.einsum("kib,kb->i", HW, r)
        dx = np.linalg.solve(N, g)
        pose = Pose.from_matrix(np.asarray(pose.position) + dx[:3], _expm(dx[3:]) @ np.asarray(pose.rotation))
        if np.abs(dx[:3]).max() < 1e-13 and np.abs(dx[3:]).max() < 1e-12:
            break
    return pose


def gain_rows(H: np.ndarray, W: np.ndarray, idx) -> np.ndarray:
    """A_S = (H_S^T W_S H_S)^-1 H_S^T W_S as a 6 x 2m matrix (zero columns outside S)."""
    m = H.shape[0]
    idx = np.asarray(idx)
    HW = np.einsum("kai,kab->kib", H[idx], W[idx])
    N = np.einsum("kib,kbj->ij", HW, H[idx])
    A = np.zeros((6, m, 2))
    A[:, idx, :] = np.linalg.solve(N, HW.transpose(1, 0, 2).reshape(6, -1)).reshape(6, len(idx), 2)
    return A.reshape(6, 2 * m)


# ---------------------------------------------------------------------------------------------
# detection noise from the images


def image_noise(gray: np.ndarray) -> float:
    """Immerkaer's white-noise estimate (grey levels): the robust spread of the difference-of-
    Laplacians response (6 sigma for white noise), strong edges (over 3 first estimates) left out."""
    g = gray.astype(np.float64)
    r = (
        g[:-2, :-2] - 2 * g[:-2, 1:-1] + g[:-2, 2:]
        - 2 * g[1:-1, :-2] + 4 * g[1:-1, 1:-1] - 2 * g[1:-1, 2:]
        + g[2:, :-2] - 2 * g[2:, 1:-1] + g[2:, 2:]
    )  # fmt: skip
    a = np.abs(r).ravel()
    s0 = 1.4826 * np.median(a) / 6.0
    keep = a < 3.0 * 6.0 * max(s0, 1e-9)
    return float(1.4826 * np.median(a[keep]) / 6.0)


def tensor_covariance(gray: np.ndarray, uv: np.ndarray, noise: float, win: int = SUBPIX_WIN) -> np.ndarray:
    """Forstner covariance of each corner (m, 2, 2), px^2: (noise^2 / 2) M^-1 with M the sum over the
    (2 win + 1)^2 window of g g^T, g the central-difference gradient (variance noise^2 / 2 per
    component for white noise), bilinearly sampled at the corner."""
    g = gray.astype(np.float64)
    gx = np.zeros_like(g)
    gy = np.zeros_like(g)
    gx[:, 1:-1] = 0.5 * (g[:, 2:] - g[:, :-2])
    gy[1:-1, :] = 0.5 * (g[2:, :] - g[:-2, :])
    out = np.zeros((len(uv), 2, 2))
    off = np.arange(-win, win + 1)
    for i, (u, v) in enumerate(uv):
        x0, y0 = int(round(u)), int(round(v))
        ys, xs = y0 + off, x0 + off
        ys = ys[(ys >= 0) & (ys < g.shape[0])]
        xs = xs[(xs >= 0) & (xs < g.shape[1])]
        X = gx[np.ix_(ys, xs)].ravel()
        Y = gy[np.ix_(ys, xs)].ravel()
        M = np.array([[X @ X, X @ Y], [X @ Y, Y @ Y]])
        out[i] = 0.5 * noise**2 * np.linalg.inv(M)
    return out


def redetection_spread(gray: np.ndarray, uv: np.ndarray, noise: float, draws: int = 20, seed: int = 0) -> np.ndarray:
    """The spread of cornerSubPix over re-noised copies of the image: each draw adds white Gaussian
    noise of std ``noise`` to the image and refines the corners from the original detections.  The
    covariance of the refined corners over the draws (m, 2, 2), px^2: the detector's own noise at the
    image's noise level (measured, not modelled)."""
    rng = np.random.default_rng(seed)
    g = gray.astype(np.float64)
    pts = []
    for _ in range(draws):
        noisy = np.clip(np.rint(g + rng.normal(0.0, noise, g.shape)), 0, 255).astype(np.uint8)
        pts.append(refine_corners(noisy, uv))
    pts = np.array(pts)  # (draws, m, 2)
    dev = pts - pts.mean(axis=0)
    return np.einsum("dma,dmb->mab", dev, dev) / (draws - 1)


# ---------------------------------------------------------------------------------------------
# one view, scored with a calibration that did not use it


def view_fit(cam: Camera, board: np.ndarray, uv: np.ndarray) -> dict:
    """The all-corner fit of one view: pose, residuals (m, 2), sigma^2 = SSR / (2m - 6), H and J_c."""
    cv2 = _cv2()
    K, dist, _ = cam.to_opencv()
    ok, rv, tv = cv2.solvePnP(board, uv, np.asarray(K), np.asarray(dist), flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:  # pragma: no cover - every shipped view is found
        raise InvalidInputError("cv2.solvePnP found no pose")
    pose = refine(cam, board, uv, _pose(cv2, rv, tv), np.tile(np.eye(2), (len(board), 1, 1)))
    r = uv - project(cam, pose, board, pixels="opencv").xy
    m = len(board)
    return {
        "pose": pose,
        "residuals": r,
        "sigma_px": float(np.sqrt(np.sum(r * r) / (2 * m - 6))),
        "H": jacobian(cam, pose, board, attitude="rotvec"),
        "Jc": intrinsics_jacobian(cam, pose, board)[:, :, :N_INTR],
    }


def residual_structure(uvs, residuals, sigmas, cams) -> dict:
    """Where the all-corner residuals are large and how they are correlated, pooled over the views;
    residuals normalised by each view's sigma."""
    z = np.array([r / s for r, s in zip(residuals, sigmas)])  # (n, m, 2)
    uvs = np.asarray(uvs)
    c = np.array([[cam.cx, cam.cy] for cam in cams])
    rad = np.linalg.norm(uvs - c[:, None, :], axis=2) / np.hypot(320.0, 240.0)  # 1: the image's corner
    edges = (0.0, 0.35, 0.55, 0.75, 1.5)
    radial = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (rad >= lo) & (rad < hi)
        if not sel.any():
            continue
        radial.append({"radius": [lo, hi], "n": int(sel.sum()), "rms_normalised": float(np.sqrt(np.mean(z[sel] ** 2)))})
    col, row = np.arange(54) % PATTERN[0], np.arange(54) // PATTERN[0]
    # neighbour correlation (same coordinate) by grid distance, pooled over views and u, v
    corr = {}
    for dist_ in (1, 2, 3, 5):
        pairs = [
            (i, j)
            for i in range(54)
            for j in range(i + 1, 54)
            if max(abs(col[i] - col[j]), abs(row[i] - row[j])) == dist_
            and min(abs(col[i] - col[j]), abs(row[i] - row[j])) == 0
        ]
        a = np.concatenate([z[:, [p[0] for p in pairs], k].ravel() for k in (0, 1)])
        b = np.concatenate([z[:, [p[1] for p in pairs], k].ravel() for k in (0, 1)])
        corr[str(dist_)] = float(np.corrcoef(a, b)[0, 1])
    # the same corner across views (board-fixed errors) and the same image place across views (lens)
    same_corner = []
    near = []
    n = len(z)
    for p, q in itertools.combinations(range(n), 2):
        same_corner.append(np.sum(z[p] * z[q]) / np.sqrt(np.sum(z[p] ** 2) * np.sum(z[q] ** 2)))
        dd = np.linalg.norm(uvs[p][:, None, :] - uvs[q][None, :, :], axis=2)
        i, j = np.nonzero(dd < 10.0)
        near.extend(zip(z[p][i].tolist(), z[q][j].tolist()))
    near = np.array(near)
    return {
        "radial": radial,
        "border_rms_normalised": float(np.sqrt(np.mean(z[:, BORDER] ** 2))),
        "interior_rms_normalised": float(np.sqrt(np.mean(z[:, ~BORDER] ** 2))),
        "corner4_rms_normalised": float(np.sqrt(np.mean(z[:, [0, 8, 45, 53]] ** 2))),
        "neighbour_correlation": corr,
        "same_corner_across_views": float(np.mean(same_corner)),
        "same_place_across_views": {
            "pairs": int(len(near)),
            "correlation": float(np.corrcoef(near[:, 0, :].ravel(), near[:, 1, :].ravel())[0, 1])
            if len(near) > 2
            else float("nan"),
        },
    }


# ---------------------------------------------------------------------------------------------
# noise models, predicted covariances and NEES


def grid_distance() -> np.ndarray:
    """(54, 54) distances between the board's inner corners, in squares."""
    col, row = np.arange(54) % PATTERN[0], np.arange(54) // PATTERN[0]
    return np.hypot(col[:, None] - col[None, :], row[:, None] - row[None, :])


def corner_class() -> np.ndarray:
    """0: one of the 4 board corners, 1: another border corner, 2: interior."""
    c = np.where(BORDER, 1, 2)
    c[[0, 8, 45, 53]] = 0
    return c


class Model:
    """A noise model of one view: the estimator's 2 x 2 weights ``W`` (m, 2, 2) and the full
    2m x 2m covariance ``S`` the prediction uses (pixel noise, correlations, calibration).
    ``consistent``: S is the block-diagonal of the weights' inverses (then A_S S A_S^T = G_S)."""

    def __init__(self, blocks: np.ndarray, S: np.ndarray | None = None):
        self.blocks = blocks
        self.W = np.linalg.inv(blocks)
        self.consistent = S is None
        self.S = block_matrix(blocks) if S is None else S


def block_matrix(blocks: np.ndarray) -> np.ndarray:
    m = len(blocks)
    S = np.zeros((2 * m, 2 * m))
    for i in range(m):
        S[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = blocks[i]
    return S


def field_params(z: np.ndarray) -> dict:
    """Fit the correlation/inflation model on standardised residuals z (views, 54, 2): the variance
    factor per corner class (4 corners, border, interior; mean 1 over the board) and the neighbour
    correlation rho (corr = rho^d, d the grid distance in squares) from the pairs one square apart."""
    cls = corner_class()
    g = np.array([np.mean(z[:, cls == c] ** 2) for c in range(3)])
    g = g / np.mean(g[cls])
    D = grid_distance()
    i, j = np.nonzero(np.triu(np.isclose(D, 1.0)))
    a = np.concatenate([z[:, i, k].ravel() for k in (0, 1)])
    b = np.concatenate([z[:, j, k].ravel() for k in (0, 1)])
    rho = float(np.clip(np.corrcoef(a, b)[0, 1], 0.0, 0.95))
    return {"class_variance": g.tolist(), "rho": rho}


def field_covariance(sigma: float, params: dict) -> tuple[np.ndarray, np.ndarray]:
    """(blocks (54, 2, 2), S (108, 108)) of the correlation/inflation model for a view of residual
    level sigma: Var_i = sigma^2 g(class_i), corr(i, j) = rho^d_ij per image coordinate."""
    g = np.asarray(params["class_variance"])[corner_class()]
    s = sigma * np.sqrt(g)
    C = np.outer(s, s) * params["rho"] ** grid_distance()
    S = np.kron(C, np.eye(2))
    blocks = np.eye(2)[None] * (s * s)[:, None, None]
    return blocks, S


def predicted(H: np.ndarray, model: Model, idx, ref=None) -> np.ndarray:
    """Cov of the subset pose (ref None) or of its difference from the estimate on ``ref``."""
    A = gain_rows(H, model.W, idx)
    if ref is not None:
        A = A - gain_rows(H, model.W, ref)
    return A @ model.S @ A.T


def _pair_terms(H: np.ndarray, model: Model) -> tuple[np.ndarray, np.ndarray]:
    HW = np.einsum("kai,kab->kib", H, model.W)  # (m, 6, 2)
    info = np.einsum("kib,kbj->kij", HW, H)  # (m, 6, 6)
    m = len(H)
    S4 = model.S.reshape(m, 2, m, 2)
    P = np.einsum("iak,ikjl,jbl->ijab", HW, S4, HW)  # (m, m, 6, 6)
    return info, P


def subset_pcov_trace(info: np.ndarray, P: np.ndarray, subsets: np.ndarray) -> np.ndarray:
    """trace of the position block of A_S S A_S^T for a batch of subsets (B, k); P None: the
    model is consistent and the trace is that of G_S."""
    N = info[subsets].sum(axis=1)
    dn = 1.0 / np.sqrt(np.einsum("bii->bi", N))
    ok = np.linalg.det(N * dn[:, :, None] * dn[:, None, :]) > 1e-14  # not collinear/degenerate
    out = np.full(len(subsets), np.inf)
    if ok.any():
        G = np.linalg.inv(N[ok])
        if P is None:  # a consistent model: A_S S A_S^T = G_S
            out[ok] = np.trace(G[:, :3, :3], axis1=1, axis2=2)
            return out
        M = P[subsets[ok][:, :, None], subsets[ok][:, None, :]].sum(axis=(1, 2))
        C = G @ M @ G
        out[ok] = np.trace(C[:, :3, :3], axis1=1, axis2=2)
    return out


def select_optimal(H: np.ndarray, model: Model, k: int, starts) -> np.ndarray:
    """The k-subset with the smallest predicted position variance under the model: best-improvement
    exchange (swap one member for one non-member) from each start, the best result."""
    if model.consistent:
        info = np.einsum("kai,kab,kbj->kij", H, model.W, H)
        P = None
    else:
        info, P = _pair_terms(H, model)
    m = len(H)
    best, best_f = None, np.inf
    for s0 in starts:
        S = np.array(sorted(s0))
        f = subset_pcov_trace(info, P, S[None])[0]
        while True:
            out_ = np.setdiff1d(np.arange(m), S)
            cand = np.repeat(S[None], len(S) * len(out_), axis=0)
            a, b = np.meshgrid(np.arange(len(S)), np.arange(len(out_)), indexing="ij")
            cand[np.arange(len(cand)), a.ravel()] = out_[b.ravel()]
            fc = subset_pcov_trace(info, P, cand)
            j = int(np.argmin(fc))
            if not fc[j] < f * (1 - 1e-12):
                break
            S, f = np.sort(cand[j]), fc[j]
        if f < best_f:
            best, best_f = S, f
    return best


def nees_of(H: np.ndarray, residuals: np.ndarray, model: Model, idx) -> tuple[float, float]:
    """(position, attitude) NEES of d = x_S - x_all under the model.  To first order d = A_S r with
    r the all-corner residuals (A_all r = 0 at the all-corner optimum), which ``refine`` confirms
    (tests/test_calibration.py)."""
    m = len(H)
    A_S = gain_rows(H, model.W, idx)
    A_all = gain_rows(H, model.W, np.arange(m))
    d = (A_S - A_all) @ residuals.ravel()
    C = (A_S - A_all) @ model.S @ (A_S - A_all).T
    return float(d[:3] @ np.linalg.solve(C[:3, :3], d[:3])), float(d[3:] @ np.linalg.solve(C[3:, 3:], d[3:]))


def nees_band(dof: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Two-sided band of the mean of n chi2(dof) values (Wilson-Hilferty; within 0.3 % of the exact
    quantiles for dof n >= 12)."""
    from statistics import NormalDist

    z = NormalDist().inv_cdf(0.5 + level / 2)
    nu = dof * n

    def q(zz):
        return nu * (1 - 2 / (9 * nu) + zz * np.sqrt(2 / (9 * nu))) ** 3 / n

    return float(q(-z)), float(q(z))


MODELS = ("scalar", "point_cov", "point_cov_scaled", "point_cov_scaled+calib", "field", "field+calib")


def prepare(data=None, size=(640, 480)) -> dict:
    """Detections, the all-view and the leave-one-view-out calibrations, and each view's fit with
    the calibration that left it out."""
    names, grays, dets = load_views(data)
    board = board_points()
    n = len(dets)
    full = calibrate(board, dets, size)
    loo = [calibrate(board, dets, size, [q for q in range(n) if q != v]) for v in range(n)]
    fits = [view_fit(loo[v]["camera"], board, dets[v]) for v in range(n)]
    for f in fits:
        H = f["H"].reshape(-1, 6)
        lev = np.einsum("ij,ji->i", H, np.linalg.solve(H.T @ H, H.T)).reshape(-1, 2)
        f["z"] = f["residuals"] / np.sqrt(1.0 - lev) / f["sigma_px"]  # standardised residuals
    return {"names": names, "grays": grays, "dets": dets, "board": board, "full": full, "loo": loo, "fits": fits}


def view_models(prep: dict, v: int, field: dict | None, tensor: np.ndarray | None) -> dict:
    """The noise models of view v (``MODELS``); ``field``: the correlation/inflation parameters
    fitted on other views (None: left out); ``tensor``: the per-point image covariances
    (``hullnav.corner_covariance``)."""
    f = prep["fits"][v]
    s = f["sigma_px"]
    m = len(prep["board"])
    Jc = f["Jc"].reshape(2 * m, -1)
    Sc = prep["loo"][v]["cov_intrinsics"]
    cal = Jc @ Sc @ Jc.T
    out = {"scalar": Model(np.tile(np.eye(2) * s * s, (m, 1, 1)))}
    if tensor is not None:
        out["point_cov"] = Model(tensor)
        lam = s * s / np.mean(np.trace(tensor, axis1=1, axis2=2) / 2)
        out["point_cov_scaled"] = Model(tensor * lam)
        out["point_cov_scaled+calib"] = Model(tensor * lam, block_matrix(tensor * lam) + cal)
    out["scalar+calib"] = Model(out["scalar"].blocks, out["scalar"].S + cal)
    if field is not None:
        b, S = field_covariance(s, field)
        out["field"] = Model(b, S)
        out["field+calib"] = Model(b, S + cal)
    return out


def score_view(prep: dict, v: int, models: dict, ks=(4, 8), draws: int = 100, seed: int = 23) -> dict:
    """Per model: the subsets (hull = the board's 4 corners; optimal k under the model; optimal k
    under the scalar model; ``draws`` random k-subsets) and their (position, attitude) NEES."""
    f = prep["fits"][v]
    H, r = f["H"], f["residuals"]
    m = len(H)
    rng = np.random.default_rng([seed, v])
    rand = {k: [np.sort(rng.choice(m, size=k, replace=False)) for _ in range(draws)] for k in ks}
    starts = {k: [np.array([0, 8, 45, 53] + [4, 49, 22, 31][: k - 4])] + [x for x in rand[k][:3]] for k in ks}
    opt_scalar = {k: select_optimal(H, models["scalar"], k, starts[k]) for k in ks}
    out = {}
    for name, mod in models.items():
        row = {"hull": nees_of(H, r, mod, [0, 8, 45, 53])}
        for k in ks:
            opt = opt_scalar[k] if name == "scalar" else select_optimal(H, mod, k, starts[k] + [opt_scalar[k]])
            row[f"optimal{k}"] = nees_of(H, r, mod, opt)
            row[f"optimal{k}_indices"] = [int(i) for i in opt]
            row[f"scalar_optimal{k}"] = nees_of(H, r, mod, opt_scalar[k])
            vals = []
            for idx in rand[k]:
                N = np.einsum("kai,kaj->ij", H[idx], H[idx])
                if np.linalg.cond(N) > 1e10:  # collinear corners: no pose
                    continue
                vals.append(nees_of(H, r, mod, idx))
            row[f"random{k}"] = np.array(vals)
        out[name] = row
    return out


# ---------------------------------------------------------------------------------------------
# the target model's error: the board is not flat


def _align(B: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """B moved by the rigid motion and scaled to the RMS radius that best match ``ref`` (the gauge
    of a board estimated from images: its pose and scale are not observable apart from the views')."""
    cb, cr = B.mean(0), ref.mean(0)
    U, _, Vt = np.linalg.svd((B - cb).T @ (ref - cr))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    R = U @ D @ Vt
    X = (B - cb) @ R
    X *= np.sqrt(np.sum((ref - cr) ** 2) / np.sum(X**2))
    return X + cr


def refine_board(board: np.ndarray, dets: np.ndarray, views, size, rounds: int = 4, h: float = 1e-6) -> dict:
    """The board's real geometry from the views ``views``: each corner's 3-D offset from the nominal
    flat grid, alternating with the calibration (as ``cv2.calibrateCameraRO`` does, here in a few
    alternations): calibrate on the current board (``cv2.calibrateCamera``, the previous
    intrinsics as the guess), then per corner the least-squares 3-D offset over the views'
    residuals at their poses (d(u, v)/dP by central differences), then the board's gauge (rigid
    motion and scale, :func:`_align`) removed.  Returns the board, the calibration on it and the
    offsets (m)."""
    cv2 = _cv2()
    views = list(views)
    B = board.copy()
    cal = calibrate(board, dets, size, views)
    for _ in range(rounds):
        N = np.zeros((len(board), 3, 3))
        g = np.zeros((len(board), 3))
        cam = cal["camera"]
        for v, p in zip(views, cal["poses"]):
            r = dets[v] - project(cam, p, B, pixels="opencv").xy
            J = np.zeros((len(board), 2, 3))
            for a in range(3):
                up, dn = B.copy(), B.copy()
                up[:, a] += h
                dn[:, a] -= h
                J[:, :, a] = (project(cam, p, up, pixels="opencv").xy - project(cam, p, dn, pixels="opencv").xy) / (
                    2 * h
                )
            N += np.einsum("kai,kaj->kij", J, J)
            g += np.einsum("kai,ka->ki", J, r)
        B = _align(B + np.linalg.solve(N, g[:, :, None])[:, :, 0], board)
        K, dist, _ = cam.to_opencv()
        obj = [B.astype(np.float32)] * len(views)
        img = [dets[v].astype(np.float32).reshape(-1, 1, 2) for v in views]
        rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(
            obj, img, size, np.asarray(K).copy(), np.asarray(dist).copy(), flags=cv2.CALIB_USE_INTRINSIC_GUESS
        )[:5]
        cal = {
            "camera": Camera.from_opencv(K, dist.ravel(), size),
            "poses": [_pose(cv2, rv, tv) for rv, tv in zip(rvecs, tvecs)],
            "rms_px": float(rms),
        }
    return {"board": B, "offset_m": B - board, "calibration": cal}


# ---------------------------------------------------------------------------------------------
# the study


def _summ(rows: list, key: str) -> dict:
    a = np.concatenate([np.atleast_2d(r[key]) for r in rows])
    return {"n": int(len(a)), "position": float(a[:, 0].mean()), "attitude": float(a[:, 1].mean())}


def run(
    data=None,
    *,
    ks=(4, 8),
    draws: int = 100,
    models=MODELS + ("scalar+calib", "board", "board+field"),
    board_folds: int | None = None,
    seed: int = 23,
    detection_draws: int = 0,
    detection: bool = True,
) -> dict:
    """The investigation (module docstring).  Every view is scored with the leave-one-view-out
    calibration; ``field`` parameters are fitted on the views of the other parity (2-fold); the
    ``board`` models use the board geometry (:func:`refine_board`) and its calibration estimated
    from the other views: leave-one-view-out (``board_folds`` None) or ``board_folds``-fold.
    ``detection_draws`` > 0 also measures the detector's spread on re-noised images (slow).
    Returns plain numbers (JSON-ready)."""
    prep = prepare(data)
    n = len(prep["dets"])
    board, dets, size = prep["board"], prep["dets"], (640, 480)
    fits = prep["fits"]
    Z = np.array([f["z"] for f in fits])
    out = {"views": prep["names"], "band_position_mean_of_n": list(nees_band(3, n)), "n_views": n}
    # residual structure (LOO calibration, flat board)
    out["residuals"] = residual_structure(
        dets, [f["residuals"] for f in fits], [f["sigma_px"] for f in fits], [c["camera"] for c in prep["loo"]]
    )
    out["sigma_px"] = [f["sigma_px"] for f in fits]
    # detection noise predicted from the image and measured by re-detection
    need = detection or any(m.startswith("point_cov") for m in models)
    noise = [image_noise(g) if need else None for g in prep["grays"]]
    tensors = [corner_covariance(g, d, window=SUBPIX_WIN) if need else None for g, d in zip(prep["grays"], dets)]
    det = (
        {}
        if not need
        else {
            "image_noise_grey": noise,
            "corner_covariance_std_px_mean": [
                float(np.mean(np.sqrt(np.trace(t, axis1=1, axis2=2) / 2))) for t in tensors
            ],
            "forstner_std_px_mean": [
                float(np.mean(np.sqrt(np.trace(tensor_covariance(g, d, s), axis1=1, axis2=2) / 2)))
                for g, d, s in zip(prep["grays"], dets, noise)
            ],
        }
    )
    if detection_draws and need:
        rd = [
            redetection_spread(g, d, s, detection_draws, seed + v)
            for v, (g, d, s) in enumerate(zip(prep["grays"], dets, noise))
        ]
        det["redetection_std_px_mean"] = [float(np.mean(np.sqrt(np.trace(t, axis1=1, axis2=2) / 2))) for t in rd]
    out["detection"] = det
    # the calibration's uncertainty and its share of the pose covariance
    cal_rows = []
    for v in range(n):
        f = fits[v]
        Jc = f["Jc"].reshape(2 * len(board), -1)
        s = f["sigma_px"]
        W = np.tile(np.eye(2), (len(board), 1, 1))
        for label, idx in (("all", np.arange(len(board))), ("hull", np.array([0, 8, 45, 53]))):
            A = gain_rows(f["H"], W, idx)
            Cpx = s * s * (A @ A.T)
            Ccal = A @ Jc @ prep["loo"][v]["cov_intrinsics"] @ Jc.T @ A.T
            Sd = np.diag(prep["loo"][v]["std_intrinsics"][:N_INTR] ** 2)
            Cdiag = A @ Jc @ Sd @ Jc.T @ A.T
            cal_rows.append(
                {
                    "view": v,
                    "subset": label,
                    "pos_std_pixels_mm": 1e3 * float(np.sqrt(np.trace(Cpx[:3, :3]))),
                    "pos_std_calibration_mm": 1e3 * float(np.sqrt(np.trace(Ccal[:3, :3]))),
                    "pos_std_calibration_diag_mm": 1e3 * float(np.sqrt(np.trace(Cdiag[:3, :3]))),
                }
            )
    out["calibration"] = {
        "rms_px_all_views": prep["full"]["rms_px"],
        "std_intrinsics_all_views": prep["full"]["std_intrinsics"][:N_INTR].tolist(),
        "rows": cal_rows,
    }
    # the board's geometry from other views
    if any(m.startswith("board") for m in models):
        if board_folds is None:
            groups = [[v] for v in range(n)]
        else:
            groups = [list(range(v, n, board_folds)) for v in range(board_folds)]
        boards = [None] * n
        for grp in groups:
            rb = refine_board(board, dets, [q for q in range(n) if q not in grp], size)
            for v in grp:
                boards[v] = rb
        bfits = [view_fit(boards[v]["calibration"]["camera"], boards[v]["board"], dets[v]) for v in range(n)]
        for f in bfits:
            H = f["H"].reshape(-1, 6)
            lev = np.einsum("ij,ji->i", H, np.linalg.solve(H.T @ H, H.T)).reshape(-1, 2)
            f["z"] = f["residuals"] / np.sqrt(1.0 - lev) / f["sigma_px"]
        out["board"] = {
            "folds": "leave-one-view-out" if board_folds is None else f"{board_folds}-fold",
            "calibration_rms_px": [boards[g[0]]["calibration"]["rms_px"] for g in groups],
            "offset_mm_max": float(1e3 * max(np.abs(b["offset_m"]).max() for b in boards)),
            "offset_mm_mean": (1e3 * np.mean([b["offset_m"] for b in boards], axis=0)).round(4).tolist(),
            "sigma_px": [f["sigma_px"] for f in bfits],
            "residuals": residual_structure(
                dets,
                [f["residuals"] for f in bfits],
                [f["sigma_px"] for f in bfits],
                [b["calibration"]["camera"] for b in boards],
            ),
        }
        BZ = np.array([f["z"] for f in bfits])
    fold = np.arange(n) % 2
    tables = {}
    per_view = []
    for v in range(n):
        fp = field_params(Z[fold != fold[v]])
        allm = view_models(prep, v, fp, tensors[v])
        mods = {k: allm[k] for k in models if k in allm}
        row = score_view(prep, v, mods, ks, draws, seed) if mods else {}
        if "board" in models or "board+field" in models:
            bprep = {"fits": [bfits[q] if q == v else None for q in range(n)], "board": board}
            s = bfits[v]["sigma_px"]
            bm = {}
            if "board" in models:
                bm["board"] = Model(np.tile(np.eye(2) * s * s, (len(board), 1, 1)))
            if "board+field" in models:
                b, S = field_covariance(s, field_params(BZ[fold != fold[v]]))
                bm["board+field"] = Model(b, S)
            bm_scalar = {"scalar": Model(np.tile(np.eye(2) * s * s, (len(board), 1, 1)))}
            brow = score_view(bprep, v, {**bm_scalar, **bm}, ks, draws, seed)
            row.update({k: brow[k] for k in bm})
        per_view.append(row)
    for name in models:
        rows = [r[name] for r in per_view if name in r]
        if not rows:
            continue
        t = {"hull": _summ(rows, "hull")}
        for k in ks:
            for key in (f"optimal{k}", f"scalar_optimal{k}", f"random{k}"):
                t[key] = _summ(rows, key)
        tables[name] = t
    out["nees"] = tables
    out["field_params"] = field_params(Z)
    return out
