// hullnav — information matrix, covariance and dilution of precision.
//
//   A = sum_i w_i H_i^T H_i        (w_i = 1/sigma_i^2, or 1 for the plain DOP)
//   G = A^{-1};  PDOP = sqrt(G11+G22+G33), ADOP = sqrt(G44+G55+G66), GDOP = sqrt(tr G)
//
// Singularity is judged on the Jacobi-scaled matrix S = D A D (D = diag(A)^{-1/2}), whose
// reciprocal condition number is unit-independent (metres and radians mix in A).
//
// Per-point image covariances (2x2, px^2, row-major c00 c01 c10 c11 per point) instead of weights:
//   C_i = L_i L_i^T (Cholesky),  U_i = L_i^{-1} H_i,  A = sum_i U_i^T U_i = sum_i H_i^T C_i^{-1} H_i
// so a covariance whitens a point's two Jacobian rows and everything downstream of the rows is
// unchanged (C_i = sigma_i^2 I gives exactly the weighted form above).  See docs/model.md.
#pragma once

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdint>

#include "rotation.hpp"
#include "status.hpp"

namespace hullnav {

// Reciprocal-condition threshold below which A is declared singular.
constexpr double kSingularRcond = 1e-12;

struct Dop {
  double pdop = 0.0, adop = 0.0, gdop = 0.0;
  double rcond = 0.0;  // of the Jacobi-scaled information matrix
};

// The accepted per-point covariance (px^2): both eigenvalues within [kPointCovMin, kPointCovMax], the
// squares of the accepted sigma range (1e-6 .. 1e6 px, hullnav.core.model.SIGMA_MIN/MAX), and the two
// off-diagonal entries equal to kPointCovSymTol relative to sqrt(c00 c11).
constexpr double kPointCovMin = 1e-12;
constexpr double kPointCovMax = 1e12;
constexpr double kPointCovSymTol = 1e-9;

// Check one 2x2 covariance c (row-major, 4 doubles) and factor it: C = L L^T with
// L = [L[0] 0; L[1] L[2]] (the symmetric part of c).  False when c is not finite, not symmetric, not
// positive definite or outside the accepted range (L is then the identity's factor).
inline bool point_cov_factor(const double* c, double L[3]) {
  L[0] = 1.0;
  L[1] = 0.0;
  L[2] = 1.0;
  const double a = c[0], d = c[3];
  if (!(std::isfinite(a) && std::isfinite(c[1]) && std::isfinite(c[2]) && std::isfinite(d))) return false;
  if (!(a > 0.0 && d > 0.0)) return false;
  if (!(std::abs(c[1] - c[2]) <= kPointCovSymTol * std::sqrt(a) * std::sqrt(d))) return false;
  const double b = 0.5 * (c[1] + c[2]);
  const double det = a * d - b * b;
  if (!(det > 0.0) || !std::isfinite(det)) return false;
  const double lmax = 0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  const double lmin = det / lmax;
  if (!(lmin >= kPointCovMin && lmax <= kPointCovMax)) return false;
  L[0] = std::sqrt(a);
  L[1] = b / L[0];
  L[2] = std::sqrt(det / a);
  return true;
}

// y = L^{-1} (x0, x1): the whitening of one residual (L from point_cov_factor).
inline void whiten2(const double L[3], double x0, double x1, double& y0, double& y1) {
  y0 = x0 / L[0];
  y1 = (x1 - L[1] * y0) / L[2];
}

// U_i = L^{-1} H_i: both Jacobian rows of a point (12 doubles, two rows of six) whitened.
inline void whiten_rows(const double L[3], const double* Hi, double* Ui) {
  for (int c = 0; c < 6; ++c) whiten2(L, Hi[c], Hi[6 + c], Ui[c], Ui[6 + c]);
}

// A += w * (H_i^T H_i), H_i given as 12 doubles (two rows of six). Upper triangle only.
inline void accumulate_upper(Mat6& A, const double* Hi, double w) {
  const double* a = Hi;
  const double* b = Hi + 6;
  for (int r = 0; r < 6; ++r) {
    const double ar = w * a[r], br = w * b[r];
    for (int c = r; c < 6; ++c) A(r, c) += ar * a[c] + br * b[c];
  }
}

inline void symmetrize_from_upper(Mat6& A) {
  for (int r = 1; r < 6; ++r)
    for (int c = 0; c < r; ++c) A(r, c) = A(c, r);
}

// Information matrix of a subset (idx == nullptr: points 0..k-1). w == nullptr: unit weights.
inline Status information(const double* H, const double* w, const std::int64_t* idx, std::int64_t k, std::int64_t m,
                          Mat6& A) {
  A.setZero();
  for (std::int64_t j = 0; j < k; ++j) {
    const std::int64_t i = idx ? idx[j] : j;
    if (i < 0 || i >= m) return Status::invalid_input;
    accumulate_upper(A, H + 12 * i, w ? w[i] : 1.0);
  }
  symmetrize_from_upper(A);
  return Status::ok;
}

// Information matrix of a subset with per-point covariances cov (m x 4, px^2): sum H_i^T C_i^{-1} H_i.
// invalid_input for an index out of range or a covariance point_cov_factor refuses.
inline Status information_cov(const double* H, const double* cov, const std::int64_t* idx, std::int64_t k,
                              std::int64_t m, Mat6& A) {
  A.setZero();
  for (std::int64_t j = 0; j < k; ++j) {
    const std::int64_t i = idx ? idx[j] : j;
    if (i < 0 || i >= m) return Status::invalid_input;
    double L[3], U[12];
    if (!point_cov_factor(cov + 4 * i, L)) return Status::invalid_input;
    whiten_rows(L, H + 12 * i, U);
    accumulate_upper(A, U, 1.0);
  }
  symmetrize_from_upper(A);
  return Status::ok;
}

// G = A^{-1} with a singularity check. rcond receives the scaled reciprocal condition estimate.
inline Status invert_information(const Mat6& A, Mat6& G, double* rcond = nullptr) {
  if (!A.allFinite()) return Status::invalid_input;
  Vec6 d;
  for (int i = 0; i < 6; ++i) {
    if (!(A(i, i) > 0.0)) {
      if (rcond) *rcond = 0.0;
      return Status::singular;
    }
    d(i) = 1.0 / std::sqrt(A(i, i));
  }
  const Mat6 S = d.asDiagonal() * A * d.asDiagonal();
  Eigen::LLT<Mat6> llt(S);
  if (llt.info() != Eigen::Success) {
    if (rcond) *rcond = 0.0;
    return Status::singular;
  }
  const double rc = llt.rcond();
  if (rcond) *rcond = rc;
  if (!(rc > kSingularRcond)) return Status::singular;
  G = d.asDiagonal() * llt.solve(Mat6::Identity()) * d.asDiagonal();
  return Status::ok;
}

inline void dop_from_covariance(const Mat6& G, Dop& out) {
  const double p = G(0, 0) + G(1, 1) + G(2, 2);
  const double a = G(3, 3) + G(4, 4) + G(5, 5);
  out.pdop = std::sqrt(p);
  out.adop = std::sqrt(a);
  out.gdop = std::sqrt(p + a);
}

// DOP of a subset of linearised points. Needs at least min_points points.
inline Status dop_of_subset(const double* H, const double* w, const std::int64_t* idx, std::int64_t k, std::int64_t m,
                            Dop& out, Mat6& G, std::int64_t min_points = 4) {
  if (k < min_points) return Status::too_few_points;
  Mat6 A;
  Status s = information(H, w, idx, k, m, A);
  if (s != Status::ok) return s;
  s = invert_information(A, G, &out.rcond);
  if (s != Status::ok) return s;
  dop_from_covariance(G, out);
  return Status::ok;
}

// DOP of a subset with per-point covariances cov (m x 4, px^2): G = (sum H_i^T C_i^{-1} H_i)^{-1}.
inline Status dop_of_subset_cov(const double* H, const double* cov, const std::int64_t* idx, std::int64_t k,
                                std::int64_t m, Dop& out, Mat6& G, std::int64_t min_points = 4) {
  if (k < min_points) return Status::too_few_points;
  Mat6 A;
  Status s = information_cov(H, cov, idx, k, m, A);
  if (s != Status::ok) return s;
  s = invert_information(A, G, &out.rcond);
  if (s != Status::ok) return s;
  dop_from_covariance(G, out);
  return Status::ok;
}

}  // namespace hullnav
