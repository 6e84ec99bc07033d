"""Image covariance of sub-pixel corners: how well ``cv2.cornerSubPix`` has located each corner.

:func:`corner_covariance` takes a grey-level image and corner positions (OpenCV pixels: integer
coordinates at pixel centres, the output of ``cv2.cornerSubPix``) and returns one 2 x 2 covariance
per corner in px^2, in the same pixels.  Two models (docs/detect.md derives both and gives their
measured calibration):

``"subpix"`` (default): the first-order propagation of white image noise through
    ``cornerSubPix``'s own estimator.  cornerSubPix finds the fixed point q of
    Phi(q) = sum_p w_p g_p g_p^T p = 0 over the window (p: offsets from q, g_p: the central-difference
    gradient of the bilinearly resampled window, w_p = exp(-(p_x/W_x)^2 - (p_y/W_y)^2)).  With
    dPhi = (dPhi/dq) dq + (dPhi/dI) dI = 0, dq = -(dPhi/dq)^-1 (dPhi/dI) dI = J dI and
    Cov(q) = sigma_n^2 J J^T, J evaluated on the image itself (dPhi/dI in closed form, dPhi/dq by
    central differences of Phi in q, falling back to -A = -sum w g g^T when that is ill-conditioned).
    On synthetic corners it predicts the Monte-Carlo covariance of cornerSubPix to within about
    10 % (trace ratio) at signal-to-noise ratios >= 40.

``"forstner"``: Förstner's structure-tensor covariance sigma_n^2 (sum_p w_p grad I grad I^T)^-1 with
    the same window weights and grad I = Sobel / 8 (intensity per pixel).  It is the Cramér-Rao
    bound of a translation estimate, i.e. what an efficient matcher could reach; cornerSubPix is not
    efficient and scatters 2.5-12 times more (trace ratio, measured), so this model is over-confident
    for cornerSubPix output.

The noise sigma_n is estimated from the image when not given (``hullnav.image.covariance.estimate_noise``: Immerkær's
Laplacian-difference high-pass with a median absolute deviation, on unclipped pixels).

Points too close to the border for the window, and corners whose tensor is singular (a flat patch
or a straight edge: no 2-D position), get the fallback covariance ((2 W_x + 1)^2 / 12, (2 W_y + 1)^2 / 12)
on the diagonal (a position uniform over the window) and ``ok = False`` (``full=True``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..core.errors import InvalidInputError

MODELS = ("subpix", "forstner")
# Immerkær (1996) noise-estimation kernel: the difference of two Laplacians, orthogonal to planes
# and quadratics; its output has standard deviation 6 sigma for white noise (||N||_2 = sqrt(36)).
_IMMERKAER = np.array([[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]])
_MAD_TO_SIGMA = 1.482602218505602  # 1 / Phi^-1(3/4)
_TRUNC3 = 0.9733369246625415  # the variance of a unit normal truncated to |x| < 3
# dPhi/dq is accepted when every eigenvalue of -A^-1 dPhi/dq lies in this band (1 for an ideal corner)
_FIXED_POINT_BAND = (0.5, 2.0)
_COND_MAX = 1e8
_MAX_SAMPLES = 250_000  # high-pass responses the noise estimate's median and RMS use at most  # the tensor's condition number above which a corner is "singular"


class CornerCovariance(NamedTuple):
    """The full result of :func:`corner_covariance` (``full=True``)."""

    cov: np.ndarray
    """(m, 2, 2) covariance per corner, px^2 (the fallback where ``ok`` is False)."""
    ok: np.ndarray
    """(m,) bool: the model's estimate (True) or the fallback (False: border, singular tensor)."""
    noise_sigma: float
    """The image noise used, grey levels (given or estimated)."""
    tensor: np.ndarray
    """(m, 2, 2) the window's structure tensor sum w grad I grad I^T, (grey levels / px)^2 (NaN at the border)."""


