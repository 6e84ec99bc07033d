"""hullnav.corner_covariance (issue #23): the image covariance of cv2.cornerSubPix corners.

Checked by measurement: on synthetic anti-aliased, blurred wedge corners with known white noise, the
empirical covariance of cornerSubPix over 200 noise draws against the predicted one (trace ratio and
the mean NEES, 2 if consistent); the Förstner bound is shown to be over-confident for cornerSubPix;
rotation equivariance and the elongation along a near-straight edge; the noise estimate; the
fallback at the border and on flat patches; hostile input.  Measured figures are in docs/detect.md.
"""

from __future__ import annotations

import numpy as np
import pytest

import hullnav
from hullnav import InvalidInputError
from hullnav.image.covariance import estimate_noise

cv2 = pytest.importorskip("cv2")

CRIT = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-5)
TRUE = np.array([31.3, 32.7])


def wedge(size=64, corner=TRUE, a0=0.3, opening=np.pi / 2, lo=60.0, hi=190.0, blur=1.0, ss=8):
    """A wedge of grey level ``hi`` on ``lo`` with its tip at ``corner`` (OpenCV pixels), rendered at
    ``ss`` x ``ss`` samples per pixel (area anti-aliasing), then Gaussian-blurred (float64)."""
    ys, xs = np.mgrid[0 : size * ss, 0 : size * ss]
    x = (xs + 0.5) / ss - 0.5 - corner[0]
    y = (ys + 0.5) / ss - 0.5 - corner[1]
    inside = (np.arctan2(y, x) - a0) % (2 * np.pi) < opening
    img = np.where(inside, hi, lo).reshape(size, ss, size, ss).mean(axis=(1, 3))
    return cv2.GaussianBlur(img, (0, 0), blur) if blur > 0 else img


def monte_carlo(img0, sigma, draws=200, seed=0, model="subpix", uint8=True):
    rng = np.random.default_rng(seed)
    est, pred = [], []
    for _ in range(draws):
        im = img0 + rng.normal(0.0, sigma, img0.shape)
        im = np.clip(im.round(), 0, 255).astype(np.uint8) if uint8 else im.astype(np.float32)
        q = cv2.cornerSubPix(im, np.array([[[32.0, 33.0]]], np.float32), (7, 7), (-1, -1), CRIT).reshape(1, 2)
        est.append(q[0])
        pred.append(hullnav.corner_covariance(im, q, window=7, model=model)[0])  # sigma estimated
    est, pred = np.array(est), np.array(pred)
    emp = np.cov(est.T)
    d = est - est.mean(axis=0)
    nees = float(np.mean([di @ np.linalg.solve(P, di) for di, P in zip(d, pred)]))
    return np.trace(emp) / np.trace(pred.mean(axis=0)), nees


@pytest.mark.parametrize(
    ("opening_deg", "blur", "sigma"),
    [(90, 1.0, 2.0), (143, 0.8, 3.0), (120, 1.5, 1.0)],
)
def test_subpix_model_matches_cornersubpix_monte_carlo(opening_deg, blur, sigma):
    img0 = wedge(opening=np.radians(opening_deg), blur=blur)
    ratio, nees = monte_carlo(img0, sigma)
    # measured (docs/detect.md): trace ratio 0.80-1.14, NEES 1.74-2.27 over 20 such settings at SNR >= 40;
    # 200 draws give the trace ratio a ~10 % sampling spread, the mean NEES ~0.15
    assert 0.7 < ratio < 1.4, ratio
    assert 1.45 < nees < 2.7, nees


def test_forstner_bound_is_over_confident_for_cornersubpix():
    img0 = wedge(opening=np.radians(120), blur=1.2)
    ratio, nees = monte_carlo(img0, 2.0, draws=200, model="forstner")
    assert ratio > 2.0 and nees > 4.0, (ratio, nees)  # measured 2.3-16 (trace ratio)


