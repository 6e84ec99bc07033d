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
// The root may instead branch k ways on how many points each group of a partition contributes
// (clusters of near-duplicate points, or regions of the root relaxation's support, taken when the
// plain search passes a small node budget); see "Branching on a partition" below.
// The incumbent starts from exchange (select_exchange.hpp).  A time or node limit returns the
// incumbent with the smallest bound among the open nodes (status time_limit); without a limit the
// returned subset is optimal and phi_lower = phi.
#pragma once

#include "select_exchange.hpp"
#include "select_relax.hpp"

namespace hullnav {

constexpr std::size_t optimal_workspace_ints(std::int64_t n, std::int64_t k) {
  return static_cast<std::size_t>(4 * n + 3 * n + 5 * (n + 2) + 2 * k + n);
}

namespace detail {

// Clusters of near-duplicate points for branching on clusters: connected components of the graph
// "rows i and j differ by less than tau relative" (single linkage, union-find in grp), for the
// smallest tau in {0.003, 0.01, 0.03, 0.1} that leaves 2..kMaxGroups components (pairs found by a sweep
// along the row coordinate with the widest range; ord: n ints of scratch).  Returns the number of
// groups (grp[i] in 0..ng-1), or 0 when no such partition exists, n > 2000, or the deadline passed.  Any partition
// keeps the search exact; a good one only makes it faster.
inline int find_clusters(const SelectProblem& P, std::int64_t* grp, std::int64_t* tmp, std::int64_t* ord,
                         const Deadline& dl, double max_tau = 0.1) {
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
    if (tau > max_tau) break;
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


// Regions for branching on clusters where the points have no near-duplicate structure (uniform
// layouts seen at close range, rims, lines): the converged root relaxation puts its weight on a few
// points in a few regions (e.g. the image corners and centre), and its integrality gap is mostly the
// fractional count it gives each region.  The support (w > 1e-6, the kMaxSupport largest) is split by
// single linkage in row space (its minimum spanning tree, Prim, cut at its ng - 1 longest edges, ng in
// 2..kMaxGroups where the cut is the most pronounced, else the finest) and every point joins the
// region of its nearest support point.  Any partition keeps the search exact.  Returns ng (0: fewer
// than 2 support points).  Its arrays live on the stack (kMaxSupport = 48: about 2 KB).
constexpr std::int64_t kFinestRegionsMaxK = 8;
constexpr int kMaxSupport = 48;

// The support of the relaxation (free points with w > 1e-6, the kMaxSupport largest weights) and its
// minimum spanning tree in row space (Prim: parent par[r] and edge length key[r] of support point r).
struct SupportTree {
  int s = 0;
  std::int64_t sup[kMaxSupport];
  double sw[kMaxSupport];
  double key[kMaxSupport];
  int par[kMaxSupport];
};

// The distance of rows a and b relative to the larger row norm.
inline double row_distance(const SelectProblem& P, std::int64_t a, std::int64_t b) {
  const double* x = P.U + 12 * a;
  const double* y = P.U + 12 * b;
  double d = 0, nx = 0, ny = 0;
  for (int c = 0; c < 12; ++c) {
    d += (x[c] - y[c]) * (x[c] - y[c]);
    nx += x[c] * x[c];
    ny += y[c] * y[c];
  }
  const double m = std::max(nx, ny);
  return m > 0 ? std::sqrt(d / m) : 0.0;
}

inline void support_points(const SelectProblem& P, const double* w, const std::int64_t* state, SupportTree& T) {
  T.s = 0;
  for (std::int64_t i = 0; i < P.n; ++i) {
    if (state[i] != 0 || !(w[i] > 1e-6)) continue;
    if (T.s < kMaxSupport) {
      T.sup[T.s] = i;
      T.sw[T.s++] = w[i];
    } else {  // keep the kMaxSupport largest weights
      int lo = 0;
      for (int r = 1; r < T.s; ++r)
        if (T.sw[r] < T.sw[lo]) lo = r;
      if (w[i] > T.sw[lo]) {
        T.sup[lo] = i;
        T.sw[lo] = w[i];
      }
    }
  }
}

inline void support_mst(const SelectProblem& P, SupportTree& T) {
  const int s = T.s;
  bool done[kMaxSupport];
  for (int r = 0; r < s; ++r) {
    T.key[r] = std::numeric_limits<double>::infinity();
    T.par[r] = -1;
    done[r] = false;
  }
  T.key[0] = 0;
  for (int it = 0; it < s; ++it) {
    int u = -1;
    for (int r = 0; r < s; ++r)
      if (!done[r] && (u < 0 || T.key[r] < T.key[u])) u = r;
    done[u] = true;
    for (int r = 0; r < s; ++r)
      if (!done[r]) {
        const double d = row_distance(P, T.sup[u], T.sup[r]);
        if (d < T.key[r]) {
          T.key[r] = d;
          T.par[r] = u;
        }
      }
  }
}

// How many groups, and the cut: the MST edge lengths in decreasing order e, ng groups by cutting the
// ng - 1 longest edges, ng chosen with the largest ratio e[ng-2] / e[ng-1]; cut = e[ng-2].  Returns
// 0 for none.
inline int support_cut(const SupportTree& T, std::int64_t k, double& cut) {
  double e[kMaxSupport];
  int ne = 0;
  for (int r = 0; r < T.s; ++r)
    if (T.par[r] >= 0) e[ne++] = T.key[r];
  std::sort(e, e + ne, [](double a, double b) { return a > b; });
  int ng = 0;
  double best = 0;
  for (int g = 2; g <= kMaxGroups && g - 1 < ne + 1; ++g) {
    const double c = e[g - 2], next = g - 1 < ne ? e[g - 1] : 0.0;
    const double ratio = next > 0 ? c / next : std::numeric_limits<double>::infinity();
    if (ratio > best) {
      best = ratio;
      ng = g;
    }
  }
  // no pronounced cut (ratio <= 1.5): for small k the finest partition (measured: box, k = 6, GDOP,
  // n = 1 000, whose support has no gaps: plain search 9.3 s / 2.3 s, these regions 0.12 s / 0.12 s),
  // else none (rim, k = 30 of 60: 476 -> 1 680 nodes with the finest)
  if (ng < 2 || !(best > 1.5)) {
    if (k > kFinestRegionsMaxK) return 0;
    ng = std::min(T.s, kMaxGroups);
  }
  cut = e[ng - 1 - 1];
  return ng;
}

// Regions for branching on clusters where the points have no near-duplicate structure (uniform
// layouts seen at close range, rims, lines): the converged root relaxation puts its weight on a few
// points in a few regions (e.g. the image corners and centre), and its integrality gap is mostly the
// fractional count it gives each region.  The support (w > 1e-6, the kMaxSupport largest) is split by
// single linkage in row space (its minimum spanning tree, Prim, cut at its ng - 1 longest edges, ng in
// 2..kMaxGroups where the cut is the most pronounced, else the finest) and every point joins the
// region of its nearest support point.  Any partition keeps the search exact.  Returns ng (0: fewer
// than 2 support points).  Its arrays live on the stack (kMaxSupport = 48: about 2 KB).
inline int support_regions(const SelectProblem& P, std::int64_t k, const double* w, const std::int64_t* state,
                           std::int64_t* grp) {
  SupportTree T;
  support_points(P, w, state, T);
  if (T.s < 2) return 0;
  support_mst(P, T);
  double cut = 0;
  if (support_cut(T, k, cut) == 0) return 0;
  // components of the MST without the edges of length >= cut (union by walking to the root)
  const int s = T.s;
  int comp[kMaxSupport];
  for (int r = 0; r < s; ++r) comp[r] = -1;
  int nc = 0;
  for (int r = 0; r < s; ++r) {
    // walk up while the edge is kept
    int u = r;
    while (T.par[u] >= 0 && T.key[u] < cut) u = T.par[u];
    if (comp[u] < 0) comp[u] = nc++;
    comp[r] = comp[u];
  }
  if (nc < 2 || nc > kMaxGroups) return 0;
  for (std::int64_t i = 0; i < P.n; ++i) {
    int bestr = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (int r = 0; r < s; ++r) {
      const double d = row_distance(P, i, T.sup[r]);
      if (d < bd) {
        bd = d;
        bestr = r;
      }
    }
    grp[i] = comp[bestr];
  }
  return nc;
}

// Every composition (c_0..c_{ng-1}) of k with 0 <= c_g <= size[g], in odometer order over the first
// ng - 1 counts (the last takes the rest); fn(c) returns false to stop.
template <class Fn>
inline void for_each_composition(const std::int64_t* size, int ng, std::int64_t k, Fn&& fn) {
  std::int64_t cnt[kMaxGroups] = {};
  bool more = ng >= 2;
  while (more) {
    std::int64_t rest = k;
    for (int g = 0; g + 1 < ng; ++g) rest -= cnt[g];
    if (rest >= 0 && rest <= size[ng - 1]) {
      cnt[ng - 1] = rest;
      if (!fn(static_cast<const std::int64_t*>(cnt))) return;
    }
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
}

// The root linearisation's bound for every composition of a partition: the gradients g at the root
// relaxation w* sorted by (group, gradient) into gs (group c from gstart[c]; ord: n ints of scratch),
// bound(c) = base + the c_g smallest gradients of each group, base = f(w*) - g.w*.  Returns false
// when the partition has too many compositions (more than kMaxCompositions) to enumerate.
constexpr double kMaxCompositions = 20000;
struct CompositionBounds {
  int ng = 0;
  std::int64_t size[kMaxGroups] = {}, gstart[kMaxGroups + 1] = {};
  double base = 0, babs = 0;
  const double* gs = nullptr;
  double operator()(const std::int64_t* c) const {
    double v = base, a = babs;
    for (int g = 0; g < ng; ++g)
      for (std::int64_t r = 0; r < c[g]; ++r) {
        v += gs[gstart[g] + r];
        a += std::abs(gs[gstart[g] + r]);
      }
    return v - 1e-11 * a;
  }
};
inline bool composition_bounds(std::int64_t n, std::int64_t k, const std::int64_t* grp, int ng, const double* w,
                               const double* g, double phi, std::int64_t* ord, double* gs, CompositionBounds& C) {
  C = CompositionBounds();
  C.ng = ng;
  double ncomp = 1;
  for (int h = 1; h < ng; ++h) ncomp = ncomp * static_cast<double>(k + h) / h;
  if (ng < 2 || ncomp > kMaxCompositions) return false;
  C.base = phi;
  C.babs = std::abs(phi);
  for (std::int64_t i = 0; i < n; ++i) {
    C.base -= g[i] * w[i];
    C.babs += std::abs(g[i]) * w[i];
    ++C.size[grp[i]];
  }
  for (std::int64_t i = 0; i < n; ++i) ord[i] = i;
  std::sort(ord, ord + n,
            [&](std::int64_t x, std::int64_t y) { return grp[x] < grp[y] || (grp[x] == grp[y] && g[x] < g[y]); });
  for (std::int64_t r = 0; r < n; ++r) gs[r] = g[ord[r]];
  for (int c = 0, r = 0; c < ng; ++c) {
    C.gstart[c] = r;
    while (r < n && grp[ord[r]] == c) ++r;
  }
  C.gstart[ng] = n;
  C.gs = gs;
  return true;
}


}  // namespace detail
constexpr std::size_t optimal_workspace_doubles(std::int64_t n, std::int64_t k) {
  return exchange_workspace_doubles(n, k) + relax_workspace_doubles(n) + static_cast<std::size_t>(n + 2) +
         static_cast<std::size_t>(n);
}

namespace detail {

// The state of one select_optimal call: the node relaxation's work arrays, the fixings with their
// trail, the depth-first stack (per depth: the fixing mark, the stage 0 new / 1 first child done /
// 2 both done, the branching variable and value, the bound), the incumbent (phi inc, subset in
// R.idx) and the bounds that certify it.  select_optimal below drives it: the plain search first,
// then, where it passes its budget, the search on a partition (see "Branching on a partition").
struct OptimalSearch {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  const SelectProblem& P;
  const std::int64_t k, n;
  const SelectOptions& opt;
  const Deadline& dl;
  SelectResult& R;
  const bool trace;
  const double gtol;
  const std::int64_t maxit;
  double inc = kInf;
  RelaxWork W;
  std::int64_t* tmp = nullptr;  // k: a candidate subset
  std::int64_t *trail = nullptr, *fmark = nullptr, *fmark2 = nullptr, *fvar = nullptr, *fstage = nullptr,
               *fval = nullptr, *grp = nullptr;
  double *flb = nullptr, *gsort = nullptr;
  std::int64_t nt = 0, nin = 0, nout = 0;  // trail length, fixed in, fixed out
  double pruned_lb = kInf;                 // the smallest bound that pruned (certifies phi_lower)
  bool limited = false;                    // a node or time limit stopped the search
  bool budget_hit = false;                 // the plain search passed plain_budget
  std::int64_t plain_budget = std::numeric_limits<std::int64_t>::max();
  double open_lb = kInf;                   // the smallest bound among the open nodes (limited)
  bool use_g = false;
  RelaxGroups groups;
  RelaxGroups* Gr = nullptr;  // set while searching one composition of a partition
  // the partition step: ng groups (0: none), kind 1 clusters / 2 regions, the root's bound
  int ng = 0, kind = 1;
  bool root_pruned = false, plain_done = false;
  double root_lb = -kInf;  // a valid bound on every subset

  OptimalSearch(const SelectProblem& P_, std::int64_t k_, const SelectOptions& o, const Deadline& d, SelectResult& R_)
      : P(P_),
        k(k_),
        n(P_.n),
        opt(o),
        dl(d),
        R(R_),
        trace(is_trace(P_.crit)),
        gtol(o.gap_tol),
        maxit(o.max_iter > 0 ? o.max_iter : 200 + P_.n) {}

  // The incumbent from exchange (under the same deadline); R.idx receives it.
  Status incumbent(Arena& ws) {
    SelectResult E;
    E.idx = ws.take_i(static_cast<std::size_t>(k));
    tmp = ws.take_i(static_cast<std::size_t>(k));
    if (!E.idx || !tmp) return Status::capacity;
    const std::size_t ui = ws.ui, ud = ws.ud;
    const Status s = exchange_with_deadline(P, k, opt, ws, E, dl);
    ws.ui = ui;
    ws.ud = ud;
    if (s != Status::ok && s != Status::time_limit) return s;
    if (!(E.phi < kInf)) return Status::singular;
    inc = E.phi;
    for (std::int64_t j = 0; j < k; ++j) R.idx[j] = E.idx[j];
    R.k = k;
    return Status::ok;
  }

  // The search's buffers from the arena, cleared, with the weights warm at the incumbent.
  bool take(Arena& ws) {
    const std::size_t N = static_cast<std::size_t>(n);
    W.w = ws.take_d(N);
    W.g = ws.take_d(N);
    W.state = ws.take_i(N);
    W.scratch = ws.take_i(N);
    trail = ws.take_i(N);
    fmark = ws.take_i(N + 2);
    fmark2 = ws.take_i(N + 2);
    fvar = ws.take_i(N + 2);
    fstage = ws.take_i(N + 2);
    fval = ws.take_i(N + 2);
    flb = ws.take_d(N + 2);
    grp = ws.take_i(N);
    gsort = ws.take_d(N);
    if (!W.w || !W.g || !W.state || !W.scratch || !trail || !fmark || !fmark2 || !fvar || !fstage || !fval || !flb ||
        !grp || !gsort)
      return false;
    for (std::int64_t i = 0; i < n; ++i) {
      W.state[i] = 0;
      W.w[i] = 0.0;
      W.g[i] = 0.0;
    }
    for (std::int64_t j = 0; j < k; ++j) W.w[R.idx[j]] = 1.0;  // warm start at the incumbent
    return true;
  }

  void fix(std::int64_t i, std::int64_t v) {
    W.state[i] = v;
    trail[nt++] = i;
    if (v == 1) ++nin;
    else ++nout;
  }
  void undo_to(std::int64_t mark) {
    while (nt > mark) {
      const std::int64_t i = trail[--nt];
      if (W.state[i] == 1) --nin;
      else --nout;
      W.state[i] = 0;
    }
  }
  // Pruning threshold: a node whose bound reaches thr() holds no subset better than the incumbent by
  // more than the tie tolerance (1e-10 relative) or, with gap_tol > 0, by more than gap_tol on the
  // reported criterion (PDOP = sqrt(phi): lb >= inc / (1 + gap_tol)^2; logdet: lb >= inc - gap_tol).
  // Every bound that pruned is remembered (pruned_lb), so the returned phi_lower stays certified.
  double thr() const {
    const double tie = inc - 1e-10 * std::abs(inc);
    if (!(gtol > 0)) return tie;
    return std::min(tie, trace ? inc / ((1.0 + gtol) * (1.0 + gtol)) : inc - gtol);
  }
  double slack() const { return inc - thr(); }
  void note_prune(double b) { pruned_lb = std::min(pruned_lb, b); }
  void try_subset(const std::int64_t* idx) {
    Mat6 G;
    double phi;
    if (evaluate_subset(P, idx, k, G, phi) == Status::ok && phi < inc) {
      inc = phi;
      for (std::int64_t j = 0; j < k; ++j) R.idx[j] = idx[j];
    }
  }

  // Depth-first search of the subtree below the current fixings (all free) with root bound lb0.
  void search(double lb0) {
    std::int64_t depth = 0;
    fstage[0] = 0;
    flb[0] = lb0;
    while (depth >= 0) {
      const std::int64_t d = depth;
      if (fstage[d] == 0) {
        if (R.nodes >= plain_budget) {  // the plain search's budget (see below): abandon it
          budget_hit = true;
          break;
        }
        if (R.nodes >= opt.max_nodes || dl.passed()) {
          limited = true;
          open_lb = flb[d];  // this node's parent bound
          for (std::int64_t e = 0; e < d; ++e)
            if (fstage[e] == 1) open_lb = std::min(open_lb, flb[e]);
          break;
        }
        fmark[d] = nt;
        double node_lb = flb[d];
        std::int64_t bvar = -1, bval = 1;
        if (solve_node(node_lb, bvar, bval) || bvar < 0) {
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
  }

  // One node: up to 8 rounds of relaxation, rounding and bound-based fixing.  Returns true when the
  // node is closed (empty, a leaf, singular or pruned); else bvar / bval: the branching variable and
  // its first value (bvar < 0: nothing to branch on).  node_lb: in, the parent's bound; out, the node's.
  bool solve_node(double& node_lb, std::int64_t& bvar, std::int64_t& bval) {
    for (int round = 0; round < 8; ++round) {
      const std::int64_t nf = n - nin - nout;
      const std::int64_t m = k - nin;
      if (m < 0 || nf < m) return true;
      if (m == 0 || nf == m) {
        std::int64_t q = 0;
        for (std::int64_t i = 0; i < n; ++i)
          if (W.state[i] == 1 || (m > 0 && W.state[i] == 0)) tmp[q++] = i;
        try_subset(tmp);
        return true;
      }
      if (Gr && group_node_closed()) return true;
      RelaxResult rr;
      ++R.nodes;
      // every node (the root included) stops 4 iterations after f(w) falls below the incumbent
      // (measured: running the root to its whole budget made uniform n = 1000 about 3x slower)
      relax_solve(P, k, W, inc, slack(), maxit, 1e-9, use_g, rr, &dl, 4, Gr);
      use_g = true;
      if (rr.singular) return true;
      node_lb = std::max(node_lb, rr.best_lb);
      round_node(m);
      if (node_lb >= thr()) {
        note_prune(node_lb);
        return true;
      }
      if (fix_by_bounds(rr) > 0 && round < 7) continue;
      choose_branch(bvar);
      bval = (bvar >= 0 && W.w[bvar] >= 0.5) ? 1 : 2;
      return false;
    }
    return false;
  }

  // Group counts (inside a composition's subtree): true when the node is empty or a leaf (every
  // group decided; the leaf's subset is evaluated).
  bool group_node_closed() {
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
    if (empty) return true;
    if (!leaf) return false;
    std::int64_t q = 0;
    for (std::int64_t i = 0; i < n; ++i)
      if (W.state[i] == 1 || (W.state[i] == 0 && gfree[grp[i]] == Gr->cnt[grp[i]] - gin[grp[i]])) tmp[q++] = i;
    if (q == k) try_subset(tmp);
    return true;
  }

  // Rounding heuristic: the fixed-in points plus the m largest free weights (per group, its m_c
  // largest: free points partitioned by group), evaluated exactly.
  void round_node(std::int64_t m) {
    std::int64_t q = 0, f = 0;
    for (std::int64_t i = 0; i < n; ++i) {
      if (W.state[i] == 1) tmp[q++] = i;
      else if (W.state[i] == 0) W.scratch[f++] = i;
    }
    auto heavier = [&](std::int64_t x, std::int64_t y) {
      return W.w[x] > W.w[y] || (W.w[x] == W.w[y] && W.g[x] < W.g[y]);
    };
    if (Gr) {
      for_each_group(W.scratch, f, grp, Gr->ng, [&](int c, std::int64_t* seg, std::int64_t* end) {
        const std::int64_t len = end - seg, mc = std::min(Gr->m[c], len);
        if (mc > 0 && mc < len) std::nth_element(seg, seg + (mc - 1), end, heavier);
        for (std::int64_t r = 0; r < mc; ++r) tmp[q++] = seg[r];
      });
      if (q == k) try_subset(tmp);
    } else {
      std::nth_element(W.scratch, W.scratch + (m - 1), W.scratch + f, heavier);
      for (std::int64_t r = 0; r < m; ++r) tmp[q++] = W.scratch[r];
      try_subset(tmp);
    }
  }

  // Bound-based fixing from the last linearisation (rr); returns how many points it fixed.
  std::int64_t fix_by_bounds(const RelaxResult& rr) {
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
    return nfix;
  }

  // The branching variable: the most fractional free weight; when the weights are integral (but the
  // node not proven), the weakest selected point; else the first free point.
  void choose_branch(std::int64_t& bvar) const {
    double bestf = -1;
    for (std::int64_t i = 0; i < n; ++i) {
      if (W.state[i] != 0) continue;
      const double f = std::min(W.w[i], 1.0 - W.w[i]);
      if (f > bestf) {
        bestf = f;
        bvar = i;
      }
    }
    if (bestf > 1e-9) return;
    double gmax = -kInf;
    for (std::int64_t i = 0; i < n; ++i)
      if (W.state[i] == 0 && W.w[i] > 0.5 && W.g[i] > gmax) {
        gmax = W.g[i];
        bvar = i;
      }
    if (bvar < 0)
      for (std::int64_t i = 0; i < n; ++i)
        if (W.state[i] == 0) {
          bvar = i;
          break;
        }
  }

  // Branching on a partition of the points into 2..kMaxGroups groups: the root relaxation is weak
  // where it splits a group's count (e.g. 1.4 points from one cluster or image corner, 0.6 from
  // another), and fixing single members cannot change that.  So the root branches k ways at once: one
  // subtree per composition (c_1..c_ng), sum = k, c_g <= |g|, each bounded first by the root
  // linearisation (f(w*) + the best vertex with those counts - g.w*, valid by convexity) and searched
  // only when that bound is below the pruning threshold.  Exhaustive (every k-subset has exactly one
  // composition) for any partition, so exact; gap_tol applies as before.
  //
  // Which partition.  Clusters of near-duplicate points at the tightest level (find_clusters, tau =
  // 0.003) are taken at once: cheap, and decisive where they exist.  Otherwise the plain search runs
  // first, with a node budget (kPlainWork / n, clamped to [kPlainNodesMin, kPlainNodesMax]): most
  // instances finish there (the paper's scenario in about 10 nodes).  Past the budget it is abandoned
  // (its fixings undone, its incumbent kept), the root relaxation is solved, and the search restarts
  // on the regions of its support (support_regions), else on clusters at any level (find_clusters),
  // else plain without a budget.  (Scoring the two candidates by how many compositions their root
  // bound leaves open chose useless 2-way clusters on two-lines and close range at n = 1 000.)
  // Measured on the scenario families (docs/selection.md, docs/benchmarks.md).
  void run();
  void restart_on_partition();
  void search_compositions();
  Status finish();
};

}  // namespace detail

// The plain search's node budget before the search restarts on a partition (kPlainWork / n nodes,
// clamped to [kPlainNodesMin, kPlainNodesMax]: 50 nodes from n = 60 up; measured on the scenario
// families against 6000 and 12000: the same or faster on all but a few n = 60 instances); the root
// relaxation's tolerance there (measured: 1e-4 finds the same regions as 1e-9 at a fraction of the
// iterations: uniform n = 200 1.3 ms against 9.8 ms); clusters at this level are taken at once.
constexpr std::int64_t kPlainWork = 3000, kPlainNodesMin = 50, kPlainNodesMax = 400;
constexpr double kRootTol = 1e-4;
constexpr double kTightTau = 0.003;

namespace detail {

inline void OptimalSearch::run() {
  R.nodes = 0;
  if (k < n && !dl.passed()) ng = find_clusters(P, grp, W.scratch, fstage, dl, kTightTau);
  bool partition = false;
  if (ng < 2) {
    const std::int64_t budget =
        std::min(std::max(kPlainWork / std::max<std::int64_t>(n, 1), kPlainNodesMin), kPlainNodesMax);
    if (opt.max_nodes > budget) plain_budget = budget;
    search(-kInf);
    plain_budget = std::numeric_limits<std::int64_t>::max();
    partition = budget_hit;  // the budget check comes before the limit check: never both
    plain_done = !budget_hit;
    ng = 0;
  }
  if (partition) restart_on_partition();
  R.partition = 0;
  if (ng >= 2) search_compositions();
  if (ng < 2 && !root_pruned && !plain_done && !limited) search(root_lb);
}

// The plain search passed its budget: undo its fixings, solve the root relaxation from the
// incumbent and take the regions of its support, else clusters at any level (ng, kind).
inline void OptimalSearch::restart_on_partition() {
  undo_to(0);
  pruned_lb = kInf;  // the restarted search certifies everything
  RelaxResult r0;
  for (std::int64_t i = 0; i < n; ++i) W.w[i] = 0.0;
  for (std::int64_t j = 0; j < k; ++j) W.w[R.idx[j]] = 1.0;  // from the incumbent
  // stops early only when its bound proves the incumbent (then nothing is left to search)
  relax_solve(P, k, W, inc, slack(), maxit, kRootTol, false, r0, &dl, maxit);
  ++R.nodes;
  if (!r0.singular) root_lb = r0.best_lb;
  if (!r0.singular && r0.best_lb >= thr()) {
    note_prune(r0.best_lb);
    root_pruned = true;
  } else if (!r0.singular && !dl.passed()) {
    // regions of the support first; clusters at any level where the support has no regions
    // (measured: the regions searched faster than the clusters on every family where both exist)
    ng = support_regions(P, k, W.w, W.state, grp);
    if (ng >= 2) kind = 2;
    else if (!dl.passed()) ng = find_clusters(P, grp, W.scratch, fstage, dl);
  }
}

// One subtree per composition of k over the ng groups whose root bound is below the threshold.
inline void OptimalSearch::search_compositions() {
  // root relaxation without groups, solved to convergence (its w* and gradient give every
  // composition's bound; warm where the partition step solved it)
  RelaxResult rr;
  relax_solve(P, k, W, kInf, 0.0, maxit, kRootTol, false, rr, &dl, 4);
  ++R.nodes;
  use_g = true;
  CompositionBounds C;
  if (rr.singular || !composition_bounds(n, k, grp, ng, W.w, W.g, rr.phi, fvar, gsort, C)) {
    ng = 0;
    return;
  }
  R.partition = kind;
  // the subtree searches overwrite W.g; the composition bounds keep the root's (gsort)
  for_each_composition(C.size, ng, k, [&](const std::int64_t* cnt) {
    const double b = C(cnt);
    if (limited) {
      open_lb = std::min(open_lb, b);
    } else if (b >= thr()) {
      note_prune(b);
    } else {
      // search this composition's subtree (its own relaxation, with the group counts)
      groups.grp = grp;
      groups.ng = ng;
      for (int g = 0; g < ng; ++g) groups.cnt[g] = cnt[g];
      Gr = &groups;
      undo_to(0);
      search(b);
      Gr = nullptr;
      undo_to(0);
    }
    return true;
  });
}

// The result: phi, the certified lower bound (from the pruned and, when limited, the open nodes),
// proven, the status; the subset sorted.
inline Status OptimalSearch::finish() {
  R.phi = inc;
  if (limited && !(open_lb > -kInf)) {
    // stopped before the root was solved: still certify the incumbent with a short root solve
    undo_to(0);
    for (std::int64_t i = 0; i < n; ++i) W.w[i] = 0.0;
    for (std::int64_t j = 0; j < k; ++j) W.w[R.idx[j]] = 1.0;
    RelaxResult rr;
    // the deadline has passed: one gradient at the incumbent (the Frank-Wolfe bound at a vertex, O(n))
    relax_solve(P, k, W, kInf, 0.0, 100 + n, 1e-6, false, rr, &dl);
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

}  // namespace detail

inline Status select_optimal(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                             SelectResult& R) {
  Status s = check_problem(P, k, R, &opt);
  if (s != Status::ok) return R.status = s;
  const Deadline dl(opt.time_limit_s);
  R.proven = false;
  detail::OptimalSearch S(P, k, opt, dl, R);
  s = S.incumbent(ws);
  if (s != Status::ok) return R.status = s;
  if (k == P.n) {
    R.phi = S.inc;
    R.phi_lower = S.inc;
    R.proven = true;
    return R.status = Status::ok;
  }
  if (!S.take(ws)) return R.status = Status::capacity;
  S.run();
  return S.finish();
}

}  // namespace hullnav
