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

#include "select_common.hpp"

namespace hullnav {

namespace detail {

// Drop points from S (m entries) until k remain.  S is compacted in place.
inline Status backward_from(const SelectProblem& P, std::int64_t* S, std::int64_t m, std::int64_t k, Mat6& G,
                            double& phi) {
  Status s = evaluate_subset(P, S, m, G, phi);
  if (s != Status::ok) return s;
  std::int64_t since = 0;
  while (m > k) {
    double best = std::numeric_limits<double>::infinity();
    std::int64_t bj = -1;
    Rank2 br;
    for (std::int64_t j = 0; j < m; ++j) {
      Rank2 r;
      if (!rank2_delta(P.crit, G, point_U(P.U, S[j]), -1.0, r)) continue;
      if (r.dphi < best) {
        best = r.dphi;
        bj = j;
        br = r;
      }
    }
    if (bj < 0) return Status::singular;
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

// Add points to S (m entries, capacity k) until k.  member: n flags (1 = in S), updated.
inline Status forward_from(const SelectProblem& P, std::int64_t* S, std::int64_t m, std::int64_t k,
                           std::int64_t* member, Mat6& G, double& phi) {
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
    for (std::int64_t i = 0; i < P.n; ++i) {
      if (member[i]) continue;
      Rank2 r;
      rank2_delta(P.crit, G, point_U(P.U, i), 1.0, r, -1.0);
      if (r.dphi < best) {
        best = r.dphi;
        bi = i;
        br = r;
      }
    }
    if (bi < 0) return Status::invalid_input;
    rank2_apply(G, br, 1.0);
    member[bi] = 1;
    S[m++] = bi;
  }
  return evaluate_subset(P, S, m, G, phi);
}

}  // namespace detail

inline std::size_t greedy_workspace_ints(std::int64_t n) { return static_cast<std::size_t>(2 * n); }

inline Status select_greedy(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                            SelectResult& R) {
  Status s = check_problem(P, k, R);
  if (s != Status::ok) return R.status = s;
  std::int64_t* S = ws.take_i(static_cast<std::size_t>(P.n));
  std::int64_t* member = ws.take_i(static_cast<std::size_t>(P.n));
  if (!S || !member) return R.status = Status::capacity;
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
    s = detail::forward_from(P, S, m, k, member, G, R.phi);
  } else {
    if (!opt.initial) {
      for (std::int64_t i = 0; i < P.n; ++i) S[i] = i;
      m = P.n;
    }
    if (m < k) return R.status = Status::invalid_input;
    s = detail::backward_from(P, S, m, k, G, R.phi);
  }
  if (s != Status::ok) return R.status = s;
  for (std::int64_t j = 0; j < k; ++j) R.idx[j] = S[j];
  sort_small(R.idx, k);
  R.k = k;
  return R.status = Status::ok;
}

}  // namespace hullnav
