// hullnav — what every DOP-aware selection algorithm shares.
//
// A selection problem is n linearised points, each with its 2x6 Jacobian rows H_i (12 doubles,
// row-major, as written by linearise_points) and an optional weight w_i = 1/sigma_i^2.  Write
// U_i = sqrt(w_i) H_i^T (6x2); a subset S has information A(S) = sum_{i in S} U_i U_i^T and
// covariance G = A^{-1}.  Every algorithm minimises the *surrogate*
//
//     phi(S) = tr(P G)          for pdop (P = the position block), adop (attitude block), gdop (all)
//     phi(S) = log det G        for logdet (D-optimal)
//
// which is a monotone transform of the reported criterion (PDOP = sqrt(phi) ...), so an optimum of
// phi is an optimum of the criterion and a lower bound on phi is one on the criterion after the
// same transform.  Both forms of phi are convex in A (and so in relaxed weights, see
// select_relax.hpp).
//
// Adding (s = +1) or removing (s = -1) a point changes G by a rank-2 term (Sherman–Morrison–
// Woodbury):  V = G U,  S = I + s U^T V,  G' = G - s V S^{-1} V^T,
//     phi' - phi = -s tr(P V S^{-1} V^T)      (trace criteria)
//     phi' - phi = -log det S                 (logdet:  det A' = det A det S)
//
// All functions here are allocation-free and exception-free; buffers come from an Arena the caller
// fills with its own memory.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "dop.hpp"
#include "rotation.hpp"
#include "settings.hpp"
#include "status.hpp"

