// Binding-side glue shared by the binding files: a pose that remembers its Euler angles, and
// gathering the linearised rows of the points a call may use, with the visibility checks that
// turn into clear Python errors.  (Binding layer: std::vector and exceptions are fine here; the
// core itself uses neither.)
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "common.hpp"
#include "hullnav/core.hpp"

namespace hullnav::py {

struct PoseEx {
  Pose pose;
  Vec3 angles = Vec3::Zero();  // the paper's Euler angles, rad
  bool has_angles = false;     // false only at gimbal lock
};

inline PoseEx make_pose(const Vec3& t, const Mat3& R, const Vec3* angles) {
  PoseEx p;
  p.pose.t = t;
  p.pose.R = R;
  if (angles) {
    p.angles = *angles;
    p.has_angles = true;
  } else {
    p.has_angles = euler_paper_from_matrix(R, p.angles) == Status::ok;
  }
  return p;
}

inline void make_linearizer(const Camera& cam, const PoseEx& pose, int attitude, Linearizer& lin) {
  if (attitude != 0 && attitude != 1) throw InvalidInput("attitude must be 'euler' or 'rotvec'");
  const Attitude att = attitude == 0 ? Attitude::euler_paper : Attitude::rotvec_camera;
  const Status s = Linearizer::make(cam, pose.pose, att, pose.has_angles ? &pose.angles : nullptr, lin);
  if (s == Status::gimbal_lock)
    throw Degenerate(
        "the Euler attitude is at gimbal lock (theta = +-90 deg): its Jacobian is singular; "
        "use attitude='rotvec'");
  check(s, "pose");
}

inline const char* visibility_name(std::uint8_t v) {
  switch (v) {
    case visible: return "is visible";
    case outside_image: return "is outside the image";
    case behind: return "is behind the camera";
    default: return "is not finite";
  }
}

struct Selected {
  std::vector<double> H;            // 12 per used point
  std::vector<double> w;            // per used point (empty: unit weights)
  std::vector<double> cov;          // 4 per used point: its 2x2 covariance (empty: none)
  std::vector<std::int64_t> used;   // indices into the input of the used points
  std::vector<std::int64_t> slot;   // per input point: its row in H, or -1
  std::vector<std::uint8_t> vis;    // per input point
};

inline std::string index_list(const std::vector<std::int64_t>& v) {
  std::string s;
  for (size_t i = 0; i < v.size() && i < 8; ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  if (v.size() > 8) s += ", ... (" + std::to_string(v.size()) + " in all)";
  return s;
}

// Linearise the points a call may use. idx == nullptr (k < 0): every point; otherwise the subset.
// only_visible: drop points outside the image instead of raising. require_all == false: never
// raise for visibility, just leave such points out (slot -1).  covs (m x 4, optional): per-point 2x2
// covariances, checked (point_cov_factor) and kept for the used points.
inline void gather(const Linearizer& lin, const CArr<double, 2>& pts, const std::int64_t* idx, std::int64_t k,
                   bool only_visible, const double* sigmas, Selected& out, bool require_all = true,
                   const double* covs = nullptr) {
  const std::int64_t m = static_cast<std::int64_t>(pts.shape(0));
  const double* P = pts.data();
  out.slot.assign(m, -1);
  out.vis.assign(m, visible);
  std::vector<std::int64_t> order;
  if (idx) {
    order.assign(idx, idx + k);
    for (std::int64_t i : order)
      if (i < 0 || i >= m)
        throw InvalidInput("subset index " + std::to_string(i) + " out of range for " + std::to_string(m) + " points");
    std::vector<std::int64_t> s(order);
    std::sort(s.begin(), s.end());
    if (std::adjacent_find(s.begin(), s.end()) != s.end()) throw InvalidInput("subset has a duplicate index");
  } else {
    order.resize(m);
    for (std::int64_t i = 0; i < m; ++i) order[i] = i;
  }
  std::vector<std::int64_t> bad_finite, bad_behind, bad_outside, bad_sigma, bad_cov;
  out.H.reserve(12 * order.size());
  for (std::int64_t i : order) {
    const Vec3 p(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
    Mat26 J;
    Vec2 q;
    if (!p.allFinite()) {
      out.vis[i] = not_finite;
      bad_finite.push_back(i);
      continue;
    }
    if (lin.jacobian(p, J, q) != Status::ok) {
      out.vis[i] = behind;
      bad_behind.push_back(i);
      continue;
    }
    if (!lin.cam.in_image(q(0), q(1))) {
      out.vis[i] = outside_image;
      if (!only_visible) bad_outside.push_back(i);
      continue;
    }
    double wi = 1.0;
    if (sigmas) {
      const double s = sigmas[i];
      if (!(s > 0) || !std::isfinite(s)) {
        bad_sigma.push_back(i);
        continue;
      }
      wi = 1.0 / (s * s);
      out.w.push_back(wi);
    }
    if (covs) {
      double L[3];
      if (!point_cov_factor(covs + 4 * i, L)) {
        bad_cov.push_back(i);
        continue;
      }
      out.cov.insert(out.cov.end(), covs + 4 * i, covs + 4 * i + 4);
    }
    out.slot[i] = static_cast<std::int64_t>(out.used.size());
    out.used.push_back(i);
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 6; ++c) out.H.push_back(J(r, c));
  }
  if (!bad_finite.empty()) throw InvalidInput("points are not finite (NaN or inf): " + index_list(bad_finite));
  if (!bad_sigma.empty()) throw InvalidInput("sigma_px must be finite and > 0; bad at points " + index_list(bad_sigma));
  if (!bad_cov.empty())
    throw InvalidInput(
        "point_cov must be finite, symmetric and positive definite (eigenvalues in [1e-12, 1e12] px^2); "
        "bad at points " +
        index_list(bad_cov));
  if (!require_all) return;
  if (!bad_behind.empty()) throw VisibilityErr("points are behind the camera: " + index_list(bad_behind));
  if (!bad_outside.empty())
    throw VisibilityErr("points are outside the image: " + index_list(bad_outside) +
                        " (pass only_visible=True to leave them out)");
}

}  // namespace hullnav::py
