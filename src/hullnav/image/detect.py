"""A keypoint front-end for rendered or real images of a known target: 2-D–3-D matches with covariances.

:func:`detect` takes an image, the camera, the :class:`hullnav.scene.Target` and a prior pose and
returns :class:`Detections` (docs/detect.md has the details and the measured accuracy):

1. **Keyframe**: the target rendered at the prior pose with depth (:func:`hullnav.scene.render`, no
   noise, no Earth), when generic features, the bias correction or the patch test need it (the
   ``[render]`` extra; without it a note and the landmark-only path).
2. **Generic features** (``generic=True``): ORB in the image (masked to the keyframe's silhouette
   grown by ``search_px``) and in the keyframe, Hamming matches with Lowe's ratio test and a
   cross-check, each keyframe pixel back-projected through its depth to a target-frame point (no
   silhouette or depth-step features), cleaned by a PnP consensus whose pose is the *refined
   prior*.  Covariance (sigma_0 s^gamma)^2 I, s the feature's pyramid scale (fitted, docs/detect.md).
3. **Landmarks** (the target's keypoints the prior says are visible and lit,
   :func:`hullnav.scene.visibility`): Shi–Tomasi corners near the (refined) prior's predictions
   (``pixels="opencv"``), or, without a refined prior, near the prior's predictions shifted by the
   image displacement most keypoints vote for; nearest candidate unless ambiguous, refined by
   ``cv2.cornerSubPix`` (the window shrunk near other keypoints, retried smaller where nearby edges
   pull it), checked against the keyframe's patch, one corner per keypoint; a consensus of all
   matches then gives a pose whose predictions are searched again, tightly.
4. **Model-offset correction** (``correct_bias``): the same refinement on the keyframe says where
   the detector puts each keypoint relative to its exact projection (a thin panel's other corner,
   an antenna tip too thin to see, blur); that offset is subtracted.
5. **Landmark covariance**: :func:`hullnav.corner_covariance` (cornerSubPix linearised, the image's
   noise) + the measured model error ``MODEL_SIGMA_PX`` + a share of the correction.

Everything is in OpenCV pixels (integer at a pixel centre), as :func:`hullnav.project` with
``pixels="opencv"`` and ``cv2`` use.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InvalidInputError
from ..core.model import Camera, Pose, project
from .covariance import _cv2, corner_covariance, estimate_noise

#: A generic feature's image standard deviation per axis is sigma_0 s^gamma (px), s its pyramid scale,
#: fitted per pyramid level to the matched features' reprojection error with the true pose on 30
#: rendered SPEED+ frames with the default two passes (ORB: 1 057 matches, 0.63 px at s = 1 to 0.88 px
#: at s = 3.58; docs/detect.md).  Calibrated per point; the errors are correlated between points
#: (docs/detect.md: a pose from them is over-confident), which this does not model.  AKAZE, SIFT: not fitted.
GENERIC_SIGMA = {"orb": (0.65, 0.27), "akaze": (0.65, 0.27), "sift": (0.65, 0.27)}
#: The landmarks' model error (px per axis), added to the image-noise covariance: what the corner
#: refinement and the keyframe's correction leave on rendered frames (with bias_share 0.35: 0.15 px, docs/detect.md).
MODEL_SIGMA_PX = 0.15
FEATURES = tuple(GENERIC_SIGMA)
#: The fewest generic matches whose consensus may refine the prior (8 -> 6 recovered 4 of 20 failing rendered frames
#: without a wrong match, docs/detect.md).
MIN_GENERIC = 6


@dataclass(frozen=True, eq=False)
class Detections:
    """2-D–3-D matches found by :func:`detect`.

    Parameters
    ----------
    points : numpy.ndarray, shape (n, 3)
        Target-frame points of the matches, metres (a keypoint, or a generic feature's
        back-projected surface point).
    index : numpy.ndarray of int, shape (n,)
        Index into ``target.keypoints``; -1 for a generic feature.
    uv : numpy.ndarray, shape (n, 2)
        Image positions, OpenCV pixels.
    cov : numpy.ndarray, shape (n, 2, 2)
        Image covariance of each position, px^2 (OpenCV pixels).
    response : numpy.ndarray, shape (n,)
        Landmarks: the Shi–Tomasi response over sigma_n^2; generic features: the detector's response.
    scale : numpy.ndarray, shape (n,)
        Landmarks: 1; generic features: the pyramid scale of the feature (1.2^octave for ORB).
    predicted : numpy.ndarray, shape (n, 2)
        Where the (refined) prior put each match: the keypoint's projection, or the generic
        point's projection by the refined prior.
    noise_sigma : float
        The image noise used for the covariances, grey levels.
    prior : Pose
        The prior pose given.
    window : numpy.ndarray of int, shape (n,)
        Landmarks: cornerSubPix's half window used (and given to :func:`hullnav.corner_covariance`);
        0 for generic features.
    bias : numpy.ndarray, shape (n, 2)
        The model offset subtracted from each landmark (``correct_bias``), px; 0 for generic features.
    refined_prior : Pose or None
        The pose fitted to the generic matches (None without generic features or too few).
    keyframe : object or None
        The rendered keyframe (:class:`hullnav.scene.Frame`) or None.
    searched : numpy.ndarray of int
        The keypoints searched (those the prior said were detectable).
    notes : tuple of str
        What was skipped and why (no render extra, too few matches, ...).
    """

    points: np.ndarray
    index: np.ndarray
    uv: np.ndarray
    cov: np.ndarray
    response: np.ndarray
    scale: np.ndarray
    predicted: np.ndarray
    noise_sigma: float
    prior: Pose
    window: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    bias: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    refined_prior: Pose | None = None
    keyframe: object = None
    searched: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    notes: tuple = ()

    def __len__(self) -> int:
        return len(self.index)

    @property
    def landmarks(self) -> np.ndarray:
        """Boolean mask of the landmark detections (``index >= 0``)."""
        return self.index >= 0

    def __repr__(self) -> str:
        n_l = int(np.count_nonzero(self.index >= 0))
        return f"Detections({len(self)} matches: {n_l} landmarks, {len(self) - n_l} generic; sigma_n={self.noise_sigma:.3g})"


# ------------------------------------------------------------------------------------------
# checks


def _check_image(image, camera: Camera) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise InvalidInputError(f"image must be a numpy array, got {type(image).__name__}")
    img = image[..., 0] if image.ndim == 3 and image.shape[2] == 1 else image
    if img.ndim != 2:
        raise InvalidInputError(f"image must be a 2-D grey-level image (H, W), got shape {image.shape}")
    if img.dtype != np.uint8:
        raise InvalidInputError(f"image must be uint8 (8-bit grey levels), got dtype {img.dtype}")
    w, h = int(round(camera.width)), int(round(camera.height))
    if img.shape != (h, w):
        raise InvalidInputError(f"image is {img.shape[1]} x {img.shape[0]} but the camera's image is {w} x {h}")
    return np.ascontiguousarray(img)


def _int(v, name, lo, hi):
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
        raise InvalidInputError(f"{name} must be an integer in [{lo}, {hi}], got {v!r}")
    return int(v)


def _pos(v, name, lo=0.0, hi=math.inf, *, allow_zero=False):
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"{name} must be a number, got {v!r}")
    v = float(v)
    if not (math.isfinite(v) and (v > lo or (allow_zero and v == lo)) and v <= hi):
        raise InvalidInputError(f"{name} must be a finite number in ({lo}, {hi}], got {v!r}")
    return v


# ------------------------------------------------------------------------------------------
# landmarks


def _shi_tomasi(cv2, img: np.ndarray) -> np.ndarray:
    """The structure tensor's eigenvalues (smaller, larger), (grey levels / px)^2: Sobel / 8, Gaussian window 5 x 5."""
    f = img.astype(np.float32)
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    a = cv2.GaussianBlur(gx * gx, (5, 5), 1.0)
    b = cv2.GaussianBlur(gx * gy, (5, 5), 1.0)
    c = cv2.GaussianBlur(gy * gy, (5, 5), 1.0)
    m, d = 0.5 * (a + c), np.sqrt(0.25 * (a - c) ** 2 + b * b)
    return m - d, m + d


