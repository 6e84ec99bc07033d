"""hullnav.scene.render: headless images with exact ground truth (small cameras; one full-size smoke render).

The rendered silhouette, depth and shadows are compared with a per-pixel ray cast through the
camera's exact undistortion (NumPy, independent of OpenGL), so the distortion remap, the pixel-centre
convention and the shadow map are all checked against geometry.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("trimesh", reason="hullnav.scene needs trimesh (pip install 'hullnav[render]')")
pytest.importorskip("moderngl", reason="rendering needs moderngl (pip install 'hullnav[render]')")
pytest.importorskip("cv2", reason="rendering needs opencv-python-headless (pip install 'hullnav[render]')")

import hullnav  # noqa: E402
from hullnav import InvalidInputError  # noqa: E402
from hullnav.scene import Earth, Frame, RenderUnavailableError, render, speedplus_camera, tango  # noqa: E402
from hullnav.scene.raycast import ray_hits  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def gl_context():
    from hullnav.scene import _gl

    try:
        _gl.context()
    except RenderUnavailableError as exc:
        pytest.skip(f"no headless OpenGL context (EGL/Mesa: apt-get install libegl1 libgl1-mesa-dri): {exc}")


CAM = speedplus_camera(scale=1 / 6)  # 320 x 200, the SPEED+ field of view and distortion
PINHOLE = speedplus_camera(scale=1 / 6, distortion=False)


def pose_looking_at(direction_t, distance, roll=0.0, offset=(0.0, 0.0)):
    z = -np.asarray(direction_t, float)
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(roll), np.sin(roll)
    x, y = c * x + s * y, -s * x + c * y
    return hullnav.Pose.from_matrix(np.array([offset[0], offset[1], distance]), np.stack([x, y, z]))


def pixel_raycast(camera, pose, target):
    """Per pixel centre: the first hit's face and camera z (NaN off the target), by NumPy ray casting."""
    w, h = int(camera.width), int(camera.height)
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    xy = np.ascontiguousarray(np.stack([u.ravel() - camera.cx, v.ravel() - camera.cy], axis=1))
    xn = np.asarray(camera.undistort_points(xy))
    d_cam = np.hstack([xn, np.ones((len(xn), 1))])
    R, t = pose.rotation, pose.position
    origin = -R.T @ t
    d_t = d_cam @ R  # = (R^T d)^T
    # only rays that pass within the target's bounding sphere (about its origin) can hit
    dn = d_t / np.linalg.norm(d_t, axis=1, keepdims=True)
    miss = np.linalg.norm(np.cross(dn, -origin), axis=1) > target.radius * 1.001
    tt = np.full((len(d_t), len(target.triangles)), np.inf)
    tt[~miss] = ray_hits(np.tile(origin, (int((~miss).sum()), 1)), d_t[~miss], target.triangles)
    face = np.argmin(tt, axis=1)
    tmin = tt[np.arange(len(tt)), face]
    hit = np.isfinite(tmin)
    z = np.where(hit, tmin, np.nan)  # d_cam has z = 1: t is the camera z
    pts = origin + tmin[:, None] * d_t
    return hit.reshape(h, w), z.reshape(h, w), np.where(hit, face, -1).reshape(h, w), pts.reshape(h, w, 3)


def boundary(mask, width=1):
    import cv2

    k = np.ones((2 * width + 1, 2 * width + 1), np.uint8)
    m = mask.astype(np.uint8)
    return (cv2.dilate(m, k) - cv2.erode(m, k)).astype(bool)


POSES = [
    pose_looking_at([0.4, 1.0, 0.7], 4.5, roll=0.3),
    pose_looking_at([-0.8, -0.3, -0.5], 5.0, roll=-0.9, offset=(0.25, -0.1)),
    pose_looking_at([0.1, -0.2, 1.0], 4.0, roll=1.2, offset=(-0.3, 0.15)),
]
SUN = np.array([0.3, -0.5, -0.8])


