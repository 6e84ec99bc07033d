// hullnav — SQPnP: a globally optimal Perspective-n-Point solver for n >= 3 points, planar or not.
//
// After G. Terzakis and M. Lourakis, "A Consistently Fast and Globally Optimal Solution to the
// Perspective-n-Point Problem", ECCV 2020 (LNCS 12346, pp. 478-494).  Written for hullnav from the
// paper; docs/cold_start.md explains the method and its use as estimate_pose's cold start.
//
// The problem.  With r = vec(R) the rows of R stacked (9-vector), a target point X_i (centred on the
// weighted centroid) and its normalised image point u_i = (x_i, y_i), the projection equations
// x_i (r3.X + t3) = r1.X + t1 and y_i (r3.X + t3) = r2.X + t2 give the squared error
//     e_i = w_i |M_i (A_i r + t)|^2,   M_i = [1 0 -x_i; 0 1 -y_i],   A_i = I_3 (x) X_i^T,
// i.e. the reprojection error in normalised coordinates times the depth, squared.  Minimising
// sum e_i over t in closed form (t = T r) leaves a quadratic form r^T Omega r with a 9x9 PSD Omega,
// accumulated in one O(n) pass.  SQPnP minimises it over the rotations (the 6 quadratic
// constraints R R^T = I, plus det R = +1 and the chirality) by sequential quadratic programming
// started from the nearest rotations of +-sqrt(3) e_k for the eigenvectors e_k of Omega with the
// smallest eigenvalues; the paper shows that the global minimum lies in the basin of one of these
// starts, and that a start from an eigenvector whose eigenvalue lambda_k satisfies 3 lambda_k >= the
// best cost found so far cannot improve on it (|r|^2 = 3), which bounds the number of starts.
//
// Planar targets (the centred points' scatter of rank 2): the cost does not see the column of R
// along the plane normal, so Omega's null space has 3 uninformative dimensions; the starts then
// come from the 6x6 block of the two in-plane columns (nearest orthonormal pair + cross product,
// bound |r'|^2 = 2), and the SQP runs on the full Omega as before (docs/cold_start.md).
//
// Each SQP step linearises the constraints h(r) = 0 (H(r) delta = -h(r)) and minimises
// (r + delta)^T Omega (r + delta) on that affine set, by the null-space method: an orthonormal
// basis Q of the row space of H (Gram-Schmidt) and one N of its null space (the tangent directions
// vec([e_k]x R), orthogonalised), delta = Q y + N z with H Q y = -h, (N^T Omega N) z =
// -N^T Omega (r + Q y).
//
// Fixed-size Eigen only (9x9 Omega, its eigen-decomposition): no heap, no exceptions, O(n) + a
// constant.  The cost returned is r^T Omega r, in normalised image units times depth squared.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <cstdint>

#include "rotation.hpp"
#include "status.hpp"

namespace hullnav {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

struct SqpnpOptions {
  int max_iterations = 15;        // SQP steps per start
  double step_tolerance = 1e-10;  // |delta|^2 that ends an SQP run
  double rank_tolerance = 1e-10;  // an eigenvalue <= this times the largest counts as null
};

// The solutions found, best (lowest cost) first: distinct local minima in front of the camera.
constexpr int kSqpnpMaxSolutions = 4;
struct SqpnpResult {
  int n = 0;  // solutions (0 .. kSqpnpMaxSolutions)
  Mat3 R[kSqpnpMaxSolutions];
  Vec3 t[kSqpnpMaxSolutions];      // x_c = R X + t
  double cost[kSqpnpMaxSolutions];  // r^T Omega r (weighted, normalised units times depth^2)
  int starts = 0;                   // SQP runs (diagnostics)
  int iterations = 0;               // SQP steps over all runs
};

namespace sqpnp_detail {

inline Mat3 to_mat(const Vec9& r) {
  Mat3 R;
  R << r(0), r(1), r(2), r(3), r(4), r(5), r(6), r(7), r(8);
  return R;
}

inline Vec9 to_vec(const Mat3& R) {
  Vec9 r;
  r << R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2);
  return r;
}

// The rotation nearest to M in the Frobenius norm (SVD; det = +1).
inline Mat3 nearest_rotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3& U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  if ((U * V.transpose()).determinant() < 0) D(2, 2) = -1.0;
  return U * D * V.transpose();
}