def _cv2():
    try:
        import cv2
    except ImportError:  # pragma: no cover - depends on the environment
        raise InvalidInputError("OpenCV is not installed: pip install 'hullnav[vision]'") from None
    return cv2


def _image(image, name: str = "image") -> np.ndarray:
    """A 2-D grey-level image as float32 (uint8, uint16 or finite float; (H, W, 1) accepted)."""
    if not isinstance(image, np.ndarray):
        raise InvalidInputError(f"{name} must be a numpy array, got {type(image).__name__}")
    img = image[..., 0] if image.ndim == 3 and image.shape[2] == 1 else image
    if img.ndim != 2:
        raise InvalidInputError(f"{name} must be a 2-D grey-level image (H, W), got shape {image.shape}")
    if img.dtype not in (np.uint8, np.uint16, np.float32, np.float64):
        raise InvalidInputError(f"{name} must be uint8, uint16, float32 or float64, got dtype {img.dtype}")
    if img.shape[0] < 3 or img.shape[1] < 3:
        raise InvalidInputError(f"{name} must be at least 3 x 3 pixels, got {img.shape}")
    if img.dtype.kind == "f" and not np.all(np.isfinite(img)):
        raise InvalidInputError(f"{name} contains NaN or inf")
    return np.ascontiguousarray(img, dtype=np.float32)


def _window(window) -> tuple[int, int]:
    if isinstance(window, (bool, np.bool_)):
        raise InvalidInputError(f"window must be a positive integer or a pair (wx, wy), got {window!r}")
    w = (window, window) if isinstance(window, (int, np.integer)) else window
    try:
        wx, wy = w
    except (TypeError, ValueError):
        raise InvalidInputError(f"window must be a positive integer or a pair (wx, wy), got {window!r}") from None
    out = []
    for v in (wx, wy):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or not 1 <= v <= 256:
            raise InvalidInputError(f"window half-sizes must be integers in 1..256, got {window!r}")
        out.append(int(v))
    return out[0], out[1]


