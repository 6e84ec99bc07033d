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
  return static_cast<std::size_t>(4 * n + 3 * n + 5 * (n + 2) + 2 * k + n);
}

namespace detail {

// Clusters of near-duplicate points for branching on clusters: connected components of the graph
// "rows i and j differ by less than tau relative" (single linkage, union-find in grp), for the
// smallest tau in {0.003, 0.01, 0.03, 0.1} that leaves 2..kMaxGroups components (pairs found by a sweep
// along the row coordinate with the widest range; ord: n ints of scratch).  Returns the number of
// groups (grp[i] in 0..ng-1), or 0 when no such partition exists, n > 2000, or the deadline passed.  Any partition keeps the search exact; a good one only makes it faster.
inline int find_clusters(const SelectProblem& P, std::int64_t* grp, std::int64_t* tmp, std::int64_t* ord,
                         const Deadline& dl) {
  const std::int64_t n = P.n;
  if (n > 2000 || n < 2 * 2) return 0;
  // sweep order: the row coordinate with the widest range (a pair closer than tau relative is closer
  // than tau * the largest row norm in that coordinate)
  int cs = 0;
  double best_range = -1, maxn2 = 0;
  for (int c = 0; c < 12; ++c) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::int64_t i = 0; i < n; ++i) {
      lo = std::min(lo, P.U[12 * i + c]);
      hi = std::max(hi, P.U[12 * i + c]);
    }
    if (hi - lo > best_range) {
      best_range = hi - lo;
      cs = c;
    }
  }
  for (std::int64_t i = 0; i < n; ++i) {
    double na = 0;
    for (int c = 0; c < 12; ++c) na += P.U[12 * i + c] * P.U[12 * i + c];
    maxn2 = std::max(maxn2, na);
    ord[i] = i;
  }
  std::sort(ord, ord + n, [&](std::int64_t x, std::int64_t y) { return P.U[12 * x + cs] < P.U[12 * y + cs]; });
  const double taus[4] = {0.003, 0.01, 0.03, 0.1};
  for (double tau : taus) {
    for (std::int64_t i = 0; i < n; ++i) grp[i] = i;
    auto root = [&](std::int64_t i) {
      while (grp[i] != i) i = grp[i] = grp[grp[i]];
      return i;
    };
    const double win = tau * std::sqrt(maxn2);
    for (std::int64_t p = 0; p < n; ++p) {
      if ((p & 255) == 255 && dl.passed()) return 0;
      const std::int64_t i = ord[p];
      const double* a = P.U + 12 * i;
      double na = 0;
      for (int c = 0; c < 12; ++c) na += a[c] * a[c];
      for (std::int64_t q = p + 1; q < n; ++q) {
        const std::int64_t j = ord[q];
        const double* b = P.U + 12 * j;
        if (b[cs] - a[cs] >= win) break;
        double nb = 0, d = 0;
        for (int c = 0; c < 12; ++c) {
          nb += b[c] * b[c];
          d += (a[c] - b[c]) * (a[c] - b[c]);
        }
        if (d < tau * tau * std::max(na, nb)) {
          const std::int64_t ri = root(i), rj = root(j);
          if (ri != rj) grp[ri] = rj;
        }
      }
    }
  int ng = 0;
    for (std::int64_t i = 0; i < n; ++i) tmp[i] = -1;
    for (std::int64_t i = 0; i < n && ng <= kMaxGroups; ++i) {
      const std::int64_t r = root(i);
      if (tmp[r] < 0) tmp[r] = ng++;
    }
    if (ng > kMaxGroups) continue;
    if (ng < 2) return 0;
    // labels: roots carry theirs in tmp; every other point first records its root (encoded), since
    // grp is the parent array until the last pass
    for (std::int64_t i = 0; i < n; ++i)
      if (tmp[i] < 0) tmp[i] = -2 - root(i);
    for (std::int64_t i = 0; i < n; ++i) grp[i] = tmp[i] >= 0 ? tmp[i] : tmp[-2 - tmp[i]];
    return ng;
  }
  return 0;
}

}  // namespace detail
inline std::size_t optimal_workspace_doubles(std::int64_t n, std::int64_t k) {
  return exchange_workspace_doubles(n, k) + relax_workspace_doubles(n) + static_cast<std::size_t>(n + 2) +
         static_cast<std::size_t>(n);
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
  std::int64_t* grp = ws.take_i(static_cast<std::size_t>(n));
  double* gsort = ws.take_d(static_cast<std::size_t>(n));
  if (!W.w || !W.g || !W.state || !W.scratch || !trail || !fmark || !fmark2 || !fvar || !fstage || !fval || !flb ||
      !grp || !gsort)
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
  bool limited = false;
  double open_lb = std::numeric_limits<double>::infinity();
  R.nodes = 0;
  bool use_g = false;
  RelaxGroups groups;
  RelaxGroups* Gr = nullptr;  // set while searching one cluster-count composition
  // Depth-first search of the subtree below the current fixings (all free) with root bound lb0.
  auto search = [&](double lb0) {
  std::int64_t depth = 0;
  fstage[0] = 0;
  flb[0] = lb0;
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
        if (Gr) {  // group counts: empty node, or a leaf (every group decided)
          std::int64_t gin[kMaxGroups] = {}, gfree[kMaxGroups] = {};
          for (std::int64_t i = 0; i < n; ++i) {
            if (W.state[i] == 1) ++gin[grp[i]];
            else if (W.state[i] == 0) ++gfree[grp[i]];
          }
          bool empty = false, leaf = true;
          for (int c = 0; c < Gr->ng; ++c) {
            const std::int64_t mc = Gr->cnt[c] - gin[c];
            if (mc < 0 || gfree[c] < mc) empty = true;
            if (mc != 0 && gfree[c] != mc) leaf = false;
          }
          if (empty) { pruned = true; break; }
          if (leaf) {
            std::int64_t q = 0;
            for (std::int64_t i = 0; i < n; ++i)
              if (W.state[i] == 1 || (W.state[i] == 0 && gfree[grp[i]] == Gr->cnt[grp[i]] - gin[grp[i]])) tmp[q++] = i;
            if (q == k) try_subset(tmp);
            pruned = true;
            break;
          }
        }
        RelaxResult rr;
        ++R.nodes;
        // every node (the root included) stops 4 iterations after f(w) falls below the incumbent
        // (measured: running the root to its whole budget made uniform n = 1000 about 3x slower)
        relax_solve(P, k, W, inc, slack(), maxit, 1e-9, use_g, rr, &dl, 4, Gr);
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
          if (Gr) {  // per group, its m_c largest free weights
            std::sort(W.scratch, W.scratch + f, [&](std::int64_t x, std::int64_t y) {
              return grp[x] < grp[y] || (grp[x] == grp[y] && (W.w[x] > W.w[y] || (W.w[x] == W.w[y] && W.g[x] < W.g[y])));
            });
            std::int64_t r = 0;
            for (int c = 0; c < Gr->ng; ++c) {
              std::int64_t taken = 0;
              for (; r < f && grp[W.scratch[r]] == c; ++r)
                if (taken < Gr->m[c]) {
                  tmp[q++] = W.scratch[r];
                  ++taken;
                }
            }
            if (q == k) try_subset(tmp);
          } else {
            std::nth_element(W.scratch, W.scratch + (m - 1), W.scratch + f, [&](std::int64_t x, std::int64_t y) {
              return W.w[x] > W.w[y] || (W.w[x] == W.w[y] && W.g[x] < W.g[y]);
            });
            for (std::int64_t r = 0; r < m; ++r) tmp[q++] = W.scratch[r];
            try_subset(tmp);
          }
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
          // the m-th / (m+1)-th smallest free gradient of the LMO that i competes in (its group's)
          const double g_m = Gr ? Gr->gm[grp[i]] : rr.g_m, g_m1 = Gr ? Gr->gm1[grp[i]] : rr.g_m1;
          if (Gr && Gr->m[grp[i]] == 0) {  // the group is full: i is out in every subset of the node
            fix(i, 2);
            ++nfix;
            continue;
          }
          if (gi <= g_m) {  // (one of) the m best: test the child "i out"
            if (std::isfinite(g_m1) && lb + (g_m1 - gi) >= thr()) {
              note_prune(lb + (g_m1 - gi));
              fix(i, 1);
              ++nfix;
            }
          } else if (lb + (gi - g_m) >= thr()) {
            note_prune(lb + (gi - g_m));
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
  };
  // Branching on clusters (n <= 2000, 2..kMaxGroups clusters of near-duplicate points, see
  // find_clusters): the root relaxation is weak there because it may split a cluster's count (e.g.
  // 1.4 points from one cluster, 0.6 from another), and fixing single members cannot change that.
  // So the root branches k ways at once: one subtree per composition (c_1..c_ng), sum = k, c_g <= |g|,
  // each bounded first by the root linearisation (f(w*) + the best vertex with those counts - g.w*,
  // valid by convexity) and searched only when that bound is below the pruning threshold.
  // Exhaustive (every k-subset has exactly one composition), so exact; gap_tol applies as before.
  int ng = 0;
  if (k < n && !dl.passed()) ng = detail::find_clusters(P, grp, W.scratch, fstage, dl);
  if (ng >= 2) {
    std::int64_t size[kMaxGroups] = {}, cnt[kMaxGroups] = {};
    for (std::int64_t i = 0; i < n; ++i) ++size[grp[i]];
    // root relaxation without groups, solved to convergence (its w* and gradient give every
    // composition's bound)
    RelaxResult rr;
    relax_solve(P, k, W, std::numeric_limits<double>::infinity(), 0.0, maxit, 1e-9, false, rr, &dl, 4);
    ++R.nodes;
    use_g = true;
    if (rr.singular) ng = 0;
    double base = rr.phi, babs = std::abs(rr.phi);
    for (std::int64_t i = 0; i < n && ng; ++i) {
      base -= W.g[i] * W.w[i];
      babs += std::abs(W.g[i]) * W.w[i];
    }
    // the root gradients sorted by (group, gradient) (gsort; group c from gstart[c]): the subtree
    // searches overwrite W.g, the composition bounds need the root's
    std::int64_t gstart[kMaxGroups + 1] = {};
    if (ng) {
      std::int64_t* ord = fvar;  // n + 2 ints, free until the first subtree search
      for (std::int64_t i = 0; i < n; ++i) ord[i] = i;
      std::sort(ord, ord + n, [&](std::int64_t x, std::int64_t y) {
        return grp[x] < grp[y] || (grp[x] == grp[y] && W.g[x] < W.g[y]);
      });
      for (std::int64_t r = 0; r < n; ++r) gsort[r] = W.g[ord[r]];
      for (int c = 0, r = 0; c < ng; ++c) {
        gstart[c] = r;
        while (r < n && grp[ord[r]] == c) ++r;
      }
      gstart[ng] = n;
      // the number of compositions (at most C(k + ng - 1, ng - 1)) must stay small
      double ncomp = 1;
      for (int g = 1; g < ng; ++g) ncomp = ncomp * static_cast<double>(k + g) / g;
      if (ncomp > 20000) ng = 0;
    }
    auto comp_bound = [&](const std::int64_t* c) {
      double v = base, a = babs;
      for (int g = 0; g < ng; ++g)
        for (std::int64_t r = 0; r < c[g]; ++r) {
          v += gsort[gstart[g] + r];
          a += std::abs(gsort[gstart[g] + r]);
        }
      return v - 1e-11 * a;
    };
    // enumerate the compositions (odometer over the first ng - 1 counts; the last takes the rest);
    // their bounds are computed first and kept only as the smallest (so the search needs no list):
    // pass 1 searches the compositions whose bound is below the threshold, in odometer order.
    std::int64_t nsub = 0;
    bool more = ng >= 2;
    for (int g = 0; g < ng; ++g) cnt[g] = 0;
    while (more) {
      std::int64_t rest = k;
      for (int g = 0; g + 1 < ng; ++g) rest -= cnt[g];
      if (rest >= 0 && rest <= size[ng - 1]) {
        cnt[ng - 1] = rest;
        const double b = comp_bound(cnt);
        if (limited) {
          open_lb = std::min(open_lb, b);
        } else if (b >= thr()) {
          note_prune(b);
        } else {
          // search this composition's subtree (its own relaxation, with the group counts)
          ++nsub;
          groups.grp = grp;
          groups.ng = ng;
          for (int g = 0; g < ng; ++g) groups.cnt[g] = cnt[g];
          Gr = &groups;
          undo_to(0);
          search(b);
          Gr = nullptr;
          undo_to(0);
        }
      }
      // next odometer state over cnt[0..ng-2]
      int g = 0;
      for (; g + 1 < ng; ++g) {
        if (cnt[g] < size[g]) {
          ++cnt[g];
          std::int64_t sum = 0;
          for (int h2 = g; h2 + 1 < ng; ++h2) sum += cnt[h2];
          if (sum <= k) break;
        }
        cnt[g] = 0;
      }
      if (g + 1 >= ng) more = false;
    }
    (void)nsub;
  }
  if (ng < 2) search(-std::numeric_limits<double>::infinity());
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
