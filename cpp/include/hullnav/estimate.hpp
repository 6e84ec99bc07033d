// hullnav — pose estimation from 2-D/3-D correspondences on the paper's model.
//
// Initialisation without a guess: SQPnP (sqpnp.hpp; Terzakis & Lourakis, ECCV 2020), a globally
// optimal solver of the depth-weighted algebraic error, planar or not (docs/cold_start.md).  The
// linear starts remain as fallbacks when SQPnP gives no start that converges:
//   * planar targets (all points on one plane, any plane): normalised DLT homography
//     (Hartley normalisation, 9x9 normal equations) decomposed as H ~ [r1 r2 t];
//   * general targets (>= 6 points): normalised DLT of the 3x4 projection [R | t] (12x12 normal
//     equations), R made orthonormal by SVD.
// Refinement: Levenberg–Marquardt on the reprojection error with the analytic Jacobian, the
// attitude updated multiplicatively (C <- exp([da]x) C, the rotvec chart of model.hpp), so the
// iteration has no gimbal lock; the covariance is then reported in the caller's chart.
// The planar two-fold ambiguity: the second candidate starts from the first with the plane
// normal mirrored about the line of sight, and is refined the same way.
//
// Everything uses fixed-size Eigen types: no heap allocation, no exceptions.
#pragma once

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <cstdint>

#include "dop.hpp"
#include "model.hpp"
#include "sqpnp.hpp"

namespace hullnav {

struct EstimateOptions {
  int max_iterations = 50;
  double tolerance = 1e-12;        // relative step / cost change that ends the iteration
  Attitude covariance_chart = Attitude::euler_paper;
};

struct Estimate {
  Pose pose;
  Mat6 G = Mat6::Zero();           // (H^T W H)^{-1} at the solution, in covariance_chart
  double rms = 0.0;                // reprojection RMS over all coordinates, px
  double cost = 0.0;               // sum of weighted squared residuals
  int iterations = 0;
  bool converged = false;
  Attitude chart = Attitude::euler_paper;  // the chart G is in: covariance_chart, or rotvec when the
                                           // Euler chart is singular at the solution (gimbal lock)
  int candidate = 0;  // which start won (estimate_pose: 4 the SQPnP start, 5 its mirror
                      // (planar or nearly planar targets), 6 another SQPnP minimum; the fallbacks:
                      // 0 the DLT/homography start, 1 its planar mirror, 2 the plane-fit
                      // homography, 3 its mirror; -1 the caller's initial pose)
};

inline Mat3 rodrigues(const Vec3& w) {
  const double th = w.norm();
  const Mat3 K = skew(w);
  if (th < 1e-12) return Mat3::Identity() + K + 0.5 * K * K;
  return Mat3::Identity() + (std::sin(th) / th) * K + ((1.0 - std::cos(th)) / (th * th)) * K * K;
}

inline Mat3 nearest_rotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 R = U * V.transpose();
  if (R.determinant() < 0) {
    U.col(2) *= -1.0;
    R = U * V.transpose();
  }
  return R;
}

// Plane fit: centroid c and an orthonormal frame B (columns e1, e2, n). planar == true when the
// points' spread along n is below tol times their spread in the plane.
inline void plane_frame(const double* P, std::int64_t m, Vec3& c, Mat3& B, bool& planar, double tol = 1e-6) {
  c.setZero();
  for (std::int64_t i = 0; i < m; ++i) c += Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
  c /= static_cast<double>(m);
  Mat3 S = Mat3::Zero();
  for (std::int64_t i = 0; i < m; ++i) {
    const Vec3 d = Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]) - c;
    S += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(S);
  const Vec3 ev = es.eigenvalues();  // ascending
  B.col(0) = es.eigenvectors().col(2);
  B.col(1) = es.eigenvectors().col(1);
  B.col(2) = B.col(0).cross(B.col(1));
  planar = ev(0) <= tol * tol * ev(2) || ev(2) == 0.0;
}

