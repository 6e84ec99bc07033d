"""Headless rendering of a target with exact ground truth: image, keypoints, visibility, depth, mask.

The image is **8-bit grayscale, H × W** (like SPEED+), in the camera's real (distorted) pixels:
the scene is rendered through a pinhole camera with the same focal lengths over the field of view
the distorted image needs (OpenGL 3.3 core through moderngl on a headless EGL context: Mesa's
llvmpipe on a CPU-only machine), then resampled with ``cv2.remap`` through the camera's exact
undistortion (``Camera.undistort_points``, the inverse of the model :func:`hullnav.project`
uses), so ``Frame.keypoints_px`` (= ``hullnav.project(..., pixels="opencv")``) lands on the
rendered corners.

Lighting: a directional Sun (``sun``, unit vector towards it in the camera frame) with shadows
(a 2048² shadow map, 2 × 2 PCF, normal-offset bias), per-face Lambertian albedo plus Blinn-Phong
specular, a small ambient term; optionally a procedural Earth (sphere, land/ocean/cloud noise, a
limb glow) behind the target; 4× multisampling; then optical blur (Gaussian, ``blur_sigma`` px),
sensor noise (Gaussian, ``noise_sigma`` DN, seeded) and 8-bit quantisation. Deterministic for a
seed on a given machine and driver.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..core.errors import InvalidInputError
from ..core.model import Camera, Pose, project
from ._gl import RenderUnavailableError, context
from .target import Target
from .visibility import Visibility, check_camera, check_pose, check_sun, check_target, visibility

__all__ = ["Earth", "Frame", "render", "RenderUnavailableError"]

#: Largest image rendered (pixels, width × height) and side.
MAX_PIXELS = 40_000_000
MAX_SIDE = 8192
#: Largest enlargement of the pinhole render over the output (strong distortion).
MAX_ENLARGE = 2.0

EARTH_RADIUS_M = 6_371_000.0


@dataclass(frozen=True)
class Earth:
    """A procedural Earth behind the target.

    Parameters
    ----------
    direction : array_like, shape (3,), optional
        Towards the Earth's centre, camera frame. Default: below the optical axis (+y, image
        down) so that the limb crosses the lower part of the image.
    altitude_m : float, optional
        The camera's altitude above the surface (m), 700 km by default.
    albedo : float, optional
        Mean albedo scale (0.3 ≈ Earth's Bond albedo).
    resolution : float, optional
        The Earth is rendered at this fraction of the image's resolution and upsampled (0.25 by
        default: the finest texture cells still span ~10 of its pixels at 700 km; the limb is
        antialiased analytically at any resolution).
    """

    direction: tuple | None = None
    altitude_m: float = 700e3
    albedo: float = 0.3
    resolution: float = 0.25


@dataclass(frozen=True, eq=False)
class Frame:
    """A rendered frame and its ground truth (returned by :func:`render`).

    Parameters
    ----------
    image : numpy.ndarray of uint8, shape (H, W)
        Grayscale image in the camera's (distorted) pixels.
    keypoints_px : numpy.ndarray, shape (m, 2)
        The keypoints in OpenCV pixels (``hullnav.project(camera, pose, keypoints,
        pixels="opencv")``); NaN behind the camera.
    visible : numpy.ndarray of bool, shape (m,)
        In the field of view and not occluded (ray casting).
    lit : numpy.ndarray of bool, shape (m,)
        Not in shadow and on a face turned to the Sun.
    depth : numpy.ndarray of float32, shape (H, W)
        Camera-frame z (m, along the optical axis) of the target's surface; NaN off the target.
    mask : numpy.ndarray of bool, shape (H, W)
        Target pixels (at least half of the pixel's samples cover the target).
    camera, pose, sun
        What was rendered (``sun`` the unit vector used).
    visibility : Visibility
        The full visibility record (``in_fov``, ``occluded``, ``shadowed``, ``sun_facing``).
    seed : int
        The noise seed.
    """

    image: np.ndarray
    keypoints_px: np.ndarray
    visible: np.ndarray
    lit: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    camera: Camera
    pose: Pose
    sun: np.ndarray
    visibility: Visibility
    seed: int = 0

    @property
    def detectable(self) -> np.ndarray:
        """Visible and lit."""
        return self.visible & self.lit


@functools.cache
def _normal_table() -> np.ndarray:
    """Standard normal quantiles of the 65 536 midpoints (k + 1/2) / 65536 (float32)."""
    from statistics import NormalDist

    inv = NormalDist().inv_cdf
    return np.array([inv((k + 0.5) / 65536.0) for k in range(65536)], dtype=np.float32)


def _gaussian(rng: np.random.Generator, shape) -> np.ndarray:
    """Standard normal float32 samples: 16-bit uniform draws through the normal quantile table.

    Twice as fast as ``rng.standard_normal`` for an image; the standard deviation is 1 to 1e-5,
    the tails end at 4.3 sigma (a sensor noise model, not a statistics library).
    """
    n = int(np.prod(shape))
    idx = np.frombuffer(rng.bytes(2 * n), dtype="<u2")
    return _normal_table()[idx].reshape(shape)


def _camera_key(camera: Camera) -> tuple:
    return (
        float(camera.fx),
        float(camera.fy),
        float(camera.cx),
        float(camera.cy),
        float(camera.skew),
        tuple(float(x) for x in np.asarray(camera.distortion).ravel()),
        int(round(camera.width)),
        int(round(camera.height)),
    )


@functools.lru_cache(maxsize=4)
def _pinhole_map(key: tuple):
    """For a distorted camera: the pinhole render's size and principal point, and the remap maps."""
    fx, fy, cx, cy, skew, dist, w, h = key
    if skew == 0.0 and not any(dist):
        return None
    cam = Camera(fx, fy, cx, cy, w, h, skew, list(dist))
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    xy = np.ascontiguousarray(np.stack([u.ravel() - cx, v.ravel() - cy], axis=1))
    xn = np.asarray(cam.undistort_points(xy))
    ok = np.isfinite(xn).all(axis=1)
    if not ok.any():
        raise InvalidInputError("camera: its distortion cannot be inverted over the image")
    pu, pv = fx * xn[:, 0], fy * xn[:, 1]
    margin = 2.0
    u0, u1 = pu[ok].min() - margin, pu[ok].max() + margin
    v0, v1 = pv[ok].min() - margin, pv[ok].max() + margin
    rw, rh = int(np.ceil(u1 - u0)) + 1, int(np.ceil(v1 - v0)) + 1
    if rw > MAX_ENLARGE * w + 8 or rh > MAX_ENLARGE * h + 8:
        raise InvalidInputError(
            f"camera: its distortion needs a {rw} x {rh} pinhole render for a {w} x {h} image "
            f"(more than {MAX_ENLARGE:g}x): not supported"
        )
    pcx, pcy = -u0, -v0
    mx = np.where(ok, pu + pcx, -10.0).reshape(h, w).astype(np.float32)
    my = np.where(ok, pv + pcy, -10.0).reshape(h, w).astype(np.float32)
    import cv2

    m1, m2 = cv2.convertMaps(mx, my, cv2.CV_16SC2)  # fixed-point maps: faster remap
    return rw, rh, pcx, pcy, mx, my, m1, m2


def _check_float(value, name, lo, hi) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number, got {value!r}") from None
    if not (np.isfinite(x) and lo <= x <= hi):
        raise InvalidInputError(f"{name} must be in [{lo:g}, {hi:g}], got {value!r}")
    return x


def _earth_centre(earth: Earth, camera: Camera) -> np.ndarray:
    alt = _check_float(earth.altitude_m, "earth.altitude_m", 1e3, 1e9)
    dist = EARTH_RADIUS_M + alt
    if earth.direction is None:
        rho = np.arcsin(EARTH_RADIUS_M / dist)  # angular radius of the Earth
        half_fov_y = np.arctan(camera.height / 2 / camera.fy)
        a = rho + 0.35 * half_fov_y  # the limb 35 % of the half-height below the centre
        d = np.array([0.0, np.sin(a), np.cos(a)])
    else:
        d = check_sun(earth.direction)  # the same checks as a direction
    return d * dist


def render(
    camera: Camera,
    pose: Pose,
    target: Target,
    sun,
    *,
    earth: bool | Earth = False,
    noise_sigma: float = 2.0,
    blur_sigma: float = 0.6,
    seed: int = 0,
    ambient: float = 0.03,
    exposure: float = 1.0,
    samples: int = 4,
    shadow_map: int = 2048,
) -> Frame:
    """Render the target headless, with its exact ground truth.

    Parameters
    ----------
    camera : Camera
        The camera (image size required; its distortion is applied to the image).
    pose : Pose
        The target's pose in the camera frame (t = target origin in the camera frame, R target →
        camera).
    target : Target
        The target (mesh, keypoints, materials).
    sun : array_like, shape (3,) or None
        Towards the Sun, camera frame (any length > 0). None: no Sun (ambient light only; ``lit``
        all False).
    earth : bool or Earth, optional
        Draw a procedural Earth behind the target (True: the default :class:`Earth`).
    noise_sigma : float, optional
        Gaussian sensor noise, DN (8-bit levels), 2.0 by default; 0 for none.
    blur_sigma : float, optional
        Gaussian optical blur, px (0.6 by default); 0 for none.
    seed : int, optional
        Seed of the sensor noise and the Earth's texture.
    ambient : float, optional
        Ambient light as a fraction of the Sun's (0–1).
    exposure : float, optional
        Scale of the image: a white Lambertian face lit head-on is ``255 * exposure`` DN.
    samples : int, optional
        Multisampling (1, 2 or 4 samples a pixel).
    shadow_map : int, optional
        Shadow-map side, texels (256–8192).

    Returns
    -------
    Frame

    Raises
    ------
    InvalidInputError
        A bad camera, pose, target, Sun vector or option.
    RenderUnavailableError
        No headless OpenGL context (moderngl or the EGL/Mesa libraries missing).
    """
    camera = check_camera(camera)
    target = check_target(target)
    R, t = check_pose(pose)
    s = check_sun(sun)
    noise_sigma = _check_float(noise_sigma, "noise_sigma", 0.0, 255.0)
    blur_sigma = _check_float(blur_sigma, "blur_sigma", 0.0, 50.0)
    ambient = _check_float(ambient, "ambient", 0.0, 1.0)
    exposure = _check_float(exposure, "exposure", 0.0, 1e3)
    if samples not in (1, 2, 4):
        raise InvalidInputError(f"samples must be 1, 2 or 4, got {samples!r}")
    if not (isinstance(shadow_map, (int, np.integer)) and 256 <= shadow_map <= 8192):
        raise InvalidInputError(f"shadow_map must be an int in [256, 8192], got {shadow_map!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError(f"seed must be a non-negative int, got {seed!r}")
    if earth is True:
        earth = Earth()
    elif earth is False or earth is None:
        earth = None
    elif not isinstance(earth, Earth):
        raise InvalidInputError(f"earth must be a bool or a hullnav.scene.Earth, got {type(earth).__name__}")
    if earth is not None:
        _check_float(earth.albedo, "earth.albedo", 0.0, 10.0)
        _check_float(earth.resolution, "earth.resolution", 0.05, 1.0)
        _earth_centre(earth, camera)  # checks the direction and altitude
    if not np.isfinite(t).all() or not np.isfinite(R).all():
        raise InvalidInputError("pose: not finite")
    w, h = int(round(camera.width)), int(round(camera.height))
    if w > MAX_SIDE or h > MAX_SIDE or w * h > MAX_PIXELS:
        raise InvalidInputError(
            f"camera: {w} x {h} is larger than the render limit ({MAX_SIDE} a side, {MAX_PIXELS} px)"
        )

    vis = visibility(camera, pose, target, s)
    kp_px = np.asarray(project(camera, pose, target.keypoints, pixels="opencv").xy, dtype=float)

    key = _camera_key(camera)
    pm = _pinhole_map(key)
    if pm is None:
        rw, rh, pcx, pcy = w, h, float(camera.cx), float(camera.cy)
    else:
        rw, rh, pcx, pcy = pm[:4]
    box, trad, tz, tcov = _draw(target, R, t, s, camera, rw, rh, pcx, pcy, ambient, exposure, samples, shadow_map)

    import cv2

    border = {"borderMode": cv2.BORDER_CONSTANT, "borderValue": 0}
    if earth is not None:
        img = _draw_earth(context(), earth, camera, s, 255.0 * exposure, seed, key, pm is not None)
    else:
        img = np.zeros((h, w), np.float32)
    depth = np.full((h, w), np.nan, np.float32)
    mask = np.zeros((h, w), bool)
    obox = None
    if box is not None:
        x0, y0, x1, y1 = box
        if pm is None:
            obox, rad, cov, z = box, trad, tcov, tz
        else:
            obox = _output_box(camera, box, pcx, pcy, w, h)
        if pm is not None and obox is not None:
            ox0, oy0, ox1, oy1 = obox
            sl = (slice(oy0, oy1), slice(ox0, ox1))
            m1 = pm[6][sl] - np.array([x0, y0], np.int16)  # fixed-point maps into the box crop
            m2 = pm[7][sl]
            mx, my = pm[4][sl] - np.float32(x0), pm[5][sl] - np.float32(y0)
            rad = cv2.remap(trad, m1, m2, cv2.INTER_LINEAR, **border)
            cov = cv2.remap(tcov, m1, m2, cv2.INTER_LINEAR, **border)
            near = cv2.remap(tz, mx, my, cv2.INTER_NEAREST, **border)
            zsum = cv2.remap(tz * tcov, m1, m2, cv2.INTER_LINEAR, **border)
            lin = zsum / np.where(cov > 0, cov, 1.0)
            # linear interpolation on a surface (exact for a plane to second order), the nearest
            # sample across a depth step (where interpolating would invent a surface between two)
            z = np.where(np.abs(lin - near) <= 0.01 * near, lin, near)
        if obox is not None:
            ox0, oy0, ox1, oy1 = obox
            sl = (slice(oy0, oy1), slice(ox0, ox1))
            # the target over the background (its radiance is premultiplied by its coverage)
            img[sl] = rad + (1.0 - np.clip(cov, 0.0, 1.0)) * img[sl]
            m = (cov >= 0.5) & (z > 0)
            mask[sl] = m
            depth[sl] = np.where(m, z, np.nan)
    if blur_sigma > 0 and obox is not None:
        # the target's box and a 4-sigma margin (the background is black, or the Earth: smooth at the
        # pixel scale, rendered at reduced resolution)
        r = int(np.ceil(4 * blur_sigma)) + 1
        ox0, oy0, ox1, oy1 = obox
        ex = (slice(max(oy0 - r, 0), min(oy1 + r, h)), slice(max(ox0 - r, 0), min(ox1 + r, w)))
        img[ex] = cv2.GaussianBlur(img[ex], (0, 0), blur_sigma, borderType=cv2.BORDER_REPLICATE)
    if noise_sigma > 0:
        img += np.float32(noise_sigma) * _gaussian(np.random.default_rng(seed), (h, w))
    np.clip(img, 0.0, 255.0, out=img)
    img += np.float32(0.5)  # round half up (img >= 0)
    image = img.astype(np.uint8)
    lit = vis.lit if vis.lit is not None else np.zeros(len(vis), bool)
    return Frame(
        image=image,
        keypoints_px=kp_px,
        visible=vis.visible,
        lit=lit,
        depth=depth,
        mask=mask,
        camera=camera,
        pose=pose,
        sun=s,
        visibility=vis,
        seed=int(seed),
    )


def _output_box(camera, box, pcx, pcy, w, h):
    """The output (distorted) pixel box covering a box of the pinhole render, or None."""
    x0, y0, x1, y1 = box
    n = 16
    us = np.linspace(x0 - 1.0, x1, n)
    vs = np.linspace(y0 - 1.0, y1, n)
    edge = np.concatenate(
        [
            np.stack([us, np.full(n, y0 - 1.0)], 1),
            np.stack([us, np.full(n, float(y1))], 1),
            np.stack([np.full(n, x0 - 1.0), vs], 1),
            np.stack([np.full(n, float(x1)), vs], 1),
        ]
    )
    xn = np.ascontiguousarray(np.stack([(edge[:, 0] - pcx) / camera.fx, (edge[:, 1] - pcy) / camera.fy], 1))
    px = np.asarray(camera.distort_points(xn)) + np.array([camera.cx, camera.cy])
    if not np.isfinite(px).all():
        return 0, 0, w, h
    ox0, oy0 = (int(np.floor(px[:, 0].min())) - 3, int(np.floor(px[:, 1].min())) - 3)
    ox1, oy1 = (int(np.ceil(px[:, 0].max())) + 4, int(np.ceil(px[:, 1].max())) + 4)
    ox0, oy0, ox1, oy1 = max(ox0, 0), max(oy0, 0), min(ox1, w), min(oy1, h)
    if ox1 <= ox0 or oy1 <= oy0:
        return None
    return ox0, oy0, ox1, oy1


def _light_matrix(s_t: np.ndarray, radius: float) -> np.ndarray:
    """Target frame → shadow-map [0, 1]³ (orthographic along the Sun; depth 0 nearest the Sun)."""
    a = np.cross(s_t, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 0.5:
        a = np.cross(s_t, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(s_t, a)
    r = 1.02 * radius
    M = np.zeros((4, 4))
    M[0, :3], M[0, 3] = a / (2 * r), 0.5
    M[1, :3], M[1, 3] = b / (2 * r), 0.5
    M[2, :3], M[2, 3] = -s_t / (2 * r), 0.5
    M[3, 3] = 1.0
    return M


def _target_box(target, R, t, fx, fy, cx, cy, rw, rh):
    """The target's pixel box in the pinhole render (x0, y0, x1, y1), or None when it is off the image."""
    lo, hi = target.triangles.reshape(-1, 3).min(axis=0), target.triangles.reshape(-1, 3).max(axis=0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    pc = corners @ R.T + t
    if (pc[:, 2] <= 0).all():
        return None
    if (pc[:, 2] <= 1e-9).any():
        return 0, 0, rw, rh  # straddles the camera plane: the whole image
    u = fx * pc[:, 0] / pc[:, 2] + cx
    v = fy * pc[:, 1] / pc[:, 2] + cy
    x0, x1 = int(np.floor(u.min())) - 2, int(np.ceil(u.max())) + 3
    y0, y1 = int(np.floor(v.min())) - 2, int(np.ceil(v.max())) + 3
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, rw), min(y1, rh)
    if x1 <= x0 or y1 <= y0:
        return None
    return x0, y0, x1, y1


def _rotation_from_seed(rng) -> np.ndarray:
    q = rng.standard_normal(4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _earth_size(w: int, h: int, resolution: float) -> tuple[int, int]:
    return max(1, int(np.ceil(w * resolution))), max(1, int(np.ceil(h * resolution)))


@functools.lru_cache(maxsize=4)
def _half_rays(key: tuple, resolution: float) -> np.ndarray:
    """Normalised rays (hh, hw, 2) of the reduced output grid's pixel centres (a distorted camera)."""
    fx, fy, cx, cy, skew, dist, w, h = key
    cam = Camera(fx, fy, cx, cy, w, h, skew, list(dist))
    hw, hh = _earth_size(w, h, resolution)
    # reduced pixel j is centred on full-res x = (j + 0.5) w / hw - 0.5 (cv2.resize's convention)
    x = (np.arange(hw) + 0.5) * (w / hw) - 0.5
    y = (np.arange(hh) + 0.5) * (h / hh) - 0.5
    u, v = np.meshgrid(x, y)
    xy = np.ascontiguousarray(np.stack([u.ravel() - cx, v.ravel() - cy], axis=1))
    xn = np.asarray(cam.undistort_points(xy)).reshape(hh, hw, 2)
    return np.where(np.isfinite(xn), xn, 1e6).astype(np.float32)  # no inverse: a ray that misses


def _draw_earth(r, earth, camera, s, gain, seed, key, distorted) -> np.ndarray:
    """The Earth in the output (distorted) image, rendered at ``earth.resolution`` and upsampled (float32 DN)."""
    import cv2

    w, h = int(round(camera.width)), int(round(camera.height))
    hw, hh = _earth_size(w, h, float(earth.resolution))
    fbo = r.earth_fbo(hw, hh)
    fbo.use()
    fbo.clear(0.0, 0.0, 0.0, 0.0)
    sx, sy = hw / w, hh / h
    rng = np.random.default_rng([int(seed), 0xEA27])
    ep = r.earth_prog
    ep["intr"].value = (
        float(camera.fx) * sx,
        float(camera.fy) * sy,
        (float(camera.cx) + 0.5) * sx,
        (float(camera.cy) + 0.5) * sy,
    )
    ep["use_rays"].value = int(distorted)
    if distorted:
        r.rays_texture((key, float(earth.resolution)), _half_rays(key, float(earth.resolution))).use(location=2)
        ep["rays"].value = 2
    ep["centre"].value = tuple(float(x) for x in _earth_centre(earth, camera))
    ep["radius"].value = EARTH_RADIUS_M
    ep["sun"].value = tuple(float(x) for x in (s if s is not None else np.zeros(3)))
    ep["has_sun"].value = int(s is not None)
    ep["gain"].value = gain
    ep["albedo"].value = float(earth.albedo)
    ep["spin"].write(_rotation_from_seed(rng).T.astype("f4").tobytes())
    ep["shift"].value = tuple(float(x) for x in rng.uniform(0, 100, 3))
    r.ctx.disable(r.mgl.DEPTH_TEST)
    r.earth_vao.render(r.mgl.TRIANGLES, vertices=3)
    half = np.frombuffer(fbo.read(components=1, dtype="f4"), dtype=np.float32).reshape(hh, hw)
    return cv2.resize(half, (w, h), interpolation=cv2.INTER_LINEAR)


def _draw(target, R, t, s, camera, rw, rh, pcx, pcy, ambient, exposure, samples, shadow_size):
    """The target's box (x0, y0, x1, y1) in the pinhole render or None, and in that box its radiance
    (premultiplied by coverage), camera z and coverage."""
    r = context()
    ctx = r.ctx
    gain = 255.0 * exposure
    fx, fy = float(camera.fx), float(camera.fy)
    box = _target_box(target, R, t, fx, fy, pcx, pcy, rw, rh)
    if box is None:
        return None, None, None, None
    x0, y0, x1, y1 = box
    bw, bh = x1 - x0, y1 - y0
    # framebuffers come in sizes rounded up to 128 px (reused across frames); draw into the corner
    fw, fh = min(-(-bw // 128) * 128, max(rw, 128)), min(-(-bh // 128) * 128, max(rh, 128))
    fw, fh = max(fw, bw), max(fh, bh)
    vao, svao = r.mesh(target)
    rad = target.radius
    dist = float(np.linalg.norm(t))
    near = max(dist - 1.05 * rad, 1e-3 * max(rad, 1e-3), 1e-4)
    far = max(dist + 1.05 * rad, near * 1.01 + 1e-3)

    tex, sfbo = r.shadow_map(int(shadow_size))
    has_sun = s is not None
    ctx.enable(r.mgl.DEPTH_TEST)
    ctx.disable(r.mgl.CULL_FACE)
    if has_sun:
        L = _light_matrix(R.T @ s, rad)
        sfbo.use()
        sfbo.clear(depth=1.0)
        r.shadow_prog["light"].write(L.T.astype("f4").tobytes())
        svao.render()
        texel = 2.04 * rad / shadow_size
    else:
        L = np.eye(4)
        texel = 0.0

    ms, rs = r.framebuffers(fw, fh, samples)
    ms.use()
    ctx.viewport = (0, 0, bw, bh)
    ctx.scissor = (0, 0, bw, bh)
    ms.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    p = r.prog
    p["R"].write(R.T.astype("f4").tobytes())  # GLSL mat3 is column-major
    p["t"].value = tuple(float(x) for x in t)
    p["intr"].value = (fx, fy, pcx - x0 + 0.5, pcy - y0 + 0.5)
    p["size"].value = (float(bw), float(bh))
    p["nf"].value = (near, far)
    p["sun"].value = tuple(float(x) for x in (s if has_sun else np.zeros(3)))
    p["ambient"].value = ambient
    p["gain"].value = gain
    p["has_sun"].value = int(has_sun)
    p["light"].write(L.T.astype("f4").tobytes())
    p["offset"].value = 1.5 * texel
    p["bias"].value = 0.5 / shadow_size
    tex.use(location=0)
    p["shadow_map"].value = 0
    vao.render()
    if rs is not ms:
        ctx.copy_framebuffer(rs, ms)
    ctx.scissor = None
    vp = (0, 0, bw, bh)
    trad = np.frombuffer(rs.read(viewport=vp, attachment=0, components=1, dtype="f4"), dtype=np.float32).reshape(bh, bw)
    tzc = np.frombuffer(rs.read(viewport=vp, attachment=1, components=2, dtype="f4"), dtype=np.float32).reshape(
        bh, bw, 2
    )
    cov = np.ascontiguousarray(tzc[..., 1])
    z = np.where(cov > 0, tzc[..., 0] / np.where(cov > 0, cov, 1.0), 0.0).astype(np.float32)
    return box, trad.copy(), z, cov
