"""hullnav in a page: model, DOP, selection, certificate, pose estimation (the README's example)."""

import numpy as np

import hullnav

camera = hullnav.Camera.paper()  # Table 1: 3.8 mm, 8.9 µm, 1280×768
pose = hullnav.Pose.from_euler([0.5, 1.0, 10.0], [30, 10, 25], degrees=True)  # position (m), (φ, θ, ψ)
rng = np.random.default_rng([0, 2019])
points = rng.uniform(-0.5, 0.5, size=(40, 2))  # a 1 m × 1 m planar target (z = 0)

proj = hullnav.project(camera, pose, points)  # px from the principal point + visibility
H = hullnav.jacobian(camera, pose, points)  # (40, 2, 6): columns t_x t_y t_z φ θ ψ
d = hullnav.dop(camera, pose, points, sigma_px=0.5)
print(f"all {len(points)} points: PDOP {d.pdop:.4f} m/px, ADOP {d.adop:.4f} rad/px")

for method in ("hull", "exchange", "optimal"):  # the paper's hull, then beyond it
    s = hullnav.select(camera, pose, points, method=method, certify=True)
    print(
        f"{method:9s} k={s.k:2d} PDOP {s.pdop:.4f}  gap to the proven bound <= {100 * s.gap:.2f} %"
        f"  ({s.seconds * 1e6:.0f} µs)"
    )

best = hullnav.select(camera, pose, points, method="exchange", criterion="gdop")
noisy = proj.xy[best.indices] + rng.normal(0.0, 0.5, (best.k, 2))
est = hullnav.estimate_pose(camera, points[best.indices], noisy, sigma_px=0.5)
err = np.linalg.norm(est.pose.position - pose.position)
print(
    f"pose from {best.k} points: position error {err:.3f} m "
    f"(predicted 1-sigma {np.sqrt(np.trace(est.covariance[:3, :3])):.3f} m)"
)
