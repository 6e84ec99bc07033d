"""Images for the pipeline: a textured planar target rendered through the camera model, and feature
matching between the flat texture and the rendered view (OpenCV).

Needs the ``vision`` extra (``pip install hullnav[vision]``: opencv-python-headless, scikit-image);
the textures are the images that ship inside scikit-image's wheel (``skimage.data``), so nothing
is downloaded at run time.

Conventions.  Texture pixel (u, v) (OpenCV: integer at the pixel centre) covers the target-frame
plate point x_t = (u + 1/2) s - W s / 2, y_t = (v + 1/2) s - H s / 2, z_t = 0, with s = plate_m / W
metres per texture pixel: the plate is ``plate_m`` wide and centred on the target origin, its x
axis along the texture's rows and y down its columns (so the target's z axis points away from a
camera that sees the texture upright).  Camera-image pixel (u, v) (OpenCV convention) is hullnav's
image point (u + 1/2 - c_x, v + 1/2 - c_y).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InvalidInputError
from ..core.model import Camera, Pose

TEXTURES = ("astronaut", "camera", "brick", "gravel", "grass", "coffee", "chelsea", "rocket", "moon")


def _cv2():
    try:
        import cv2
    except ImportError:  # pragma: no cover - depends on the environment
        raise InvalidInputError("OpenCV is not installed: pip install 'hullnav[vision]'") from None
    return cv2


def texture(name: str = "astronaut") -> np.ndarray:
    """A grey-level uint8 texture from scikit-image's bundled images (no network access)."""
    if name not in TEXTURES:
        raise InvalidInputError(f"texture must be one of {', '.join(TEXTURES)}; got {name!r}")
    try:
        from skimage import data
    except ImportError:  # pragma: no cover
        raise InvalidInputError("scikit-image is not installed: pip install 'hullnav[vision]'") from None
    img = getattr(data, name)()
    if img.ndim == 3:
        img = (img[..., :3] @ np.array([0.299, 0.587, 0.114])).round().clip(0, 255).astype(np.uint8)
    return np.ascontiguousarray(img)


def plate_scale(tex_shape, plate_m: float) -> float:
    """Metres per texture pixel."""
    return float(plate_m) / tex_shape[1]


def texture_to_target(uv, tex_shape, plate_m: float) -> np.ndarray:
    """Texture pixels (n, 2) (OpenCV convention) -> target-frame points (n, 3) on the plate, m."""
    s = plate_scale(tex_shape, plate_m)
    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    h, w = tex_shape[:2]
    out = np.zeros((len(uv), 3))
    out[:, 0] = (uv[:, 0] + 0.5) * s - w * s / 2
    out[:, 1] = (uv[:, 1] + 0.5) * s - h * s / 2
    return out


def image_to_hullnav(camera: Camera, uv) -> np.ndarray:
    """Camera-image pixels (OpenCV convention) -> hullnav image coordinates (px from the principal point)."""
    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    return uv + 0.5 - np.array([camera.cx, camera.cy])


def hullnav_to_image(camera: Camera, xy) -> np.ndarray:
    return np.asarray(xy, dtype=np.float64).reshape(-1, 2) - 0.5 + np.array([camera.cx, camera.cy])


def plate_homography(camera: Camera, pose: Pose, tex_shape, plate_m: float, supersample: int = 1) -> np.ndarray:
    """The plane-induced homography K [c1 c2 t] A from texture pixels to camera-image pixels (both in
    OpenCV's convention; the camera image ``supersample`` times finer)."""
    s = plate_scale(tex_shape, plate_m)
    h, w = tex_shape[:2]
    A = np.array([[s, 0.0, 0.5 * s - w * s / 2], [0.0, s, 0.5 * s - h * s / 2], [0.0, 0.0, 1.0]])
    C, t = np.asarray(pose.rotation), np.asarray(pose.position)
    K = np.array([[camera.fx, 0.0, camera.cx], [0.0, camera.fy, camera.cy], [0.0, 0.0, 1.0]])
    ss = float(supersample)
    # K gives edge coordinates (0 at the image's left edge); the fine image's OpenCV pixel centres
    # are at ss * edge - 1/2.
    S = np.array([[ss, 0.0, -0.5], [0.0, ss, -0.5], [0.0, 0.0, 1.0]])
    M = S @ K @ np.c_[C[:, 0], C[:, 1], t] @ A
    return M / M[2, 2]


