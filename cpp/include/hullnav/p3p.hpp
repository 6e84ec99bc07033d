// hullnav — the minimal absolute-pose solver: P3P by Lambda Twist.
//
//     int p3p(const Vec3 y[3], const Vec3 X[3], Mat3 R[4], Vec3 t[4])
//
// Three bearings y_i (unit vectors from the camera centre towards the image points) and their target
// points X_i give at most four poses (R, t) with  lambda_i y_i = R X_i + t,  lambda_i > 0.  Returns how
// many it wrote (0 for a degenerate sample: collinear or coincident points, parallel bearings).
//
// The method is Persson & Nordberg, "Lambda Twist: An Accurate Fast Robust Perspective Three Point
// (P3P) Solver", ECCV 2018, written here from the paper:
//   * the three distance constraints  lambda_i^2 + lambda_j^2 - 2 b_ij lambda_i lambda_j = a_ij
//     (a_ij = |X_i - X_j|^2, b_ij = y_i . y_j) are the quadrics  L^T M_ij L = a_ij;  eliminating the
//     right-hand sides gives two homogeneous quadrics D1 = a23 M12 - a12 M23, D2 = a23 M13 - a13 M23;
//   * one real root gamma of the cubic det(D1 + gamma D2) = 0 makes D0 = D1 + gamma D2 a degenerate
//     conic (rank 2: a pair of lines through the origin): with its non-zero eigenvalues s1, s2 (opposite
//     signs) and eigenvectors e1, e2, L^T D0 L = 0 splits into the two planes (e1 -+ s e2)^T L = 0,
//     s = sqrt(-s2 / s1);
//   * on each plane one lambda is linear in the other two; substituting into D2 (or D1 where D2 is the
//     near-degenerate one, |gamma| > 1) gives a quadratic in their ratio, and a distance constraint the
//     scale.  The lambdas are polished by Gauss–Newton on the three constraints, and the pose follows
//     in closed form from two difference vectors and their cross product.
// Two misprints of the published paper (also noted by PoseLib's implementation): the cubic's
// coefficients of gamma^2 and gamma^1 are swapped in the paper's equation, and the constant term of the
// degenerate eigenproblem's characteristic polynomial misses a minus sign.  This file does not use the
// paper's closed forms for either: the cubic's coefficients are traces of cofactor products
// (det(A + g B) = det A + g tr(adj(A) B) + g^2 tr(A adj(B)) + g^3 det B, checked in tests/test_robust_core.py),
// and the eigenvectors are the largest cross product of two rows of (D0 - s I).
//
// Fixed-size Eigen only, no heap, no exceptions.
#pragma once

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "model.hpp"

