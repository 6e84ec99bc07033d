// hullnav — exact selection by branch and bound ("optimal").
//
// Depth-first search over fixings (each point free, fixed in, or fixed out), with a trail so that
// backtracking only undoes what a node changed.  At each node:
//   1. leaves: |in| = k, or |in| + |free| = k, are evaluated exactly; infeasible nodes are dropped;
//   2. the node relaxation (select_relax.hpp) is solved from the current weights; the node is pruned
//      when its Frank–Wolfe bound proves f* >= incumbent (minus a relative 1e-10 tie tolerance), or
//      when even A(in + free) is singular (every subset of the node is singular);
//   3. rounding heuristic: in + the m largest free weights, evaluated exactly, may improve the incumbent;
//   4. bound-based fixing: the same linearisation bounds every child, so for a free point i the bound
//      of the child "i out" is lb + g_(m+1) - g_i (i among the m best) and of "i in" is lb + g_i - g_(m);
//      a child whose bound reaches the incumbent is empty of better subsets, and i is fixed the other
//      way (then the node is solved again);
//   5. otherwise branch on the most fractional free weight (the nearer value first).
// The incumbent starts from exchange (select_exchange.hpp).  A time or node limit returns the
// incumbent with the smallest bound among the open nodes (status time_limit); without a limit the
// returned subset is optimal and phi_lower = phi.
#pragma once

#include "select_exchange.hpp"
#include "select_relax.hpp"