@pytest.mark.parametrize(
    ("camera", "k"),
    [(CAM, 0), (CAM, 1), (CAM, 2), (PINHOLE, 1)],
    ids=["distorted-0", "distorted-1", "distorted-2", "pinhole-1"],
)
def test_mask_depth_and_keypoints_match_the_geometry(camera, k):
    t = tango()
    pose = POSES[k]
    f = render(camera, pose, t, SUN, noise_sigma=0.0, blur_sigma=0.0)
    assert isinstance(f, Frame)
    assert f.image.shape == (200, 320) and f.image.dtype == np.uint8
    assert f.depth.shape == (200, 320) and f.mask.shape == (200, 320)
    # keypoints: the camera model's own projection, OpenCV pixels
    np.testing.assert_array_equal(f.keypoints_px, hullnav.project(camera, pose, t.keypoints, pixels="opencv").xy)
    hit, z, _, _ = pixel_raycast(camera, pose, t)
    assert hit.sum() > 2000
    # silhouette: the rendered mask = the ray-cast mask away from its 1-px boundary (but for a few
    # pixels of sub-pixel antenna tips that 2 of 4 samples cover and no pixel centre hits) ...
    away = ~boundary(hit)
    assert (f.mask[away] != hit[away]).sum() <= 4
    # ... and it differs on few boundary pixels (antialiased coverage decides there; measured 3-8 %)
    assert (f.mask != hit).sum() <= 0.15 * boundary(hit).sum()
    # no sub-pixel shift: the centroids agree within 0.15 px (measured <= 0.10 px; a camera shifted
    # by 0.25 px moves them 0.19-0.29 px, a half-pixel convention error would move them 0.5 px)
    vr, ur = np.nonzero(f.mask)
    vh, uh = np.nonzero(hit)
    assert abs(ur.mean() - uh.mean()) < 0.15 and abs(vr.mean() - vh.mean()) < 0.15
    # depth: = the ray-cast camera z inside the target (float32 rasterisation: sub-mm)
    inner = hit & f.mask & away & ~boundary(np.isfinite(z) & (np.abs(np.gradient(np.nan_to_num(z))[0]) > 0.01), 1)
    err = np.abs(f.depth[inner] - z[inner])
    assert inner.sum() > 1000 and np.median(err) < 2e-4 and np.quantile(err, 0.99) < 5e-3
    assert np.isnan(f.depth[~f.mask]).all()
    # depth at the visible keypoints' pixels = the keypoints' depth within 1 % (the nearest of the 3x3
    # pixels: a corner keypoint sits on the silhouette, its neighbours a pixel (~9 mm here) along a face)
    zc = (t.keypoints @ pose.rotation.T + pose.position)[:, 2]
    tested = 0
    for i in np.flatnonzero(f.visible):
        u, v = np.rint(f.keypoints_px[i]).astype(int)
        patch = f.depth[max(v - 1, 0) : v + 2, max(u - 1, 0) : u + 2]
        if i >= 8 and not np.isfinite(patch).any():
            continue  # an antenna's apex: the cone is thinner than a pixel there (not in the mask)
        assert np.nanmin(np.abs(patch - zc[i])) < 0.01 * zc[i], i
        tested += 1
    assert tested >= 4


def test_shadow_map_agrees_with_ray_cast_shadows():
    """Pixels of the bus's +y face in the panel's shadow (ray cast) are dark in the image; the others bright."""
    t = tango()
    pose = pose_looking_at([0.3, 1.0, 0.5], 4.0)
    R = pose.rotation
    s_t = np.array([0.2, 0.55, 1.0])  # the shadow covers about 40 % of the +y face
    s_t /= np.linalg.norm(s_t)
    f = render(CAM, pose, t, R @ s_t, noise_sigma=0.0, blur_sigma=0.0, ambient=0.05)
    hit, _, face, pts = pixel_raycast(CAM, pose, t)
    side = hit & (np.abs(t.face_normals[np.maximum(face, 0)] @ [0.0, 1.0, 0.0] - 1.0) < 1e-9)
    side &= ~boundary(side, 2)
    p = pts[side]
    from hullnav.scene.raycast import rays_blocked

    shadow = rays_blocked(p + 1e-6 * s_t, np.tile(s_t, (len(p), 1)), t.triangles, 1e-5)
    img = f.image[side].astype(float)
    lit, dark = img[~shadow], img[shadow]
    assert len(lit) > 50 and len(dark) > 50
    # away from the shadow's edge (the shadow map's PCF blurs ~1 texel) the classes separate cleanly
    assert np.median(lit) > np.median(dark) + 30
    agree = ((img > (np.median(lit) + np.median(dark)) / 2) == ~shadow).mean()
    assert agree > 0.93


def test_deterministic_for_a_seed_and_noise_is_gaussian():
    t = tango()
    pose = POSES[0]
    a = render(CAM, pose, t, SUN, seed=3, earth=True)
    b = render(CAM, pose, t, SUN, seed=3, earth=True)
    np.testing.assert_array_equal(a.image, b.image)
    np.testing.assert_array_equal(a.depth, b.depth)
    c = render(CAM, pose, t, SUN, seed=4, earth=True)
    assert not np.array_equal(a.image, c.image)
    clean = render(CAM, pose, t, SUN, noise_sigma=0.0, blur_sigma=0.0, ambient=0.2)
    noisy = render(CAM, pose, t, SUN, noise_sigma=5.0, blur_sigma=0.0, ambient=0.2, seed=9)
    ok = (clean.image > 20) & (clean.image < 235)
    d = noisy.image[ok].astype(float) - clean.image[ok]
    assert ok.sum() > 1000 and abs(d.mean()) < 0.3 and 4.7 < d.std() < 5.3