// Planar initialisation. Q: local plane coordinates (m x 2), uv: normalised image coordinates.
inline Status init_homography(const double* Q, const double* uv, std::int64_t m, Mat3& R, Vec3& t) {
  if (m < 4) return Status::too_few_points;
  // Hartley normalisation of both point sets.
  Vec2 cq = Vec2::Zero(), cu = Vec2::Zero();
  for (std::int64_t i = 0; i < m; ++i) {
    cq += Vec2(Q[2 * i], Q[2 * i + 1]);
    cu += Vec2(uv[2 * i], uv[2 * i + 1]);
  }
  cq /= double(m);
  cu /= double(m);
  double sq = 0, su = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    sq += (Vec2(Q[2 * i], Q[2 * i + 1]) - cq).norm();
    su += (Vec2(uv[2 * i], uv[2 * i + 1]) - cu).norm();
  }
  if (!(sq > 0) || !(su > 0)) return Status::singular;
  sq = std::sqrt(2.0) * double(m) / sq;
  su = std::sqrt(2.0) * double(m) / su;
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::int64_t i = 0; i < m; ++i) {
    const double X = sq * (Q[2 * i] - cq(0)), Y = sq * (Q[2 * i + 1] - cq(1));
    const double u = su * (uv[2 * i] - cu(0)), v = su * (uv[2 * i + 1] - cu(1));
    Eigen::Matrix<double, 9, 1> a, b;
    a << X, Y, 1, 0, 0, 0, -u * X, -u * Y, -u;
    b << 0, 0, 0, X, Y, 1, -v * X, -v * Y, -v;
    AtA.noalias() += a * a.transpose() + b * b.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(AtA);
  if (es.info() != Eigen::Success) return Status::singular;
  const double e0 = es.eigenvalues()(0), e1 = es.eigenvalues()(1);
  if (!(e1 > 1e-12 * es.eigenvalues()(8)) || !(e0 < e1)) return Status::singular;
  const Eigen::Matrix<double, 9, 1> h = es.eigenvectors().col(0);
  Mat3 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Mat3 Tq, Tu_inv;
  Tq << sq, 0, -sq * cq(0), 0, sq, -sq * cq(1), 0, 0, 1;
  Tu_inv << 1 / su, 0, cu(0), 0, 1 / su, cu(1), 0, 0, 1;
  Mat3 H = Tu_inv * Hn * Tq;
  const double n1 = H.col(0).norm(), n2 = H.col(1).norm();
  if (!(n1 > 0) || !(n2 > 0)) return Status::singular;
  double lam = 2.0 / (n1 + n2);
  if (H(2, 2) * lam < 0) lam = -lam;  // the plane origin's depth t_z must be positive
  const Vec3 r1 = lam * H.col(0), r2 = lam * H.col(1);
  Mat3 M;
  M.col(0) = r1;
  M.col(1) = r2;
  M.col(2) = r1.cross(r2);
  R = nearest_rotation(M);
  t = lam * H.col(2);
  return R.allFinite() && t.allFinite() ? Status::ok : Status::singular;
}

