// hullnav — the selection settings: the one object that says how to select, from Python to the engine.
//
//     hullnav::SelectSettings s;            // every field has its default (the same in C++ and Python)
//     s.method = hullnav::Method::optimal;
//     s.k = 8;
//     hullnav::SelectReason why;
//     if (!hullnav::check(s, &why)) std::puts(hullnav::reason_message(why));
//
// The engine (engine.hpp) checks the settings with the same check() before it does anything else, and
// Python's hullnav.select builds this very struct (bound as hullnav.SelectSettings) from its keywords.
// Adding an option: a field here, its line in check(), its name in the binding, its docs.
#pragma once

#include <cstdint>
#include <limits>

#include "model.hpp"
#include "status.hpp"

namespace hullnav {

enum class Criterion : int { pdop = 0, adop = 1, gdop = 2, logdet = 3 };
constexpr int kCriterionCount = 4;

// "No time limit" for SelectSettings::time_limit_s.
constexpr double kNoTimeLimit = std::numeric_limits<double>::infinity();

enum class Method : int {
  hull = 0,         // the paper's selection: the image-plane convex hull (k caps it by the paper's wrap)
  chan = 1,         // the paper's two-stage Chan/Graham hull, stopped after k vertices
  max_area = 2,     // the largest-area k-gon among the hull vertices
  greedy = 3,       // greedy backward elimination (or forward selection) with rank-2 updates
  exchange = 4,     // best-improvement swaps from the hull / greedy starts (recommended)
  relaxation = 5,   // the continuous relaxation rounded to the k largest weights, with its bound
  optimal = 6,      // exact branch and bound (certified; gap_tol, time_limit)
  brute_force = 7,  // every k-subset, revolving-door order, rank-2 updates, threads
  random = 8,       // k candidates uniformly without replacement (a baseline; seed)
  all = 9,          // every candidate (or the first k)
};
constexpr int kMethodCount = 10;

inline const char* method_name(Method m) {
  switch (m) {
    case Method::hull: return "hull";
    case Method::chan: return "chan";
    case Method::max_area: return "max-area";
    case Method::greedy: return "greedy";
    case Method::exchange: return "exchange";
    case Method::relaxation: return "relaxation";
    case Method::optimal: return "optimal";
    case Method::brute_force: return "brute-force";
    case Method::random: return "random";
    case Method::all: return "all";
  }
  return "?";
}

inline const char* criterion_name(Criterion c) {
  switch (c) {
    case Criterion::pdop: return "pdop";
    case Criterion::adop: return "adop";
    case Criterion::gdop: return "gdop";
    case Criterion::logdet: return "logdet";
  }
  return "?";
}

// Exchange / optimal start policy.  auto_: the hull (trimmed or grown to k) and greedy forward
// selection, plus greedy backward elimination when n <= both_below, plus the rounded continuous
// relaxation when n > kRelaxationStartAbove (200); the best local optimum wins (then the
// perturbation restarts, on the two best).
enum class ExchangeStart : int { auto_ = 0, hull = 1, forward = 2, backward = 3 };
// auto start: the rounded continuous relaxation is a start only above this many candidate points
inline constexpr std::int64_t kRelaxationStartAbove = 200;

// Why a call was refused (SelectOutput::reason, or check()'s answer), so that a caller can say exactly
// what is wrong: reason_message() gives the text.
enum class SelectReason : int {
  none = 0,
  bad_method,          // method out of range
  bad_criterion,       // criterion out of range
  bad_attitude,        // attitude out of range
  bad_k,               // k < 0
  bad_time_limit,      // time_limit_s not +inf and not finite > 0
  bad_gap_tol,         // gap_tol not finite >= 0
  bad_threads,         // threads not in 0..kMaxThreadsSetting
  bad_start,           // start out of range
  bad_both_below,      // both_below < 0
  bad_restarts,        // restarts not in 0..kMaxRestarts
  bad_direction,       // direction not -1 or +1
  bad_max_nodes,       // max_nodes < 1
  bad_max_subsets,     // max_subsets not >= 1 (+inf: no cap)
  bad_rel_tol,         // rel_tol not in (0, 1)
  bad_max_iter,        // max_iter < 0
  bad_hull_tol,        // hull_tol_px not finite >= 0
  bad_input,           // null pointers / negative m
  points_not_finite,   // reason_index: the first such row
  image_not_finite,    // a measured image coordinate is not finite (reason_index: the row)
  bad_sigma,           // sigma_px not finite > 0 (reason_index: the row)
  bad_candidate,       // a candidate index out of range or repeated (reason_index: its position)
  bad_pose,            // pose or camera not finite / invalid
  gimbal_lock,         // Euler attitude at theta = +-90 deg: use Attitude::rotvec_camera
  k_below_minimum,     // k < 4 (planar) or 6
  k_above_candidates,  // k > number of candidates (and not clamp_k)
  too_few_candidates,  // fewer candidates than a pose needs
  too_many_subsets,    // brute force: C(n, k) > max_subsets and no time limit
  selection_too_small, // the method returned fewer points than a pose needs (e.g. a triangular hull)
  singular_selection,  // the selection's H^T H is numerically singular
  capacity,            // the workspace is too small
  method_failed,       // the method itself failed (status says how)
  no_subset_in_time,   // brute force: the time limit ran out before any non-singular k-subset was found
                       // (status singular: every subset examined was)
  bad_point_cov,       // a point covariance not finite, symmetric, positive definite, in range (reason_index)
  sigma_and_point_cov, // both sigma_px and point_cov given (one noise model per call)
};
constexpr int kSelectReasonCount = static_cast<int>(SelectReason::sigma_and_point_cov) + 1;

constexpr int kMaxThreadsSetting = 1024;
constexpr int kMaxRestarts = 1000;

// How to select.  One struct for the whole path: Python's keywords fill it (hullnav.SelectSettings),
// the engine checks it once (check()) and every method reads its own fields from it.
struct SelectSettings {
  Method method = Method::exchange;
  std::int64_t k = 0;                   // 0: the hull size (the paper's convention)
  Criterion criterion = Criterion::pdop;
  Attitude attitude = Attitude::euler_paper;
  bool certify = false;                 // add the relaxation's lower bound on the best k-subset
  bool clamp_k = false;                 // a k above the candidates takes them all instead of failing
  double time_limit_s = kNoTimeLimit;   // +inf: none; else finite > 0, checked in every phase of every
                                       // method (wall time <= about 1.2 x the limit + 1 ms)
  double gap_tol = 1e-4;  // optimal: stop once value <= (1 + gap_tol) x the proven bound
                          // (log det: additive); 0: proven exact
  std::uint64_t seed = 0;  // random
  int threads = 1;  // brute-force: 0 = hardware concurrency; 1 never starts a thread
  ExchangeStart start = ExchangeStart::auto_;  // exchange / optimal
  std::int64_t both_below = 40;  // exchange auto start: also backward greedy when n <= both_below
  int restarts = 2;  // exchange: perturbation restarts from the two best starts (0: none)
  int direction = -1;  // greedy: -1 backward elimination, +1 forward selection
  std::int64_t max_nodes = 10000000;  // optimal: node limit (status time_limit when hit)
  double max_subsets = 2e9;  // brute-force: refuse more subsets unless a time limit is set
                             // (+inf: no cap)
  double rel_tol = 1e-7;  // relaxation / certify: relative convergence of the bound
  std::int64_t max_iter = 0;  // relaxation: iterations (0: automatic)
  double hull_tol_px = 0.0;  // hull: drop vertices within this distance of their neighbours' line
                             // (simplify_hull, hull.hpp); 0: the strict exact hull
};

// Is `s` a valid set of settings?  On false, *why (when given) says which field is wrong.  The engine
// runs exactly this check first; a caller may run it earlier (when the settings are built, as
// Ceres's Solver::Options::IsValid).
constexpr bool check(const SelectSettings& s, SelectReason* why = nullptr) {
  SelectReason r = SelectReason::none;
  const int mi = static_cast<int>(s.method), ci = static_cast<int>(s.criterion);
  const int ai = static_cast<int>(s.attitude), st = static_cast<int>(s.start);
  const double dmax = std::numeric_limits<double>::max();
  if (mi < 0 || mi >= kMethodCount) r = SelectReason::bad_method;
  else if (ci < 0 || ci >= kCriterionCount) r = SelectReason::bad_criterion;
  else if (ai < 0 || ai > 1) r = SelectReason::bad_attitude;
  else if (s.k < 0) r = SelectReason::bad_k;
  else if (!(s.time_limit_s == kNoTimeLimit || (s.time_limit_s > 0 && s.time_limit_s <= dmax)))
    r = SelectReason::bad_time_limit;
  else if (!(s.gap_tol >= 0 && s.gap_tol <= dmax)) r = SelectReason::bad_gap_tol;
  else if (s.threads < 0 || s.threads > kMaxThreadsSetting) r = SelectReason::bad_threads;
  else if (st < 0 || st > 3) r = SelectReason::bad_start;
  else if (s.both_below < 0) r = SelectReason::bad_both_below;
  else if (s.restarts < 0 || s.restarts > kMaxRestarts) r = SelectReason::bad_restarts;
  else if (s.direction != 1 && s.direction != -1) r = SelectReason::bad_direction;
  else if (s.max_nodes < 1) r = SelectReason::bad_max_nodes;
  else if (!(s.max_subsets >= 1)) r = SelectReason::bad_max_subsets;
  else if (!(s.rel_tol > 0 && s.rel_tol < 1)) r = SelectReason::bad_rel_tol;
  else if (s.max_iter < 0) r = SelectReason::bad_max_iter;
  else if (!(s.hull_tol_px >= 0 && s.hull_tol_px <= dmax)) r = SelectReason::bad_hull_tol;
  if (why) *why = r;
  return r == SelectReason::none;
}

// One line that says what a refusal means (the Python exceptions start from the same texts).
inline const char* reason_message(SelectReason r) {
  switch (r) {
    case SelectReason::none: return "ok";
    case SelectReason::bad_method:
      return "unknown method (choose from hull, chan, max-area, greedy, exchange, relaxation, optimal, "
             "brute-force, random, all)";
    case SelectReason::bad_criterion: return "criterion must be pdop, adop, gdop or logdet";
    case SelectReason::bad_attitude: return "attitude must be euler or rotvec";
    case SelectReason::bad_k: return "k must be >= 0 (0: the hull size)";
    case SelectReason::bad_time_limit: return "time_limit must be a finite number of seconds > 0 (or no limit)";
    case SelectReason::bad_gap_tol: return "gap_tol must be a finite number >= 0 (0: exact)";
    case SelectReason::bad_threads: return "threads must be an integer in 0..1024 (0: all cores)";
    case SelectReason::bad_start: return "start must be auto, hull, forward or backward";
    case SelectReason::bad_both_below: return "both_below must be an integer >= 0";
    case SelectReason::bad_restarts: return "restarts must be an integer in 0..1000";
    case SelectReason::bad_direction: return "direction must be backward (-1) or forward (+1)";
    case SelectReason::bad_max_nodes: return "max_nodes must be an integer >= 1";
    case SelectReason::bad_max_subsets: return "max_subsets must be >= 1 (inf: no cap)";
    case SelectReason::bad_rel_tol: return "rel_tol must be a finite number in (0, 1)";
    case SelectReason::bad_max_iter: return "max_iter must be an integer >= 0 (0: automatic)";
    case SelectReason::bad_hull_tol: return "hull_tol_px must be a finite number >= 0";
    case SelectReason::bad_input: return "invalid input buffers (null pointer or negative size)";
    case SelectReason::points_not_finite: return "points are not finite (NaN or inf)";
    case SelectReason::image_not_finite: return "image_xy is not finite (NaN or inf)";
    case SelectReason::bad_sigma: return "sigma_px must be finite and > 0 for every point";
    case SelectReason::bad_candidate: return "candidates: index out of range or repeated";
    case SelectReason::bad_pose: return "camera or pose is not valid (finite values, f > 0)";
    case SelectReason::gimbal_lock:
      return "the Euler attitude is at gimbal lock (theta = +-90 deg): its Jacobian is singular; use the "
             "rotation-vector attitude";
    case SelectReason::k_below_minimum: return "k is below the minimum a pose needs (4 planar, 6 otherwise)";
    case SelectReason::k_above_candidates: return "k exceeds the number of candidate points";
    case SelectReason::too_few_candidates: return "too few visible points to fix a pose (4 planar, 6 otherwise)";
    case SelectReason::too_many_subsets:
      return "brute-force: C(n, k) exceeds max_subsets; use the optimal method, or pass a time limit or a "
             "larger max_subsets";
    case SelectReason::selection_too_small: return "the method selected fewer points than a pose needs";
    case SelectReason::singular_selection:
      return "the selected points cannot give a pose (H^T H is numerically singular)";
    case SelectReason::capacity: return "the workspace is too small (see select_workspace_size)";
    case SelectReason::method_failed: return "the selection method failed (see the status)";
    case SelectReason::no_subset_in_time:
      return "the time limit ran out before any k-subset that gives a pose was found";
    case SelectReason::bad_point_cov:
      return "point_cov must be a finite, symmetric, positive definite 2x2 covariance (px^2) for every point, with "
             "eigenvalues in [1e-12, 1e12]";
    case SelectReason::sigma_and_point_cov: return "give sigma_px or point_cov, not both";
  }
  return "unknown reason";
}

}  // namespace hullnav