def test_rotation_equivariance_and_elongation_along_an_edge():
    # a near-straight edge (166 deg wedge): the position along the edge is poorly determined
    a0, opening = 0.3, np.radians(166)
    img = np.clip(wedge(a0=a0, opening=opening, blur=1.0).round(), 0, 255).astype(np.uint8)
    q = cv2.cornerSubPix(img, np.array([[[32.0, 33.0]]], np.float32), (7, 7), (-1, -1), CRIT).reshape(1, 2)
    C = hullnav.corner_covariance(img, q, noise_sigma=2.0)[0]
    w, V = np.linalg.eigh(C)
    assert w[1] / w[0] > 8.0, w
    along = a0 + (opening - np.pi) / 2  # the mean direction of the two nearly collinear edges
    major = np.arctan2(V[1, 1], V[0, 1])
    dev = abs((major - along + np.pi / 2) % np.pi - np.pi / 2)
    assert dev < np.radians(5), np.degrees(dev)
    # a right-angle corner with its edges along the axes: equal variance along both edges
    sq = wedge(corner=(32.0, 32.0), a0=0.0, opening=np.pi / 2).astype(np.float32)
    C0 = hullnav.corner_covariance(sq, [[32.0, 32.0]], noise_sigma=2.0)[0]
    assert C0[0, 0] == pytest.approx(C0[1, 1], rel=1e-4)
    # rotating the image by 90 deg rotates the covariance: (u, v) -> (v, W - 1 - u) for np.rot90
    h, wid = img.shape
    rot = np.ascontiguousarray(np.rot90(img))
    q2 = np.array([[q[0, 1], wid - 1 - q[0, 0]]])
    C2 = hullnav.corner_covariance(rot, q2, noise_sigma=2.0)[0]
    R = np.array([[0.0, 1.0], [-1.0, 0.0]])
    np.testing.assert_allclose(C2, R @ C @ R.T, rtol=1e-4, atol=1e-9)


def test_noise_scales_the_covariance_quadratically():
    img = wedge().astype(np.float32)
    c1 = hullnav.corner_covariance(img, [TRUE], noise_sigma=1.0)
    c3 = hullnav.corner_covariance(img, [TRUE], noise_sigma=3.0)
    np.testing.assert_allclose(c3, 9.0 * c1, rtol=1e-12)


@pytest.mark.parametrize("sigma", [0.8, 2.0, 6.0])
def test_noise_estimate(sigma):
    rng = np.random.default_rng(3)
    # a scene with edges, a gradient and a black clipped background (a lit body on a black sky)
    h, w = 200, 320
    img = np.zeros((h, w))
    yy, xx = np.mgrid[0:h, 0:w]
    pts = np.array([[60, 40], [250, 30], [290, 170], [80, 160]], np.int32)
    cv2.fillPoly(img, [pts], 1.0)
    img = img * (80 + 0.4 * xx)
    cv2.rectangle(img, (120, 70), (200, 120), 200.0, -1)
    img = cv2.GaussianBlur(img, (0, 0), 1.0) + rng.normal(0, sigma, img.shape)
    u8 = np.clip(img.round(), 0, 255).astype(np.uint8)
    est = estimate_noise(u8)
    assert est == pytest.approx(np.sqrt(sigma**2 + 1 / 12), rel=0.12), est
    assert estimate_noise(img.astype(np.float32)) == pytest.approx(sigma, rel=0.12)
    assert hullnav.corner_covariance(u8, [[200.0, 120.0]], full=True).noise_sigma == pytest.approx(est)