// General initialisation: DLT of [R | t] from >= 6 non-coplanar points.
inline Status init_dlt(const double* P, const double* uv, std::int64_t m, Mat3& R, Vec3& t) {
  if (m < 6) return Status::too_few_points;
  Vec3 c = Vec3::Zero();
  Vec2 cu = Vec2::Zero();
  for (std::int64_t i = 0; i < m; ++i) {
    c += Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
    cu += Vec2(uv[2 * i], uv[2 * i + 1]);
  }
  c /= double(m);
  cu /= double(m);
  double s3 = 0, su = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    s3 += (Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]) - c).norm();
    su += (Vec2(uv[2 * i], uv[2 * i + 1]) - cu).norm();
  }
  if (!(s3 > 0) || !(su > 0)) return Status::singular;
  s3 = std::sqrt(3.0) * double(m) / s3;
  su = std::sqrt(2.0) * double(m) / su;
  using Mat12 = Eigen::Matrix<double, 12, 12>;
  using Vec12 = Eigen::Matrix<double, 12, 1>;
  Mat12 AtA = Mat12::Zero();
  for (std::int64_t i = 0; i < m; ++i) {
    const double X = s3 * (P[3 * i] - c(0)), Y = s3 * (P[3 * i + 1] - c(1)), Z = s3 * (P[3 * i + 2] - c(2));
    const double u = su * (uv[2 * i] - cu(0)), v = su * (uv[2 * i + 1] - cu(1));
    Vec12 a, b;
    a << X, Y, Z, 1, 0, 0, 0, 0, -u * X, -u * Y, -u * Z, -u;
    b << 0, 0, 0, 0, X, Y, Z, 1, -v * X, -v * Y, -v * Z, -v;
    AtA.noalias() += a * a.transpose() + b * b.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat12> es(AtA);
  if (es.info() != Eigen::Success) return Status::singular;
  if (!(es.eigenvalues()(1) > 1e-12 * es.eigenvalues()(11))) return Status::singular;
  const Vec12 p = es.eigenvectors().col(0);
  Eigen::Matrix<double, 3, 4> Pn;
  Pn << p(0), p(1), p(2), p(3), p(4), p(5), p(6), p(7), p(8), p(9), p(10), p(11);
  Eigen::Matrix<double, 4, 4> T3 = Eigen::Matrix<double, 4, 4>::Identity();
  T3.topLeftCorner<3, 3>() *= s3;
  T3.topRightCorner<3, 1>() = -s3 * c;
  Mat3 Tu_inv;
  Tu_inv << 1 / su, 0, cu(0), 0, 1 / su, cu(1), 0, 0, 1;
  Eigen::Matrix<double, 3, 4> Pm = Tu_inv * Pn * T3;
  Mat3 M = Pm.leftCols<3>();
  double det = M.determinant();
  if (!std::isfinite(det) || det == 0.0) return Status::singular;
  if (det < 0) {
    Pm = -Pm;
    M = -M;
  }
  const double scale = std::cbrt(std::abs(M.determinant()));
  R = nearest_rotation(M / scale);
  t = Pm.col(3) / scale;
  return R.allFinite() && t.allFinite() ? Status::ok : Status::singular;
}

// The image noise of a fit: unit weights (both nullptr), weights w_i = 1/sigma_i^2 (m), or per-point
// 2x2 covariances (m x 4, row-major, px^2), whitened by their Cholesky factors (dop.hpp): the
// residual r_i and the Jacobian J_i become L_i^{-1} r_i and L_i^{-1} J_i, so the cost is
// sum r_i^T C_i^{-1} r_i and the covariance (H^T W H)^{-1} with W = blockdiag(C_i^{-1}).
struct PointNoise {
  const double* w = nullptr;
  const double* cov = nullptr;
};

// One point's weighted squared residual (the covariance was checked by estimate_pose).
inline double noise_cost(const PointNoise& nz, std::int64_t i, double ex, double ey) {
  if (!nz.cov) return (nz.w ? nz.w[i] : 1.0) * (ex * ex + ey * ey);
  double L[3], y0, y1;
  point_cov_factor(nz.cov + 4 * i, L);
  whiten2(L, ex, ey, y0, y1);
  return y0 * y0 + y1 * y1;
}

// A += J^T W_i J and (g != nullptr) g += J^T W_i r for one point.
inline void noise_accumulate(const PointNoise& nz, std::int64_t i, const Mat26& J, const Vec2& r, Mat6& A, Vec6* g) {
  if (!nz.cov) {
    const double wi = nz.w ? nz.w[i] : 1.0;
    A.noalias() += wi * J.transpose() * J;
    if (g) g->noalias() += wi * J.transpose() * r;
    return;
  }
  double L[3];
  point_cov_factor(nz.cov + 4 * i, L);
  Mat26 Jw;
  Vec2 rw;
  for (int c = 0; c < 6; ++c) whiten2(L, J(0, c), J(1, c), Jw(0, c), Jw(1, c));
  whiten2(L, r(0), r(1), rw(0), rw(1));
  A.noalias() += Jw.transpose() * Jw;
  if (g) g->noalias() += Jw.transpose() * rw;
}