def _bbox(mask: np.ndarray, grow: int):
    """The bounding box (x0, y0, x1, y1), end exclusive, of a mask grown by ``grow`` px, clipped to the image."""
    h, w = mask.shape
    ys, xs = np.nonzero(mask)
    if not len(xs):
        return 0, 0, 0, 0
    return max(0, xs.min() - grow), max(0, ys.min() - grow), min(w, xs.max() + grow + 1), min(h, ys.max() + grow + 1)


def _roi_candidates(cv2, img, pts, thresh, border, grow):
    """Shi-Tomasi candidates in the box around ``pts`` grown by ``grow`` px (the response is computed
    there only; candidates within 8 px of the box's cut edges or ``border`` of the image are dropped)."""
    h, w = img.shape
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    pts = pts[(pts[:, 0] > -grow) & (pts[:, 0] < w + grow) & (pts[:, 1] > -grow) & (pts[:, 1] < h + grow)]
    if not len(pts):
        return np.zeros((0, 2)), np.zeros(0)
    pad = grow + 8
    x0, y0 = max(0, int(pts[:, 0].min()) - pad), max(0, int(pts[:, 1].min()) - pad)
    x1, y1 = min(w, int(pts[:, 0].max()) + pad + 1), min(h, int(pts[:, 1].max()) + pad + 1)
    if x1 - x0 < 8 or y1 - y0 < 8:
        return np.zeros((0, 2)), np.zeros(0)
    cand, resp = _candidates(cv2, _shi_tomasi(cv2, img[y0:y1, x0:x1]), thresh, 1)
    cand = cand + [x0, y0]
    lo = np.array([x0 + 8 if x0 > 0 else border, y0 + 8 if y0 > 0 else border])
    hi = np.array([x1 - 9 if x1 < w else w - 1 - border, y1 - 9 if y1 < h else h - 1 - border])
    keep = np.all((cand >= lo) & (cand <= hi), axis=1)
    return cand[keep], resp[keep]


#: A corner candidate's eigenvalue ratio lambda_min / lambda_max at least this: a point on a strong
#: straight edge has a noise-driven lambda_min above the threshold but a tiny ratio (measured on 30
#: rendered frames: such a point, 19 px from the corner, ratio 0.006, was once taken for it; the
#: correct landmarks' ratios were 0.027 and up).
MIN_EIGEN_RATIO = 0.015


def _candidates(cv2, R, thresh: float, border: int):
    """Local maxima (3 x 3) of the smaller eigenvalue above ``thresh`` with lambda_min / lambda_max >=
    MIN_EIGEN_RATIO, away from the image border: (k, 2) px, (k,) values.  ``R``: (lambda_min, lambda_max)."""
    R, Rmax = R
    peak = (R >= cv2.dilate(R, np.ones((3, 3), np.uint8))) & (R > thresh) & (R >= MIN_EIGEN_RATIO * Rmax)
    peak[:border, :] = False
    peak[-border:, :] = False
    peak[:, :border] = False
    peak[:, -border:] = False
    v, u = np.nonzero(peak)
    return np.c_[u, v].astype(np.float64), R[v, u].astype(np.float64)


def _vote_shift(pred, cand, radius, bin_px):
    """The image shift most keypoints agree on: a 2-D histogram of prediction -> candidate displacements,
    each keypoint voting once per bin; returns (shift, votes)."""
    votes = {}
    for p in pred:
        d = cand - p
        near = np.hypot(d[:, 0], d[:, 1]) <= radius
        if not near.any():
            continue
        bins = {(int(math.floor(x / bin_px)), int(math.floor(y / bin_px))) for x, y in d[near]}
        for b in bins:  # a keypoint votes once in a bin and its 8 neighbours (the displacement may straddle bins)
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    votes.setdefault((b[0] + dx, b[1] + dy), set()).add(id(p))
    if not votes:
        return np.zeros(2), 0
    best = max(votes, key=lambda k: (len(votes[k]), -abs(k[0]) - abs(k[1])))
    return (np.array(best, float) + 0.5) * bin_px, len(votes[best])


def _ncc(a: np.ndarray, b: np.ndarray) -> float:
    a = a - a.mean()
    b = b - b.mean()
    den = math.sqrt(float((a * a).sum() * (b * b).sum()))
    return float((a * b).sum() / den) if den > 0 else 0.0


def _patch(cv2, img, uv, r):
    return cv2.getRectSubPix(img, (2 * r + 1, 2 * r + 1), (float(uv[0]), float(uv[1])), patchType=cv2.CV_32F)


