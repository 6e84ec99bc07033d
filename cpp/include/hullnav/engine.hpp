// hullnav — the selection engine: one entry point for every selection method.
//
//     Status hullnav::select(const SelectInput&, const SelectSettings&, SelectWorkspace&, SelectOutput&)
//
// This is the whole selection policy, shared by flight software and by the Python package
// (hullnav.select and hullnav.select_from_image call it once, through one binding, with the same
// SelectSettings).  Each step is one function of engine_detail, in this order (select() below is the
// list): check_settings, reserve, classify, take_hull, resolve_k, run_method, evaluate, certify.
//
//   1. validate the settings: check(settings) (settings.hpp), the same check a caller may run first;
//   2. project and linearise every point at the pose; classify it: not finite (an error), behind the
//      camera, outside the image, visible.  Candidates are the visible points (with measured image
//      coordinates: every point in front of the camera), optionally restricted to a caller's list;
//   3. planar target = every input point has z == 0 exactly; a pose then needs >= 4 points, else >= 6;
//   4. resolve k: 0 means the number of vertices of the image-plane convex hull of the candidates
//      (the paper's convention; raised to the minimum for the DOP-aware methods, all candidates for
//      "all"); a k below the minimum or above the candidates is refused (or clamped, clamp_k);
//   5. run the method on the candidates (hull, chan, max-area, greedy, exchange with its start
//      policy, relaxation, optimal, brute-force, random, all) and time it;
//   6. evaluate the selection's DOP from the same rows; with certify, add the relaxation's proven
//      lower bound and the gap.
//
// Never throws, never allocates: every buffer comes from the caller's SelectWorkspace, sized by
// select_workspace_size().  Brute force with threads > 1 starts threads (the only method that may);
// a thread that cannot start is reported as Status::thread_error, never thrown.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

#include "hull.hpp"
#include "model.hpp"
#include "rng.hpp"
#include "select.hpp"
#include "settings.hpp"
#include "workspace.hpp"