// Weighted reprojection cost at (R, t). Returns behind_camera if a point has z_c <= 0.
inline Status reprojection_cost(const Camera& cam, const Mat3& R, const Vec3& t, const double* P, const double* xy,
                                const PointNoise& nz, std::int64_t m, double& cost) {
  cost = 0.0;
  for (std::int64_t i = 0; i < m; ++i) {
    const Vec3 s = R * Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]) + t;
    if (!(s(2) > 0.0)) return Status::behind_camera;
    double px, py;
    if (cam.pinhole()) {
      px = cam.fx * s(0) / s(2);
      py = cam.fy * s(1) / s(2);
    } else {
      cam.to_pixels(s(0) / s(2), s(1) / s(2), px, py);
    }
    const double ex = xy[2 * i] - px, ey = xy[2 * i + 1] - py;
    cost += noise_cost(nz, i, ex, ey);
  }
  return Status::ok;
}

inline Status reprojection_cost(const Camera& cam, const Mat3& R, const Vec3& t, const double* P, const double* xy,
                                const double* w, std::int64_t m, double& cost) {
  return reprojection_cost(cam, R, t, P, xy, PointNoise{w, nullptr}, m, cost);
}

// (H^T W H)^{-1} at (R, t) in the chart `att`.
inline Status covariance_at(const Camera& cam, const Mat3& R, const Vec3& t, const double* P, const PointNoise& nz,
                            std::int64_t m, Attitude att, Mat6& G) {
  Pose pose;
  pose.R = R;
  pose.t = t;
  Linearizer lin;
  Status s = Linearizer::make(cam, pose, att, nullptr, lin);
  if (s != Status::ok) return s;
  Mat6 A = Mat6::Zero();
  for (std::int64_t i = 0; i < m; ++i) {
    Mat26 J;
    Vec2 q;
    if (lin.jacobian(Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]), J, q) != Status::ok) return Status::behind_camera;
    noise_accumulate(nz, i, J, q, A, nullptr);
  }
  return invert_information(A, G);
}

inline Status covariance_at(const Camera& cam, const Mat3& R, const Vec3& t, const double* P, const double* w,
                            std::int64_t m, Attitude att, Mat6& G) {
  return covariance_at(cam, R, t, P, PointNoise{w, nullptr}, m, att, G);
}

// Chirality repair of a start: when (R, t) puts a point on or behind the camera plane, move the
// target back along the optical axis until the nearest point is in front by a margin (a tenth of
// the target's extent, at least 1e-6 of the distance).  LM then pulls it back in.
inline void push_in_front(const double* P, std::int64_t m, const Vec3& centroid, Mat3& R, Vec3& t) {
  double zmin = INFINITY, ext = 0.0;
  for (std::int64_t i = 0; i < m; ++i) {
    const Vec3 p(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
    const double z = (R * p + t)(2);
    zmin = z < zmin ? z : zmin;
    const double e = (p - centroid).norm();
    ext = e > ext ? e : ext;
  }
  if (zmin > 0.0) return;
  const double margin = std::max(0.1 * ext, 1e-6 * (t.norm() + ext)) + 1e-12;
  t(2) += margin - zmin;
}

// The normal equations A = J^T W J, g = J^T W r and the cost at (R, t) in one pass (rotvec chart);
// behind_camera if a point has z_c <= 0.
inline Status normal_equations(const Camera& cam, const Mat3& R, const Vec3& t, const double* P, const double* xy,
                               const PointNoise& w, std::int64_t m, Mat6& A, Vec6& g, double& cost) {
  Pose pose;
  pose.R = R;
  pose.t = t;
  Linearizer lin;
  const Status s = Linearizer::make(cam, pose, Attitude::rotvec_camera, nullptr, lin);
  if (s != Status::ok) return s;
  A.setZero();
  g.setZero();
  cost = 0.0;
  for (std::int64_t i = 0; i < m; ++i) {
    Mat26 J;
    Vec2 q;
    if (lin.jacobian(Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]), J, q) != Status::ok) return Status::behind_camera;
    const Vec2 r(xy[2 * i] - q(0), xy[2 * i + 1] - q(1));
    noise_accumulate(w, i, J, r, A, &g);
    cost += noise_cost(w, i, r(0), r(1));
  }
  return Status::ok;
}

