// hullnav — information matrix, covariance and dilution of precision.
//
//   A = sum_i w_i H_i^T H_i        (w_i = 1/sigma_i^2, or 1 for the plain DOP)
//   G = A^{-1};  PDOP = sqrt(G11+G22+G33), ADOP = sqrt(G44+G55+G66), GDOP = sqrt(tr G)
//
// Singularity is judged on the Jacobi-scaled matrix S = D A D (D = diag(A)^{-1/2}), whose
// reciprocal condition number is unit-independent (metres and radians mix in A).
#pragma once

#include <Eigen/Cholesky>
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

}  // namespace hullnav