def _landmarks(cv2, img, cand, cresp, window, ambiguity_px, min_ncc, kf_img, kf_px, pred, searched, radius):
    """Associate each searched keypoint with a Shi-Tomasi candidate near its prediction and refine it:
    (index, uv, predicted, response, window) arrays.

    Each keypoint's nearest candidate within ``radius``, unless a second one is about as near
    (ambiguous); refined and checked (cornerSubPix stays within 2 px, the keyframe patch
    correlates); then greedily by distance, each candidate to one keypoint only (a keypoint whose
    nearest candidate went to a nearer keypoint is dropped, not given its second choice)."""
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    ps = pred[searched]
    ok_pred = np.all(np.isfinite(ps), axis=1)
    if not len(cand) or not ok_pred.any():
        return np.zeros(0, int), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(0, int)
    choice = []
    for j in np.flatnonzero(ok_pred):
        d = np.hypot(*(cand - ps[j]).T)
        near = np.flatnonzero(d <= radius)
        if not len(near):
            continue
        order = near[np.argsort(d[near])]
        c0 = order[0]
        if len(order) > 1 and d[order[1]] - d[c0] < ambiguity_px and cresp[order[1]] > 0.5 * cresp[c0]:
            continue  # ambiguous: two corners about as near
        choice.append((float(d[c0]), int(j), int(c0)))
    valid = []
    good = ps[ok_pred]
    for dist, j, c0 in sorted(choice):
        k = int(searched[j])
        gaps = np.hypot(*(good - cand[c0]).T)
        gaps = gaps[gaps > dist + 1e-9]  # the other keypoints' predictions
        gap = float(gaps.min()) if len(gaps) else 1e6
        win = int(max(3, min(window, math.floor(0.5 * gap) - 1)))
        q = None
        for w in sorted({win, min(win, 5), 3}, reverse=True):  # a smaller window where nearby edges pull
            q0 = cand[c0].astype(np.float32).reshape(1, 1, 2)
            qw = cv2.cornerSubPix(img, q0, (w, w), (-1, -1), crit).reshape(2).astype(np.float64)
            if np.all(np.isfinite(qw)) and np.hypot(*(qw - cand[c0])) <= 2.0:
                q, win = qw, w
                break
        if q is None:
            continue  # the refinement wandered off with every window
        if kf_img is not None and np.all(np.isfinite(kf_px[k])):
            r = max(win, 5)
            if _ncc(_patch(cv2, img, q, r), _patch(cv2, kf_img, kf_px[k], r)) < min_ncc:
                continue  # does not look like the model's corner
        valid.append((dist, j, c0, q, win))
    taken = set()
    idx, uvs, preds, resps, wins = [], [], [], [], []
    for _, j, c0, q, win in valid:  # sorted by distance
        if c0 in taken:
            continue  # the corner went to a keypoint predicted nearer to it
        taken.add(c0)
        idx.append(int(searched[j]))
        uvs.append(q)
        preds.append(ps[j])
        resps.append(float(cresp[c0]))
        wins.append(win)
    return (
        np.asarray(idx, int),
        np.asarray(uvs, float).reshape(-1, 2),
        np.asarray(preds, float).reshape(-1, 2),
        np.asarray(resps, float),
        np.asarray(wins, int),
    )


def _model_offsets(cv2, kf_img, uv, pred, kf_px, wins):
    """Where the detector puts each landmark on the model, relative to the keypoint: the image corner
    mapped into the keyframe (by the prediction's displacement: keyframe keypoint - prediction),
    refined there by cornerSubPix with the same window; offset = that corner - the keyframe's exact
    keypoint.  (offsets (n, 2), ok (n,)): not ok where the keyframe's refinement wanders > 1.5 px."""
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    h, w = kf_img.shape
    off = np.zeros((len(uv), 2))
    ok = np.zeros(len(uv), bool)
    for i, (q, p, kk, win) in enumerate(zip(uv, pred, kf_px, wins)):
        start = q + (kk - p)
        if not (
            np.all(np.isfinite(start)) and win + 2 <= start[0] <= w - 3 - win and win + 2 <= start[1] <= h - 3 - win
        ):
            continue
        s0 = start.astype(np.float32).reshape(1, 1, 2)
        qk = cv2.cornerSubPix(kf_img, s0, (int(win), int(win)), (-1, -1), crit).reshape(2).astype(np.float64)
        if np.all(np.isfinite(qk)) and np.hypot(*(qk - start)) <= 1.5:
            off[i] = qk - kk
            ok[i] = True
    return off, ok


# ------------------------------------------------------------------------------------------
# generic features


def _detector(cv2, features, max_features):
    if features == "orb":
        return cv2.ORB_create(
            nfeatures=max_features, scaleFactor=1.2, nlevels=8, edgeThreshold=15, patchSize=15, fastThreshold=10
        )
    if features == "akaze":
        if not hasattr(cv2, "AKAZE_create"):
            raise InvalidInputError(
                "features='akaze': this OpenCV build has no AKAZE (OpenCV 5 moved it to opencv-contrib)"
            )
        return cv2.AKAZE_create(threshold=5e-4)
    return cv2.SIFT_create(nfeatures=max_features)


def _octave_scale(kp, features):
    if features == "orb":
        return 1.2**kp.octave
    if features == "akaze":
        return 2.0 ** (kp.octave & 0xFF)
    octave = kp.octave & 0xFF
    octave = octave - 256 if octave >= 128 else octave
    return 2.0**octave


def _match(cv2, d1, d2, features, ratio):
    """Ratio test (1 -> 2) and cross-check (the best 2 -> 1 match agrees): list of (i1, i2)."""
    norm = cv2.NORM_L2 if features == "sift" else cv2.NORM_HAMMING
    bf = cv2.BFMatcher(norm)
    fwd = bf.knnMatch(d1, d2, k=2)
    back = bf.match(d2, d1)
    best_back = {m.queryIdx: m.trainIdx for m in back}
    out = []
    for pair in fwd:
        if len(pair) < 2:
            continue
        m, n = pair
        if m.distance < ratio * n.distance and best_back.get(m.trainIdx) == m.queryIdx:
            out.append((m.queryIdx, m.trainIdx))
    return out