def test_earth_background_blur_and_no_sun():
    t = tango()
    pose = POSES[0]
    plain = render(CAM, pose, t, SUN, noise_sigma=0.0, blur_sigma=0.0)
    far = ~boundary(plain.mask, 2) & ~plain.mask
    # black space (edge pixels under half covered, sub-pixel antenna tips carry some target)
    assert plain.image[:40, :40].max() == 0 and (plain.image[far] == 0).mean() > 0.99
    earth = render(CAM, pose, t, SUN, earth=True, noise_sigma=0.0, blur_sigma=0.0)
    lower = np.zeros_like(earth.mask)
    lower[150:] = True
    assert earth.image[lower & ~earth.mask].mean() > 5  # the Earth fills the lower part
    np.testing.assert_array_equal(earth.mask, plain.mask)  # the mask is the target's alone
    custom = render(CAM, pose, t, SUN, earth=Earth(direction=(0.0, -1.0, 1.0)), noise_sigma=0.0, blur_sigma=0.0)
    upper = ~lower
    assert custom.image[upper & ~custom.mask].mean() > earth.image[upper & ~earth.mask].mean()
    blurred = render(CAM, pose, t, SUN, noise_sigma=0.0, blur_sigma=2.0)
    assert (
        np.abs(np.diff(blurred.image.astype(float), axis=1)).mean()
        < np.abs(np.diff(plain.image.astype(float), axis=1)).mean()
    )
    dark = render(CAM, pose, t, None, noise_sigma=0.0, blur_sigma=0.0, ambient=0.1)
    assert not dark.lit.any() and dark.sun is None
    assert dark.image[dark.mask].max() <= 0.1 * 255 * 0.8 + 1  # ambient only: albedo <= 0.8


def test_target_off_screen_or_behind():
    t = tango()
    behind = hullnav.Pose.from_euler([0.0, 0.0, -5.0], [0.0, 0.0, 0.0], degrees=True)
    f = render(CAM, behind, t, SUN, noise_sigma=0.0)
    assert not f.mask.any() and f.image.max() == 0 and not f.visible.any()
    aside = hullnav.Pose.from_euler([50.0, 0.0, 5.0], [0.0, 0.0, 0.0], degrees=True)
    assert not render(CAM, aside, t, SUN).mask.any()


def test_full_size_smoke_render():
    cam = speedplus_camera()
    f = render(cam, pose_looking_at([0.4, 1.0, 0.7], 8.0, roll=0.3), tango(), SUN, earth=True, seed=1)
    assert f.image.shape == (1200, 1920) and f.image.dtype == np.uint8
    assert 1000 < f.mask.sum() < 0.5 * f.mask.size
    vis = f.visible
    assert vis.any()
    np.testing.assert_array_equal(f.keypoints_px, hullnav.project(cam, f.pose, tango().keypoints, pixels="opencv").xy)


def test_hostile_render_arguments():
    t = tango()
    pose = POSES[0]
    for kw, msg in [
        ({"noise_sigma": -1.0}, "noise_sigma"),
        ({"blur_sigma": np.nan}, "blur_sigma"),
        ({"ambient": 2.0}, "ambient"),
        ({"samples": 3}, "samples"),
        ({"shadow_map": 100}, "shadow_map"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"earth": "yes"}, "earth"),
        ({"exposure": "x"}, "exposure"),
    ]:
        with pytest.raises(InvalidInputError, match=msg):
            render(CAM, pose, t, SUN, **kw)
    with pytest.raises(InvalidInputError, match="image size"):
        render(hullnav.Camera(300.0), pose, t, SUN)
    with pytest.raises(InvalidInputError, match="render limit"):
        render(hullnav.Camera(3000.0, width=10000, height=10000), pose, t, SUN)
    with pytest.raises(InvalidInputError, match="zero vector"):
        render(CAM, pose, t, (0, 0, 0))
    with pytest.raises(InvalidInputError, match="Target"):
        render(CAM, pose, None, SUN)
    with pytest.raises(InvalidInputError, match="altitude"):
        render(CAM, pose, t, SUN, earth=Earth(altitude_m=-5.0))


def test_threads_render_the_same_images():
    from concurrent.futures import ThreadPoolExecutor

    t = tango()
    serial = [render(CAM, p, t, SUN, seed=i, earth=True).image for i, p in enumerate(POSES)]
    with ThreadPoolExecutor(3) as ex:
        threaded = list(ex.map(lambda ip: render(CAM, ip[1], t, SUN, seed=ip[0], earth=True).image, enumerate(POSES)))
    for a, b in zip(serial, threaded):
        np.testing.assert_array_equal(a, b)


def test_a_process_forked_after_rendering_refuses_instead_of_hanging():
    import os
    import select
    import signal

    render(CAM, POSES[0], tango(), SUN)  # this process has a context now
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: report what render does, then leave at once
        try:
            render(CAM, POSES[0], tango(), SUN)
            msg = "rendered"
        except RenderUnavailableError as exc:
            msg = str(exc)
        except BaseException as exc:  # noqa: BLE001 - anything else is reported to the parent
            msg = f"{type(exc).__name__}: {exc}"
        os.write(w, msg.encode()[:4000])
        os._exit(0)
    os.close(w)
    ready, _, _ = select.select([r], [], [], 60.0)
    if not ready:
        os.kill(pid, signal.SIGKILL)
    msg = os.read(r, 4096).decode() if ready else "the child hung"
    os.close(r)
    os.waitpid(pid, 0)
    assert "forked" in msg and "spawn" in msg, msg
