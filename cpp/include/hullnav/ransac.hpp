// hullnav — outlier rejection for 2-D/3-D correspondences: P3P LO-MSAC with a deterministic sampler.
//
//     Status reject_outliers(const RobustInput&, const RobustSettings&, RobustWorkspace&, RobustOutput&)
//
// Feature matchers produce mismatches, and the convex hull picks the extreme image points first, which
// is where mismatches tend to sit; this finds the correspondences that agree with one pose before
// anything is selected.  One call, for flight software and for Python (hullnav.reject_outliers):
//
//   1. checks: finite points and pixels, factorable covariances, a valid camera and settings;
//   2. every measured pixel is undistorted once (camera.hpp's Newton inverse).  A pixel outside the
//      camera's invertible distortion domain (beyond the fold of the radial map, past the rational
//      model's pole), or whose covariance does not map to a finite, positive-definite one, is an
//      outlier: never sampled, never an inlier.  Too few remaining points: too_few_points;
//   3. hypotheses: three distinct points drawn by the core's own generator (splitmix64 seeded with
//      `seed`, Lemire's unbiased integers: the same samples on every target and compiler), the
//      minimal solver P3P (p3p.hpp, Lambda Twist; planar and general targets alike), up to 4 poses;
//   4. scoring: MSAC, sum min(r_i^2, T^2) over the usable points, r_i the residual in undistorted
//      pixels (f_x dx_n, f_y dy_n), or with covariances the Mahalanobis residual r^T C'^-1 r with
//      C' = D C D^T, D = diag(f_x, f_y) d(x_n, y_n)/d(x, y) (then T is in standard deviations).  A
//      point behind the camera costs T^2.  The sum stops as soon as it exceeds the best (exact:
//      the partial sum only grows);
//   5. local optimisation (LO-MSAC, Chum et al. 2003 / Lebeda et al. 2012): every new best hypothesis
//      is refined by Levenberg–Marquardt (estimate.hpp's refine, the real distorted model, the
//      covariance weights) on its inliers, a few iterations, and kept when it scores better;
//   6. adaptive termination: stop once a sample of three inliers has been drawn with probability
//      `confidence` (N = log(1 - confidence) / log(1 - w^3), w the best inlier share), between
//      min_iterations and max_iterations; a time limit bounds the whole call (status time_limit,
//      the result valid when a consensus exists);
//   7. the consensus: at least min_inliers points (default 6: a sample and three more), else too_few_points;
//      then up to `refine` rounds of LM on the inliers (full iterations) and re-classification by the
//      residual in the real, distorted image (pixels, or Mahalanobis with the covariances as given),
//      until the set stops changing.
//
// Never throws, never allocates: the buffers come from the caller's RobustWorkspace, sized by
// robust_workspace_size(m).
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

#include "dop.hpp"
#include "estimate.hpp"
#include "model.hpp"
#include "p3p.hpp"
#include "rng.hpp"
#include "settings.hpp"
#include "status.hpp"