namespace hullnav {

inline std::size_t optimal_workspace_ints(std::int64_t n, std::int64_t k) {
  return static_cast<std::size_t>(4 * n + 3 * n + 5 * (n + 2) + 2 * k);
}
inline std::size_t optimal_workspace_doubles(std::int64_t n, std::int64_t k) {
  return exchange_workspace_doubles(n, k) + relax_workspace_doubles(n) + static_cast<std::size_t>(n + 2);
}

inline Status select_optimal(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                             SelectResult& R) {
  Status s = check_problem(P, k, R, &opt);
  if (s != Status::ok) return R.status = s;
  const std::int64_t n = P.n;
  const Deadline dl(opt.time_limit_s);
  R.proven = false;
  // incumbent from exchange
  SelectResult E;
  E.idx = ws.take_i(static_cast<std::size_t>(k));
  std::int64_t* tmp = ws.take_i(static_cast<std::size_t>(k));
  if (!E.idx || !tmp) return R.status = Status::capacity;
  {
    const std::size_t ui = ws.ui, ud = ws.ud;
    s = exchange_with_deadline(P, k, opt, ws, E, dl);
    ws.ui = ui;
    ws.ud = ud;
    if (s != Status::ok && s != Status::time_limit) return R.status = s;
    if (!(E.phi < std::numeric_limits<double>::infinity())) return R.status = Status::singular;
  }
  double inc = E.phi;
  for (std::int64_t j = 0; j < k; ++j) R.idx[j] = E.idx[j];
  R.k = k;
  if (k == n) {
    R.phi = inc;
    R.phi_lower = inc;
    R.proven = true;
    return R.status = Status::ok;
  }
  RelaxWork W;
  W.w = ws.take_d(static_cast<std::size_t>(n));
  W.g = ws.take_d(static_cast<std::size_t>(n));
  W.state = ws.take_i(static_cast<std::size_t>(n));
  W.scratch = ws.take_i(static_cast<std::size_t>(n));
  std::int64_t* trail = ws.take_i(static_cast<std::size_t>(n));
  std::int64_t* fmark = ws.take_i(static_cast<std::size_t>(n + 2));
  std::int64_t* fmark2 = ws.take_i(static_cast<std::size_t>(n + 2));
  std::int64_t* fvar = ws.take_i(static_cast<std::size_t>(n + 2));
  std::int64_t* fstage = ws.take_i(static_cast<std::size_t>(n + 2));
  std::int64_t* fval = ws.take_i(static_cast<std::size_t>(n + 2));
  double* flb = ws.take_d(static_cast<std::size_t>(n + 2));
  if (!W.w || !W.g || !W.state || !W.scratch || !trail || !fmark || !fmark2 || !fvar || !fstage || !fval || !flb)
    return R.status = Status::capacity;
  for (std::int64_t i = 0; i < n; ++i) {
    W.state[i] = 0;
    W.w[i] = 0.0;
    W.g[i] = 0.0;
  }
  for (std::int64_t j = 0; j < k; ++j) W.w[E.idx[j]] = 1.0;  // warm start at the incumbent
  std::int64_t nt = 0, nin = 0, nout = 0;
  auto fix = [&](std::int64_t i, std::int64_t v) {
    W.state[i] = v;
    trail[nt++] = i;
    if (v == 1) ++nin;
    else ++nout;
  };
  auto undo_to = [&](std::int64_t mark) {
    while (nt > mark) {
      const std::int64_t i = trail[--nt];
      if (W.state[i] == 1) --nin;
      else --nout;
      W.state[i] = 0;
    }
  };
  // Pruning threshold: a node whose bound reaches thr() holds no subset better than the incumbent by
  // more than the tie tolerance (1e-10 relative) or, with gap_tol > 0, by more than gap_tol on the
  // reported criterion (PDOP = sqrt(phi): lb >= inc / (1 + gap_tol)^2; logdet: lb >= inc - gap_tol).
  // Every bound that pruned is remembered (pruned_lb), so the returned phi_lower stays certified.
  const bool trace = is_trace(P.crit);
  const double gtol = opt.gap_tol;
  auto thr = [&]() {
    const double tie = inc - 1e-10 * std::abs(inc);
    if (!(gtol > 0)) return tie;
    return std::min(tie, trace ? inc / ((1.0 + gtol) * (1.0 + gtol)) : inc - gtol);
  };
  auto slack = [&]() { return inc - thr(); };
  double pruned_lb = std::numeric_limits<double>::infinity();
  auto note_prune = [&](double b) { pruned_lb = std::min(pruned_lb, b); };
  auto try_subset = [&](const std::int64_t* idx) {
    Mat6 G;
    double phi;
    if (evaluate_subset(P, idx, k, G, phi) == Status::ok && phi < inc) {
      inc = phi;
      for (std::int64_t j = 0; j < k; ++j) R.idx[j] = idx[j];
    }
  };
  const std::int64_t maxit = opt.max_iter > 0 ? opt.max_iter : 200 + n;
  std::int64_t depth = 0;
  fstage[0] = 0;
  flb[0] = -std::numeric_limits<double>::infinity();
  bool limited = false;
  double open_lb = std::numeric_limits<double>::infinity();
  R.nodes = 0;
  bool use_g = false;
  while (depth >= 0) {
    const std::int64_t d = depth;
    if (fstage[d] == 0) {
      if (R.nodes >= opt.max_nodes || dl.passed()) {
        limited = true;
        open_lb = flb[d];  // this node's parent bound
        for (std::int64_t e = 0; e < d; ++e)
          if (fstage[e] == 1) open_lb = std::min(open_lb, flb[e]);
        break;
      }
      fmark[d] = nt;
      const double lb_parent = flb[d];
      bool pruned = false;
      std::int64_t bvar = -1, bval = 1;
      double node_lb = lb_parent;
      for (int round = 0; round < 8; ++round) {
        const std::int64_t nf = n - nin - nout;
        const std::int64_t m = k - nin;
        if (m < 0 || nf < m) { pruned = true; break; }
        if (m == 0 || nf == m) {
          std::int64_t q = 0;
          for (std::int64_t i = 0; i < n; ++i)
            if (W.state[i] == 1 || (m > 0 && W.state[i] == 0)) tmp[q++] = i;
          try_subset(tmp);
          pruned = true;
          break;
        }
        RelaxResult rr;
        ++R.nodes;
        // every node (the root included) stops 4 iterations after f(w) falls below the incumbent
        // (measured: running the root to its whole budget made uniform n = 1000 about 3x slower)
        relax_solve(P, k, W, inc, slack(), maxit, 1e-9, use_g, rr, &dl, 4);
        use_g = true;
        if (rr.singular) { pruned = true; break; }
        node_lb = std::max(node_lb, rr.best_lb);
        // rounding heuristic
        {
          std::int64_t q = 0, f = 0;
          for (std::int64_t i = 0; i < n; ++i) {
            if (W.state[i] == 1) tmp[q++] = i;
            else if (W.state[i] == 0) W.scratch[f++] = i;
          }
          std::nth_element(W.scratch, W.scratch + (m - 1), W.scratch + f, [&](std::int64_t x, std::int64_t y) {
            return W.w[x] > W.w[y] || (W.w[x] == W.w[y] && W.g[x] < W.g[y]);
          });
          for (std::int64_t r = 0; r < m; ++r) tmp[q++] = W.scratch[r];
          try_subset(tmp);
        }
        if (node_lb >= thr()) {
          note_prune(node_lb);
          pruned = true;
          break;
        }
        // bound-based fixing from the last linearisation
        std::int64_t nfix = 0;
        const double lb = rr.lb;
        for (std::int64_t i = 0; i < n; ++i) {
          if (W.state[i] != 0) continue;
          const double gi = W.g[i];
          if (gi <= rr.g_m) {  // (one of) the m best: test the child "i out"
            if (std::isfinite(rr.g_m1) && lb + (rr.g_m1 - gi) >= thr()) {
              note_prune(lb + (rr.g_m1 - gi));
              fix(i, 1);
              ++nfix;
            }
          } else if (lb + (gi - rr.g_m) >= thr()) {
            note_prune(lb + (gi - rr.g_m));
            fix(i, 2);
            ++nfix;
          }
        }
        if (nfix > 0 && round < 7) continue;
        // branching variable: most fractional free weight
        double bestf = -1;
        for (std::int64_t i = 0; i < n; ++i) {
          if (W.state[i] != 0) continue;
          const double f = std::min(W.w[i], 1.0 - W.w[i]);
          if (f > bestf) {
            bestf = f;
            bvar = i;
          }
        }
        if (bestf <= 1e-9) {  // integral but not proven: branch on the weakest selected point
          double gmax = -std::numeric_limits<double>::infinity();
          for (std::int64_t i = 0; i < n; ++i)
            if (W.state[i] == 0 && W.w[i] > 0.5 && W.g[i] > gmax) {
              gmax = W.g[i];
              bvar = i;
            }
          if (bvar < 0)
            for (std::int64_t i = 0; i < n; ++i)
              if (W.state[i] == 0) { bvar = i; break; }
        }
        bval = (bvar >= 0 && W.w[bvar] >= 0.5) ? 1 : 2;
        break;
      }
      if (pruned || bvar < 0) {
        undo_to(fmark[d]);
        --depth;
        continue;
      }
      flb[d] = node_lb;
      fvar[d] = bvar;
      fval[d] = bval;
      fstage[d] = 1;
      fmark2[d] = nt;
      fix(bvar, bval);
      fstage[d + 1] = 0;
      flb[d + 1] = node_lb;
      ++depth;
    } else if (fstage[d] == 1) {
      undo_to(fmark2[d]);
      fix(fvar[d], fval[d] == 1 ? 2 : 1);
      fstage[d] = 2;
      fstage[d + 1] = 0;
      flb[d + 1] = flb[d];
      ++depth;
    } else {
      undo_to(fmark[d]);
      --depth;
    }
  }
  R.phi = inc;
  if (limited && !(open_lb > -std::numeric_limits<double>::infinity())) {
    // stopped before the root was solved: still certify the incumbent with a short root solve
    undo_to(0);
    for (std::int64_t i = 0; i < n; ++i) W.w[i] = 0.0;
    for (std::int64_t j = 0; j < k; ++j) W.w[R.idx[j]] = 1.0;
    RelaxResult rr;
    // the deadline has passed: one gradient at the incumbent (the Frank-Wolfe bound at a vertex, O(n))
    relax_solve(P, k, W, std::numeric_limits<double>::infinity(), 0.0, 100 + n, 1e-6, false, rr, &dl);
    if (!rr.singular) open_lb = rr.best_lb;
  }
  // ties (1e-10 relative) count as proven
  const double tie = inc - 1e-10 * std::abs(inc);
  if (limited) {
    R.phi_lower = std::min(std::min(open_lb, pruned_lb), inc);
    R.status = Status::time_limit;
  } else {
    R.phi_lower = std::min(pruned_lb, inc);
    R.status = Status::ok;
  }
  R.proven = !limited && R.phi_lower >= tie;
  if (R.proven) R.phi_lower = inc;
  sort_small(R.idx, k);
  return R.status;
}

}  // namespace hullnav