// |R R^T - I|_F^2 of the 3x3 matrix r.
inline double orthogonality_error(const Vec9& r) {
  const Mat3 R = to_mat(r);
  return (R * R.transpose() - Mat3::Identity()).squaredNorm();
}

// One SQP step at r: delta with H(r) delta = -h(r) minimising (r + delta)^T Omega (r + delta).
// Returns false when the linearised problem is degenerate (rows of r dependent).
inline bool sqp_step(const Mat9& Omega, const Vec9& r, Vec9& delta) {
  const Eigen::Matrix<double, 3, 1> r1 = r.segment<3>(0), r2 = r.segment<3>(3), r3 = r.segment<3>(6);
  double h[6] = {
      r1.squaredNorm() - 1.0, r2.squaredNorm() - 1.0, r3.squaredNorm() - 1.0, r1.dot(r2), r2.dot(r3), r1.dot(r3)};
  // columns of H^T: the constraint gradients
  Eigen::Matrix<double, 9, 9> V = Eigen::Matrix<double, 9, 9>::Zero();
  V.col(0).segment<3>(0) = 2.0 * r1;
  V.col(1).segment<3>(3) = 2.0 * r2;
  V.col(2).segment<3>(6) = 2.0 * r3;
  V.col(3).segment<3>(0) = r2;
  V.col(3).segment<3>(3) = r1;
  V.col(4).segment<3>(3) = r3;
  V.col(4).segment<3>(6) = r2;
  V.col(5).segment<3>(0) = r3;
  V.col(5).segment<3>(6) = r1;
  // candidate null-space directions: vec([e_k]x R), tangent to the rotations at R
  const Mat3 R = to_mat(r);
  for (int k = 0; k < 3; ++k) {
    Vec3 e = Vec3::Zero();
    e(k) = 1.0;
    Mat3 KR;
    KR.col(0) = e.cross(R.col(0));
    KR.col(1) = e.cross(R.col(1));
    KR.col(2) = e.cross(R.col(2));
    V.col(6 + k) = to_vec(KR);
  }
  // modified Gram-Schmidt: V = Q L^T with L^T upper triangular on the first 6 columns
  double L[6][6] = {};
  for (int j = 0; j < 9; ++j) {
    for (int i = 0; i < j; ++i) {
      const double d = V.col(i).dot(V.col(j));
      if (j < 6) L[j][i] = d;
      V.col(j) -= d * V.col(i);
    }
    const double nj = V.col(j).norm();
    if (!(nj > 1e-10)) return false;
    if (j < 6) L[j][j] = nj;
    V.col(j) /= nj;
  }
  // H^T = Q1 L^T, so H delta = L (Q1^T delta) = -h: forward substitution for y = Q1^T delta
  double y[6];
  for (int j = 0; j < 6; ++j) {
    double s = -h[j];
    for (int i = 0; i < j; ++i) s -= L[j][i] * y[i];
    y[j] = s / L[j][j];
  }
  Vec9 dh = Vec9::Zero();
  for (int j = 0; j < 6; ++j) dh.noalias() += y[j] * V.col(j);
  const Eigen::Matrix<double, 9, 3> N = V.rightCols<3>();
  const Eigen::Matrix<double, 9, 3> ON = Omega * N;
  const Mat3 W = N.transpose() * ON;
  const Vec3 b = -(ON.transpose() * (r + dh));
  // W is PSD: Cholesky when it is definite, else solve in its range (degenerate targets leave
  // directions free: take none of them)
  const Eigen::LLT<Mat3> llt(W);
  if (llt.info() == Eigen::Success && W.diagonal().minCoeff() > 1e-12 * W.diagonal().maxCoeff()) {
    const Vec3 z = llt.solve(b);
    if (z.allFinite()) {
      delta = dh + N * z;
      return delta.allFinite();
    }
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(W);
  const Vec3 ev = es.eigenvalues();
  const double emax = ev(2) > 0 ? ev(2) : 0.0;
  Vec3 c = es.eigenvectors().transpose() * b;
  for (int k = 0; k < 3; ++k) c(k) = ev(k) > 1e-12 * emax && ev(k) > 0 ? c(k) / ev(k) : 0.0;
  delta = dh + N * (es.eigenvectors() * c);
  return delta.allFinite();
}

struct Problem {
  Mat9 Omega;
  Eigen::Matrix<double, 3, 9> T;  // t' = T r (t' the translation of the centred target)
  Vec3 c;                         // weighted centroid of the target points
  const double* P;
  std::int64_t m;
};

// In front of the camera: the centroid, or failing that the majority of the points.
inline bool in_front(const Problem& pb, const Mat3& R, const Vec3& tc) {
  if (tc(2) > 0) return true;
  std::int64_t pos = 0;
  for (std::int64_t i = 0; i < pb.m; ++i) {
    const Vec3 X(pb.P[3 * i] - pb.c(0), pb.P[3 * i + 1] - pb.c(1), pb.P[3 * i + 2] - pb.c(2));
    if (R.row(2).dot(X) + tc(2) > 0) ++pos;
  }
  return 2 * pos > pb.m;
}

// Insert a solution r (a rotation) into the sorted list if it is new, in front, and good enough.
inline void offer(const Problem& pb, const Vec9& r, SqpnpResult& out, double& best) {
  const Mat3 R = to_mat(r);
  const Vec3 tc = pb.T * r;
  if (!R.allFinite() || !tc.allFinite() || !in_front(pb, R, tc)) return;
  const double c0 = r.dot(pb.Omega * r);
  const double cost = c0 > 0.0 ? c0 : 0.0;  // PSD: a negative value is rounding
  for (int k = 0; k < out.n; ++k)
    if ((to_vec(out.R[k]) - r).squaredNorm() < 1e-8) {
      if (cost < out.cost[k]) {  // the same minimum reached more precisely
        out.R[k] = R;
        out.t[k] = tc - R * pb.c;
        out.cost[k] = cost;
      }
      best = out.cost[0] < best ? out.cost[0] : best;
      return;
    }
  int pos = out.n;
  while (pos > 0 && out.cost[pos - 1] > cost) --pos;
  if (pos >= kSqpnpMaxSolutions) return;
  const int last = out.n < kSqpnpMaxSolutions ? out.n : kSqpnpMaxSolutions - 1;
  for (int k = last; k > pos; --k) {
    out.R[k] = out.R[k - 1];
    out.t[k] = out.t[k - 1];
    out.cost[k] = out.cost[k - 1];
  }
  out.R[pos] = R;
  out.t[pos] = tc - R * pb.c;
  out.cost[pos] = cost;
  if (out.n < kSqpnpMaxSolutions) ++out.n;
  best = out.cost[0] < best ? out.cost[0] : best;
}

// Polar projection of a nearly orthogonal R onto the rotations: Newton's iteration
// R <- (R + R^-T) / 2 (quadratic), or the SVD when R is far from orthogonal.
inline Mat3 polish_rotation(Mat3 R) {
  if (orthogonality_error(to_vec(R)) > 1e-6) return nearest_rotation(R);
  for (int k = 0; k < 3 && orthogonality_error(to_vec(R)) > 1e-26; ++k) {
    const double det = R.determinant();
    if (!(det > 0.0)) return nearest_rotation(R);
    Mat3 C;  // cofactor matrix: R^-T = C / det
    C.row(0) = R.row(1).cross(R.row(2));
    C.row(1) = R.row(2).cross(R.row(0));
    C.row(2) = R.row(0).cross(R.row(1));
    R = 0.5 * (R + C / det);
  }
  return R;
}

// SQP from the rotation r0; the result is made a rotation (det +1) and offered.  A run is
// abandoned once it has nearly converged (|delta|^2 < 1e-4) to a minimum that cannot be kept:
// behind the camera, or costing over 4 times the best found (it could not rank first).
inline void run_sqp(const Problem& pb, const SqpnpOptions& opt, const Vec9& r0, SqpnpResult& out, double& best) {
  Vec9 r = r0;
  ++out.starts;
  bool checked = false;
  for (int it = 0; it < opt.max_iterations; ++it) {
    Vec9 d;
    if (!sqp_step(pb.Omega, r, d)) break;
    r += d;
    ++out.iterations;
    const double dd = d.squaredNorm();
    if (dd < opt.step_tolerance) break;
    if (dd < 1e-4 && !checked) {
      checked = true;
      const double cost = r.dot(pb.Omega * r);
      if (cost > 4.0 * best) return;
      const Mat3 R = to_mat(r);
      if (!in_front(pb, R.determinant() < 0 ? Mat3(-R) : R, R.determinant() < 0 ? Vec3(-(pb.T * r)) : Vec3(pb.T * r)))
        return;
    }
  }
  Mat3 R = to_mat(r);
  if (!R.allFinite()) return;
  if (R.determinant() < 0) R = -R;  // -r has the same cost; its translation is the mirrored one
  offer(pb, to_vec(polish_rotation(R)), out, best);
}

// The start(s) from the eigenvector e (unit): +-sqrt(3) e itself when it is already a rotation
// (up to sign), else SQP from the nearest rotations of +sqrt(3) e and of -sqrt(3) e.
inline void starts_from(const Problem& pb, const SqpnpOptions& opt, const Vec9& e, SqpnpResult& out, double& best) {
  const Vec9 s = std::sqrt(3.0) * e;
  if (orthogonality_error(s) < 1e-8) {
    Mat3 R = to_mat(s);
    if (R.determinant() < 0) R = -R;
    run_sqp(pb, opt, to_vec(R), out, best);  // a polish: converges in one or two steps
    return;
  }
  run_sqp(pb, opt, to_vec(nearest_rotation(to_mat(s))), out, best);
  run_sqp(pb, opt, to_vec(nearest_rotation(to_mat(-s))), out, best);
}

}  // namespace sqpnp_detail

