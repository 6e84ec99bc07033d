// hullnav — one robust frame for flight code: detections in, consensus, selection, pose + covariance out.
//
//     Status robust_frame(const FrameInput&, const FrameSettings&, FrameWorkspace&, FrameOutput&)
//
// The same chain as hullnav.pose_from_image in Python, in one call with one workspace:
//   1. consensus: reject_outliers (ransac.hpp: P3P LO-MSAC) on every correspondence;
//   2. selection: the engine (engine.hpp) among the inliers, linearised at the prior when the caller
//      gives one (a filter's prediction), else at the consensus pose; the hull-based methods use the
//      measured points (undistorted pixels for a distorted camera, so straight edges stay straight);
//   3. estimate: Levenberg–Marquardt (estimate.hpp) on the selected correspondences only, started
//      from the pose the selection was linearised at; its covariance (H^T W H)^-1 in the settings'
//      chart, W from the per-point covariances when given.
// FrameOutput says which stage stopped a failed call (stage) and keeps every stage's output.
// Never throws, never allocates: every buffer comes from the caller's FrameWorkspace
// (frame_workspace_size; StaticFrameWorkspace for static storage).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>

#include "engine.hpp"
#include "estimate.hpp"
#include "ransac.hpp"
#include "workspace.hpp"

namespace hullnav {

struct FrameSettings {
  RobustSettings robust;                    // the consensus
  SelectSettings select;                    // the selection among the inliers (clamp_k: see below)
  int estimate_iterations = 50;             // LM iterations of the final estimate
  Attitude covariance_chart = Attitude::euler_paper;
  FrameSettings() {
    select.clamp_k = true;      // the number of inliers is not known in advance: k above it takes them all
    select.hull_tol_px = 1.0;   // measured points: noisy straight edges do not all become hull vertices
  }
};

struct FrameInput {
  Camera camera;
  const double* points = nullptr;     // m x 3, metres, target frame
  const double* image_xy = nullptr;   // m x 2, centred pixels of the real (distorted) image
  const double* point_cov = nullptr;  // m x 4 (row-major 2x2, px^2) or nullptr: unit noise
  std::int64_t m = 0;
  const Pose* prior = nullptr;        // optional: linearise the selection (and start the estimate) here
};

enum class FrameStage : int { consensus = 0, selection = 1, estimate = 2, done = 3 };

struct FrameOutput {
  RobustOutput consensus;   // consensus.mask: caller-provided, m
  SelectOutput selection;   // selection.indices: caller-provided, m
  Estimate estimate;        // the pose and its covariance (G, in estimate.chart)
  Pose linearised_at;
  Status status = Status::ok;
  FrameStage stage = FrameStage::consensus;  // the stage that stopped a failed call (done on success)
  double seconds[4] = {0, 0, 0, 0};          // consensus, selection, estimate, total
};

// The buffers of one call: the consensus's, the engine's (for the settings' method) and the
// estimate's (the selected rows: 3 + 2 + 4 + 4 doubles per point), plus the candidates (m integers)
// and the hull coordinates (2m doubles).
struct FrameWorkspaceSize {
  RobustWorkspaceSize robust;
  SelectWorkspaceSize select;
  std::size_t doubles = 0, ints = 0;
};
constexpr FrameWorkspaceSize frame_workspace_size(const SelectSettings& s, std::int64_t m) {
  FrameWorkspaceSize w;
  w.robust = robust_workspace_size(m);
  w.select = select_workspace_size(s, m);
  const std::size_t M = static_cast<std::size_t>(m > 0 ? m : 0);
  w.doubles = 15 * M + 8;
  w.ints = M + 1;
  return w;
}

struct FrameWorkspace {
  RobustWorkspace robust;
  SelectWorkspace select;
  double* d = nullptr;
  std::size_t nd = 0;
  std::int64_t* i = nullptr;
  std::size_t ni = 0;
};

// Static storage for frames of up to M points with the selection settings' method (no heap).
template <std::int64_t M, std::size_t SelectBytes>
class StaticFrameWorkspace {
 public:
  FrameWorkspace workspace(const SelectSettings& s, std::int64_t m) {
    FrameWorkspace w;
    w.robust = RobustWorkspace{rd_, sizeof rd_ / sizeof rd_[0], ri_, sizeof ri_ / sizeof ri_[0]};
    w.select = sel_.workspace(s, m);
    w.d = d_;
    w.nd = sizeof d_ / sizeof d_[0];
    w.i = i_;
    w.ni = sizeof i_ / sizeof i_[0];
    return w;
  }