// Levenberg–Marquardt refinement from (R, t) in `out.pose`.  The first trial step of an iteration
// is evaluated with its normal equations in the same pass (normal_equations: an accepted step then
// costs one pass over the points, not two); after a rejection the trials cost only the cost
// (reprojection_cost).  A rejected step whose predicted decrease is below the tolerance ends the
// iteration: the start is a minimum to within rounding.
inline Status refine_pose(const Camera& cam, const double* P, const double* xy, const PointNoise& w, std::int64_t m,
                          const EstimateOptions& opt, Estimate& out) {
  Mat3 R = out.pose.R;
  Vec3 t = out.pose.t;
  double cost;
  Mat6 A;
  Vec6 g;
  Status s = normal_equations(cam, R, t, P, xy, w, m, A, g, cost);
  if (s != Status::ok) return s;
  double lambda = 1e-3;
  out.converged = false;
  int it = 0;
  bool stale = false;  // A, g not yet evaluated at (R, t)
  for (; it < opt.max_iterations; ++it) {
    if (stale) {
      double c2;
      s = normal_equations(cam, R, t, P, xy, w, m, A, g, c2);
      if (s != Status::ok) return s;
      stale = false;
    }
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Mat6 Ad = A;
      for (int k = 0; k < 6; ++k) Ad(k, k) += lambda * (A(k, k) > 0 ? A(k, k) : 1.0);
      Eigen::LDLT<Mat6> ldlt(Ad);
      if (ldlt.info() != Eigen::Success) return Status::singular;
      const Vec6 dx = ldlt.solve(g);
      if (!dx.allFinite()) return Status::singular;
      const Mat3 Rn = nearest_rotation(rodrigues(dx.tail<3>()) * R);
      const Vec3 tn = t + dx.head<3>();
      double cn;
      Mat6 An;
      Vec6 gn;
      const bool fused = tries == 0;
      const Status sn = fused ? normal_equations(cam, Rn, tn, P, xy, w, m, An, gn, cn)
                              : reprojection_cost(cam, Rn, tn, P, xy, w, m, cn);
      if (sn == Status::ok && cn <= cost) {
        const double dcost = cost - cn;
        const double step = dx.head<3>().norm() / (1.0 + t.norm()) + dx.tail<3>().norm();
        R = Rn;
        t = tn;
        cost = cn;
        if (fused) {
          A = An;
          g = gn;
        } else {
          stale = true;
        }
        lambda = lambda * 0.2 > 1e-12 ? lambda * 0.2 : 1e-12;
        improved = true;
        if (step < opt.tolerance * 1e3 || dcost <= opt.tolerance * (cost + 1e-300)) {
          out.converged = true;
        }
      } else {
        // the Gauss-Newton model's decrease for this step: 2 g.dx - dx^T A dx
        const double pred = 2.0 * g.dot(dx) - dx.dot(A * dx);
        if (pred <= opt.tolerance * (cost + 1e-300)) break;  // nothing left to gain: at a minimum
        lambda *= 10.0;
      }
    }
    if (!improved) {
      // No descent direction left: at a minimum to within rounding.
      out.converged = true;
    }
    if (out.converged) {
      ++it;
      break;
    }
  }
  out.iterations = it;
  out.pose.R = R;
  out.pose.t = t;
  out.cost = cost;
  out.rms = std::sqrt(cost / (2.0 * double(m)));
  // covariance at the solution in the requested chart; where the Euler chart is singular (gimbal
  // lock, or H^T H singular only in that chart) the rotation-vector chart, which has no singularity
  s = covariance_at(cam, R, t, P, w, m, opt.covariance_chart, out.G);
  out.chart = opt.covariance_chart;
  if (s != Status::ok && opt.covariance_chart == Attitude::euler_paper) {
    s = covariance_at(cam, R, t, P, w, m, Attitude::rotvec_camera, out.G);
    out.chart = Attitude::rotvec_camera;
  }
  if (s != Status::ok) return s;
  return out.converged ? Status::ok : Status::not_converged;
}