namespace hullnav {

// The settings of one call.  Defaults are hullnav.reject_outliers's.
struct RobustSettings {
  double threshold = 3.0;               // inlier threshold T: px, or standard deviations with covariances
  double confidence = 0.999;            // adaptive termination, in (0, 1)
  std::int64_t min_iterations = 50;     // hypotheses drawn at least (1 .. kMaxRobustIterations)
  std::int64_t max_iterations = 5000;   // and at most
  int refine = 5;                       // final LM + re-classification rounds (0 .. 1000); 0: no pose
  int lo_iterations = 10;               // LM iterations of each local optimisation (0: no LO)
  std::int64_t min_inliers = 0;         // least support of a consensus (0: 6, a sample and 3 more; >= 3)
  std::uint64_t seed = 0;               // the sampler's seed
  double time_limit_s = kNoTimeLimit;   // wall-clock bound of the whole call (kNoTimeLimit: none)
};

constexpr std::int64_t kMaxRobustIterations = 10000000;
constexpr int kMaxRobustRefine = 1000;

// The problem: target points (m x 3, metres), measured image points (m x 2, centred pixels, the real
// distorted image) and optionally their covariances (m x 4, row-major 2x2, px^2).
struct RobustInput {
  Camera camera;
  const double* points = nullptr;
  const double* image_xy = nullptr;
  const double* point_cov = nullptr;
  std::int64_t m = 0;
};

enum class RobustReason : int {
  none = 0,
  bad_settings = 1,          // reason_index: 0 threshold, 1 confidence, 2 iterations, 3 refine, 4 lo, 5 min_inliers,
                             // 6 time limit
  not_finite = 2,            // a point or pixel is NaN/inf (reason_index: the row)
  bad_covariance = 3,        // a covariance is not symmetric positive definite (reason_index: the row)
  bad_camera = 4,
  too_few_points = 5,        // fewer usable points than a minimal sample (3)
  no_consensus = 6,          // no hypothesis with min_inliers support
  capacity = 7,              // the workspace is too small
};

inline const char* robust_reason_message(RobustReason r) {
  switch (r) {
    case RobustReason::none: return "";
    case RobustReason::bad_settings: return "invalid settings";
    case RobustReason::not_finite: return "a point or image coordinate is not finite";
    case RobustReason::bad_covariance: return "a covariance is not symmetric positive definite";
    case RobustReason::bad_camera: return "invalid camera";
    case RobustReason::too_few_points: return "fewer usable correspondences than a minimal sample";
    case RobustReason::no_consensus: return "no consensus with the required support";
    case RobustReason::capacity: return "workspace too small";
  }
  return "unknown";
}

struct RobustOutput {
  std::uint8_t* mask = nullptr;        // m, caller-provided: 1 for an inlier
  std::int64_t n_inliers = 0;
  std::int64_t n_outside_domain = 0;   // pixels outside the camera's invertible distortion domain
  std::int64_t iterations = 0;         // hypotheses drawn (minimal samples)
  std::int64_t lo_runs = 0;            // local optimisations run
  std::int64_t solutions = 0;          // P3P poses scored
  Pose pose;                           // the consensus pose (has_pose), else the best hypothesis
  bool has_pose = false;               // the final refinement ran and converged or stopped usable
  double rms_px = 0;                   // RMS per coordinate of the inliers' residuals under `pose`, px
  double cost = 0;                     // the best MSAC cost
  double seconds = 0;
  Status status = Status::ok;
  RobustReason reason = RobustReason::none;
  std::int64_t reason_index = -1;
  std::int64_t need = 8;               // the support asked for
};

// The caller's buffers: doubles and integers.
struct RobustWorkspaceSize {
  std::size_t doubles = 0, ints = 0;
};
constexpr RobustWorkspaceSize robust_workspace_size(std::int64_t m) {
  return RobustWorkspaceSize{static_cast<std::size_t>(m > 0 ? m : 0) * 24u + 8u,
                             static_cast<std::size_t>(m > 0 ? m : 0) * 2u + 2u};
}
struct RobustWorkspace {
  double* d = nullptr;
  std::size_t nd = 0;
  std::int64_t* i = nullptr;
  std::size_t ni = 0;
};
// A workspace in static storage for up to M points (flight code: no heap).
template <std::int64_t M>
struct StaticRobustWorkspace {
  double d[robust_workspace_size(M).doubles];
  std::int64_t i[robust_workspace_size(M).ints];
  RobustWorkspace view() { return RobustWorkspace{d, sizeof d / sizeof d[0], i, sizeof i / sizeof i[0]}; }
};

namespace robust_detail {

inline Status fail(RobustOutput& out, Status s, RobustReason r, std::int64_t index = -1) {
  out.status = s;
  out.reason = r;
  out.reason_index = index;
  return s;
}

// The buffers of one call, carved from the workspace.
struct Buffers {
  double* xn;     // 2m normalised coordinates
  double* bear;   // 3m unit bearings
  double* cu;     // 3m inverse covariance of the undistorted pixels (a, b, c of [[a, b], [b, c]])
  double* ci;     // 3m inverse covariance of the pixels as given
  double* P;      // 3m compacted target points (LM)
  double* xy;     // 2m compacted pixels (LM)
  double* cov;    // 4m compacted covariances (LM)
  double* work;   // 4m the estimator's work
  std::int64_t* idx;  // m usable rows
  std::int64_t* sel;  // m rows of the current inlier set
};

inline double mahal(const double* c, double ex, double ey) {
  return c[0] * ex * ex + 2.0 * c[1] * ex * ey + c[2] * ey * ey;
}

// Inverse of the symmetric 2x2 [[a, b], [b, c]] into out (false when not positive definite / finite).
inline bool inv2(double a, double b, double c, double* out) {
  const double det = a * c - b * b;
  if (!(det > 0.0) || !std::isfinite(det) || !(a > 0.0)) return false;
  out[0] = c / det;
  out[1] = -b / det;
  out[2] = a / det;
  return std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2]);
}