namespace hullnav {

namespace p3p_detail {

// The real root of largest magnitude of x^3 + c2 x^2 + c1 x + c0 (one always exists), polished by Newton.
inline double cubic_root(double c2, double c1, double c0) {
  const double a = c1 - c2 * c2 / 3.0;
  const double b = (2.0 * c2 * c2 * c2 - 9.0 * c2 * c1) / 27.0 + c0;
  const double disc = b * b / 4.0 + a * a * a / 27.0;
  double x;
  if (disc > 0.0) {
    const double sq = std::sqrt(disc);
    x = std::cbrt(-0.5 * b + sq) + std::cbrt(-0.5 * b - sq) - c2 / 3.0;
  } else {  // three real roots (a < 0): the trigonometric form's largest
    const double r = std::sqrt(-a / 3.0);
    double c = (a != 0.0) ? (3.0 * b / (2.0 * a)) * std::sqrt(-3.0 / a) : 0.0;
    c = c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c);
    x = 2.0 * r * std::cos(std::acos(c) / 3.0) - c2 / 3.0;
  }
  for (int it = 0; it < 2; ++it) {
    const double f = ((x + c2) * x + c1) * x + c0;
    const double df = (3.0 * x + 2.0 * c2) * x + c1;
    if (df == 0.0) break;
    const double nx = x - f / df;
    if (!std::isfinite(nx)) break;
    x = nx;
  }
  return x;
}

// Cofactor matrix of a 3x3 matrix (= adj(A)^T; A symmetric here, so also adj(A)).
inline Mat3 cofactor(const Mat3& A) {
  Mat3 C;
  C.col(0) = A.col(1).cross(A.col(2));
  C.col(1) = A.col(2).cross(A.col(0));
  C.col(2) = A.col(0).cross(A.col(1));
  return C;
}

// Unit eigenvector of the symmetric S for eigenvalue s: the longest cross product of two rows of S - s I.
inline bool eigenvector(const Mat3& S, double s, Vec3& e) {
  Mat3 A = S - s * Mat3::Identity();
  const Vec3 r0 = A.row(0).transpose(), r1 = A.row(1).transpose(), r2 = A.row(2).transpose();
  const Vec3 c01 = r0.cross(r1), c02 = r0.cross(r2), c12 = r1.cross(r2);
  const double n01 = c01.squaredNorm(), n02 = c02.squaredNorm(), n12 = c12.squaredNorm();
  double n = n01;
  e = c01;
  if (n02 > n) {
    n = n02;
    e = c02;
  }
  if (n12 > n) {
    n = n12;
    e = c12;
  }
  if (!(n > 0.0) || !std::isfinite(n)) return false;
  e /= std::sqrt(n);
  return true;
}

// Gauss–Newton on the three distance constraints (a few steps; stops when they hold to 1e-15 relative).
inline void refine_lambdas(double& l1, double& l2, double& l3, double a12, double a13, double a23, double b12,
                           double b13, double b23) {
  const double scale = a12 + a13 + a23;
  for (int it = 0; it < 5; ++it) {
    const double r1 = l1 * l1 + l2 * l2 - 2.0 * b12 * l1 * l2 - a12;
    const double r2 = l1 * l1 + l3 * l3 - 2.0 * b13 * l1 * l3 - a13;
    const double r3 = l2 * l2 + l3 * l3 - 2.0 * b23 * l2 * l3 - a23;
    if (std::abs(r1) + std::abs(r2) + std::abs(r3) <= 1e-15 * scale) return;
    // Jacobian / 2: rows d r_k / d(l1, l2, l3)
    Mat3 J;
    J << l1 - b12 * l2, l2 - b12 * l1, 0.0, l1 - b13 * l3, 0.0, l3 - b13 * l1, 0.0, l2 - b23 * l3, l3 - b23 * l2;
    const double det = J.determinant();
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return;
    const Vec3 d = J.inverse() * Vec3(r1, r2, r3) * 0.5;
    if (!d.allFinite()) return;
    l1 -= d(0);
    l2 -= d(1);
    l3 -= d(2);
  }
}

}  // namespace p3p_detail

