"""From an image to a pose, step by step (needs: pip install 'hullnav[vision]').

Renders scikit-image's ``astronaut`` on a 1 m plate 2.5 m in front of the paper's Table 1 camera,
matches ORB features between the flat texture (whose pixels have known target-frame coordinates)
and the rendered view, rejects the mismatches with RANSAC, selects the convex hull of the inliers
and estimates the pose from the selected points only.  ``hullnav demo`` does the same and draws
the figure; this script shows the API calls.

    python examples/image_pipeline.py
"""

import numpy as np

import hullnav
from hullnav.image import vision

cam = hullnav.Camera.from_sensor(3.8, 8.9, 1280, 768)  # f = 427 px, 1280 x 768
truth = hullnav.Pose.from_euler([0.2, -0.1, 2.5], [20.0, -15.0, 10.0], degrees=True)

# 1. The image: the textured plate warped through the camera model (plane-induced homography).
tex = vision.texture("astronaut")
image = vision.render_plate(cam, truth, tex, plate_m=1.0, rng=np.random.default_rng([0, 1]))  # as hullnav demo

# 2. Correspondences: ORB matches between the flat texture and the image.
uv_tex, uv_img, info = vision.match_features(tex, image, "orb")
points = vision.texture_to_target(uv_tex, tex.shape, plate_m=1.0)  # target frame, m (z = 0)
xy = vision.image_to_hullnav(cam, uv_img)  # px from the principal point

# 3. Outliers: RANSAC/MSAC on a homography (planar target), then LM on the inliers.
cons = hullnav.reject_outliers(cam, points, xy, threshold_px=3.0, seed=0)

# 4. Selection among the inliers, on the measured image points (DOP at the consensus pose).
sel = hullnav.select_from_image(cam, points, xy, "hull", pose=cons.pose, inliers=cons.mask)

# 5. The pose from the selected points only.
est = hullnav.estimate_pose(cam, points[sel.indices], xy[sel.indices], initial=cons.pose)

# (Steps 3-5 in one call: hullnav.pose_from_image(cam, points, xy, "hull").)
err_t = np.linalg.norm(est.pose.position - truth.position)
err_a = np.degrees(np.abs(est.pose.euler_rad - truth.euler_rad))
print(f"{len(points)} matches, {cons.n_inliers} inliers, {sel.k} selected (PDOP {sel.pdop:.4f} m/px)")
print("true      ", np.round(truth.position, 4), np.round(np.degrees(truth.euler_rad), 3))
print("estimated ", np.round(est.pose.position, 4), np.round(np.degrees(est.pose.euler_rad), 3))
print(
    f"error {100 * err_t:.2f} cm, attitude {np.round(err_a, 3)} deg; "
    f"predicted 1-sigma {100 * cons.rms_px * sel.pdop:.2f} cm"
)