inline Status refine_pose(const Camera& cam, const double* P, const double* xy, const double* w, std::int64_t m,
                          const EstimateOptions& opt, Estimate& out) {
  return refine_pose(cam, P, xy, PointNoise{w, nullptr}, m, opt, out);
}

// Second candidate of the planar two-fold ambiguity: mirror the plane normal about the line of
// sight to the plane's centroid and rotate the pose about that centroid accordingly.
inline void planar_flip(const Pose& p, const Vec3& centroid, const Vec3& normal_t, Pose& q) {
  const Vec3 cc = p.R * centroid + p.t;  // centroid in the camera frame
  const Vec3 l = cc.normalized();
  const Vec3 n = p.R * normal_t;
  const Vec3 n2 = 2.0 * n.dot(l) * l - n;
  Vec3 axis = n.cross(n2);
  const double sa = axis.norm(), ca = n.dot(n2);
  Mat3 Rot = Mat3::Identity();
  if (sa > 1e-12) Rot = rodrigues(axis / sa * std::atan2(sa, ca));
  q.R = Rot * p.R;
  q.t = cc - q.R * centroid;
}

// Refine one start and keep it when it beats `best` (lower cost; a converged result beats one
// that is not).  Returns the refinement's status.
inline Status try_candidate(const Camera& cam, const double* P, const double* xy, const PointNoise& w, std::int64_t m,
                            const EstimateOptions& opt, const Pose& start, int id, Estimate& best, bool& have,
                            Estimate* runner_up, Pose* refined = nullptr) {
  Estimate e;
  e.pose = start;
  const Status s = refine_pose(cam, P, xy, w, m, opt, e);
  if (s != Status::ok && s != Status::not_converged) return s;
  if (refined) *refined = e.pose;
  e.candidate = id;
  const bool better =
      !have || (e.converged && !best.converged) || (e.converged == best.converged && e.cost < best.cost);
  if (better) {
    if (have && runner_up) *runner_up = best;
    best = e;
    have = true;
  } else if (runner_up && (runner_up->iterations < 0 || e.cost < runner_up->cost)) {
    *runner_up = e;
  }
  return s;
}

// Homography start for a (near-)planar point set: local plane coordinates from the frame (c, B).
inline Status init_planar(const Camera&, const double* P, const double* uv, std::int64_t m, const Vec3& c,
                          const Mat3& B, double* Q, Mat3& R, Vec3& t) {
  for (std::int64_t i = 0; i < m; ++i) {
    const Vec3 d = B.transpose() * (Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]) - c);
    Q[2 * i] = d(0);
    Q[2 * i + 1] = d(1);
  }
  Mat3 Rl;
  Vec3 tl;
  const Status s = init_homography(Q, uv, m, Rl, tl);
  if (s != Status::ok) return s;
  // local frame -> target frame: S^c = Rl B^T (S^t - c) + tl
  R = Rl * B.transpose();
  if (R.determinant() < 0) return Status::singular;
  t = tl - R * c;
  return Status::ok;
}

// A result worth returning: huge (finite) coordinates can overflow the projection or the cost.
inline bool finite_estimate(const Estimate& e) {
  return std::isfinite(e.cost) && std::isfinite(e.rms) && e.pose.R.allFinite() && e.pose.t.allFinite() &&
         e.G.allFinite();
}

// The inputs of estimate_pose: finite points and image points, weights finite > 0, covariances that
// point_cov_factor accepts, not both weights and covariances, a valid camera.
inline Status check_estimate_inputs(const Camera& cam, const double* P, const double* xy, const PointNoise& nz,
                                    std::int64_t m) {
  for (std::int64_t i = 0; i < 3 * m; ++i)
    if (!std::isfinite(P[i])) return Status::invalid_input;
  for (std::int64_t i = 0; i < 2 * m; ++i)
    if (!std::isfinite(xy[i])) return Status::invalid_input;
  if (nz.w && nz.cov) return Status::invalid_input;
  if (nz.w)
    for (std::int64_t i = 0; i < m; ++i)
      if (!(nz.w[i] > 0.0) || !std::isfinite(nz.w[i])) return Status::invalid_input;  // weights: finite > 0
  if (nz.cov)
    for (std::int64_t i = 0; i < m; ++i) {
      double L[3];
      if (!point_cov_factor(nz.cov + 4 * i, L)) return Status::invalid_input;
    }
  if (!cam.valid()) return Status::invalid_input;
  return Status::ok;
}