namespace hullnav {

using Mat2 = Eigen::Matrix<double, 2, 2>;
using Mat62 = Eigen::Matrix<double, 6, 2>;
using Mat4 = Eigen::Matrix<double, 4, 4>;

// The points of a selection problem.  U: n x 12 doubles, row i = sqrt(w_i) * (H_i row 0, H_i row 1)
// (make_weighted_rows builds it from H and weights).
struct SelectProblem {
  const double* U = nullptr;
  std::int64_t n = 0;
  Criterion crit = Criterion::pdop;
};

// A valid time limit: +infinity (none) or a finite value > 0.  0, negative and NaN are rejected by
// every algorithm with Status::invalid_input.
inline bool time_limit_valid(double t) { return t > 0.0; }  // false for NaN

// What an algorithm gets: the caller's SelectSettings (the one settings struct, one set of defaults;
// each algorithm reads the fields it documents) plus what the engine derives for one method run.
// The engine fills the inherited time_limit_s with what is left of the call's limit and threads with
// the resolved thread count (brute force: 0 = hardware concurrency); a direct caller of an algorithm
// sets them as in SelectSettings.  A new option is a SelectSettings field: nothing to copy here.
struct SelectOptions : SelectSettings {
  const std::int64_t* initial = nullptr;  // exchange/optimal: a start subset (indices), or nullptr
  std::int64_t n_initial = 0;
  int starts = 0;                      // exchange: bit 1 initial, 2 forward greedy, 4 backward greedy,
                   // 16 the rounded relaxation, 8 perturbation restarts from the
                   // two best (0: initial when given, else backward greedy)
  std::int64_t refactor_every = 32;  // brute-force: fresh factorisation period (and an error
                                     // estimate triggers one earlier: select_brute.hpp)
};

// Result written by every algorithm.  idx must hold k entries (caller-provided).
struct SelectResult {
  std::int64_t* idx = nullptr;
  std::int64_t k = 0;
  double phi = std::numeric_limits<double>::infinity();  // surrogate of the chosen subset
  double phi_lower = -std::numeric_limits<double>::infinity();  // proven lower bound on phi* (or -inf)
  std::int64_t nodes = 0;
  std::int64_t evaluated = 0;  // subsets (brute force) or swaps (exchange) evaluated
  int start = 0;  // exchange: the start that won (1 initial, 2 forward, 4 backward,
                  // 8 perturbation restart, 16 relaxation); relaxation: the rounding that won (0 the
                  // k largest weights, 1 the warm start, 2 half + greedy, 3 repaired)
  int partition = 0;  // optimal: what the root branched on (0 nothing, 1 clusters of
                      // near-duplicate points, 2 regions of the root relaxation's support)
  bool proven = false;  // optimal / brute force: true when the subset is proven optimal (the
                        // search closed, gap 0 up to ties); false when it is only proven
                        // within gap_tol (optimal) or was stopped (time_limit).
  Status status = Status::ok;
};

// A bump allocator over caller-provided memory.  take() returns nullptr when exhausted.
struct Arena {
  double* d = nullptr;
  std::size_t nd = 0, ud = 0;
  std::int64_t* i = nullptr;
  std::size_t ni = 0, ui = 0;
  double* take_d(std::size_t m) {
    if (ud + m > nd) return nullptr;
    double* p = d + ud;
    ud += m;
    return p;
  }
  std::int64_t* take_i(std::size_t m) {
    if (ui + m > ni) return nullptr;
    std::int64_t* p = i + ui;
    ui += m;
    return p;
  }
};

// Deadline helper (steady clock; no allocation).  +infinity (or anything not > 0) = none.  Every
// finite positive limit is a real limit: a limit past what the clock can represent (a double ->
// int64 nanosecond cast overflows near 9.2e9 s) is clamped to half the clock's remaining range
// (about 146 years from boot), which is still a finite deadline, never "none".
struct Deadline {
  std::chrono::steady_clock::time_point end{};
  bool active = false;
  Deadline() = default;
  explicit Deadline(double seconds) {
    if (seconds > 0 && seconds <= std::numeric_limits<double>::max()) {
      active = true;
      using clk = std::chrono::steady_clock;
      const clk::time_point now = clk::now();
      const clk::duration room = (clk::time_point::max() - now) / 2;  // > 0: now is far from the maximum
      if (seconds >= std::chrono::duration<double>(room).count()) {
        end = now + room;
      } else {
        end = now + std::chrono::duration_cast<clk::duration>(std::chrono::duration<double>(seconds));
      }
    }
  }
  bool passed() const { return active && std::chrono::steady_clock::now() >= end; }
  // seconds left (kNoTimeLimit when inactive; at least 1e-9 so that it stays a valid limit)
  double left() const {
    if (!active) return std::numeric_limits<double>::infinity();
    const double l = std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
    return l > 1e-9 ? l : 1e-9;
  }
};

// U = sqrt(w) H (n x 12).  w == nullptr: unit weights.  Rejects non-finite values and w <= 0.
inline Status make_weighted_rows(const double* H, const double* w, std::int64_t n, double* U) {
  for (std::int64_t i = 0; i < n; ++i) {
    double s = 1.0;
    if (w) {
      if (!(w[i] > 0.0) || !std::isfinite(w[i])) return Status::invalid_input;
      s = std::sqrt(w[i]);
    }
    for (int j = 0; j < 12; ++j) {
      const double v = H[12 * i + j];
      if (!std::isfinite(v)) return Status::invalid_input;
      U[12 * i + j] = s * v;
    }
  }
  return Status::ok;
}

inline Mat62 point_U(const double* U, std::int64_t i) {
  const double* a = U + 12 * i;
  Mat62 M;
  for (int r = 0; r < 6; ++r) {
    M(r, 0) = a[r];
    M(r, 1) = a[6 + r];
  }
  return M;
}

inline void crit_block(Criterion c, int& r0, int& r1) {
  r0 = c == Criterion::adop ? 3 : 0;
  r1 = c == Criterion::pdop ? 3 : 6;
}

inline bool is_trace(Criterion c) { return c != Criterion::logdet; }

// Reported criterion value from the surrogate.
inline double value_from_phi(Criterion c, double phi) {
  if (!is_trace(c)) return phi;
  return phi >= 0 ? std::sqrt(phi) : (std::isfinite(phi) ? 0.0 : phi);
}
inline double phi_from_value(Criterion c, double v) { return is_trace(c) ? v * v : v; }

inline double trace_block(Criterion c, const Mat6& G) {
  int r0, r1;
  crit_block(c, r0, r1);
  double t = 0;
  for (int r = r0; r < r1; ++r) t += G(r, r);
  return t;
}

// A += U_i U_i^T (full symmetric).
inline void add_point(Mat6& A, const double* U, std::int64_t i, double scale = 1.0) {
  const double* a = U + 12 * i;
  const double* b = a + 6;
  for (int r = 0; r < 6; ++r) {
    const double ar = scale * a[r], br = scale * b[r];
    for (int c = r; c < 6; ++c) A(r, c) += ar * a[c] + br * b[c];
  }
}

inline void info_of(const double* U, const std::int64_t* idx, std::int64_t k, Mat6& A) {
  A.setZero();
  for (std::int64_t j = 0; j < k; ++j) add_point(A, U, idx[j]);
  symmetrize_from_upper(A);
}

// Fresh evaluation of a subset: G = A^{-1} (robust singularity test of dop.hpp) and phi.
inline Status evaluate_subset(const SelectProblem& P, const std::int64_t* idx, std::int64_t k, Mat6& G, double& phi) {
  Mat6 A;
  info_of(P.U, idx, k, A);
  const Status s = invert_information(A, G, nullptr);
  if (s != Status::ok) {
    phi = std::numeric_limits<double>::infinity();
    return s;
  }
  if (is_trace(P.crit)) {
    phi = trace_block(P.crit, G);
  } else {
    Eigen::LLT<Mat6> llt(A);
    double ld = 0;
    for (int r = 0; r < 6; ++r) ld += std::log(llt.matrixLLT()(r, r));
    phi = -2.0 * ld;
  }
  return Status::ok;
}

// Symmetric 2x2 inverse; returns false when not positive definite by margin `tol` (the smaller
// eigenvalue must exceed tol).
inline bool inv2_pd(const Mat2& S, Mat2& Si, double tol, double* det_out = nullptr) {
  Si.setZero();
  const double a = S(0, 0), b = 0.5 * (S(0, 1) + S(1, 0)), d = S(1, 1);
  const double det = a * d - b * b;
  if (det_out) *det_out = det;
  const double tr = a + d;
  // smaller eigenvalue = tr/2 - sqrt(tr^2/4 - det)
  const double disc = std::sqrt(std::max(0.25 * tr * tr - det, 0.0));
  const double lmin = 0.5 * tr - disc;
  if (!(lmin > tol) || !std::isfinite(det)) return false;
  const double id = 1.0 / det;
  Si(0, 0) = d * id;
  Si(1, 1) = a * id;
  Si(0, 1) = Si(1, 0) = -b * id;
  return true;
}

// Change of phi from adding (s=+1) or removing (s=-1) point U given G (no update of G).
// Returns false when the result would be (numerically) singular (removal only).
struct Rank2 {
  Mat62 V = Mat62::Zero();  // G U
  Mat2 Si = Mat2::Zero();  // S^{-1}
  double dphi = 0;
};

inline bool rank2_delta(Criterion c, const Mat6& G, const Mat62& U, double s, Rank2& out, double tol = 1e-9) {
  out.V.noalias() = G * U;
  Mat2 S = Mat2::Identity();
  S.noalias() += s * (U.transpose() * out.V);
  double det;
  if (!inv2_pd(S, out.Si, tol, &det)) return false;
  if (is_trace(c)) {
    int r0, r1;
    crit_block(c, r0, r1);
    double t = 0;
    for (int r = r0; r < r1; ++r) {
      const double x = out.V(r, 0), y = out.V(r, 1);
      t += out.Si(0, 0) * x * x + 2 * out.Si(0, 1) * x * y + out.Si(1, 1) * y * y;
    }
    out.dphi = -s * t;
  } else {
    out.dphi = -std::log(det);
  }
  return true;
}

// G <- G - s V S^{-1} V^T (after rank2_delta).
inline void rank2_apply(Mat6& G, const Rank2& r, double s) {
  const Mat62 W = r.V * r.Si;
  for (int a = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b) {
      const double v = G(a, b) - s * (W(a, 0) * r.V(b, 0) + W(a, 1) * r.V(b, 1));
      G(a, b) = v;
      G(b, a) = v;
    }
}

// Saturating binomial coefficient (saturates at 2^62).
inline std::int64_t binom_sat(std::int64_t n, std::int64_t k) {
  if (k < 0 || k > n) return 0;
  if (k > n - k) k = n - k;
  constexpr std::int64_t cap = std::int64_t(1) << 62;
  std::int64_t r = 1;
  for (std::int64_t j = 1; j <= k; ++j) {
    const std::int64_t f = n - k + j;
    if (r > cap / f) return cap;  // conservative: saturates slightly early near 2^62
    r = r * f / j;  // exact: r * f is divisible by j
  }
  return r;
}

// Validate k, the problem and the time limit.
inline Status check_problem(const SelectProblem& P, std::int64_t k, const SelectResult& R,
                            const SelectOptions* opt = nullptr) {
  if (!P.U || P.n <= 0 || k <= 0 || k > P.n || !R.idx) return Status::invalid_input;
  if (opt && !time_limit_valid(opt->time_limit_s)) return Status::invalid_input;
  if (opt && !(opt->gap_tol >= 0.0 && std::isfinite(opt->gap_tol))) return Status::invalid_input;
  const int c = static_cast<int>(P.crit);
  if (c < 0 || c > 3) return Status::invalid_input;
  return Status::ok;
}

// Insertion sort of a short index array (ascending).
inline void sort_small(std::int64_t* a, std::int64_t m) {
  for (std::int64_t i = 1; i < m; ++i) {
    const std::int64_t v = a[i];
    std::int64_t j = i - 1;
    while (j >= 0 && a[j] > v) {
      a[j + 1] = a[j];
      --j;
    }
    a[j + 1] = v;
  }
}

}  // namespace hullnav