def _uv(uv, shape) -> np.ndarray:
    try:
        a = np.asarray(uv, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError("uv must be an (m, 2) array of pixel coordinates") from None
    if a.ndim == 3 and a.shape[1] == 1:  # OpenCV's (m, 1, 2)
        a = a[:, 0, :]
    if a.ndim == 1 and a.size == 2:
        a = a.reshape(1, 2)
    if a.ndim != 2 or a.shape[1] != 2:
        raise InvalidInputError(f"uv must be an (m, 2) array of pixel coordinates, got shape {np.shape(uv)}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError("uv contains NaN or inf")
    h, w = shape
    outside = (a[:, 0] < -0.5) | (a[:, 0] > w - 0.5) | (a[:, 1] < -0.5) | (a[:, 1] > h - 0.5)
    if np.any(outside):
        i = int(np.flatnonzero(outside)[0])
        raise InvalidInputError(f"uv[{i}] = {a[i].tolist()} is outside the {w} x {h} image")
    return a


def estimate_noise(image, *, saturation=None) -> float:
    """Estimate the standard deviation of an image's white noise (grey levels).

    Immerkær's method made robust: the image is filtered with the difference-of-Laplacians kernel
    ``[[1, -2, 1], [-2, 4, -2], [1, -2, 1]]`` (zero on planes, so it keeps the noise and little of
    the scene; its output is 6 sigma for white noise), and sigma = 1.4826 median(|response|) / 6,
    the median absolute deviation ignoring the sparse large responses at edges and corners, refined
    once by the root mean square of the responses within 3 sigma (corrected for the truncation; the
    median alone is biased by the grey-level steps of a uint8 image at sigma < 1).  Pixels
    whose 3 x 3 neighbourhood reaches a clipped level (0, or the saturation level) or lies within
    3 sigma of it (a first estimate) are left out: clipping removes noise (a black sky clipped at 0
    has almost none).

    Parameters
    ----------
    image : ndarray
        2-D grey-level image, uint8, uint16 or float (finite).
    saturation : float, optional
        The saturation level; default 255 for uint8, 65535 for uint16, none for float images.

    Returns
    -------
    float
        The noise standard deviation in grey levels (0 where no usable pixel is left or the image
        is noise-free).

    Raises
    ------
    InvalidInputError
        A non-array, non-2-D, empty or tiny image, an unsupported dtype, NaN or inf.
    """
    cv2 = _cv2()
    dtype = image.dtype if isinstance(image, np.ndarray) else None
    img = _image(image)
    if saturation is None:
        saturation = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(dtype, np.inf)
    resp = cv2.filter2D(img.astype(np.float64), cv2.CV_64F, _IMMERKAER, borderType=cv2.BORDER_REFLECT)[1:-1, 1:-1]
    lo = cv2.erode(img, np.ones((3, 3), np.uint8))[1:-1, 1:-1]
    hi = cv2.dilate(img, np.ones((3, 3), np.uint8))[1:-1, 1:-1]
    floor = float(img.min()) if dtype is not None and dtype.kind == "f" else 0.0
    margin = 0.0
    sigma = 0.0
    for _ in range(3):  # the clipped-level margin depends on sigma: a short fixed-point iteration
        keep = (lo > floor + margin) & (hi < saturation - margin)
        if keep.sum() < 16:
            keep = np.ones_like(keep) if margin == 0 else (lo > floor) & (hi < saturation)
            if keep.sum() < 16:
                return 0.0
        r = np.abs(resp[keep])
        if r.size > _MAX_SAMPLES:  # a regular subsample: the same estimate to ~0.3 %, a tenth of the time
            r = r[:: r.size // _MAX_SAMPLES + 1]
        sigma = _MAD_TO_SIGMA * float(np.median(r)) / 6.0
        if sigma > 0:  # refine: the RMS of the responses within 3 sigma (less sensitive to grey-level steps)
            inl = r[r < 18.0 * sigma]
            sigma = float(np.sqrt(np.mean(inl**2) / _TRUNC3)) / 6.0
        new = 3.0 * sigma
        if abs(new - margin) < 0.01 * max(new, 1e-9):
            break
        margin = new
    return sigma


def _patch(cv2, img, q, wx, wy):
    """cornerSubPix's resampled window around q: (2 wy + 3, 2 wx + 3), bilinear (cv2.getRectSubPix)."""
    return cv2.getRectSubPix(img, (2 * wx + 3, 2 * wy + 3), (float(q[0]), float(q[1])), patchType=cv2.CV_32F).astype(
        np.float64
    )


def _phi(P, px, py, m):
    """cornerSubPix's normal equations on a patch: Phi = sum w g g^T p and A = sum w g g^T (g unscaled)."""
    gx = P[1:-1, 2:] - P[1:-1, :-2]
    gy = P[2:, 1:-1] - P[:-2, 1:-1]
    a, b, c = np.sum(m * gx * gx), np.sum(m * gx * gy), np.sum(m * gy * gy)
    phi = np.array([np.sum(m * (gx * gx * px + gx * gy * py)), np.sum(m * (gx * gy * px + gy * gy * py))])
    return phi, np.array([[a, b], [b, c]]), gx, gy


def _adj_x(s):
    """The adjoint of g_x[i, j] = P[i, j + 1] - P[i, j - 1] (window s -> patch)."""
    T = np.zeros((s.shape[0] + 2, s.shape[1] + 2))
    T[1:-1, 2:] += s
    T[1:-1, :-2] -= s
    return T


def _adj_y(s):
    T = np.zeros((s.shape[0] + 2, s.shape[1] + 2))
    T[2:, 1:-1] += s
    T[:-2, 1:-1] -= s
    return T


def _subpix_jacobian(cv2, img, q, wx, wy, px, py, m):
    """J = dq/dI (2 x pixels of the original image around q) of cornerSubPix's fixed point; None if singular."""
    P = _patch(cv2, img, q, wx, wy)
    _, A, gx, gy = _phi(P, px, py, m)
    ev = np.linalg.eigvalsh(A)
    if not ev[0] > 0 or ev[1] / ev[0] > _COND_MAX:
        return None, A
    # dPhi/dq by central differences in q (the window moves with q)
    h = 0.05
    M = np.empty((2, 2))
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        M[:, k] = (
            _phi(_patch(cv2, img, q + e, wx, wy), px, py, m)[0] - _phi(_patch(cv2, img, q - e, wx, wy), px, py, m)[0]
        ) / (2 * h)
    K = -np.linalg.solve(A, M)
    kev = np.linalg.eigvals(K)
    lo, hi = _FIXED_POINT_BAND
    if not (np.all(np.abs(kev.imag) < 0.25) and np.all((kev.real > lo) & (kev.real < hi))):
        M = -A  # the ideal corner's dPhi/dq: the finite difference is noise-dominated here
    s = m * (gx * px + gy * py)
    Tx = _adj_x(s) + _adj_x(m * gx * px) + _adj_y(m * gx * py)
    Ty = _adj_y(s) + _adj_x(m * gy * px) + _adj_y(m * gy * py)
    J = -np.linalg.solve(M, np.stack([Tx.ravel(), Ty.ravel()])).reshape(2, *Tx.shape)
    # the patch is the original image resampled bilinearly: spread J back onto the original pixels
    x0 = q[0] - (Tx.shape[1] - 1) / 2.0
    y0 = q[1] - (Tx.shape[0] - 1) / 2.0
    fx, fy = x0 - np.floor(x0), y0 - np.floor(y0)
    Jo = np.zeros((2, Tx.shape[0] + 1, Tx.shape[1] + 1))
    Jo[:, :-1, :-1] += (1 - fx) * (1 - fy) * J
    Jo[:, :-1, 1:] += fx * (1 - fy) * J
    Jo[:, 1:, :-1] += (1 - fx) * fy * J
    Jo[:, 1:, 1:] += fx * fy * J
    return Jo.reshape(2, -1), A


def _sobel_tensor(cv2, img, q, wx, wy, m):
    """Förstner's sum w grad I grad I^T with grad I = Sobel / 8 (grey levels per px), window at round(q)."""
    iu, iv = int(round(q[0])), int(round(q[1]))
    sub = img[iv - wy - 1 : iv + wy + 2, iu - wx - 1 : iu + wx + 2].astype(np.float64)
    gx = cv2.Sobel(sub, cv2.CV_64F, 1, 0, ksize=3)[1:-1, 1:-1] / 8.0
    gy = cv2.Sobel(sub, cv2.CV_64F, 0, 1, ksize=3)[1:-1, 1:-1] / 8.0
    a, b, c = np.sum(m * gx * gx), np.sum(m * gx * gy), np.sum(m * gy * gy)
    return np.array([[a, b], [b, c]])


def corner_covariance(image, uv, *, window=7, noise_sigma=None, model="subpix", full=False):
    """Image covariance (px^2) of sub-pixel corners, estimated from the image.

    Parameters
    ----------
    image : ndarray
        The 2-D grey-level image the corners were refined in (uint8, uint16 or finite float; the
        same array given to ``cv2.cornerSubPix``).
    uv : array_like
        (m, 2) corner positions in OpenCV pixels (integer at a pixel centre), e.g. cornerSubPix's
        output; (m, 1, 2) accepted.
    window : int or (int, int)
        The half-size of cornerSubPix's window, its ``winSize`` (7 means 15 x 15 px).  Use the value
        the corners were refined with.
    noise_sigma : float, optional
        The image's white-noise standard deviation in grey levels; estimated from the image by
        ``hullnav.image.covariance.estimate_noise`` when not given.
    model : {"subpix", "forstner"}
        ``"subpix"``: cornerSubPix's estimator linearised (calibrated against its Monte Carlo);
        ``"forstner"``: sigma^2 (sum w grad I grad I^T)^-1, the lower bound (over-confident for
        cornerSubPix).  See the module docstring and docs/detect.md.
    full : bool
        Return a :class:`CornerCovariance` (cov, ok, noise_sigma, tensor) instead of the array.

    Returns
    -------
    ndarray or CornerCovariance
        (m, 2, 2) symmetric positive-definite covariances in px^2 in the image's OpenCV pixels.
        Corners whose window (plus 2 px) leaves the image or whose tensor is singular get the
        fallback diag((2 W_x + 1)^2 / 12, (2 W_y + 1)^2 / 12) (uniform over the window), flagged
        ``ok = False`` in the full result.

    Raises
    ------
    InvalidInputError
        A non-array, non-2-D or tiny image, an unsupported dtype, NaN/inf in the image or ``uv``,
        ``uv`` of the wrong shape or outside the image, a bad window, noise or model.
    """
    cv2 = _cv2()
    img = _image(image)
    wx, wy = _window(window)
    pts = _uv(uv, img.shape)
    if model not in MODELS:
        raise InvalidInputError(f"model must be one of {', '.join(MODELS)}; got {model!r}")
    if not isinstance(full, (bool, np.bool_)):
        raise InvalidInputError(f"full must be a bool, got {full!r}")
    if noise_sigma is None:
        sigma = estimate_noise(image)
        if image.dtype.kind == "u":
            sigma = max(sigma, 0.5 / np.sqrt(3.0))  # at least the quantisation noise (1/sqrt(12) grey levels)
    else:
        if isinstance(noise_sigma, (bool, np.bool_)) or not isinstance(
            noise_sigma, (int, float, np.integer, np.floating)
        ):
            raise InvalidInputError(f"noise_sigma must be a positive number, got {noise_sigma!r}")
        sigma = float(noise_sigma)
        if not (np.isfinite(sigma) and sigma > 0):
            raise InvalidInputError(f"noise_sigma must be a positive finite number, got {noise_sigma!r}")
    h, w = img.shape
    m_pts = len(pts)
    fallback = np.diag([(2 * wx + 1) ** 2 / 12.0, (2 * wy + 1) ** 2 / 12.0])
    cov = np.broadcast_to(fallback, (m_pts, 2, 2)).copy()
    ok = np.zeros(m_pts, dtype=bool)
    tensor = np.full((m_pts, 2, 2), np.nan)
    rx, ry = np.arange(-wx, wx + 1, dtype=np.float64), np.arange(-wy, wy + 1, dtype=np.float64)
    px, py = np.meshgrid(rx, ry)
    mask = np.exp(-((px / wx) ** 2) - (py / wy) ** 2)  # cornerSubPix's weights
    for i, q in enumerate(pts):
        if not (wx + 2 <= q[0] <= w - 3 - wx and wy + 2 <= q[1] <= h - 3 - wy):
            continue
        tensor[i] = _sobel_tensor(cv2, img, q, wx, wy, mask)
        if sigma <= 0:
            continue
        if model == "forstner":
            T = tensor[i]
            ev = np.linalg.eigvalsh(T)
            if ev[0] > 0 and ev[1] / ev[0] <= _COND_MAX:
                cov[i] = sigma**2 * np.linalg.inv(T)
                ok[i] = True
        else:
            J, _ = _subpix_jacobian(cv2, img, q, wx, wy, px, py, mask)
            if J is not None:
                C = sigma**2 * (J @ J.T)
                C = 0.5 * (C + C.T)
                if np.linalg.eigvalsh(C)[0] > 0:
                    cov[i] = C
                    ok[i] = True
    if full:
        return CornerCovariance(cov=cov, ok=ok, noise_sigma=float(sigma), tensor=tensor)
    return cov