struct Scorer {
  const Camera& cam;
  const double* Pt;
  const Buffers& B;
  std::int64_t nv;
  bool weighted;
  double T2;

  // MSAC cost of (R, t) over the usable points; stops once above `bound`.  n_in: inliers (exact only
  // when the full sum ran, i.e. the cost returned is <= bound).
  double cost(const Mat3& R, const Vec3& t, double bound, std::int64_t& n_in) const {
    double c = 0.0;
    n_in = 0;
    for (std::int64_t k = 0; k < nv; ++k) {
      const std::int64_t i = B.idx[k];
      const double* X = Pt + 3 * i;
      const double zc = R(2, 0) * X[0] + R(2, 1) * X[1] + R(2, 2) * X[2] + t(2);
      double r2;
      if (!(zc > 0.0)) {
        r2 = T2;
      } else {
        const double xc = R(0, 0) * X[0] + R(0, 1) * X[1] + R(0, 2) * X[2] + t(0);
        const double yc = R(1, 0) * X[0] + R(1, 1) * X[1] + R(1, 2) * X[2] + t(1);
        const double ex = (xc / zc - B.xn[2 * i]) * cam.fx, ey = (yc / zc - B.xn[2 * i + 1]) * cam.fy;
        r2 = weighted ? mahal(B.cu + 3 * i, ex, ey) : ex * ex + ey * ey;
        if (r2 < T2) ++n_in;
        else r2 = T2;
      }
      c += r2;
      if (c > bound) return c;
    }
    return c;
  }

  // The usable rows with r^2 < T^2 under (R, t) into B.sel; returns the count.
  std::int64_t inliers(const Mat3& R, const Vec3& t) const {
    std::int64_t n = 0;
    for (std::int64_t k = 0; k < nv; ++k) {
      const std::int64_t i = B.idx[k];
      const Vec3 Xc = R * Vec3(Pt[3 * i], Pt[3 * i + 1], Pt[3 * i + 2]) + t;
      if (!(Xc(2) > 0.0)) continue;
      const double ex = (Xc(0) / Xc(2) - B.xn[2 * i]) * cam.fx, ey = (Xc(1) / Xc(2) - B.xn[2 * i + 1]) * cam.fy;
      const double r2 = weighted ? mahal(B.cu + 3 * i, ex, ey) : ex * ex + ey * ey;
      if (r2 < T2) B.sel[n++] = i;
    }
    return n;
  }
};

// Copy the rows B.sel[0..n) into the compact buffers and refine `pose` on them by LM.
inline Status refine_on(const RobustInput& in, const Buffers& B, std::int64_t n, int iterations, Pose& pose,
                        Estimate& e) {
  for (std::int64_t k = 0; k < n; ++k) {
    const std::int64_t i = B.sel[k];
    for (int c = 0; c < 3; ++c) B.P[3 * k + c] = in.points[3 * i + c];
    for (int c = 0; c < 2; ++c) B.xy[2 * k + c] = in.image_xy[2 * i + c];
    if (in.point_cov)
      for (int c = 0; c < 4; ++c) B.cov[4 * k + c] = in.point_cov[4 * i + c];
  }
  EstimateOptions opt;
  opt.max_iterations = iterations;
  e = Estimate();
  e.pose = pose;
  const PointNoise nz{nullptr, in.point_cov ? B.cov : nullptr};
  const Status s = refine_pose(in.camera, B.P, B.xy, nz, n, opt, e);
  if ((s == Status::ok || s == Status::not_converged) && e.pose.R.allFinite() && e.pose.t.allFinite()) {
    pose = e.pose;
    return Status::ok;
  }
  return s == Status::ok ? Status::singular : s;
}