// P3P: see the file's header.  y: unit bearings, X: target points; R, t: room for four poses.
inline int p3p(const Vec3 y[3], const Vec3 X[3], Mat3 R[4], Vec3 t[4]) {
  using namespace p3p_detail;
  const Vec3 d12 = X[0] - X[1], d13 = X[0] - X[2], d23 = X[1] - X[2];
  const double a12 = d12.squaredNorm(), a13 = d13.squaredNorm(), a23 = d23.squaredNorm();
  const Vec3 nX = d12.cross(d13);
  // collinear or coincident target points: no unique pose (sin of the angle below 1e-7)
  if (!(nX.squaredNorm() > 1e-14 * a12 * a13)) return 0;
  const double b12 = y[0].dot(y[1]), b13 = y[0].dot(y[2]), b23 = y[1].dot(y[2]);
  Mat3 D1, D2;
  D1 << a23, -a23 * b12, 0.0, -a23 * b12, a23 - a12, a12 * b23, 0.0, a12 * b23, -a12;
  D2 << a23, 0.0, -a23 * b13, 0.0, -a13, a13 * b23, -a23 * b13, a13 * b23, a23 - a13;
  const Mat3 C1 = cofactor(D1), C2 = cofactor(D2);
  const double c3 = D2.col(0).dot(C2.col(0));  // det D2
  const double c2 = (D1.array() * C2.array()).sum();
  const double c1 = (D2.array() * C1.array()).sum();
  const double c0 = D1.col(0).dot(C1.col(0));  // det D1
  if (!(std::abs(c3) > 0.0) || !std::isfinite(c3)) return 0;
  const double gamma = cubic_root(c2 / c3, c1 / c3, c0 / c3);
  if (!std::isfinite(gamma)) return 0;
  const Mat3 D0 = D1 + gamma * D2;
  // eigenvalues of the rank-2 D0: roots of s^2 - tr(D0) s + (sum of principal 2x2 minors)
  const double tr = D0.trace();
  const double pm = D0(0, 0) * D0(1, 1) - D0(0, 1) * D0(0, 1) + D0(0, 0) * D0(2, 2) - D0(0, 2) * D0(0, 2) +
                    D0(1, 1) * D0(2, 2) - D0(1, 2) * D0(1, 2);
  const double disc = 0.25 * tr * tr - pm;
  if (!(disc > 0.0)) return 0;
  const double sq = std::sqrt(disc);
  double s1 = 0.5 * tr + sq, s2 = 0.5 * tr - sq;
  if (std::abs(s1) < std::abs(s2)) std::swap(s1, s2);
  if (!(s1 * s2 < 0.0)) return 0;  // not a pair of real lines: degenerate sample
  Vec3 e1, e2;
  if (!eigenvector(D0, s1, e1) || !eigenvector(D0, s2, e2)) return 0;
  const double s = std::sqrt(-s2 / s1);
  const Mat3& D = std::abs(gamma) <= 1.0 ? D2 : D1;  // the quadric that does not vanish on D0's lines
  const Mat3 Xinv = (Mat3() << d12, d13, nX).finished().inverse();
  int n = 0;
  for (int sign = 0; sign < 2; ++sign) {
    const Vec3 u = sign == 0 ? Vec3(e1 - s * e2) : Vec3(e1 + s * e2);  // u . L = 0
    int k = 0;  // eliminate the lambda with the largest coefficient
    if (std::abs(u(1)) > std::abs(u(k))) k = 1;
    if (std::abs(u(2)) > std::abs(u(k))) k = 2;
    if (!(std::abs(u(k)) > 0.0)) continue;
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    Vec3 p = Vec3::Zero(), q = Vec3::Zero();  // L = alpha p + beta q on the plane
    p(i) = 1.0;
    p(k) = -u(i) / u(k);
    q(j) = 1.0;
    q(k) = -u(j) / u(k);
    const double A = p.dot(D * p), B = p.dot(D * q), C = q.dot(D * q);
    double dq = B * B - A * C;
    const double tol = 1e-12 * (B * B + std::abs(A * C));
    if (dq < -tol) continue;
    if (dq < 0.0) dq = 0.0;
    const double r = std::sqrt(dq);
    Vec3 cand[2];
    int nc = 0;
    if (std::abs(A) >= std::abs(C)) {  // alpha / beta = (-B +- r) / A
      if (!(std::abs(A) > 0.0)) continue;
      cand[nc++] = ((-B + r) / A) * p + q;
      if (r > 0.0) cand[nc++] = ((-B - r) / A) * p + q;
    } else {  // beta / alpha = (-B +- r) / C
      cand[nc++] = p + ((-B + r) / C) * q;
      if (r > 0.0) cand[nc++] = p + ((-B - r) / C) * q;
    }
    for (int c = 0; c < nc; ++c) {
      Vec3 v = cand[c];
      if (v(0) < 0.0) v = -v;  // the lambdas share one sign
      if (!(v(0) > 0.0 && v(1) > 0.0 && v(2) > 0.0)) continue;
      // scale from the distance constraint with the largest denominator
      const double q12 = v(0) * v(0) + v(1) * v(1) - 2.0 * b12 * v(0) * v(1);
      const double q13 = v(0) * v(0) + v(2) * v(2) - 2.0 * b13 * v(0) * v(2);
      const double q23 = v(1) * v(1) + v(2) * v(2) - 2.0 * b23 * v(1) * v(2);
      double sc2;
      if (q12 >= q13 && q12 >= q23) sc2 = a12 / q12;
      else if (q13 >= q23) sc2 = a13 / q13;
      else sc2 = a23 / q23;
      if (!(sc2 > 0.0) || !std::isfinite(sc2)) continue;
      v *= std::sqrt(sc2);
      double l1 = v(0), l2 = v(1), l3 = v(2);
      refine_lambdas(l1, l2, l3, a12, a13, a23, b12, b13, b23);
      if (!(l1 > 0.0 && l2 > 0.0 && l3 > 0.0)) continue;
      const Vec3 Y1 = l1 * y[0], Y2 = l2 * y[1], Y3 = l3 * y[2];
      const Vec3 v12 = Y1 - Y2, v13 = Y1 - Y3;
      const Mat3 Rm = (Mat3() << v12, v13, v12.cross(v13)).finished() * Xinv;
      if (!Rm.allFinite()) continue;
      // a spurious root (the quadric pair admits it, the distances do not) is far from a rotation; a
      // thin triangle amplifies the lambdas' rounding into the construction, which the polar
      // iteration R <- (R + R^-T) / 2 removes (two steps: quadratic convergence)
      Mat3 Rc = Rm;
      const double orth = (Rc.transpose() * Rc - Mat3::Identity()).cwiseAbs().maxCoeff();
      if (!(orth <= 1e-3) || Rc.determinant() < 0.0) continue;
      for (int it = 0; it < 2 && orth > 1e-12; ++it) Rc = 0.5 * (Rc + Rc.inverse().transpose());
      const Vec3 tc = Y1 - Rc * X[0];
      if (!tc.allFinite()) continue;
      if (n < 4) {
        R[n] = Rc;
        t[n] = tc;
        ++n;
      }
    }
  }
  return n;
}

}  // namespace hullnav
