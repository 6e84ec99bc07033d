// hullnav — attitude: the paper's direction-cosine matrix and its derivatives.
//
// C(phi, theta, psi) is the target-to-camera DCM exactly as printed in the paper
// (a 3-2-1 sequence: C = R1(phi) R2(theta) R3(psi) with R_i the frame rotations):
//
//   [ cθcψ              cθsψ              -sθ   ]
//   [ -cφsψ + sφsθcψ    cφcψ + sφsθsψ     sφcθ  ]
//   [ sφsψ + cφsθcψ     -sφcψ + cφsθsψ    cφcθ  ]
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "status.hpp"

namespace hullnav {

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat26 = Eigen::Matrix<double, 2, 6>;

inline Mat3 euler_paper(double phi, double theta, double psi) {
  const double cf = std::cos(phi), sf = std::sin(phi);
  const double ct = std::cos(theta), st = std::sin(theta);
  const double cp = std::cos(psi), sp = std::sin(psi);
  Mat3 C;
  C << ct * cp, ct * sp, -st,                                 //
      -cf * sp + sf * st * cp, cf * cp + sf * st * sp, sf * ct,  //
      sf * sp + cf * st * cp, -sf * cp + cf * st * sp, cf * ct;
  return C;
}

// dC/dphi, dC/dtheta, dC/dpsi of the paper's matrix.
inline void euler_paper_derivatives(double phi, double theta, double psi, Mat3 d[3]) {
  const double cf = std::cos(phi), sf = std::sin(phi);
  const double ct = std::cos(theta), st = std::sin(theta);
  const double cp = std::cos(psi), sp = std::sin(psi);
  d[0] << 0.0, 0.0, 0.0,                                     //
      sf * sp + cf * st * cp, -sf * cp + cf * st * sp, cf * ct,  //
      cf * sp - sf * st * cp, -cf * cp - sf * st * sp, -sf * ct;
  d[1] << -st * cp, -st * sp, -ct,      //
      sf * ct * cp, sf * ct * sp, -sf * st,  //
      cf * ct * cp, cf * ct * sp, -cf * st;
  d[2] << -ct * sp, ct * cp, 0.0,                             //
      -cf * cp - sf * st * sp, -cf * sp + sf * st * cp, 0.0,  //
      sf * cp - cf * st * sp, sf * sp + cf * st * cp, 0.0;
}

// Angles (phi, theta, psi) of a rotation matrix in the paper's convention, theta in [-pi/2, pi/2].
// Returns gimbal_lock when cos(theta) is too small for phi and psi to be defined.
inline Status euler_paper_from_matrix(const Mat3& C, Vec3& angles) {
  const double s = -C(0, 2);
  const double st = s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s);
  const double ct = std::hypot(C(0, 0), C(0, 1));
  if (!(ct > 1e-9)) return Status::gimbal_lock;
  angles(0) = std::atan2(C(1, 2), C(2, 2));
  angles(1) = std::atan2(st, ct);
  angles(2) = std::atan2(C(0, 1), C(0, 0));
  return Status::ok;
}

inline Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v(2), v(1), v(2), 0.0, -v(0), -v(1), v(0), 0.0;
  return S;
}

// Unit quaternion (w, x, y, z), Hamilton convention, rotating target vectors into the camera frame.
inline Status matrix_from_quaternion(const double q[4], Mat3& R) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-6) return Status::invalid_input;
  const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return Status::ok;
}

// Is R a rotation matrix (orthonormal, det +1) to within tol?
inline bool is_rotation(const Mat3& R, double tol = 1e-6) {
  if (!R.allFinite()) return false;
  const double e = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  return e <= tol && std::abs(R.determinant() - 1.0) <= tol;
}

}  // namespace hullnav