def _backproject(camera: Camera, pose: Pose, uv: np.ndarray, z: np.ndarray) -> np.ndarray:
    """OpenCV pixels with camera-frame depth z -> target-frame points."""
    xn = np.asarray(camera.undistort_points(np.ascontiguousarray(uv - [camera.cx, camera.cy], dtype=np.float64)))
    pc = np.c_[xn * z[:, None], z]
    R, t = np.asarray(pose.rotation), np.asarray(pose.position)
    return (pc - t) @ R  # R^T (p - t), row-wise


def _generic(cv2, img, camera, target, prior, sun, features, max_features, ratio, search_px, keyframe, notes):
    """Generic 2-D-3-D matches against a keyframe rendered at the prior: (points, uv, scale, response, keyframe)."""
    empty = (np.zeros((0, 3)), np.zeros((0, 2)), np.zeros(0), np.zeros(0), keyframe)
    if keyframe is None:
        notes.append("generic features skipped: no keyframe")
        return empty
    kf_img, depth, kmask = np.asarray(keyframe.image), np.asarray(keyframe.depth), np.asarray(keyframe.mask)
    if not kmask.any():
        notes.append("generic features skipped: the target is not in the keyframe")
        return (*empty[:4], keyframe)
    det = _detector(cv2, features, max_features)
    grow = int(max(3, round(search_px)))
    # both images cropped to the keyframe's silhouette grown by search_px (+ ORB's border): same features, less work
    (x0, y0, x1, y1) = _bbox(kmask, grow + 24)
    crop_m = kmask[y0:y1, x0:x1]
    near = (cv2.distanceTransform((~crop_m).astype(np.uint8), cv2.DIST_L2, 3) <= grow).astype(np.uint8) * 255
    k1, d1 = det.detectAndCompute(np.ascontiguousarray(img[y0:y1, x0:x1]), near)
    k2, d2 = det.detectAndCompute(np.ascontiguousarray(kf_img[y0:y1, x0:x1]), crop_m.astype(np.uint8) * 255)
    if d1 is None or d2 is None or len(k1) < 2 or len(k2) < 2:
        notes.append("generic features: too few features")
        return (*empty[:4], keyframe)
    pairs = _match(cv2, d1, d2, features, ratio)
    if not pairs:
        return (*empty[:4], keyframe)
    i1 = np.array([p[0] for p in pairs])
    i2 = np.array([p[1] for p in pairs])
    uv = np.array([k1[i].pt for i in i1], float) + [x0, y0]
    kuv = np.array([k2[i].pt for i in i2], float) + [x0, y0]
    # a match that moves much more than the prior allows is wrong
    disp = uv - kuv
    keep = np.hypot(*(disp - np.median(disp, axis=0)).T) <= search_px
    # depth at the keyframe pixel: the 3 x 3 neighbourhood on the target and within 1 % of its depth
    h, w = depth.shape
    iu = np.clip(np.round(kuv[:, 0]).astype(int), 1, w - 2)
    iv = np.clip(np.round(kuv[:, 1]).astype(int), 1, h - 2)
    nb = np.stack([depth[iv + dv, iu + du] for dv in (-1, 0, 1) for du in (-1, 0, 1)], axis=1)
    with np.errstate(invalid="ignore"):
        ok_depth = np.isfinite(nb).all(axis=1) & ((np.nanmax(nb, axis=1) - np.nanmin(nb, axis=1)) <= 0.01 * nb[:, 4])
    keep &= ok_depth
    if not keep.any():
        return (*empty[:4], keyframe)
    # bilinear depth at the sub-pixel keyframe position (all four neighbours are on the target)
    ku = kuv[keep]
    x0, y0 = np.floor(ku[:, 0]).astype(int), np.floor(ku[:, 1]).astype(int)
    x0, y0 = np.clip(x0, 0, w - 2), np.clip(y0, 0, h - 2)
    fx, fy = ku[:, 0] - x0, ku[:, 1] - y0
    z = (
        (1 - fx) * (1 - fy) * depth[y0, x0]
        + fx * (1 - fy) * depth[y0, x0 + 1]
        + (1 - fx) * fy * depth[y0 + 1, x0]
        + fx * fy * depth[y0 + 1, x0 + 1]
    ).astype(np.float64)
    good = np.isfinite(z) & (z > 0)
    pts = _backproject(camera, prior, ku[good], z[good])
    sel = np.flatnonzero(keep)[good]
    scale = np.array([_octave_scale(k1[i1[j]], features) for j in sel])
    resp = np.array([k1[i1[j]].response for j in sel], float)
    return pts, uv[sel], scale, resp, keyframe


def _consensus(cv2, camera, pts, uv, threshold_px, seed):
    """The generic matches' consensus: ``cv2.solvePnPRansac`` (EPnP hypotheses, its fixed-state sampler
    fed the matches in an order drawn from ``seed``), then Levenberg-Marquardt on the inliers and a
    re-classification by the refined pose; (pose, inlier indices) or (None, [])."""
    K, dist, _ = camera.to_opencv()
    K = np.array(K, dtype=np.float64)
    dist = np.array(dist, dtype=np.float64).reshape(-1, 1)
    order = np.random.default_rng([seed, 0x44455443]).permutation(len(pts))
    P, U = np.ascontiguousarray(pts[order], np.float64), np.ascontiguousarray(uv[order], np.float64)
    try:
        ok, rvec, tvec, inl = cv2.solvePnPRansac(
            P,
            U,
            K,
            dist,
            iterationsCount=1000,
            reprojectionError=float(threshold_px),
            confidence=0.999,
            flags=cv2.SOLVEPNP_EPNP,
        )
    except cv2.error:
        return None, np.zeros(0, int)
    if not ok or inl is None or len(inl) < 6:
        return None, np.zeros(0, int)
    inl = np.asarray(inl, int).ravel()
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 50, 1e-10)
    for _ in range(3):
        rvec, tvec = cv2.solvePnPRefineLM(P[inl], U[inl], K, dist, rvec, tvec, criteria=crit)
        proj, _ = cv2.projectPoints(P, rvec, tvec, K, dist)
        new = np.flatnonzero(np.hypot(*(proj.reshape(-1, 2) - U).T) <= threshold_px)
        if len(new) < 6 or np.array_equal(new, inl):
            break
        inl = new
    pose = Pose.from_matrix(np.asarray(tvec, float).ravel(), cv2.Rodrigues(rvec)[0])
    return pose, np.sort(order[inl])