namespace hullnav {

// The problem: target-frame points (m x 3, metres) seen by `camera` at `pose`.
struct SelectInput {
  Camera camera;
  Pose pose;
  const double* euler = nullptr;        // optional (phi, theta, psi) the pose was built from (rad)
  const double* points = nullptr;       // m x 3, row-major
  std::int64_t m = 0;
  const double* sigma_px = nullptr;     // m per-point image noise (px), or nullptr: unit weights
  // Per-point image covariances (m x 4: row-major 2x2 per point, px^2, centred pixels), or nullptr.
  // Each candidate's two Jacobian rows are whitened by the Cholesky factor (U_i = L_i^{-1} J_i,
  // C_i = L_i L_i^T, dop.hpp), so every method runs as it does on weighted rows.  Not with sigma_px.
  const double* point_cov = nullptr;
  // Measured image coordinates (m x 2, px from the principal point), or nullptr.  When given, the
  // hull-based methods use them instead of the projections, and every point in front of the camera
  // is a candidate (the measurement exists even where the pose puts the point off the image).
  const double* image_xy = nullptr;
  const std::int64_t* candidates = nullptr;  // optional restriction to these input rows
  std::int64_t n_candidates = 0;
};


// What a selection achieved.  indices (capacity m, caller-provided) receive input row numbers:
// counter-clockwise for hull/chan, ascending otherwise.  visibility (optional, m) receives each
// point's Visibility.
struct SelectOutput {
  std::int64_t* indices = nullptr;
  std::uint8_t* visibility = nullptr;
  std::int64_t k = 0;
  double value = 0;                     // the criterion's value (PDOP, ADOP, GDOP or log det G)
  double pdop = 0, adop = 0, gdop = 0;  // per pixel of noise (weighted when sigma_px is given)
  double phi = 0;                       // the surrogate the methods minimise (value^2, or log det G)
  bool has_bound = false;
  double lower_bound = 0;               // proven lower bound on the best value of size k (has_bound)
  double gap = 0;                       // value / lower_bound - 1 (log det: value - lower_bound)
  bool proven_optimal = false;          // optimal/brute-force: proven optimal (not only within gap_tol)
  std::int64_t nodes = -1;              // optimal: nodes; brute-force: 0; -1: not applicable
  int partition = 0;                    // optimal: the root's partition (0 none, 1 clusters, 2 regions)
  std::int64_t evaluated = 0;           // subsets (brute force) or swaps (exchange) evaluated
  std::int64_t iterations = 0;          // exchange passes / relaxation iterations
  int start = 0;                        // exchange: the start that won (1 hull, 2 forward, 4 backward, 8 restart,
                                        // 16 relaxation)
  std::int64_t n_points = 0, n_candidates = 0, hull_size = -1;
  bool capped = false;                  // hull/chan: fewer vertices than the hull kept (the paper's cap)
  bool grown = false;                   // max-area: k > hull size, grown by greedy forward selection
  double area_px2 = 0;                  // max-area: the k-gon's area
  double seconds = 0;                   // wall time of the selection: linearisation, visibility, hull and
                       // method (not the result's DOP); the paper's hull time includes its hull
  Status status = Status::ok;  // ok, time_limit (result valid), or the error
  SelectReason reason = SelectReason::none;
  std::int64_t reason_index = -1;  // the offending row / position, where one applies
  std::int64_t need = 4;  // the minimum subset size (4 planar, 6 otherwise)
};


namespace engine_detail {

inline Status fail(SelectOutput& out, Status s, SelectReason r, std::int64_t index = -1) {
  out.status = s;
  out.reason = r;
  out.reason_index = index;
  return s;
}

inline bool finite_pos(double v) { return v > 0 && v <= std::numeric_limits<double>::max(); }

inline Status check_settings(const SelectSettings& s, SelectOutput& out) {
  SelectReason why = SelectReason::none;
  if (!check(s, &why)) return fail(out, Status::invalid_input, why);
  return Status::ok;
}

// The random baseline draws with rng.hpp's splitmix64 / uniform_below (deterministic per seed).

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}


// ---- the phases of select(), in call order ------------------------------------------------------

// Every output field a call sets, back to "nothing yet".
inline void reset_output(SelectOutput& out, std::int64_t m) {
  out.status = Status::ok;
  out.reason = SelectReason::none;
  out.reason_index = -1;
  out.k = 0;
  out.has_bound = false;
  out.proven_optimal = false;
  out.nodes = -1;
  out.partition = 0;
  out.evaluated = 0;
  out.iterations = 0;
  out.start = 0;
  out.hull_size = -1;
  out.capped = out.grown = false;
  out.area_px2 = 0;
  out.seconds = 0;
  out.n_points = m;
  out.n_candidates = 0;
}

// The engine's regions of the caller's workspace (select_workspace_size() sized them).
struct Buffers {
  double* U = nullptr;  // 12 m: rows (then compacted, weighted, candidates first)
  double* xy = nullptr;  // 2 m: image coordinates (compacted)
  double* hxy = nullptr;  // 2 m: hull vertex coordinates (max-area)
  std::int64_t* map = nullptr;  // m: candidate -> input row
  std::int64_t* hull = nullptr;  // m: hull of the candidates (candidate indices)
  std::int64_t* sel = nullptr;  // m: the selection (candidate indices)
  std::int64_t* flag = nullptr;  // m: scratch flags
  Arena A;  // the method's arena (the rest of the workspace)
  HullWorkspace hws;
};

// Reserve: check the inputs' pointers and that the workspace is large enough, then carve it.
inline Status reserve(const SelectInput& in, const SelectSettings& set, const SelectWorkspace& ws, SelectOutput& out,
                      Buffers& B) {
  const std::int64_t m = in.m;
  if (m < 0 || (m > 0 && (!in.points || !out.indices)) || (in.n_candidates < 0) ||
      (in.n_candidates > 0 && !in.candidates))
    return fail(out, Status::invalid_input, SelectReason::bad_input);
  const SelectWorkspaceSize need = select_workspace_size(set, m);
  if (ws.nd < need.doubles || ws.ni < need.ints || ws.nhp < need.hull_points || (need.doubles && !ws.d) ||
      (need.ints && !ws.i) || (need.hull_points && !ws.hp))
    return fail(out, Status::capacity, SelectReason::capacity);
  const std::size_t M = static_cast<std::size_t>(m);
  B.U = ws.d;
  B.xy = B.U + 12 * M;
  B.hxy = B.xy + 2 * M;
  B.map = ws.i;
  B.hull = B.map + M;
  B.sel = B.hull + M;
  B.flag = B.sel + M;
  std::int64_t* hull_ints = B.flag + M;
  const std::size_t n_hull_ints = M + 2;
  B.A = Arena{B.hxy + 2 * M, ws.nd - 16 * M, 0, hull_ints + n_hull_ints, ws.ni - 4 * M - n_hull_ints, 0};
  B.hws = HullWorkspace{ws.hp, static_cast<std::int64_t>(ws.nhp), hull_ints, static_cast<std::int64_t>(n_hull_ints)};
  return Status::ok;
}

// The linearisation at the pose (the Euler angles the pose was built from, when given).
inline Status make_linearizer(const SelectInput& in, const SelectSettings& set, SelectOutput& out, Linearizer& lin) {
  Vec3 ang;
  const Vec3* angp = nullptr;
  if (in.euler) {
    ang = Vec3(in.euler[0], in.euler[1], in.euler[2]);
    angp = &ang;
  }
  const Status s = Linearizer::make(in.camera, in.pose, set.attitude, angp, lin);
  if (s == Status::gimbal_lock) return fail(out, s, SelectReason::gimbal_lock);
  if (s != Status::ok) return fail(out, Status::invalid_input, SelectReason::bad_pose);
  return Status::ok;
}

// Every input row finite (points, sigma, covariance, image coordinates); out.need from planarity.
inline Status check_rows(const SelectInput& in, SelectOutput& out) {
  if (in.sigma_px && in.point_cov) return fail(out, Status::invalid_input, SelectReason::sigma_and_point_cov);
  bool planar = true;
  for (std::int64_t r = 0; r < in.m; ++r) {
    const double* p = in.points + 3 * r;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
      return fail(out, Status::invalid_input, SelectReason::points_not_finite, r);
    if (p[2] != 0.0) planar = false;
    if (in.sigma_px && !finite_pos(in.sigma_px[r])) return fail(out, Status::invalid_input, SelectReason::bad_sigma, r);
    double L[3];
    if (in.point_cov && !point_cov_factor(in.point_cov + 4 * r, L))
      return fail(out, Status::invalid_input, SelectReason::bad_point_cov, r);
    if (in.image_xy && !(std::isfinite(in.image_xy[2 * r]) && std::isfinite(in.image_xy[2 * r + 1])))
      return fail(out, Status::invalid_input, SelectReason::image_not_finite, r);
  }
  out.need = planar ? 4 : 6;
  return Status::ok;
}

// flag[r] = 1 when input row r may be selected (the caller's candidate list, else every row).
inline Status candidate_flags(const SelectInput& in, std::int64_t* flag, SelectOutput& out) {
  if (in.n_candidates > 0 || in.candidates) {
    for (std::int64_t r = 0; r < in.m; ++r) flag[r] = 0;
    for (std::int64_t q = 0; q < in.n_candidates; ++q) {
      const std::int64_t r = in.candidates[q];
      if (r < 0 || r >= in.m || flag[r]) return fail(out, Status::invalid_input, SelectReason::bad_candidate, q);
      flag[r] = 1;
    }
  } else {
    for (std::int64_t r = 0; r < in.m; ++r) flag[r] = 1;
  }
  return Status::ok;
}

// A candidate's rows whitened by its covariance (checked by check_rows): U = L^{-1} J.
inline void write_whitened_rows(const double* cov, const Mat26& J, double* Ui) {
  double L[3], Hi[12];
  point_cov_factor(cov, L);
  for (int a = 0; a < 2; ++a)
    for (int c = 0; c < 6; ++c) Hi[6 * a + c] = J(a, c);
  whiten_rows(L, Hi, Ui);
}

// Classify: project and linearise every point, record its visibility, and compact the candidates'
// weighted rows and image coordinates into B (n of them).
inline Status classify(const SelectInput& in, const SelectSettings& set, Buffers& B, SelectOutput& out,
                       std::int64_t& n) {
  Linearizer lin;
  Status s = make_linearizer(in, set, out, lin);
  if (s == Status::ok) s = check_rows(in, out);
  if (s == Status::ok) s = candidate_flags(in, B.flag, out);
  if (s != Status::ok) return s;
  n = 0;
  for (std::int64_t r = 0; r < in.m; ++r) {
    const Vec3 p(in.points[3 * r], in.points[3 * r + 1], in.points[3 * r + 2]);
    Mat26 J;
    Vec2 q;
    std::uint8_t v;
    if (lin.jacobian(p, J, q) != Status::ok) {
      v = behind;
    } else {
      v = lin.cam.in_image(q(0), q(1)) ? visible : outside_image;
      const bool cand = B.flag[r] && (v == visible || (in.image_xy && v == outside_image));
      if (cand) {
        double* Ui = B.U + 12 * n;
        if (in.point_cov) {
          write_whitened_rows(in.point_cov + 4 * r, J, Ui);
        } else {
          const double sc = in.sigma_px ? 1.0 / in.sigma_px[r] : 1.0;
          for (int a = 0; a < 2; ++a)
            for (int c = 0; c < 6; ++c) Ui[6 * a + c] = sc * J(a, c);
        }
        B.xy[2 * n] = in.image_xy ? in.image_xy[2 * r] : q(0);
        B.xy[2 * n + 1] = in.image_xy ? in.image_xy[2 * r + 1] : q(1);
        B.map[n++] = r;
      }
    }
    if (out.visibility) out.visibility[r] = v;
  }
  out.n_candidates = n;
  if (n < out.need) return fail(out, Status::too_few_points, SelectReason::too_few_candidates);
  for (std::int64_t j = 0; j < 12 * n; ++j)
    if (!std::isfinite(B.U[j])) return fail(out, Status::invalid_input, SelectReason::points_not_finite, B.map[j / 12]);
  return Status::ok;
}

// Does this call need the image-plane hull?  (k = 0, the hull-based methods, the hull start.)
inline bool needs_hull(const SelectSettings& set) {
  const Method meth = set.method;
  return set.k == 0 || meth == Method::hull || meth == Method::chan || meth == Method::max_area ||
         ((meth == Method::exchange || meth == Method::optimal) &&
          (set.start == ExchangeStart::auto_ || set.start == ExchangeStart::hull));
}

// Hull: the candidates' hull (simplified by hull_tol_px) into B.hull, h vertices (0 when not needed).
inline Status take_hull(const SelectSettings& set, Buffers& B, std::int64_t n, SelectOutput& out, std::int64_t& h) {
  h = 0;
  if (!needs_hull(set)) return Status::ok;
  Status s = convex_hull(B.xy, n, HullMethod::monotone, -1, B.hws, B.hull, h);
  if (s == Status::ok) s = simplify_hull(B.xy, B.hull, h, set.hull_tol_px);
  if (s != Status::ok) return fail(out, s, SelectReason::method_failed);
  out.hull_size = h;
  return Status::ok;
}

// Resolve k: 0 is the hull size (raised to the minimum for the DOP-aware methods, every candidate for
// "all"); otherwise between the minimum and the candidates (clamp_k: a larger k takes them all).
inline Status resolve_k(const SelectSettings& set, std::int64_t n, std::int64_t h, SelectOutput& out, std::int64_t& k) {
  const Method meth = set.method;
  if (set.k == 0) {
    k = meth == Method::all ? n : h;
    if (meth != Method::hull && meth != Method::chan && k < out.need) k = out.need;
    return Status::ok;
  }
  k = set.k;
  if (k < out.need) return fail(out, Status::invalid_input, SelectReason::k_below_minimum);
  if (k > n) {
    if (!set.clamp_k) return fail(out, Status::invalid_input, SelectReason::k_above_candidates);
    k = n;
  }
  return Status::ok;
}

// What the linearisation and the hull left of the call's time limit (at least 1e-9 s).
inline double time_left(const SelectSettings& set, std::chrono::steady_clock::time_point t_call) {
  if (set.time_limit_s == kNoTimeLimit) return kNoTimeLimit;
  const double left = set.time_limit_s - seconds_since(t_call);
  return left > 1e-9 ? left : 1e-9;
}

// The algorithms' options from the settings (each algorithm reads the fields it documents).
inline SelectOptions method_options(const SelectSettings& set, std::chrono::steady_clock::time_point t_call) {
  SelectOptions o;
  static_cast<SelectSettings&>(o) = set;  // the settings as given; then what this run derives:
  o.time_limit_s = time_left(set, t_call);
  o.threads = set.method == Method::brute_force ? resolve_threads(set.threads) : 1;
  return o;
}

// A method's run: its result, the size of the selection, and what it proves.
struct MethodRun {
  SelectResult R;
  std::int64_t ks = 0;  // size of the selection (the hull may have fewer than k vertices)
  bool bound = false;  // the method's own lower bound applies (R.phi_lower)
  bool proven = false;  // optimal / brute force: proven optimal (not only within gap_tol)
  Status s = Status::ok;  // ok or time_limit
};

// The usual check after an algorithm: ok and time_limit (a complete subset) go on, the rest fail.
inline Status method_status(Status s, SelectOutput& out) {
  if (s != Status::ok && s != Status::time_limit) return fail(out, s, SelectReason::method_failed);
  return Status::ok;
}

// hull: the whole hull when k >= h; hull (k < h) and chan: the paper's wrap, stopped after k vertices.
inline Status run_hull(const SelectSettings& set, Buffers& B, std::int64_t n, std::int64_t h, std::int64_t k,
                       SelectOutput& out, MethodRun& run) {
  if (set.method == Method::hull && k >= h) {
    for (std::int64_t j = 0; j < h; ++j) B.sel[j] = B.hull[j];
    run.ks = h;
    return Status::ok;
  }
  const Status s = convex_hull(B.xy, n, HullMethod::chan, k, B.hws, B.sel, run.ks);
  if (s != Status::ok) return fail(out, s, SelectReason::method_failed);
  out.capped = run.ks >= k && k < h;
  return Status::ok;
}

// max-area: the largest-area k-gon of the hull vertices, or, for k > h, the hull grown by greedy forward
// selection.
inline Status run_max_area(const SelectProblem& P, Buffers& B, std::int64_t h, std::int64_t k, SelectOptions& o,
                           SelectOutput& out, MethodRun& run) {
  if (h >= 3 && k <= h) {
    for (std::int64_t j = 0; j < h; ++j) {
      B.hxy[2 * j] = B.xy[2 * B.hull[j]];
      B.hxy[2 * j + 1] = B.xy[2 * B.hull[j] + 1];
    }
    double* best = B.A.take_d(max_area_workspace_doubles(h, k));
    std::int64_t* back = B.A.take_i(max_area_workspace_ints(h, k));
    std::int64_t* sub = B.A.take_i(static_cast<std::size_t>(k));
    if (!best || !back || !sub) return fail(out, Status::capacity, SelectReason::capacity);
    const Status s = max_area_kgon(B.hxy, h, k, best, back, sub, out.area_px2);
    if (s != Status::ok) return fail(out, s, SelectReason::method_failed);
    for (std::int64_t j = 0; j < k; ++j) B.sel[j] = B.hull[sub[j]];
    sort_small(B.sel, k);
    return Status::ok;
  }
  o.initial = B.hull;
  o.n_initial = h;
  o.direction = 1;
  run.s = select_greedy(P, k, o, B.A, run.R);
  if (method_status(run.s, out) != Status::ok) return out.status;
  out.grown = true;
  return Status::ok;
}

// exchange / optimal: the start policy (auto: hull, forward, and backward when n <= both_below; above
// kRelaxationStartAbove points also the rounded relaxation), then the search.
inline Status run_exchange_optimal(const SelectSettings& set, const SelectProblem& P, Buffers& B, std::int64_t h,
                                   std::int64_t k, SelectOptions& o, SelectOutput& out, MethodRun& run) {
  const std::int64_t n = P.n;
  const bool exchange = set.method == Method::exchange;
  int mask;
  switch (set.start) {
    case ExchangeStart::hull: mask = 1; break;
    case ExchangeStart::forward: mask = 2; break;
    case ExchangeStart::backward: mask = 4; break;
    // auto: the rounded relaxation only above kRelaxationStartAbove points (O(n) per iteration where
    // backward elimination is O(n^2); measured on far-range n = 1000 it reaches the optimum where the
    // other starts stop 0.2-0.3 % above it; at n = 60 it cost up to 15 ms on paper-scenario instances
    // where its solve needs 1500 iterations, 40x the rest of exchange, for no measured gain at n <= 200)
    default: mask = (h > 0 ? 1 : 0) | 2 | (n <= set.both_below ? 4 : 0) | (n > kRelaxationStartAbove ? 16 : 0); break;
  }
  if (mask & 1) {
    o.initial = B.hull;
    o.n_initial = h;
  }
  if (exchange && set.restarts > 0) mask |= 8;  // perturbation restarts from the best
  o.starts = mask;
  if (exchange) {
    run.s = select_exchange(P, k, o, B.A, run.R);
  } else {
    run.s = select_optimal(P, k, o, B.A, run.R);
    run.bound = true;
    out.nodes = run.R.nodes;
    out.partition = run.R.partition;
    run.proven = run.R.proven;
  }
  if (method_status(run.s, out) != Status::ok) return out.status;
  out.start = run.R.start;
  if (exchange) out.iterations = run.R.nodes;
  return Status::ok;
}

// brute-force: every k-subset (refused above max_subsets without a time limit).
inline Status run_brute_force(const SelectSettings& set, const SelectProblem& P, Buffers& B, std::int64_t k,
                              const SelectOptions& o, SelectOutput& out, MethodRun& run) {
  // C(n, k) saturates at 2^62 (then > any finite max_subsets).  With a time limit, or max_subsets = inf,
  // brute force runs whatever the size: never refused for size when the caller bounded it in time.
  const std::int64_t total = binom_sat(P.n, k);
  if (static_cast<double>(total) > set.max_subsets && set.time_limit_s == kNoTimeLimit)
    return fail(out, Status::invalid_input, SelectReason::too_many_subsets);
  run.s = select_brute_force(P, k, o, B.A, run.R);
  if (method_status(run.s, out) != Status::ok) return out.status;
  // stopped before the first non-singular subset: there is no result to return (found by the fuzzer:
  // the unfilled index buffer was evaluated).  A failure status (every subset examined was singular),
  // so that the usual `st != ok && st != time_limit` check of a caller sees it.
  if (run.s == Status::time_limit && !(run.R.phi < std::numeric_limits<double>::infinity()))
    return fail(out, Status::singular, SelectReason::no_subset_in_time);
  run.bound = run.s == Status::ok;
  run.proven = run.s == Status::ok;
  out.nodes = run.R.nodes;
  return Status::ok;
}

// random: k candidates uniformly without replacement (a partial Fisher-Yates on the seed's stream).
inline void run_random(const SelectSettings& set, Buffers& B, std::int64_t n, std::int64_t k) {
  std::uint64_t st = set.seed;
  std::int64_t* perm = B.flag;
  for (std::int64_t i = 0; i < n; ++i) perm[i] = i;
  for (std::int64_t j = 0; j < k; ++j) {
    const std::int64_t r = j + static_cast<std::int64_t>(uniform_below(st, static_cast<std::uint64_t>(n - j)));
    const std::int64_t t = perm[j];
    perm[j] = perm[r];
    perm[r] = t;
    B.sel[j] = perm[j];
  }
  sort_small(B.sel, k);
}

// Run the method on the n candidates: the selection into B.sel (run.ks of them).
inline Status run_method(const SelectSettings& set, const SelectProblem& P, Buffers& B, std::int64_t h, std::int64_t k,
                         SelectOptions& o, SelectOutput& out, MethodRun& run) {
  const std::int64_t n = P.n;
  run.R.idx = B.sel;
  run.ks = k;
  switch (set.method) {
    case Method::hull:
    case Method::chan: return run_hull(set, B, n, h, k, out, run);
    case Method::max_area: return run_max_area(P, B, h, k, o, out, run);
    case Method::greedy:  // time_limit: a complete subset (the rest chosen at once)
      run.s = select_greedy(P, k, o, B.A, run.R);
      return method_status(run.s, out);
    case Method::exchange:
    case Method::optimal: return run_exchange_optimal(set, P, B, h, k, o, out, run);
    case Method::brute_force: return run_brute_force(set, P, B, k, o, out, run);
    case Method::relaxation:  // time_limit: a rounded subset and a certified bound
      run.s = select_relaxation(P, k, o, B.A, run.R);
      if (method_status(run.s, out) != Status::ok) return out.status;
      run.bound = true;
      out.iterations = run.R.nodes;
      return Status::ok;
    case Method::random: run_random(set, B, n, k); return Status::ok;
    case Method::all:
      for (std::int64_t j = 0; j < k; ++j) B.sel[j] = j;
      return Status::ok;
  }
  return Status::ok;
}

// Evaluate: the selection's DOP from the same rows, and its input row numbers into out.indices.
inline Status evaluate(const SelectSettings& set, const SelectProblem& P, const Buffers& B, const MethodRun& run,
                       SelectOutput& out) {
  if (run.ks < out.need) return fail(out, Status::too_few_points, SelectReason::selection_too_small);
  Mat6 G;
  double phi;
  if (evaluate_subset(P, B.sel, run.ks, G, phi) != Status::ok)
    return fail(out, Status::singular, SelectReason::singular_selection);
  Dop d;
  dop_from_covariance(G, d);
  out.pdop = d.pdop;
  out.adop = d.adop;
  out.gdop = d.gdop;
  out.phi = phi;
  out.value = value_from_phi(set.criterion, phi);
  out.k = run.ks;
  for (std::int64_t j = 0; j < run.ks; ++j) out.indices[j] = B.map[B.sel[j]];
  return Status::ok;
}

// The certificate's lower bound on phi: the relaxation on the selection's size, in the method's arena
// (the method is done) and within what is left of the time limit.
inline double certificate_phi(const SelectSettings& set, const SelectProblem& P, Buffers& B, std::int64_t ks,
                              std::chrono::steady_clock::time_point t_call) {
  B.A.ud = 0;  // the method is done: its arena is free again
  B.A.ui = 0;
  SelectResult C;
  C.idx = B.flag;
  SelectOptions co;
  co.rel_tol = set.rel_tol;
  co.time_limit_s = time_left(set, t_call);  // the certificate shares the call's time budget
  const Status cs = select_relaxation(P, ks, co, B.A, C);
  if ((cs == Status::ok || cs == Status::time_limit) && C.phi_lower > -std::numeric_limits<double>::infinity())
    return C.phi_lower;
  return is_trace(set.criterion) ? 0.0 : -std::numeric_limits<double>::infinity();  // always valid
}

// phi of all n candidates together: a lower bound on phi of every subset (adding a point never
// increases phi), always finite where a selection exists, so a certificate is finite even when a
// time or node limit stopped the relaxation before its first bound (issue #22, bug 4).  One pass
// over the rows; -inf when the candidates' information is singular (it cannot be: the selection's
// is not).
inline double all_points_phi(const SelectProblem& P, Buffers& B) {
  for (std::int64_t i = 0; i < P.n; ++i) B.flag[i] = i;
  Mat6 G;
  double phi;
  if (evaluate_subset(P, B.flag, P.n, G, phi) != Status::ok) return -std::numeric_limits<double>::infinity();
  return phi;
}

// Certify: the bound (the method's own, or with certify the relaxation's, floored by all points' phi)
// and the gap.
inline void certify(const SelectSettings& set, const SelectProblem& P, Buffers& B, const MethodRun& run,
                    Status method_st, std::chrono::steady_clock::time_point t_call, SelectOutput& out) {
  double phi_lb = -std::numeric_limits<double>::infinity();
  if (run.bound && run.R.phi_lower > -std::numeric_limits<double>::infinity()) {
    phi_lb = run.R.phi_lower;
    out.has_bound = true;
  } else if (set.certify) {
    phi_lb = certificate_phi(set, P, B, run.ks, t_call);
    out.has_bound = true;
  }
  if (!out.has_bound) return;
  phi_lb = std::max(phi_lb, all_points_phi(P, B));
  double lb = value_from_phi(set.criterion, phi_lb);
  double gap;
  if (!is_trace(set.criterion)) gap = out.value - lb;
  else gap = lb > 0 ? out.value / lb - 1.0 : std::numeric_limits<double>::infinity();
  if (gap < 0.0 && gap > -1e-9) {  // bound and value agree to rounding: the search closed the gap
    lb = out.value;
    gap = 0.0;
  }
  out.lower_bound = lb;
  out.gap = gap;
  out.proven_optimal = run.proven && method_st == Status::ok;
}

}  // namespace engine_detail