// Full estimate (documented at the overload with weights below), with the image noise as a PointNoise:
// weights or per-point covariances (m x 4, px^2, of the centred pixels xy).
inline Status estimate_pose(const Camera& cam, const double* P, const double* xy, const PointNoise& w, std::int64_t m,
                            bool use_initial, const EstimateOptions& opt, Estimate& best, Estimate* second,
                            double* work /* 4*m doubles */) {
  if (m < (use_initial ? 3 : 4)) return Status::too_few_points;
  const Status chk = check_estimate_inputs(cam, P, xy, w, m);
  if (chk != Status::ok) return chk;
  Vec3 c;
  Mat3 B;
  bool planar;
  plane_frame(P, m, c, B, planar);
  if (second) second->iterations = -1;
  if (use_initial) {
    Estimate e;
    e.pose = best.pose;
    const Status s = refine_pose(cam, P, xy, w, m, opt, e);
    if (s != Status::ok && s != Status::not_converged) return s;
    e.candidate = -1;
    best = e;
    if (planar && second && m >= 4) {  // the other branch of the planar ambiguity, on request
      Pose q;
      planar_flip(best.pose, c, B.col(2), q);
      second->pose = q;
      const Status s2 = refine_pose(cam, P, xy, w, m, opt, *second);
      if (s2 != Status::ok && s2 != Status::not_converged) {
        second->iterations = -1;
      } else if (second->cost < best.cost) {
        const Estimate tmp = best;
        best = *second;
        *second = tmp;
      }
    }
    if (!finite_estimate(best)) return Status::invalid_input;
    return best.converged ? Status::ok : Status::not_converged;
  }
  double* uv = work;
  double* Q = work + 2 * m;
  for (std::int64_t i = 0; i < m; ++i)
    if (!cam.undistort(xy[2 * i], xy[2 * i + 1], uv[2 * i], uv[2 * i + 1])) return Status::invalid_input;
  if (!planar && m < 6) return Status::too_few_points;
  // near-planarity of a general target: spread along the plane normal vs. in the plane
  double thin = 0.0;
  {
    double sn = 0.0, s1 = 0.0;
    for (std::int64_t i = 0; i < m; ++i) {
      const Vec3 d = B.transpose() * (Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]) - c);
      sn += d(2) * d(2);
      s1 += d(0) * d(0);
    }
    thin = s1 > 0 ? std::sqrt(sn / s1) : 0.0;
  }
  bool have = false;
  Status last = Status::singular;
  Estimate runner;
  runner.iterations = -1;
  Estimate* ru = planar ? &runner : nullptr;
  auto run = [&](const Mat3& R0, const Vec3& t0, int id) {
    Pose p0, r0;
    p0.R = R0;
    p0.t = t0;
    push_in_front(P, m, c, p0.R, p0.t);
    const Status s = try_candidate(cam, P, xy, w, m, opt, p0, id, best, have, ru, &r0);
    if (s != Status::ok && s != Status::not_converged) {
      last = s;
      r0 = p0;
    }
    // the mirrored candidate of the refined pose (the planar two-fold ambiguity)
    Pose q;
    planar_flip(r0, c, B.col(2), q);
    push_in_front(P, m, c, q.R, q.t);
    const Status s2 = try_candidate(cam, P, xy, w, m, opt, q, id + 1, best, have, ru);
    if (s2 != Status::ok && s2 != Status::not_converged) last = s2;
  };
  auto single = [&](const Mat3& R0, const Vec3& t0, int id, Pose* refined) {
    Pose p0;
    p0.R = R0;
    p0.t = t0;
    push_in_front(P, m, c, p0.R, p0.t);
    const Status s = try_candidate(cam, P, xy, w, m, opt, p0, id, best, have, nullptr, refined);
    if (s != Status::ok && s != Status::not_converged) last = s;
    return s;
  };
  // 1. SQPnP (sqpnp.hpp): the global minimum of the depth-weighted algebraic error, refined by LM on
  // the real (distorted) model.  Per-point covariances enter it as the scalar weights 2 / trace C_i.
  const double* sw = w.w;
  if (w.cov) {
    for (std::int64_t i = 0; i < m; ++i) Q[i] = 2.0 / (w.cov[4 * i] + w.cov[4 * i + 3]);
    sw = Q;
  }
  SqpnpResult sq;
  const Status ssq = sqpnp(P, uv, sw, m, sq);
  if (ssq == Status::ok) {
    if (planar) {
      run(sq.R[0], sq.t[0], 4);  // and its mirror (5)
    } else {
      Pose r0;
      const Status s = single(sq.R[0], sq.t[0], 4, &r0);
      // another SQPnP minimum nearly as good: the refinement may rank them the other way
      for (int k = 1; k < sq.n; ++k)
        if (sq.cost[k] <= 2.0 * sq.cost[0] + 1e-300) single(sq.R[k], sq.t[k], 6, nullptr);
      if (thin < 0.05 && (s == Status::ok || s == Status::not_converged)) {
        // a nearly planar target keeps a nearly two-fold ambiguity: try the mirror too
        Pose q;
        planar_flip(r0, c, B.col(2), q);
        single(q.R, q.t, 5, nullptr);
      }
    }
  } else {
    last = ssq;
  }
  // 2. the linear starts, where SQPnP gave nothing that converged
  if (!have || !best.converged) {
    Mat3 R;
    Vec3 t;
    Status s0;
    if (planar) {
      s0 = init_planar(cam, P, uv, m, c, B, Q, R, t);
      if (s0 == Status::ok) run(R, t, 0);
      else last = s0;
    } else {
      s0 = init_dlt(P, uv, m, R, t);
      if (s0 == Status::ok) single(R, t, 0, nullptr);
      else last = s0;
      const bool dlt_good = have && best.converged && s0 == Status::ok;
      if (!dlt_good || thin < 0.05) {
        if (init_planar(cam, P, uv, m, c, B, Q, R, t) == Status::ok) {
          ru = nullptr;
          run(R, t, 2);
        }
      }
    }
  }
  if (!have) return last;
  if (!finite_estimate(best)) return Status::invalid_input;
  if (second && planar) *second = runner;
  return best.converged ? Status::ok : Status::not_converged;
}

