// hullnav — the measurement model: projection and its analytic Jacobian.
//
// A target-frame point S^t maps to the camera frame as S^c = C S^t + t (paper eq. 2) and to the
// image as x_p = f_x x_c / z_c, y_p = f_y y_c / z_c (the correct form of the paper's eq. 3), or,
// for a camera with skew or lens distortion, through camera.hpp's OpenCV model.
// The state is x = (t_x, t_y, t_z, a_1, a_2, a_3); the attitude coordinates a are the paper's
// Euler angles (phi, theta, psi) by default, or a small rotation vector in the camera frame
// (C' = exp([da]x) C) for users who want a singularity-free linearisation.
//
// The 2x6 Jacobian row for image coordinate x_p with respect to any state coordinate q is
//     d x_p / d q = f_x (z_c d x_c/dq - x_c d z_c/dq) / z_c^2
// with d S^c / d t = I and d S^c / d a_k = (dC/da_k) S^t; with distortion the chain rule goes
// through D = d(x, y)/d(x_n, y_n) (camera.hpp).  See docs/model.md.
#pragma once

#include <cstdint>

#include "camera.hpp"
#include "rotation.hpp"

namespace hullnav {

enum class Attitude : int { euler_paper = 0, rotvec_camera = 1 };

struct Pose {
  Mat3 R = Mat3::Identity();  // target-to-camera direction-cosine matrix
  Vec3 t = Vec3::Zero();      // target origin in the camera frame, metres
};

// Everything needed to project and linearise at one pose, precomputed once.
struct Linearizer {
  Camera cam;
  Mat3 R;
  Vec3 t;
  Mat3 dR[3];

  // Build from a pose. For the Euler parameterisation the angles are taken from `angles` when
  // given (so a pose built from angles is linearised at exactly those angles), otherwise they
  // are extracted from R.
  static Status make(const Camera& cam, const Pose& pose, Attitude att, const Vec3* angles, Linearizer& out) {
    if (!cam.valid() || !pose.t.allFinite() || !pose.R.allFinite()) return Status::invalid_input;
    out.cam = cam;
    out.R = pose.R;
    out.t = pose.t;
    if (att == Attitude::euler_paper) {
      Vec3 a;
      if (angles) {
        a = *angles;
        if (!a.allFinite()) return Status::invalid_input;
        if (std::abs(std::cos(a(1))) < 1e-9) return Status::gimbal_lock;
      } else {
        const Status s = euler_paper_from_matrix(pose.R, a);
        if (s != Status::ok) return s;
      }
      euler_paper_derivatives(a(0), a(1), a(2), out.dR);
    } else {
      for (int k = 0; k < 3; ++k) out.dR[k] = skew(Vec3::Unit(k)) * pose.R;
    }
    return Status::ok;
  }

  // Projection and visibility need no attitude chart: a linearizer in the rotation-vector chart
  // exists at every rotation (used by project(), which must not fail at theta = +-90 deg).
  static Status make_for_projection(const Camera& cam, const Pose& pose, Linearizer& out) {
    return make(cam, pose, Attitude::rotvec_camera, nullptr, out);
  }

  Vec3 to_camera(const Vec3& p) const { return R * p + t; }

  // Image coordinates (centred pixels, camera.hpp). behind_camera when z_c <= 0.
  Status project(const Vec3& p, Vec2& xy) const {
    const Vec3 s = to_camera(p);
    if (!(s(2) > 0.0)) return Status::behind_camera;
    if (cam.pinhole()) {
      xy(0) = cam.fx * s(0) / s(2);
      xy(1) = cam.fy * s(1) / s(2);
    } else {
      cam.to_pixels(s(0) / s(2), s(1) / s(2), xy(0), xy(1));
    }
    return Status::ok;
  }