// Re-classify every usable point by its residual in the real image under `pose` into B.sel.
inline std::int64_t classify_image(const RobustInput& in, const Buffers& B, std::int64_t nv, bool weighted, double T2,
                                   const Pose& pose) {
  std::int64_t n = 0;
  for (std::int64_t k = 0; k < nv; ++k) {
    const std::int64_t i = B.idx[k];
    const Vec3 Xc = pose.R * Vec3(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]) + pose.t;
    if (!(Xc(2) > 0.0)) continue;
    double x, y;
    in.camera.to_pixels(Xc(0) / Xc(2), Xc(1) / Xc(2), x, y);
    const double ex = x - in.image_xy[2 * i], ey = y - in.image_xy[2 * i + 1];
    const double r2 = weighted ? mahal(B.ci + 3 * i, ex, ey) : ex * ex + ey * ey;
    if (r2 < T2) B.sel[n++] = i;
  }
  return n;
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace robust_detail

// Checks the settings alone (reason_index in RobustOutput's documentation).
inline bool check(const RobustSettings& s, std::int64_t* which = nullptr) {
  auto bad = [&](std::int64_t w) {
    if (which) *which = w;
    return false;
  };
  if (!(s.threshold > 0.0) || !std::isfinite(s.threshold)) return bad(0);
  if (!(s.confidence > 0.0 && s.confidence < 1.0)) return bad(1);
  if (s.min_iterations < 1 || s.max_iterations < 1 || s.min_iterations > kMaxRobustIterations ||
      s.max_iterations > kMaxRobustIterations)
    return bad(2);
  if (s.refine < 0 || s.refine > kMaxRobustRefine) return bad(3);
  if (s.lo_iterations < 0 || s.lo_iterations > 1000) return bad(4);
  if (s.min_inliers != 0 && s.min_inliers < 3) return bad(5);
  if (!(s.time_limit_s > 0.0)) return bad(6);  // NaN, 0, negative; +inf / kNoTimeLimit: none
  return true;
}