// Full estimate: initialise (unless `use_initial`), refine; the best of several starts.
// P: target points (m x 3), xy: image points in centred pixels (camera.hpp), w: per-point weights
// 1/sigma^2 or nullptr (unit); any non-finite value, or a weight <= 0, is Status::invalid_input, and
// so is a result that is not finite (huge finite coordinates can overflow the projection or the cost).
// (The PointNoise overload above takes per-point 2x2 covariances instead of weights: PointNoise::cov.)
//   * every target: the SQPnP solution (sqpnp.hpp), refined on the real model; for a planar target
//     also its mirror (the two-fold ambiguity), for a general one any other SQPnP minimum within
//     twice the best's cost, and for a nearly coplanar one (smallest spread below 5 % of the
//     largest) the mirror of the refined pose;
//   * only when none of these converges, the linear starts as before: planar target, the
//     homography start and its mirror; general target, the DLT start and, when the DLT fails or
//     the points are nearly coplanar, the homography of the best-fit plane and its mirror;
//   * every start is pushed in front of the camera first (push_in_front), so a start that puts a
//     point behind the camera is repaired, not refused.
// With `use_initial`, the caller's pose is refined alone (>= 3 points: refinement only).
// `second` (optional) receives the runner-up of the planar ambiguity (iterations = -1: none).
inline Status estimate_pose(const Camera& cam, const double* P, const double* xy, const double* w, std::int64_t m,
                            bool use_initial, const EstimateOptions& opt, Estimate& best, Estimate* second,
                            double* work /* 4*m doubles */) {
  return estimate_pose(cam, P, xy, PointNoise{w, nullptr}, m, use_initial, opt, best, second, work);
}

}  // namespace hullnav