# ------------------------------------------------------------------------------------------


def detect(
    image,
    camera: Camera,
    target,
    prior_pose: Pose,
    *,
    sun=None,
    generic: bool = True,
    search_px: float = 60.0,
    max_features: int = 500,
    features: str = "orb",
    window: int = 7,
    min_snr: float = 4.0,
    ambiguity_px: float = 2.0,
    min_ncc: float = 0.5,
    ratio: float = 0.8,
    threshold_px: float = 3.0,
    correct_bias: bool = True,
    model_sigma_px: float = MODEL_SIGMA_PX,
    bias_share: float = 0.35,
    max_bias_px: float = 3.0,
    generic_sigma=None,
    passes: int = 2,
    max_passes: int | None = None,
    converge_px: float = 0.5,
    keyframe=None,
    seed: int = 0,
) -> Detections:
    """Find the target's landmarks and generic features in an image: 2-D–3-D matches with covariances.

    Parameters
    ----------
    image : numpy.ndarray of uint8, shape (H, W)
        The grey-level image (the camera's distorted pixels), e.g. :attr:`hullnav.scene.Frame.image`.
    camera : Camera
        The camera (its image size must be the image's).
    target : hullnav.scene.Target
        The target (mesh and keypoints).
    prior_pose : Pose
        The prior pose of the target in the camera frame (as everywhere in hullnav).
    sun : array_like, shape (3,), optional
        Towards the Sun in the camera frame: keypoints the prior puts in shadow are not searched,
        and the keyframe is lit by it.  Without it every keypoint in view is searched and the
        keyframe has ambient light only, so it matches a sunlit image poorly (a note says so).
    generic : bool
        Also match generic features against the keyframe.  The keyframe (rendered at the prior
        without noise, needs the ``[render]`` extra; skipped with a note without it) is rendered
        when ``generic``, ``correct_bias`` or the ``min_ncc`` test needs it; with all three off
        nothing is rendered.
    search_px : float
        How far (px) a landmark or a feature may lie from where the prior puts it.
    max_features : int
        Generic features detected per image (ORB's ``nfeatures``).
    features : {"orb", "akaze", "sift"}
        The generic feature detector and descriptor.
    window : int
        cornerSubPix's half window (px) for landmarks, shrunk near other keypoints (at least 3).
    min_snr : float
        Shi–Tomasi threshold: the response (the tensor's smaller eigenvalue, (grey level/px)^2) over
        sigma_n^2.
    ambiguity_px : float
        A second candidate this much farther than the nearest or less makes a landmark ambiguous
        (rejected).
    min_ncc : float
        With a keyframe: the least normalised cross-correlation between the image and keyframe
        patches of a landmark (-1 disables the test).
    ratio : float
        Lowe's ratio for the generic matches.
    threshold_px : float
        The outlier threshold (px) of the generic matches' consensus (:func:`hullnav.reject_outliers`).
    correct_bias : bool
        With a keyframe: subtract from each landmark the offset the same corner refinement shows on
        the keyframe between the corner it finds and the exact keypoint (a thin panel's other corner,
        an antenna's tip too thin to see, the blur's bias); a landmark without a stable counterpart in
        the keyframe is dropped.
    model_sigma_px : float
        The landmarks' model error, px per axis, added to their image-noise covariance
        (``MODEL_SIGMA_PX``, measured).
    bias_share : float
        A landmark's correction ``bias`` adds ``(bias_share * abs(bias))**2`` per axis to its covariance.
    max_bias_px : float
        Landmarks whose correction is larger are dropped (measured: a correction of 8.9 px had
        landed on another corner; those of 1.7-2.6 px left 1.2-1.7 px errors).
    generic_sigma : (float, float), optional
        (sigma_0, gamma) of the generic features' covariance (sigma_0 s^gamma)^2 I, px; default the
        fitted ``GENERIC_SIGMA[features]``.  A larger sigma_0 is one way to absorb the errors'
        correlation between points (docs/detect.md: x 1.46 brought the pose's NEES near 3).
    passes : int
        1: one pass with a keyframe at the prior.  2 (default): a second pass whose keyframe is
        rendered at the first pass's refined prior (when there is one) — the generic features' 3-D
        points and the landmarks' corrections then come from a view within about a pixel of the
        image's, which is what makes the pose's covariance hold (measured: position NEES mean 9.8
        with one pass, 3.0 with two, docs/detect.md).  Each pass renders one keyframe.
    max_passes : int, optional
        More passes, up to this many (default 4 with ``passes >= 2``, else 1), while the last pass's refined prior moved the
        matches by more than ``converge_px`` from where its keyframe put them: the estimate keeps a
        share of the keyframe pose's error (measured on rendered frames, docs/detect.md), so a
        keyframe still far from the view is rendered again at the new estimate.
    converge_px : float
        The convergence test of the extra passes: the RMS displacement (px) of the matches' 3-D
        points between the keyframe's pose and the pass's refined prior.
    keyframe : hullnav.scene.Frame, optional
        A keyframe already rendered at ``prior_pose`` (with the same camera and Sun), to reuse.
    seed : int
        Seed of the consensus' sampler.

    Returns
    -------
    Detections

    Raises
    ------
    InvalidInputError
        A non-uint8, non-2-D or wrongly sized image, a bad camera, pose, target or option.
    """
    passes = _int(passes, "passes", 1, 5)
    if max_passes is None:
        max_passes = 4 if passes >= 2 else 1
    max_passes = max(passes, _int(max_passes, "max_passes", 1, 8))
    converge_px = _pos(converge_px, "converge_px", 0.0, 1e4, allow_zero=True)
    opts = dict(
        sun=sun,
        generic=generic,
        search_px=search_px,
        max_features=max_features,
        features=features,
        window=window,
        min_snr=min_snr,
        ambiguity_px=ambiguity_px,
        min_ncc=min_ncc,
        ratio=ratio,
        threshold_px=threshold_px,
        correct_bias=correct_bias,
        model_sigma_px=model_sigma_px,
        bias_share=bias_share,
        max_bias_px=max_bias_px,
        generic_sigma=generic_sigma,
        seed=seed,
    )
    det = _detect_pass(image, camera, target, prior_pose, keyframe=keyframe, **opts)
    kf_pose, done = prior_pose, 1
    while done < max_passes:
        if det.refined_prior is None or det.keyframe is None:
            break
        if done >= passes and _moved_px(camera, kf_pose, det.refined_prior, det.points) <= converge_px:
            break  # the keyframe was already at the estimate
        again = _detect_pass(image, camera, target, det.refined_prior, keyframe=None, **opts)
        done += 1
        if again.refined_prior is None:
            break  # this view found no consensus: keep the previous pass
        kf_pose, det = det.refined_prior, again
    return dataclasses.replace(det, prior=prior_pose, notes=det.notes + (f"passes: {done}",))