inline Status select(const SelectInput& in, const SelectSettings& set, SelectWorkspace& ws, SelectOutput& out) {
  using namespace engine_detail;
  // The time limit counts from here: linearisation, the hull and the method share it (the method gets
  // what is left), so the whole call, not only the method, is bounded.
  const auto t_call = std::chrono::steady_clock::now();
  reset_output(out, in.m);
  Status s = check_settings(set, out);
  Buffers B;
  if (s == Status::ok) s = reserve(in, set, ws, out, B);
  std::int64_t n = 0, h = 0, k = 0;
  if (s == Status::ok) s = classify(in, set, B, out, n);
  if (s == Status::ok) s = take_hull(set, B, n, out, h);
  if (s == Status::ok) s = resolve_k(set, n, h, out, k);
  if (s != Status::ok) return s;
  const SelectProblem P{B.U, n, set.criterion};
  SelectOptions o = method_options(set, t_call);
  MethodRun run;
  s = run_method(set, P, B, h, k, o, out, run);
  if (s != Status::ok) return s;
  out.seconds = seconds_since(t_call);
  out.evaluated = run.R.evaluated;  // 0 for the methods that count nothing
  const Status method_st = run.s == Status::time_limit ? Status::time_limit : Status::ok;
  s = evaluate(set, P, B, run, out);
  if (s != Status::ok) return s;
  certify(set, P, B, run, method_st, t_call, out);
  out.status = method_st;
  return method_st;
}

// Convenience overload: the plain case (no measured coordinates, every point a candidate).
inline Status select(const Camera& cam, const Pose& pose, const double* points, std::int64_t m, const double* sigma_px,
                     const SelectSettings& set, SelectWorkspace& ws, SelectOutput& out) {
  SelectInput in;
  in.camera = cam;
  in.pose = pose;
  in.points = points;
  in.m = m;
  in.sigma_px = sigma_px;
  return select(in, set, ws, out);
}

}  // namespace hullnav