def render_plate(
    camera: Camera,
    pose: Pose,
    tex: np.ndarray,
    plate_m: float = 1.0,
    *,
    supersample: int = 3,
    noise_dn: float = 1.0,
    background: int = 0,
    rng=None,
) -> np.ndarray:
    """Render the textured plate seen by ``camera`` at ``pose`` (uint8, height x width).

    The plate is warped with the plane-induced homography at ``supersample`` times the camera's
    resolution and box-filtered down (an anti-aliased render); ``noise_dn`` adds Gaussian sensor
    noise (grey levels) from ``rng`` (a numpy Generator; default ``default_rng([0])``).
    The plate must be in front of the camera.
    """
    cv2 = _cv2()
    C, t = np.asarray(pose.rotation), np.asarray(pose.position)
    corners = texture_to_target(
        [
            [-0.5, -0.5],
            [tex.shape[1] - 0.5, -0.5],
            [tex.shape[1] - 0.5, tex.shape[0] - 0.5],
            [-0.5, tex.shape[0] - 0.5],
        ],
        tex.shape,
        plate_m,
    )
    if np.any((corners @ C.T + t)[:, 2] <= 0):
        raise InvalidInputError("the plate is (partly) behind the camera")
    W, H = int(camera.width), int(camera.height)
    ss = int(supersample)
    M = plate_homography(camera, pose, tex.shape, plate_m, ss)
    big = cv2.warpPerspective(
        tex, M, (W * ss, H * ss), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=int(background)
    )
    img = cv2.resize(big, (W, H), interpolation=cv2.INTER_AREA) if ss > 1 else big
    if noise_dn > 0:
        rng = np.random.default_rng([0]) if rng is None else rng
        img = np.clip(img + rng.normal(0.0, noise_dn, img.shape), 0, 255).round().astype(np.uint8)
    return img


def match_features(
    tex: np.ndarray, image: np.ndarray, detector: str = "orb", n_features: int = 2000, ratio: float = 0.85
):
    """Detect features in the flat texture and in the image and match them (nearest neighbour with
    Lowe's ratio test).  Returns (texture_uv (n, 2), image_uv (n, 2), info dict) in OpenCV pixels."""
    cv2 = _cv2()
    if detector == "orb":
        det = cv2.ORB_create(nfeatures=int(n_features), scaleFactor=1.2, nlevels=8, fastThreshold=10)
        norm = cv2.NORM_HAMMING
    elif detector == "sift":
        det = cv2.SIFT_create(nfeatures=int(n_features))
        norm = cv2.NORM_L2
    else:
        raise InvalidInputError(f"detector must be 'orb' or 'sift', got {detector!r}")
    k1, d1 = det.detectAndCompute(tex, None)
    k2, d2 = det.detectAndCompute(image, None)
    info = {"detector": detector, "texture_keypoints": len(k1), "image_keypoints": len(k2)}
    if d1 is None or d2 is None or len(k1) < 2 or len(k2) < 2:
        return np.zeros((0, 2)), np.zeros((0, 2)), info
    matches = cv2.BFMatcher(norm).knnMatch(d2, d1, k=2)  # query: image features
    good = [p[0] for p in matches if len(p) == 2 and p[0].distance < ratio * p[1].distance]
    uv_t = np.array([k1[g.trainIdx].pt for g in good], dtype=np.float64).reshape(-1, 2)
    uv_i = np.array([k2[g.queryIdx].pt for g in good], dtype=np.float64).reshape(-1, 2)
    info["matches"] = len(good)
    return uv_t, uv_i, info