def _moved_px(camera: Camera, a: Pose, b: Pose, points: np.ndarray) -> float:
    """RMS displacement (OpenCV px) of ``points`` projected by pose ``a`` and by pose ``b`` (inf without points)."""
    if len(points) == 0:
        return math.inf
    ua = np.asarray(project(camera, a, points, pixels="opencv").xy, dtype=float)
    ub = np.asarray(project(camera, b, points, pixels="opencv").xy, dtype=float)
    return float(np.sqrt(np.mean(np.sum((ua - ub) ** 2, axis=1))))


def _detect_pass(
    image,
    camera,
    target,
    prior_pose,
    *,
    sun,
    generic,
    search_px,
    max_features,
    features,
    window,
    min_snr,
    ambiguity_px,
    min_ncc,
    ratio,
    threshold_px,
    correct_bias,
    model_sigma_px,
    bias_share,
    max_bias_px,
    generic_sigma,
    keyframe,
    seed,
) -> Detections:
    """One pass of :func:`detect` with a keyframe at ``prior_pose`` (rendered unless given)."""
    cv2 = _cv2()
    from ..scene import visibility

    if not isinstance(camera, Camera):
        raise InvalidInputError(f"camera must be a hullnav.Camera, got {type(camera).__name__}")
    if not isinstance(prior_pose, Pose):
        raise InvalidInputError(f"prior_pose must be a hullnav.Pose, got {type(prior_pose).__name__}")
    img = _check_image(image, camera)
    for name, v in (("generic", generic), ("correct_bias", correct_bias)):
        if not isinstance(v, (bool, np.bool_)):
            raise InvalidInputError(f"{name} must be a bool, got {v!r}")
    search_px = _pos(search_px, "search_px", 0.0, 1e5)
    max_features = _int(max_features, "max_features", 1, 1_000_000)
    if features not in FEATURES:
        raise InvalidInputError(f"features must be one of {', '.join(FEATURES)}; got {features!r}")
    window = _int(window, "window", 3, 64)
    min_snr = _pos(min_snr, "min_snr", 0.0, 1e9)
    ambiguity_px = _pos(ambiguity_px, "ambiguity_px", 0.0, 1e5, allow_zero=True)
    if isinstance(min_ncc, bool) or not isinstance(min_ncc, (int, float)) or not -1.0 <= min_ncc <= 1.0:
        raise InvalidInputError(f"min_ncc must be a number in [-1, 1], got {min_ncc!r}")
    ratio = _pos(ratio, "ratio", 0.0, 1.0)
    threshold_px = _pos(threshold_px, "threshold_px", 0.0, 1e4)
    model_sigma_px = _pos(model_sigma_px, "model_sigma_px", 0.0, 1e3, allow_zero=True)
    bias_share = _pos(bias_share, "bias_share", 0.0, 10.0, allow_zero=True)
    max_bias_px = _pos(max_bias_px, "max_bias_px", 0.0, 1e5)
    if generic_sigma is not None:
        try:
            g0, g1 = generic_sigma
        except (TypeError, ValueError):
            raise InvalidInputError(f"generic_sigma must be a pair (sigma_0, gamma), got {generic_sigma!r}") from None
        generic_sigma = (_pos(g0, "generic_sigma[0]", 0.0, 1e3), _pos(g1, "generic_sigma[1]", -5.0, 5.0))
    seed = _int(seed, "seed", 0, 2**63 - 1)
    vis = visibility(camera, prior_pose, target, sun)
    notes: list[str] = []
    sigma_n = max(estimate_noise(img), 0.5 / math.sqrt(3.0))

    # (b) generic features first: their consensus pose refines the prior for the landmarks
    g_pts, g_uv, g_scale, g_resp = np.zeros((0, 3)), np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    refined = None
    if sun is None and (generic or correct_bias):
        notes.append("no sun: the keyframe is lit by ambient light only")
    if keyframe is None and (generic or correct_bias or min_ncc > -1.0):
        from ..scene import RenderUnavailableError, render

        try:
            keyframe = render(camera, prior_pose, target, sun, noise_sigma=0.0, blur_sigma=0.6)
        except RenderUnavailableError as exc:
            notes.append(f"no keyframe: no renderer ({exc})")
    if generic:
        g_pts, g_uv, g_scale, g_resp, keyframe = _generic(
            cv2, img, camera, target, prior_pose, sun, features, max_features, ratio, search_px, keyframe, notes
        )
        if len(g_pts) >= MIN_GENERIC:
            refined, inl = _consensus(cv2, camera, g_pts, g_uv, threshold_px, seed)
            if refined is None:
                notes.append("generic matches: no consensus")
            g_pts, g_uv, g_scale, g_resp = g_pts[inl], g_uv[inl], g_scale[inl], g_resp[inl]
        else:
            notes.append(f"generic matches: {len(g_pts)} (< {MIN_GENERIC}), no refined prior")
            g_pts, g_uv, g_scale, g_resp = g_pts[:0], g_uv[:0], g_scale[:0], g_resp[:0]

    # (a) landmarks: a first search around the (refined) prior's predictions, a consensus pose of
    # everything found, then a second, tight search around that pose's predictions
    kp = np.asarray(target.keypoints, dtype=float)
    kf_img = None if keyframe is None or min_ncc <= -1.0 else np.asarray(keyframe.image)
    kf_px = np.asarray(project(camera, prior_pose, kp, pixels="opencv").xy, dtype=float)  # the keyframe's keypoints
    roi = kf_px if refined is None else np.vstack([kf_px, project(camera, refined, kp, pixels="opencv").xy])
    cand, cresp = _roi_candidates(cv2, img, roi, min_snr * sigma_n**2, window + 3, int(math.ceil(search_px)) + window)
    args = (cv2, img, cand, cresp, window, ambiguity_px, min_ncc, kf_img, kf_px)
    guide = refined if refined is not None else prior_pose
    vis = visibility(camera, guide, target, sun) if refined is not None else vis
    searched = np.flatnonzero(vis.detectable)
    pred = np.asarray(project(camera, guide, kp, pixels="opencv").xy, dtype=float)
    radius = search_px / 3.0 if refined is not None else search_px
    if refined is None and len(searched) >= 2 and len(cand):
        shift, votes = _vote_shift(pred[searched], cand, search_px, 4.0)
        if votes >= 2:
            pred = pred + shift
            radius = min(search_px, 12.0)
        else:
            notes.append("landmarks: no image shift agreed by two keypoints")
    found = _landmarks(*args, pred, searched, radius)
    n_all = len(found[0]) + len(g_pts)
    if n_all >= 6:
        P = np.vstack([kp[found[0]], g_pts])
        U = np.vstack([found[1], g_uv])
        pose1, inl = _consensus(cv2, camera, P, U, threshold_px, seed)
        if pose1 is not None and len(inl) >= 6:
            vis1 = visibility(camera, pose1, target, sun)
            searched = np.flatnonzero(vis1.detectable)
            pred = np.asarray(project(camera, pose1, kp, pixels="opencv").xy, dtype=float)
            again = _landmarks(*args, pred, searched, max(3.0 * threshold_px, 6.0))
            # keep the first round's landmarks that the consensus accepted and the second did not find
            keep1 = np.isin(np.arange(len(found[0])), inl) & ~np.isin(found[0], again[0])
            found = tuple(np.concatenate([a, f[keep1]]) for a, f in zip(again, found))
            refined = pose1
    l_idx, l_uv, l_pred, l_resp, l_win = found
    l_cov = np.zeros((len(l_uv), 2, 2))
    ok = np.ones(len(l_uv), bool)
    l_bias = np.zeros((len(l_uv), 2))
    if correct_bias and keyframe is not None and len(l_uv):
        l_bias, ok = _model_offsets(cv2, np.asarray(keyframe.image), l_uv, l_pred, kf_px[l_idx], l_win)
        ok &= np.hypot(*l_bias.T) <= max_bias_px  # a large correction is as likely another corner's
    for w in np.unique(l_win):  # the covariance with the window each corner was refined with
        sel = l_win == w
        cc = corner_covariance(img, l_uv[sel], window=int(w), noise_sigma=sigma_n, full=True)
        l_cov[sel], ok[sel] = cc.cov, ok[sel] & cc.ok
    l_uv = l_uv - l_bias  # the detector's offset from the keypoint, as seen on the model (0 without)
    # the model error: a floor, and a share of the correction (the keyframe is at the prior, not the truth)
    l_cov = l_cov + (model_sigma_px**2 + (bias_share * np.hypot(*l_bias.T)) ** 2)[:, None, None] * np.eye(2)
    l_idx, l_uv, l_pred, l_resp, l_win, l_cov, l_bias = (
        l_idx[ok],
        l_uv[ok],
        l_pred[ok],
        l_resp[ok] / sigma_n**2,
        l_win[ok],
        l_cov[ok],
        l_bias[ok],
    )
    # the generic covariance: (scale sigma_0)^2 I
    s0, gamma = GENERIC_SIGMA[features] if generic_sigma is None else generic_sigma
    g_cov = (s0 * g_scale**gamma)[:, None, None] ** 2 * np.eye(2)
    g_pred = (
        np.asarray(project(camera, refined, g_pts, pixels="opencv").xy, dtype=float).reshape(-1, 2)
        if refined is not None and len(g_pts)
        else np.full((len(g_pts), 2), np.nan)
    )
    if refined is not None and len(g_pts):
        # the final pose's residuals, whitened: a generic match beyond 3 sigma is most likely a wrong one
        r = np.hypot(*(g_uv - g_pred).T) / (s0 * g_scale**gamma)
        keep = r <= 3.0
        g_pts, g_uv, g_scale, g_resp, g_cov, g_pred = (a[keep] for a in (g_pts, g_uv, g_scale, g_resp, g_cov, g_pred))
    n_l = len(l_idx)
    return Detections(
        points=np.vstack([kp[np.asarray(l_idx, int)] if n_l else np.zeros((0, 3)), g_pts]),
        index=np.r_[np.asarray(l_idx, int), -np.ones(len(g_pts), int)],
        uv=np.vstack([l_uv, g_uv]),
        cov=np.concatenate([l_cov, g_cov]),
        response=np.r_[np.asarray(l_resp, float), g_resp],
        scale=np.r_[np.ones(n_l), g_scale],
        window=np.r_[l_win, np.zeros(len(g_pts), int)],
        bias=np.vstack([l_bias, np.zeros((len(g_pts), 2))]),
        predicted=np.vstack([np.asarray(l_pred, float).reshape(-1, 2), g_pred]),
        noise_sigma=float(sigma_n),
        prior=prior_pose,
        refined_prior=refined,
        keyframe=keyframe,
        searched=searched,
        notes=tuple(notes),
    )