def test_fallback_at_the_border_and_on_flat_patches():
    img = np.clip(wedge().round(), 0, 255).astype(np.uint8)
    res = hullnav.corner_covariance(img, [[31.3, 32.7], [3.0, 30.0], [60.0, 60.0], [14.0, 14.0]], window=7, full=True)
    assert res.ok.tolist() == [True, False, False, False]
    fb = np.diag([15.0**2 / 12, 15.0**2 / 12])
    for i in (1, 2):  # inside the border margin: window + 2 px
        np.testing.assert_array_equal(res.cov[i], fb)
    np.testing.assert_array_equal(res.cov[3], fb)  # a flat patch: singular tensor
    assert np.all(np.isnan(res.tensor[1])) and np.isfinite(res.tensor[3]).all()
    assert np.all(np.linalg.eigvalsh(res.cov) > 0)
    # an anisotropic window changes the fallback and the mask
    assert hullnav.corner_covariance(img, [[3.0, 30.0]], window=(5, 3))[0].diagonal().tolist() == [121 / 12, 49 / 12]
    assert hullnav.corner_covariance(img, np.empty((0, 2))).shape == (0, 2, 2)


def test_real_chessboard_view_gives_finite_covariances():
    from cpp_build import ROOT

    gray = cv2.imread(str(ROOT / "examples" / "data" / "opencv-chessboard" / "left01.jpg"), cv2.IMREAD_GRAYSCALE)
    ok, c = cv2.findChessboardCorners(gray, (9, 6))
    assert ok
    c = cv2.cornerSubPix(gray, c, (7, 7), (-1, -1), CRIT)  # (54, 1, 2) accepted as it is
    res = hullnav.corner_covariance(gray, c, window=7, full=True)
    assert res.cov.shape == (54, 2, 2) and res.ok.all()
    assert np.all(np.linalg.eigvalsh(res.cov) > 0)
    # JPEG removes the high-frequency noise: the estimate sits at the quantisation floor (docs/detect.md:
    # the white-noise covariance then under-predicts the real residuals ~50-100 x)
    assert res.noise_sigma < 1.0


@pytest.mark.parametrize(
    ("image", "uv", "kw", "match"),
    [
        (np.zeros((0, 0), np.uint8), [[1.0, 1.0]], {}, "at least 3 x 3"),
        (np.zeros((50, 50), bool), [[10.0, 10.0]], {}, "dtype"),
        (np.zeros((50, 50), np.int64), [[10.0, 10.0]], {}, "dtype"),
        (np.zeros((50, 50, 3), np.uint8), [[10.0, 10.0]], {}, "2-D"),
        ([[0, 1], [2, 3]], [[1.0, 1.0]], {}, "numpy array"),
        (np.full((50, 50), np.nan, np.float32), [[10.0, 10.0]], {}, "NaN"),
        (np.zeros((50, 50), np.uint8), [[np.nan, 10.0]], {}, "NaN"),
        (np.zeros((50, 50), np.uint8), [[10.0, 60.0]], {}, "outside"),
        (np.zeros((50, 50), np.uint8), [[-3.0, 10.0]], {}, "outside"),
        (np.zeros((50, 50), np.uint8), [[1.0, 2.0, 3.0]], {}, r"\(m, 2\)"),
        (np.zeros((50, 50), np.uint8), "ab", {}, "uv"),
        (np.zeros((50, 50), np.uint8), [[10.0, 10.0]], {"window": 0}, "window"),
        (np.zeros((50, 50), np.uint8), [[10.0, 10.0]], {"window": 2.5}, "window"),
        (np.zeros((50, 50), np.uint8), [[10.0, 10.0]], {"window": True}, "window"),
        (np.zeros((50, 50), np.uint8), [[10.0, 10.0]], {"noise_sigma": -1.0}, "noise_sigma"),
        (np.zeros((50, 50), np.uint8), [[10.0, 10.0]], {"noise_sigma": np.inf}, "noise_sigma"),
        (np.zeros((50, 50), np.uint8), [[10.0, 10.0]], {"noise_sigma": "1"}, "noise_sigma"),
        (np.zeros((50, 50), np.uint8), [[10.0, 10.0]], {"model": "harris"}, "model"),
    ],
)
def test_hostile_input(image, uv, kw, match):
    with pytest.raises(InvalidInputError, match=match):
        hullnav.corner_covariance(image, uv, **kw)