 private:
  static constexpr FrameWorkspaceSize kSize = frame_workspace_size(SelectSettings{}, M);
  double rd_[kSize.robust.doubles];
  std::int64_t ri_[kSize.robust.ints];
  StaticSelectWorkspace<SelectBytes> sel_;
  double d_[kSize.doubles];
  std::int64_t i_[kSize.ints];
};

inline Status robust_frame(const FrameInput& in, const FrameSettings& set, FrameWorkspace& ws, FrameOutput& out) {
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [](std::chrono::steady_clock::time_point a) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
  };
  const std::int64_t m = in.m;
  out.stage = FrameStage::consensus;
  const FrameWorkspaceSize need = frame_workspace_size(set.select, m);
  if (!ws.d || !ws.i || ws.nd < need.doubles || ws.ni < need.ints) {
    out.status = Status::capacity;
    return out.status;
  }
  // 1. consensus
  RobustInput ri;
  ri.camera = in.camera;
  ri.points = in.points;
  ri.image_xy = in.image_xy;
  ri.point_cov = in.point_cov;
  ri.m = m;
  Status s = reject_outliers(ri, set.robust, ws.robust, out.consensus);
  out.seconds[0] = out.consensus.seconds;
  if (!usable(s)) return out.status = s;
  // 2. selection among the inliers, linearised at the prior or the consensus pose
  out.stage = FrameStage::selection;
  const auto t1 = std::chrono::steady_clock::now();
  out.linearised_at = in.prior ? *in.prior : out.consensus.pose;
  std::int64_t* cand = ws.i;
  std::int64_t nc = 0;
  for (std::int64_t j = 0; j < m; ++j)
    if (out.consensus.mask[j]) cand[nc++] = j;
  double* hxy = ws.d;  // hull coordinates: undistorted pixels (the measured ones for a pinhole camera)
  double* E = ws.d + 2 * m;
  const Camera& cam = in.camera;
  for (std::int64_t j = 0; j < m; ++j) {
    double xn = 0.0, yn = 0.0;
    if (cam.pinhole()) {
      hxy[2 * j] = in.image_xy[2 * j];
      hxy[2 * j + 1] = in.image_xy[2 * j + 1];
    } else if (out.consensus.mask[j] && cam.undistort(in.image_xy[2 * j], in.image_xy[2 * j + 1], xn, yn)) {
      hxy[2 * j] = cam.fx * xn + cam.skew * yn;
      hxy[2 * j + 1] = cam.fy * yn;
    } else {
      hxy[2 * j] = hxy[2 * j + 1] = 0.0;  // never a candidate
    }
  }
  SelectInput si;
  si.camera = cam;
  si.pose = out.linearised_at;
  si.points = in.points;
  si.m = m;
  si.point_cov = in.point_cov;
  si.image_xy = hxy;
  si.candidates = cand;
  si.n_candidates = nc;
  s = select(si, set.select, ws.select, out.selection);
  out.seconds[1] = since(t1);
  if (!usable(s)) return out.status = s;
  const Status sel_status = s;
  // 3. the estimate from the selected correspondences, started where the selection was linearised
  out.stage = FrameStage::estimate;
  const auto t2 = std::chrono::steady_clock::now();
  const std::int64_t k = out.selection.k;
  double* P = E;
  double* xy = P + 3 * k;
  double* cov = xy + 2 * k;
  double* work = cov + 4 * k;
  for (std::int64_t q = 0; q < k; ++q) {
    const std::int64_t j = out.selection.indices[q];
    for (int c = 0; c < 3; ++c) P[3 * q + c] = in.points[3 * j + c];
    for (int c = 0; c < 2; ++c) xy[2 * q + c] = in.image_xy[2 * j + c];
    if (in.point_cov)
      for (int c = 0; c < 4; ++c) cov[4 * q + c] = in.point_cov[4 * j + c];
  }
  EstimateOptions eo;
  eo.max_iterations = set.estimate_iterations;
  eo.covariance_chart = set.covariance_chart;
  out.estimate = Estimate();
  out.estimate.pose = out.linearised_at;
  const PointNoise nz{nullptr, in.point_cov ? cov : nullptr};
  s = estimate_pose(cam, P, xy, nz, k, true, eo, out.estimate, nullptr, work);
  out.seconds[2] = since(t2);
  out.seconds[3] = since(t0);
  if (s != Status::ok && s != Status::not_converged) return out.status = s;
  out.stage = FrameStage::done;
  // not_converged is reported (the estimate is still the last iterate); a time limit of the
  // consensus or the selection is reported as time_limit (the result is valid)
  if (s == Status::not_converged) return out.status = s;
  if (out.consensus.status == Status::time_limit || sel_status == Status::time_limit)
    return out.status = Status::time_limit;
  return out.status = Status::ok;
}

}  // namespace hullnav