# ------------------------------------------------------------------------------------------
# The pose's noise model beyond the per-point covariances (docs/detect.md, "Coverage on the
# rendered benchmark"): a frame's variance factor and the generic features' common mode.

#: The common-mode error of the generic features (px per image axis): a shift of every generic
#: match of a frame by the same amount (the keyframe is rendered at an estimate, so shading and
#: perspective move its features alike), fitted on the rendered calibration set (seed 1000).
COMMON_MODE_SIGMA_PX = 0.2
#: A frame whose variance factor (:func:`frame_variance_factor`) exceeds this has matches that fit no
#: pose (chi^2 / (2n - 6) > 10 has p < 1e-12 at any n >= 6): the benchmark counts it as a failure.
MAX_VARIANCE_FACTOR = 10.0


def _checked_set(camera, pose, points, uv, point_cov):
    if not isinstance(camera, Camera):
        raise InvalidInputError(f"camera must be a hullnav.Camera, got {type(camera).__name__}")
    if not isinstance(pose, Pose):
        raise InvalidInputError(f"pose must be a hullnav.Pose, got {type(pose).__name__}")
    try:
        P = np.asarray(points, dtype=float)
        C = np.asarray(point_cov, dtype=float)
        U = None if uv is None else np.asarray(uv, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("points, uv and point_cov must be numeric arrays") from None
    n = len(P)
    if P.ndim != 2 or P.shape[1] != 3 or C.shape != (n, 2, 2) or (U is not None and U.shape != (n, 2)):
        raise InvalidInputError(
            f"points must be (n, 3), uv (n, 2) and point_cov (n, 2, 2); got {P.shape}, "
            f"{None if U is None else U.shape}, {C.shape}"
        )
    if not (np.isfinite(P).all() and np.isfinite(C).all() and (U is None or np.isfinite(U).all())):
        raise InvalidInputError("points, uv and point_cov must be finite")
    if n and (np.linalg.eigvalsh(0.5 * (C + C.transpose(0, 2, 1))).min() <= 0):
        raise InvalidInputError("point_cov must be positive definite")
    return P, U, C


def frame_variance_factor(camera: Camera, points, uv, point_cov, pose: Pose) -> float:
    """The frame's a-posteriori variance factor, at least 1: ``max(1, chi^2 / (2n - 6))``.

    chi^2 is the sum of the whitened reprojection residuals of all the frame's matches at
    ``pose`` (their own estimate).  A frame whose matches scatter more than their covariances say
    (a keyframe far from the view, a few wrong but consistent matches) gets every covariance
    scaled by it; a frame that scatters less keeps them (the common mode, which no residual
    shows, is not in it).  Multiplying every point's covariance by one factor leaves every
    selection unchanged and scales the pose covariance by it.

    Parameters
    ----------
    camera : Camera
        The camera.
    points : array_like, shape (n, 3)
        Target-frame points.
    uv : array_like, shape (n, 2)
        Their detections, OpenCV pixels.
    point_cov : array_like, shape (n, 2, 2)
        Their covariances, px^2.
    pose : Pose
        The pose the residuals are taken at (the estimate from all of them).

    Returns
    -------
    float
        The factor (1 when n <= 3).

    Raises
    ------
    InvalidInputError
        Bad camera, pose or arrays (shapes, non-finite values, a covariance not positive definite).
    """
    P, U, C = _checked_set(camera, pose, points, uv, point_cov)
    n = len(P)
    if n <= 3:
        return 1.0
    r = U - np.asarray(project(camera, pose, P, pixels="opencv").xy, dtype=float)
    chi2 = float(np.einsum("ni,nij,nj->", r, np.linalg.inv(C), r))
    return max(1.0, chi2 / (2 * n - 6))


def _pose_jacobian(camera: Camera, pose: Pose, P: np.ndarray) -> np.ndarray:
    """d(uv, OpenCV px)/d(pose) in the chart of ``attitude="rotvec"``: position (camera frame, m) and
    a rotation vector applied on the left (R -> exp(w) R); central differences, (2n, 6)."""
    R, t = np.asarray(pose.rotation, dtype=float), np.asarray(pose.position, dtype=float)
    J = np.zeros((2 * len(P), 6))
    for j in range(6):
        h = 1e-6 * max(1.0, float(np.linalg.norm(t))) if j < 3 else 1e-6
        cols = []
        for s in (1.0, -1.0):
            dt, w = np.zeros(3), np.zeros(3)
            (dt if j < 3 else w)[j % 3] = s * h
            th = np.linalg.norm(w)
            K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            Rw = np.eye(3) + K + (0.5 if th == 0 else (1 - math.cos(th)) / th**2) * K @ K
            cols.append(np.asarray(project(camera, Pose.from_matrix(t + dt, Rw @ R), P, pixels="opencv").xy, float))
        J[:, j] = ((cols[0] - cols[1]) / (2 * h)).ravel()
    return J


def common_mode_covariance(
    camera: Camera, pose: Pose, points, point_cov, common, *, sigma_px: float = COMMON_MODE_SIGMA_PX
) -> np.ndarray:
    """The pose covariance (6 x 6, the ``attitude="rotvec"`` chart) of a common-mode image error.

    Every point flagged ``common`` is moved by the same shift (sigma_px per image axis); the
    weighted least-squares estimate with ``point_cov`` maps it to the pose as
    ``G B B^T G^T sigma_px^2``, G = (J^T W J)^-1 J^T W (J the projection's Jacobian at ``pose``,
    W the inverse covariances), B the two shift modes.  Add it to the estimate's covariance: the
    generic features' errors share this part (docs/detect.md), which no per-point covariance can
    carry and which does not shrink with the number of points.

    Parameters
    ----------
    camera : Camera
        The camera.
    pose : Pose
        The estimate.
    points : array_like, shape (n, 3)
        The target-frame points the estimate used.
    point_cov : array_like, shape (n, 2, 2)
        Their covariances (px^2), as given to the estimate.
    common : array_like of bool, shape (n,)
        The points that share the common mode (the generic features: ``Detections.index < 0``).
    sigma_px : float
        The common shift's standard deviation per axis, px (``COMMON_MODE_SIGMA_PX``, fitted).

    Returns
    -------
    numpy.ndarray, shape (6, 6)

    Raises
    ------
    InvalidInputError
        Bad camera, pose, arrays or sigma_px; fewer than 3 points; a singular geometry.
    """
    P, _, C = _checked_set(camera, pose, points, None, point_cov)
    m = np.asarray(common)
    if m.shape != (len(P),) or m.dtype != bool:
        raise InvalidInputError(f"common must be a bool array of shape ({len(P)},), got {m.dtype} {m.shape}")
    sigma_px = _pos(sigma_px, "sigma_px", 0.0, 1e3, allow_zero=True)
    if len(P) < 3:
        raise InvalidInputError(f"common_mode_covariance needs at least 3 points, got {len(P)}")
    if sigma_px == 0.0 or not m.any():
        return np.zeros((6, 6))
    J = _pose_jacobian(camera, pose, P)
    Wi = np.linalg.inv(C)
    JW = np.einsum("nki,nkl->nil", J.reshape(len(P), 2, 6), Wi).reshape(len(P), 6, 2)  # J_n^T W_n
    H = np.einsum("nil,nlj->ij", JW, J.reshape(len(P), 2, 6))
    try:
        Hi = np.linalg.inv(H)
    except np.linalg.LinAlgError:
        raise InvalidInputError("common_mode_covariance: the geometry does not determine the pose") from None
    S = JW[m].sum(axis=0)  # sum over the common points of J_n^T W_n: the response to a common shift
    G = Hi @ S  # (6, 2)
    return sigma_px**2 * (G @ G.T)