inline Status reject_outliers(const RobustInput& in, const RobustSettings& set, RobustWorkspace& ws,
                              RobustOutput& out) {
  using namespace robust_detail;
  const auto t_call = std::chrono::steady_clock::now();
  const std::int64_t m = in.m;
  out.n_inliers = out.n_outside_domain = out.iterations = out.lo_runs = out.solutions = 0;
  out.has_pose = false;
  out.pose = Pose();
  out.rms_px = out.cost = out.seconds = 0.0;
  out.status = Status::ok;
  out.reason = RobustReason::none;
  out.reason_index = -1;
  std::int64_t which = -1;
  if (!check(set, &which)) return fail(out, Status::invalid_input, RobustReason::bad_settings, which);
  if (m < 0 || (m > 0 && (!in.points || !in.image_xy || !out.mask)))
    return fail(out, Status::invalid_input, RobustReason::not_finite);
  const RobustWorkspaceSize need = robust_workspace_size(m);
  if (!ws.d || !ws.i || ws.nd < need.doubles || ws.ni < need.ints)
    return fail(out, Status::capacity, RobustReason::capacity);
  if (!in.camera.valid()) return fail(out, Status::invalid_input, RobustReason::bad_camera);
  for (std::int64_t i = 0; i < m; ++i) {
    out.mask[i] = 0;
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(in.points[3 * i + c])) return fail(out, Status::invalid_input, RobustReason::not_finite, i);
    for (int c = 0; c < 2; ++c)
      if (!std::isfinite(in.image_xy[2 * i + c])) return fail(out, Status::invalid_input, RobustReason::not_finite, i);
    if (in.point_cov) {
      double L[3];
      if (!point_cov_factor(in.point_cov + 4 * i, L))
        return fail(out, Status::invalid_input, RobustReason::bad_covariance, i);
    }
  }
  Buffers B;
  B.xn = ws.d;
  B.bear = B.xn + 2 * m;
  B.cu = B.bear + 3 * m;
  B.ci = B.cu + 3 * m;
  B.P = B.ci + 3 * m;
  B.xy = B.P + 3 * m;
  B.cov = B.xy + 2 * m;
  B.work = B.cov + 4 * m;
  B.idx = ws.i;
  B.sel = ws.i + m;
  const bool weighted = in.point_cov != nullptr;
  const Camera& cam = in.camera;
  // planar target (every z == 0, as the engine's rule): the support asked for and the refinement's minimum
  bool planar = true;
  for (std::int64_t i = 0; i < m && planar; ++i) planar = in.points[3 * i + 2] == 0.0;
  const std::int64_t need_in = set.min_inliers > 0 ? set.min_inliers : 6;
  out.need = need_in;
  const std::int64_t need_refine = need_in > 4 ? need_in : 4;  // LM from a start needs 3; ask 4
  // 2. undistort once; points outside the invertible domain are outliers
  std::int64_t nv = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    double xn, yn;
    if (!cam.undistort(in.image_xy[2 * i], in.image_xy[2 * i + 1], xn, yn) || !std::isfinite(xn) || !std::isfinite(yn))
      continue;
    B.xn[2 * i] = xn;
    B.xn[2 * i + 1] = yn;
    const double nrm = std::sqrt(xn * xn + yn * yn + 1.0);
    B.bear[3 * i] = xn / nrm;
    B.bear[3 * i + 1] = yn / nrm;
    B.bear[3 * i + 2] = 1.0 / nrm;
    if (weighted) {
      const double* C = in.point_cov + 4 * i;
      const double a = C[0], b = 0.5 * (C[1] + C[2]), c = C[3];
      if (!inv2(a, b, c, B.ci + 3 * i)) continue;
      // C'^-1 = E^T C^-1 E with E = D^-1 = J diag(1/fx, 1/fy), J = d(x, y)/d(x_n, y_n)
      double px, py, J[4];
      cam.to_pixels(xn, yn, px, py, J);
      const double e00 = J[0] / cam.fx, e01 = J[1] / cam.fy, e10 = J[2] / cam.fx, e11 = J[3] / cam.fy;
      const double* ci = B.ci + 3 * i;
      // M = C^-1 E
      const double m00 = ci[0] * e00 + ci[1] * e10, m01 = ci[0] * e01 + ci[1] * e11;
      const double m10 = ci[1] * e00 + ci[2] * e10, m11 = ci[1] * e01 + ci[2] * e11;
      double* cu = B.cu + 3 * i;
      cu[0] = e00 * m00 + e10 * m10;
      cu[1] = e00 * m01 + e10 * m11;
      cu[2] = e01 * m01 + e11 * m11;
      const double det = cu[0] * cu[2] - cu[1] * cu[1];
      if (!(det > 0.0) || !std::isfinite(det) || !(cu[0] > 0.0)) continue;
    }
    B.idx[nv++] = i;
  }
  out.n_outside_domain = m - nv;
  if (nv < 3) return fail(out, Status::too_few_points, RobustReason::too_few_points);

  const double T2 = set.threshold * set.threshold;
  const Scorer S{cam, in.points, B, nv, weighted, T2};
  std::uint64_t state = set.seed ^ 0x52414E53ull;  // "RANS"
  double best = std::numeric_limits<double>::infinity();
  std::int64_t best_in = 0;
  Pose best_pose;
  bool have = false;
  std::int64_t needed = set.max_iterations;
  const double log_miss = std::log1p(-set.confidence);
  Status st = Status::ok;
  auto update_needed = [&]() {
    const double w = double(best_in) / double(nv);
    const double w3 = w * w * w;
    if (w3 >= 1.0) {
      needed = 0;
    } else if (w3 > 0.0) {
      const double n = std::ceil(log_miss / std::log1p(-w3));
      needed = n < double(set.max_iterations) ? static_cast<std::int64_t>(n) : set.max_iterations;
    }
  };
  Mat3 R[4];
  Vec3 t[4];
  std::int64_t drawn = 0;
  while (drawn < set.min_iterations || (drawn < needed && drawn < set.max_iterations)) {
    if (set.time_limit_s != kNoTimeLimit && (drawn & 15) == 0 && seconds_since(t_call) > set.time_limit_s) {
      st = Status::time_limit;
      break;
    }
    ++drawn;
    const std::uint64_t n = static_cast<std::uint64_t>(nv);
    const std::int64_t k0 = static_cast<std::int64_t>(uniform_below(state, n));
    std::int64_t k1 = static_cast<std::int64_t>(uniform_below(state, n - 1));
    if (k1 >= k0) ++k1;
    std::int64_t k2 = static_cast<std::int64_t>(uniform_below(state, n - 2));
    const std::int64_t lo = k0 < k1 ? k0 : k1, hi = k0 < k1 ? k1 : k0;
    if (k2 >= lo) ++k2;
    if (k2 >= hi) ++k2;
    const std::int64_t s3[3] = {B.idx[k0], B.idx[k1], B.idx[k2]};
    Vec3 y[3], X[3];
    for (int j = 0; j < 3; ++j) {
      const std::int64_t i = s3[j];
      y[j] = Vec3(B.bear[3 * i], B.bear[3 * i + 1], B.bear[3 * i + 2]);
      X[j] = Vec3(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]);
    }
    const int ns = p3p(y, X, R, t);
    out.solutions += ns;
    for (int j = 0; j < ns; ++j) {
      std::int64_t n_in = 0;
      const double c = S.cost(R[j], t[j], best, n_in);
      if (!(c < best)) continue;
      best = c;
      best_in = n_in;
      best_pose.R = R[j];
      best_pose.t = t[j];
      have = true;
      // 5. local optimisation of the new best
      if (set.lo_iterations > 0) {
        const std::int64_t k = S.inliers(best_pose.R, best_pose.t);
        if (k >= 4) {
          Pose p = best_pose;
          Estimate e;
          ++out.lo_runs;
          if (refine_on(in, B, k, set.lo_iterations, p, e) == Status::ok) {
            std::int64_t n2 = 0;
            const double c2 = S.cost(p.R, p.t, best, n2);
            if (c2 < best) {
              best = c2;
              best_in = n2;
              best_pose = p;
            }
          }
        }
      }
      update_needed();
    }
  }
  out.iterations = drawn;
  out.cost = have ? best : 0.0;
  if (!have || best_in < need_in) {
    out.seconds = seconds_since(t_call);
    return fail(out, Status::too_few_points, RobustReason::no_consensus);
  }
  // 7. the consensus and its refinement in the real image.  B.sel holds the current set; out.mask
  // marks the set the last refinement was fitted on.
  std::int64_t k = S.inliers(best_pose.R, best_pose.t);
  out.pose = best_pose;
  out.has_pose = set.refine > 0;  // the best (locally optimised) hypothesis, unless a round improves it
  for (int r = 0; r < set.refine && k >= need_refine; ++r) {
    if (set.time_limit_s != kNoTimeLimit && seconds_since(t_call) > set.time_limit_s) {
      st = Status::time_limit;
      break;
    }
    Pose p = out.pose;
    Estimate e;
    if (refine_on(in, B, k, 50, p, e) != Status::ok) break;
    out.pose = p;
    for (std::int64_t q = 0; q < m; ++q) out.mask[q] = 0;
    for (std::int64_t q = 0; q < k; ++q) out.mask[B.sel[q]] = 1;
    const std::int64_t k2 = classify_image(in, B, nv, weighted, T2, p);
    bool same = k2 == k;
    for (std::int64_t q = 0; q < k2 && same; ++q) same = out.mask[B.sel[q]] == 1;
    if (!same && k2 < need_refine) {  // too few left: keep the set the pose was fitted on
      std::int64_t n = 0;
      for (std::int64_t q = 0; q < m; ++q)
        if (out.mask[q]) B.sel[n++] = q;
      break;
    }
    k = k2;
    if (same) break;
  }
  for (std::int64_t q = 0; q < m; ++q) out.mask[q] = 0;
  for (std::int64_t q = 0; q < k; ++q) out.mask[B.sel[q]] = 1;
  out.n_inliers = k;
  // RMS per coordinate of the inliers under the reported pose, in the real image (pixels)
  double ss = 0.0;
  for (std::int64_t q = 0; q < k; ++q) {
    const std::int64_t i = B.sel[q];
    const Vec3 Xc = out.pose.R * Vec3(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]) + out.pose.t;
    double x, y;
    if (Xc(2) > 0.0) {
      cam.to_pixels(Xc(0) / Xc(2), Xc(1) / Xc(2), x, y);
      ss += (x - in.image_xy[2 * i]) * (x - in.image_xy[2 * i]) +
            (y - in.image_xy[2 * i + 1]) * (y - in.image_xy[2 * i + 1]);
    }
  }
  out.rms_px = k > 0 ? std::sqrt(ss / (2.0 * double(k))) : 0.0;
  out.seconds = seconds_since(t_call);
  out.status = st;
  return st;
}

}  // namespace hullnav