// SQPnP.  P: target points (m x 3, row-major), uv: normalised undistorted image coordinates
// (m x 2: x_c / z_c, y_c / z_c), w: per-point weights > 0 or nullptr (unit).  out receives up to
// kSqpnpMaxSolutions distinct local minima in front of the camera, best first (out.R[0], out.t[0]
// the global minimum of the cost found).  Status: invalid_input (a value not finite, a weight <= 0),
// too_few_points (m < 3), singular (all target or all image points coincide, or a target whose
// Omega has a null space of more than 6 dimensions), ok.
inline Status sqpnp(const double* P, const double* uv, const double* w, std::int64_t m, SqpnpResult& out,
                    const SqpnpOptions& opt = SqpnpOptions()) {
  using namespace sqpnp_detail;
  out.n = 0;
  out.starts = 0;
  out.iterations = 0;
  if (m < 3) return Status::too_few_points;
  // weighted centroid (and input check)
  Vec3 c = Vec3::Zero();
  double sw = 0.0;
  for (std::int64_t i = 0; i < m; ++i) {
    const double wi = w ? w[i] : 1.0;
    if (!(wi > 0.0) || !std::isfinite(wi)) return Status::invalid_input;
    const Vec3 X(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
    if (!X.allFinite() || !std::isfinite(uv[2 * i]) || !std::isfinite(uv[2 * i + 1])) return Status::invalid_input;
    c += wi * X;
    sw += wi;
  }
  c /= sw;
  if (!c.allFinite()) return Status::invalid_input;
  // one pass: the moments that Omega, T and S are made of
  //   a* = sum w q X X^T (6 unique terms) for q = 1, x, y, x^2 + y^2;  b* = sum w q X;  s* = sum w q
  double a0[6] = {}, ax[6] = {}, ay[6] = {}, an[6] = {};
  Vec3 bx = Vec3::Zero(), by = Vec3::Zero(), bn = Vec3::Zero();
  double s0 = 0, sx = 0, sy = 0, sn = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    const double wi = w ? w[i] : 1.0;
    const double X = P[3 * i] - c(0), Y = P[3 * i + 1] - c(1), Z = P[3 * i + 2] - c(2);
    const double x = uv[2 * i], y = uv[2 * i + 1], n2 = x * x + y * y;
    const double wX = wi * X, wY = wi * Y, wZ = wi * Z;
    const double q[6] = {wX * X, wX * Y, wX * Z, wY * Y, wY * Z, wZ * Z};
    for (int k = 0; k < 6; ++k) {
      a0[k] += q[k];
      ax[k] += x * q[k];
      ay[k] += y * q[k];
      an[k] += n2 * q[k];
    }
    const Vec3 wv(wX, wY, wZ);
    bx += x * wv;
    by += y * wv;
    bn += n2 * wv;
    s0 += wi;
    sx += wi * x;
    sy += wi * y;
    sn += wi * n2;
  }
  auto sym = [](const double* a) {
    Mat3 S;
    S << a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5];
    return S;
  };
  const Mat3 A0 = sym(a0), Ax = sym(ax), Ay = sym(ay), An = sym(an);
  Mat9 Om = Mat9::Zero();
  Om.block<3, 3>(0, 0) = A0;
  Om.block<3, 3>(3, 3) = A0;
  Om.block<3, 3>(0, 6) = -Ax;
  Om.block<3, 3>(6, 0) = -Ax;
  Om.block<3, 3>(3, 6) = -Ay;
  Om.block<3, 3>(6, 3) = -Ay;
  Om.block<3, 3>(6, 6) = An;
  // B = sum w Q_i A_i (3 x 9), Q_i = M_i^T M_i; sum w X = 0 (centred) removes its identity blocks
  Eigen::Matrix<double, 3, 9> B = Eigen::Matrix<double, 3, 9>::Zero();
  B.block<1, 3>(0, 6) = -bx.transpose();
  B.block<1, 3>(1, 6) = -by.transpose();
  B.block<1, 3>(2, 0) = -bx.transpose();
  B.block<1, 3>(2, 3) = -by.transpose();
  B.block<1, 3>(2, 6) = bn.transpose();
  Mat3 S;
  S << s0, 0, -sx, 0, s0, -sy, -sx, -sy, sn;
  // S is positive definite unless every image point is the same: its determinant over s0 is
  // s0 * (weighted variance of the image points) * s0
  const double var = (s0 * sn - sx * sx - sy * sy) / (s0 * s0);
  if (!(var > 1e-20)) return Status::singular;
  const Mat3 Sinv = S.inverse();
  Problem pb;
  pb.T = -Sinv * B;
  pb.Omega = Om + B.transpose() * pb.T;
  pb.Omega = 0.5 * (pb.Omega + pb.Omega.transpose()).eval();
  pb.c = c;
  pb.P = P;
  pb.m = m;
  if (!pb.Omega.allFinite() || !pb.T.allFinite()) return Status::invalid_input;
  double best = INFINITY;
  // A planar target (the centred points' scatter A0 of rank 2): in a frame whose third axis is the
  // plane normal the cost does not see the third column of R, so Omega has a 3-dimensional null
  // space that carries no information.  The search then starts from the eigenvectors of the 6x6
  // block of the first two columns (the nearest orthonormal pair, completed by their cross
  // product), with the bound |r'|^2 = 2: the same argument on the reduced problem.
  Eigen::SelfAdjointEigenSolver<Mat3> ps(A0);
  const Vec3 pev = ps.eigenvalues();
  if (ps.info() == Eigen::Success && pev(2) > 0 && pev(0) <= 1e-12 * pev(2)) {
    Mat3 Bp = ps.eigenvectors();  // columns: normal (smallest), then the in-plane axes
    Bp.col(0).swap(Bp.col(2));    // in-plane, in-plane, normal
    if (Bp.determinant() < 0) Bp.col(2) *= -1.0;
    // r = G r~ with G = I_3 (x) Bp (R = R~ Bp^T, row by row)
    Mat9 G = Mat9::Zero();
    for (int b = 0; b < 3; ++b) G.block<3, 3>(3 * b, 3 * b) = Bp;
    const Mat9 Ot = G.transpose() * pb.Omega * G;
    const int idx[6] = {0, 1, 3, 4, 6, 7};
    Eigen::Matrix<double, 6, 6> O6;
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) O6(a, b) = Ot(idx[a], idx[b]);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es6(O6);
    if (es6.info() != Eigen::Success) return Status::singular;
    const Eigen::Matrix<double, 6, 1> lam = es6.eigenvalues();
    if (!(lam(5) > 0.0)) return Status::singular;
    int null = 0;
    while (null < 6 && lam(null) <= opt.rank_tolerance * lam(5)) ++null;
    if (null > 3) return Status::singular;
    auto start6 = [&](const Eigen::Matrix<double, 6, 1>& e) {
      for (int sgn = 1; sgn >= -1; sgn -= 2) {
        Eigen::Matrix<double, 3, 2> F;
        F << e(0), e(1), e(2), e(3), e(4), e(5);
        F *= sgn * std::sqrt(2.0);
        Eigen::JacobiSVD<Eigen::Matrix<double, 3, 2>> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
        const Eigen::Matrix<double, 3, 2> F0 = svd.matrixU().leftCols<2>() * svd.matrixV().transpose();
        Mat3 Rt;
        Rt.col(0) = F0.col(0);
        Rt.col(1) = F0.col(1);
        Rt.col(2) = F0.col(0).cross(F0.col(1));
        run_sqp(pb, opt, to_vec(Mat3(Rt * Bp.transpose())), out, best);
      }
    };
    const int first = null > 0 ? null : 1;
    for (int k = 0; k < first; ++k) start6(es6.eigenvectors().col(k));
    for (int k = first; k < 6 && best > 2.0 * lam(k); ++k) start6(es6.eigenvectors().col(k));
    return out.n > 0 ? Status::ok : Status::singular;
  }
  Eigen::SelfAdjointEigenSolver<Mat9> es(pb.Omega);
  if (es.info() != Eigen::Success) return Status::singular;
  const Vec9 lam = es.eigenvalues();  // ascending
  const double lmax = lam(8);
  if (!(lmax > 0.0)) return Status::singular;
  int null = 0;
  while (null < 9 && lam(null) <= opt.rank_tolerance * lmax) ++null;
  if (null > 6) return Status::singular;
  const int first = null > 0 ? null : 1;
  for (int k = 0; k < first; ++k) starts_from(pb, opt, es.eigenvectors().col(k), out, best);
  // further eigenvectors while they might still hold a better minimum: any rotation r has
  // |r|^2 = 3, so one dominated by eigenvalues >= lam(k) costs >= 3 lam(k)
  for (int k = first; k < 9 && best > 3.0 * lam(k); ++k) starts_from(pb, opt, es.eigenvectors().col(k), out, best);
  return out.n > 0 ? Status::ok : Status::singular;
}

}  // namespace hullnav