  // Projection and its 2x6 Jacobian.
  Status jacobian(const Vec3& p, Mat26& H, Vec2& xy) const {
    const Vec3 s = to_camera(p);
    if (!(s(2) > 0.0)) return Status::behind_camera;
    const double iz = 1.0 / s(2);
    const double xz = s(0) * iz, yz = s(1) * iz;
    if (!cam.pinhole()) {
      // d(x, y)/dS^c = D (1/z) [1 0 -x_n; 0 1 -y_n] with D = d(x, y)/d(x_n, y_n) (camera.hpp)
      double D[4];
      cam.to_pixels(xz, yz, xy(0), xy(1), D);
      Eigen::Matrix<double, 2, 3> A;
      A << D[0] * iz, D[1] * iz, -(D[0] * xz + D[1] * yz) * iz,  //
          D[2] * iz, D[3] * iz, -(D[2] * xz + D[3] * yz) * iz;
      H.leftCols<3>() = A;
      for (int k = 0; k < 3; ++k) H.col(3 + k) = A * (dR[k] * p);
      return Status::ok;
    }
    const double ax = cam.fx * iz, ay = cam.fy * iz;
    xy(0) = ax * s(0);
    xy(1) = ay * s(1);
    // translation block: (f/z) [1 0 -x/z; 0 1 -y/z]
    H(0, 0) = ax;
    H(0, 1) = 0.0;
    H(0, 2) = -ax * xz;
    H(1, 0) = 0.0;
    H(1, 1) = ay;
    H(1, 2) = -ay * yz;
    // attitude block: (f/z) (dS/da_k - (x/z, y/z) dz/da_k)
    for (int k = 0; k < 3; ++k) {
      const Vec3 ds = dR[k] * p;
      H(0, 3 + k) = ax * (ds(0) - xz * ds(2));
      H(1, 3 + k) = ay * (ds(1) - yz * ds(2));
    }
    return Status::ok;
  }
};

// Per-point outputs of linearise_points.
enum Visibility : std::uint8_t { visible = 0, outside_image = 1, behind = 2, not_finite = 3 };

// Project and linearise m points (row-major m x 3). Writes H (m x 2 x 6, row-major), xy (m x 2)
// and vis (m). Points behind the camera get NaN coordinates and a zero Jacobian; the function
// still returns ok: visibility is reported per point for the caller to act on.
inline Status linearise_points(const Linearizer& lin, const double* pts, std::int64_t m, double* H, double* xy,
                               std::uint8_t* vis) {
  for (std::int64_t i = 0; i < m; ++i) {
    const Vec3 p(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
    double* Hi = H ? H + 12 * i : nullptr;
    if (!p.allFinite()) {
      vis[i] = not_finite;
      if (xy) xy[2 * i] = xy[2 * i + 1] = std::nan("");
      if (Hi)
        for (int j = 0; j < 12; ++j) Hi[j] = 0.0;
      continue;
    }
    Mat26 J;
    Vec2 q;
    const Status s = lin.jacobian(p, J, q);
    if (s != Status::ok) {
      vis[i] = behind;
      if (xy) xy[2 * i] = xy[2 * i + 1] = std::nan("");
      if (Hi)
        for (int j = 0; j < 12; ++j) Hi[j] = 0.0;
      continue;
    }
    vis[i] = lin.cam.in_image(q(0), q(1)) ? visible : outside_image;
    if (xy) {
      xy[2 * i] = q(0);
      xy[2 * i + 1] = q(1);
    }
    if (Hi) {
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 6; ++c) Hi[6 * r + c] = J(r, c);
    }
  }
  return Status::ok;
}

// Project m points (row-major m x 3) without a Jacobian: xy (m x 2, centred pixels; NaN behind the
// camera or not finite) and vis (m).  Depends only on the rotation, never on an attitude chart.
inline Status project_points(const Linearizer& lin, const double* pts, std::int64_t m, double* xy, std::uint8_t* vis) {
  for (std::int64_t i = 0; i < m; ++i) {
    const Vec3 p(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
    Vec2 q;
    if (!p.allFinite()) {
      vis[i] = not_finite;
      xy[2 * i] = xy[2 * i + 1] = std::nan("");
    } else if (lin.project(p, q) != Status::ok) {
      vis[i] = behind;
      xy[2 * i] = xy[2 * i + 1] = std::nan("");
    } else {
      vis[i] = lin.cam.in_image(q(0), q(1)) ? visible : outside_image;
      xy[2 * i] = q(0);
      xy[2 * i + 1] = q(1);
    }
  }
  return Status::ok;
}

}  // namespace hullnav
