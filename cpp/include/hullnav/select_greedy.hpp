// hullnav — greedy selection with rank-2 updates ("greedy").
//
// Backward elimination (direction -1, the default): start from a set (all points, or opt.initial)
// and repeatedly drop the point whose removal raises phi least, using the rank-2 downdate
// G' = G + V (I - U^T V)^{-1} V^T; O(n^2) rank-2 evaluations in all.  A point whose removal would
// make the set singular (capacitance eigenvalue below 1e-9) is never dropped.
//
// Forward selection (direction +1): start from a set (empty, or opt.initial) and repeatedly add the
// point that lowers phi most.  While the set is too small to fix a pose its information is
// singular, so the forward pass works on A + rho D with D = diag(sum of all points' information)
// and rho = 1e-9 (documented regularisation; the final subset is evaluated without it).
#pragma once

#include <algorithm>

#include "select_common.hpp"

namespace hullnav {

namespace detail {

// Drop points from S (m entries) until k remain.  S is compacted in place.  dl / cost (n doubles,
// scratch): when the deadline passes, the points still to drop are dropped at once (the m - k with
// the smallest removal cost in the current pass), so the call ends within one O(m) pass.
inline Status backward_from(const SelectProblem& P, std::int64_t* S, std::int64_t m, std::int64_t k, Mat6& G,
                            double& phi, const Deadline* dl = nullptr, double* cost = nullptr) {
  Status s = evaluate_subset(P, S, m, G, phi);
  if (s != Status::ok) return s;
  std::int64_t since = 0;
  while (m > k) {
    double best = std::numeric_limits<double>::infinity();
    std::int64_t bj = -1;
    Rank2 br;
    bool cut = false;  // the deadline passed inside this pass: the members not yet costed are kept
    for (std::int64_t j = 0; j < m; ++j) {
      if (cost && dl && (j & 511) == 511 && dl->passed()) {
        for (std::int64_t q = j; q < m; ++q) cost[S[q]] = std::numeric_limits<double>::infinity();
        cut = true;
        break;
      }
      Rank2 r;
      const bool ok = rank2_delta(P.crit, G, point_U(P.U, S[j]), -1.0, r);
      if (cost) cost[S[j]] = ok ? r.dphi : std::numeric_limits<double>::infinity();
      if (!ok) continue;
      if (r.dphi < best) {
        best = r.dphi;
        bj = j;
        br = r;
      }
    }
    if (bj < 0 && !cut) return Status::singular;
    if (cost && dl && (cut || dl->passed())) {  // out of time: keep the k points with the largest removal cost
      std::nth_element(S, S + k, S + m, [&](std::int64_t x, std::int64_t y) { return cost[x] > cost[y]; });
      m = k;
      break;
    }
    S[bj] = S[m - 1];
    --m;
    if (++since >= 16) {
      since = 0;
      s = evaluate_subset(P, S, m, G, phi);
      if (s != Status::ok) return s;
    } else {
      rank2_apply(G, br, -1.0);
      phi += best;
    }
  }
  return evaluate_subset(P, S, m, G, phi);
}

// Add points to S (m entries, capacity k) until k.  member: n flags (1 = in S), updated.  dl / gain
// (n doubles, scratch): when the deadline passes, the remaining k - m points are added at once (the
// best of the current pass), so the call ends within one O(n) pass.
inline Status forward_from(const SelectProblem& P, std::int64_t* S, std::int64_t m, std::int64_t k,
                           std::int64_t* member, Mat6& G, double& phi, const Deadline* dl = nullptr,
                           double* gain = nullptr) {
  Mat6 A;
  info_of(P.U, S, m, A);
  Mat6 Aall = Mat6::Zero();
  for (std::int64_t i = 0; i < P.n; ++i) add_point(Aall, P.U, i);
  for (int r = 0; r < 6; ++r) {
    if (!(Aall(r, r) > 0)) return Status::singular;
    A(r, r) += 1e-9 * Aall(r, r);
  }
  Eigen::LLT<Mat6> llt(A);
  if (llt.info() != Eigen::Success) return Status::singular;
  G = llt.solve(Mat6::Identity());
  while (m < k) {
    double best = std::numeric_limits<double>::infinity();
    std::int64_t bi = -1;
    Rank2 br;
    std::int64_t scan_end = P.n, scanned = 0;  // a deadline inside the pass cuts it at scan_end
    for (std::int64_t i = 0; i < P.n; ++i) {
      if (member[i]) continue;
      if (gain && dl && (++scanned & 511) == 0 && scanned > k - m && dl->passed()) {
        scan_end = i;
        break;
      }
      Rank2 r;
      rank2_delta(P.crit, G, point_U(P.U, i), 1.0, r, -1.0);
      if (gain) gain[i] = r.dphi;
      if (r.dphi < best) {
        best = r.dphi;
        bi = i;
        br = r;
      }
    }
    if (bi < 0) return Status::invalid_input;
    if (gain && dl && k - m > 1 && (scan_end < P.n || dl->passed())) {
      // out of time: the k - m best of this pass, kept in a max-heap (by gain) in S[m..k)
      const std::int64_t r = k - m;
      std::int64_t h = 0;
      auto cmp = [&](std::int64_t x, std::int64_t y) { return gain[x] < gain[y]; };
      for (std::int64_t i = 0; i < scan_end; ++i) {
        if (member[i]) continue;
        if (h < r) {
          S[m + h++] = i;
          std::push_heap(S + m, S + m + h, cmp);
        } else if (gain[i] < gain[S[m]]) {
          std::pop_heap(S + m, S + m + h, cmp);
          S[m + h - 1] = i;
          std::push_heap(S + m, S + m + h, cmp);
        }
      }
      for (std::int64_t j = m; j < k; ++j) member[S[j]] = 1;
      m = k;
      break;
    }
    rank2_apply(G, br, 1.0);
    member[bi] = 1;
    S[m++] = bi;
  }
  return evaluate_subset(P, S, m, G, phi);
}

}  // namespace detail

constexpr std::size_t greedy_workspace_ints(std::int64_t n) { return static_cast<std::size_t>(2 * n); }
constexpr std::size_t greedy_workspace_doubles(std::int64_t n) { return static_cast<std::size_t>(n); }

// Status time_limit (with a complete k-subset: the remaining points chosen at once from the last
// pass) when opt.time_limit_s stopped it.
inline Status select_greedy(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                            SelectResult& R) {
  Status s = check_problem(P, k, R, &opt);
  if (s != Status::ok) return R.status = s;
  const Deadline dl(opt.time_limit_s);
  std::int64_t* S = ws.take_i(static_cast<std::size_t>(P.n));
  std::int64_t* member = ws.take_i(static_cast<std::size_t>(P.n));
  double* scratch = ws.take_d(static_cast<std::size_t>(P.n));
  if (!S || !member || !scratch) return R.status = Status::capacity;
  for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
  std::int64_t m = 0;
  if (opt.initial) {
    for (std::int64_t j = 0; j < opt.n_initial; ++j) {
      const std::int64_t i = opt.initial[j];
      if (i < 0 || i >= P.n || member[i]) return R.status = Status::invalid_input;
      member[i] = 1;
      S[m++] = i;
    }
  }
  Mat6 G;
  if (opt.direction >= 0) {
    if (m > k) return R.status = Status::invalid_input;
    s = detail::forward_from(P, S, m, k, member, G, R.phi, &dl, scratch);
  } else {
    if (!opt.initial) {
      for (std::int64_t i = 0; i < P.n; ++i) S[i] = i;
      m = P.n;
    }
    if (m < k) return R.status = Status::invalid_input;
    s = detail::backward_from(P, S, m, k, G, R.phi, &dl, scratch);
  }
  if (s != Status::ok) return R.status = s;
  for (std::int64_t j = 0; j < k; ++j) R.idx[j] = S[j];
  sort_small(R.idx, k);
  R.k = k;
  return R.status = dl.passed() ? Status::time_limit : Status::ok;
}

}  // namespace hullnav
