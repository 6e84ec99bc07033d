// hullnav — the continuous relaxation of subset selection and its rigorous lower bound.
//
// Relaxation: minimise f(w) = phi(A(w)), A(w) = sum_i w_i U_i U_i^T, over the capped simplex
//     0 <= w_i <= 1,  sum_i w_i = k,  w_i = 1 for fixed-in points, w_i = 0 for fixed-out points.
// Every k-subset is a vertex of this polytope, so min f <= phi(best subset).  f is convex (tr(P A^{-1})
// and -log det A are convex on positive definite A, and A(w) is linear in w), hence for ANY feasible
// w with A(w) positive definite and any vertex s,
//     f(x) >= f(w) + grad f(w)^T (x - w)   for all x    ==>   f* >= f(w) + min_s grad f(w)^T (s - w),
// the Frank–Wolfe duality bound.  The minimising vertex s takes the m = k - |in| free points with the
// most negative gradient, so the bound costs one partial sort.  It is valid at every iterate, not just
// at convergence; the solver below only has to make it tight.  Gradients:
//     trace criteria:  d f / d w_i = -|| P G U_i ||_F^2      (P: the criterion's rows of G)
//     logdet:          d f / d w_i = -|| L^{-1} U_i ||_F^2   (A = L L^T)
//
// Solver: pairwise Frank–Wolfe (move weight from the free point with the largest gradient that has
// weight to the one with the smallest gradient that is below 1) with an exact line search along the
// rank-4 direction (Woodbury: the 1-D function needs only 4x4 matrices), and A re-accumulated from the
// weights at every iteration (no drift).  Floating-point safety: the bound is reduced by
// 1e-11 (|f| + sum |g_i| (w_i + s_i)), far above the rounding error of its evaluation.
#pragma once

#include <algorithm>

#include "select_greedy.hpp"

namespace hullnav {

struct RelaxWork {
  double* w = nullptr;            // n: weights (warm start in, solution out)
  double* g = nullptr;            // n: gradient at w (free points)
  std::int64_t* state = nullptr;  // n: 0 free, 1 fixed in, 2 fixed out
  std::int64_t* scratch = nullptr;  // n
};

struct RelaxResult {
  double phi = 0;         // f(w) at the returned w
  double lb = -std::numeric_limits<double>::infinity();       // FW bound at the returned w (safe)
  double best_lb = -std::numeric_limits<double>::infinity();  // best bound over the iterations (safe)
  double g_m = 0, g_m1 = 0;  // m-th and (m+1)-th smallest free gradient (for fixing)
  std::int64_t m = 0;
  std::int64_t iters = 0;
  bool singular = false;
};

// Group (cluster) constraints for branch and bound on clusters of near-duplicate points: the points
// are partitioned into ng groups and the node fixes how many points each group contributes
// (cnt[c]: fixed-in members plus the free weight of the group).  The polytope is then a product of
// capped simplices; the Frank–Wolfe vertex takes, per group, the m_c free points with the most
// negative gradient, and pairwise steps move weight inside one group.  The bound stays valid for
// every subset with exactly cnt[c] members in group c.
constexpr int kMaxGroups = 6;
struct RelaxGroups {
  const std::int64_t* grp = nullptr;  // n: the group of each point (0 .. ng-1)
  int ng = 0;
  std::int64_t cnt[kMaxGroups] = {};  // members required from each group
  std::int64_t m[kMaxGroups] = {};    // out: free members still needed per group
  double gm[kMaxGroups] = {}, gm1[kMaxGroups] = {};  // out: m-th / (m+1)-th smallest free gradient per group
};

// Visit idx[0..len) group by group: partitions idx in place (O(ng len), no allocation) and calls
// fn(c, begin, end) for each group c = 0..ng-1 (grp: each point's group).
template <class Fn>
inline void for_each_group(std::int64_t* idx, std::int64_t len, const std::int64_t* grp, int ng, Fn&& fn) {
  std::int64_t* seg = idx;
  std::int64_t* const stop = idx + len;
  for (int c = 0; c < ng; ++c) {
    std::int64_t* end = c + 1 < ng ? std::partition(seg, stop, [&](std::int64_t x) { return grp[x] == c; }) : stop;
    fn(c, seg, end);
    seg = end;
  }
}

namespace detail {

inline bool relax_factor(const SelectProblem& P, const double* w, const std::int64_t* state, Mat6& A, Mat6& G,
                         double& phi, Mat6& B, int& rb) {
  A.setZero();
  for (std::int64_t i = 0; i < P.n; ++i) {
    const double wi = state[i] == 1 ? 1.0 : (state[i] == 2 ? 0.0 : w[i]);
    if (wi > 0) add_point(A, P.U, i, wi);
  }
  symmetrize_from_upper(A);
  if (invert_information(A, G, nullptr) != Status::ok) return false;
  int r0, r1;
  crit_block(P.crit, r0, r1);
  if (is_trace(P.crit)) {
    phi = trace_block(P.crit, G);
    rb = r1 - r0;
    B.topRows(rb) = G.middleRows(r0, rb);
  } else {
    Eigen::LLT<Mat6> llt(A);
    if (llt.info() != Eigen::Success) return false;
    double ld = 0;
    for (int r = 0; r < 6; ++r) ld += std::log(llt.matrixLLT()(r, r));
    phi = -2.0 * ld;
    rb = 6;
    B = llt.matrixL().solve(Mat6::Identity());
  }
  return std::isfinite(phi);
}

template <int RB>
inline void relax_gradient(const SelectProblem& P, const std::int64_t* state, const Mat6& B, double* g) {
  const Eigen::Matrix<double, RB, 6> Bt = B.topRows<RB>();
  for (std::int64_t i = 0; i < P.n; ++i) {
    if (state[i] != 0) continue;
    const Eigen::Matrix<double, RB, 2> X = Bt * point_U(P.U, i);
    g[i] = -X.squaredNorm();
  }
}

// Exact line search for the pairwise direction e_t - e_a, step in [0, gmax]:  A(gm) = A + gm D,
// D = U_t U_t^T - U_a U_a^T, f(gm) = tr(P A(gm)^-1) or -log det A(gm), f' and f'' from a 6x6
// Cholesky factorisation per trial step (f' = -tr(P G D G), f'' = 2 tr(P G D G D G); logdet:
// f' = -tr(G D), f'' = tr(G D G D)).  Safeguarded Newton on the sign of f' (bisection where A(gm)
// is not positive definite).  The 6x6 form stays accurate when t and a are near-duplicates (where a
// rank-4 Woodbury form cancels catastrophically).
inline double relax_line_search(const SelectProblem& P, const Mat6& A, std::int64_t t, std::int64_t a, double gmax) {
  Mat6 D = Mat6::Zero();
  add_point(D, P.U, t, 1.0);
  add_point(D, P.U, a, -1.0);
  symmetrize_from_upper(D);
  int r0, r1;
  crit_block(P.crit, r0, r1);
  const bool tr = is_trace(P.crit);
  auto deriv = [&](double gm, double& d1, double& d2) -> bool {
    const Mat6 Ag = A + gm * D;
    Eigen::LLT<Mat6> llt(Ag);
    if (llt.info() != Eigen::Success) return false;
    const Mat6 G = llt.solve(Mat6::Identity());
    const Mat6 GD = G * D;
    if (tr) {
      const Mat6 GDG = GD * G;
      const Mat6 GDGDG = GD * GDG;
      d1 = 0;
      d2 = 0;
      for (int r = r0; r < r1; ++r) {
        d1 -= GDG(r, r);
        d2 += 2.0 * GDGDG(r, r);
      }
    } else {
      d1 = -GD.trace();
      d2 = (GD * GD).trace();
    }
    return std::isfinite(d1) && std::isfinite(d2);
  };
  double d1, d2;
  if (deriv(gmax, d1, d2) && d1 <= 0) return gmax;
  double d10, d20;
  if (!deriv(0.0, d10, d20) || !(d10 < 0)) return 0.0;
  double lo = 0, hi = gmax;
  double gm = d20 > 0 ? std::min(-d10 / d20, 0.5 * gmax) : 0.5 * gmax;
  if (!(gm > 0)) gm = 0.5 * gmax;
  double last = 0.0;  // the last step with a valid derivative
  for (int it = 0; it < 60; ++it) {
    if (!deriv(gm, d1, d2)) {
      hi = gm;
      gm = 0.5 * (lo + hi);
      continue;
    }
    last = gm;
    if (d1 < 0) lo = gm;
    else hi = gm;
    if (std::abs(d1) <= 1e-12 * std::abs(d10) || hi - lo <= 1e-14 * gmax) break;
    double gn = d2 > 0 ? gm - d1 / d2 : 0.5 * (lo + hi);
    if (!(gn > lo && gn < hi)) gn = 0.5 * (lo + hi);
    gm = gn;
  }
  return last > 0 ? last : lo;
}

}  // namespace detail

// Put w into the node's polytope (fixed values, free sum m), keeping it sparse: excess is scaled
// away, a deficit is filled into the free points in order of the current gradient g.  When A(w) would
// be singular the weights are mixed with the uniform ones (full support).  Returns false when even
// the uniform weights are singular (then every subset of the node is singular).
inline bool relax_repair(const SelectProblem& P, std::int64_t m, RelaxWork& W, bool use_g, bool force_uniform) {
  double cur = 0;
  std::int64_t nf = 0;
  for (std::int64_t i = 0; i < P.n; ++i) {
    if (W.state[i] == 1) W.w[i] = 1.0;
    else if (W.state[i] == 2) W.w[i] = 0.0;
    else {
      W.w[i] = std::min(std::max(W.w[i], 0.0), 1.0);
      cur += W.w[i];
      W.scratch[nf++] = i;
    }
  }
  if (nf == 0) return true;
  if (force_uniform) {
    for (std::int64_t q = 0; q < nf; ++q) W.w[W.scratch[q]] = static_cast<double>(m) / nf;
    return true;
  }
  if (cur > m) {
    const double s = m / cur;
    for (std::int64_t q = 0; q < nf; ++q) W.w[W.scratch[q]] *= s;
  } else if (cur < m) {
    double d = m - cur;
    if (use_g) std::sort(W.scratch, W.scratch + nf, [&](std::int64_t x, std::int64_t y) { return W.g[x] < W.g[y]; });
    for (std::int64_t q = 0; q < nf && d > 0; ++q) {
      const std::int64_t i = W.scratch[q];
      const double add = std::min(1.0 - W.w[i], d);
      W.w[i] += add;
      d -= add;
    }
  }
  return true;
}

// relax_repair with group counts (RelaxGroups): per group, the free weights are scaled / filled to
// the group's m_c.  Returns false when a group cannot meet its count (the node is empty).
inline bool relax_repair_groups(const SelectProblem& P, RelaxGroups& Gr, RelaxWork& W, bool force_uniform) {
  double cur[kMaxGroups] = {};
  std::int64_t nf[kMaxGroups] = {}, nin[kMaxGroups] = {};
  for (std::int64_t i = 0; i < P.n; ++i) {
    const std::int64_t c = Gr.grp[i];
    if (W.state[i] == 1) {
      W.w[i] = 1.0;
      ++nin[c];
    } else if (W.state[i] == 2) W.w[i] = 0.0;
    else {
      W.w[i] = std::min(std::max(W.w[i], 0.0), 1.0);
      cur[c] += W.w[i];
      ++nf[c];
    }
  }
  double sc[kMaxGroups], def[kMaxGroups];
  for (int c = 0; c < Gr.ng; ++c) {
    Gr.m[c] = Gr.cnt[c] - nin[c];
    if (Gr.m[c] < 0 || nf[c] < Gr.m[c]) return false;
    const double mc = static_cast<double>(Gr.m[c]);
    sc[c] = force_uniform ? -1.0 : (cur[c] > mc ? mc / cur[c] : 1.0);
    def[c] = force_uniform ? 0.0 : std::max(mc - cur[c], 0.0);
  }
  for (std::int64_t i = 0; i < P.n; ++i) {
    if (W.state[i] != 0) continue;
    const std::int64_t c = Gr.grp[i];
    if (sc[c] < 0) {
      W.w[i] = static_cast<double>(Gr.m[c]) / static_cast<double>(nf[c]);
      continue;
    }
    W.w[i] *= sc[c];
    if (def[c] > 0) {
      const double add = std::min(1.0 - W.w[i], def[c]);
      W.w[i] += add;
      def[c] -= add;
    }
  }
  return true;
}

namespace detail {

// Put the warm start into the node's polytope (relax_repair / relax_repair_groups) and factor A(w),
// with the uniform weights where A(w) is singular.  false: no subset meets the group counts, or
// even the uniform weights are singular.
inline bool relax_start(const SelectProblem& P, std::int64_t m, RelaxWork& W, bool use_g, RelaxGroups* Gr, Mat6& A,
                        Mat6& G, double& phi, Mat6& B, int& rb) {
  if (Gr) {
    if (!relax_repair_groups(P, *Gr, W, false)) return false;  // no subset meets the group counts
  } else {
    relax_repair(P, m, W, use_g, false);
  }
  if (relax_factor(P, W.w, W.state, A, G, phi, B, rb)) return true;
  if (Gr) relax_repair_groups(P, *Gr, W, true);
  else relax_repair(P, m, W, false, true);
  return relax_factor(P, W.w, W.state, A, G, phi, B, rb);
}

// The linear minimisation oracle at the gradient W.g: the m smallest free gradients (per group: the
// m_c smallest, free points partitioned by group, O(ng n)).  Returns the Frank–Wolfe bound at w
// (reduced by the rounding margin); gm / gm1: the m-th / (m+1)-th smallest free gradient (per group
// in Gr->gm / gm1).
inline double relax_bound(const SelectProblem& P, std::int64_t m, std::int64_t nf, RelaxWork& W, RelaxGroups* Gr,
                          double phi, double& gm, double& gm1) {
  std::int64_t q = 0;
  double gw = 0, gabs = 0;
  for (std::int64_t i = 0; i < P.n; ++i)
    if (W.state[i] == 0) {
      W.scratch[q++] = i;
      gw += W.g[i] * W.w[i];
      gabs += std::abs(W.g[i]) * W.w[i];
    }
  double gsel = 0;
  gm = -std::numeric_limits<double>::infinity();
  gm1 = std::numeric_limits<double>::infinity();
  if (Gr) {
    for_each_group(W.scratch, q, Gr->grp, Gr->ng, [&](int c, std::int64_t* seg, std::int64_t* end) {
      const std::int64_t len = end - seg, mc = Gr->m[c];
      Gr->gm[c] = -std::numeric_limits<double>::infinity();
      Gr->gm1[c] = std::numeric_limits<double>::infinity();
      if (mc > len) return;
      if (mc > 0 && mc < len)
        std::nth_element(seg, seg + (mc - 1), end, [&](std::int64_t x, std::int64_t y) { return W.g[x] < W.g[y]; });
      for (std::int64_t r = 0; r < mc; ++r) {
        const double gr = W.g[seg[r]];
        gsel += gr;
        gabs += std::abs(gr);
        Gr->gm[c] = std::max(Gr->gm[c], gr);
      }
      for (std::int64_t r = mc; r < len; ++r) Gr->gm1[c] = std::min(Gr->gm1[c], W.g[seg[r]]);
    });
  } else if (m > 0 && nf > 0) {
    std::nth_element(W.scratch, W.scratch + (m - 1), W.scratch + nf,
                     [&](std::int64_t x, std::int64_t y) { return W.g[x] < W.g[y]; });
    for (std::int64_t r = 0; r < m; ++r) {
      gsel += W.g[W.scratch[r]];
      gabs += std::abs(W.g[W.scratch[r]]);
      gm = std::max(gm, W.g[W.scratch[r]]);
    }
    for (std::int64_t r = m; r < nf; ++r) gm1 = std::min(gm1, W.g[W.scratch[r]]);
  }
  return phi + gsel - gw - 1e-11 * (std::abs(phi) + gabs);
}

// The pairwise direction e_t - e_a: t the free point below 1 with the smallest gradient, a the free
// point with weight with the largest (with groups: the pair inside one group with the largest
// gradient difference).  -1 where there is none.
inline void relax_pair(const SelectProblem& P, const RelaxWork& W, const RelaxGroups* Gr, std::int64_t& t,
                       std::int64_t& a) {
  t = a = -1;
  if (!Gr) {
    for (std::int64_t i = 0; i < P.n; ++i) {
      if (W.state[i] != 0) continue;
      if (W.w[i] < 1.0 && (t < 0 || W.g[i] < W.g[t])) t = i;
      if (W.w[i] > 0.0 && (a < 0 || W.g[i] > W.g[a])) a = i;
    }
    return;
  }
  std::int64_t tc[kMaxGroups], ac[kMaxGroups];
  for (int c = 0; c < Gr->ng; ++c) tc[c] = ac[c] = -1;
  for (std::int64_t i = 0; i < P.n; ++i) {
    if (W.state[i] != 0) continue;
    const std::int64_t c = Gr->grp[i];
    if (W.w[i] < 1.0 && (tc[c] < 0 || W.g[i] < W.g[tc[c]])) tc[c] = i;
    if (W.w[i] > 0.0 && (ac[c] < 0 || W.g[i] > W.g[ac[c]])) ac[c] = i;
  }
  double bestd = 0;
  for (int c = 0; c < Gr->ng; ++c)
    if (tc[c] >= 0 && ac[c] >= 0 && tc[c] != ac[c] && W.g[ac[c]] - W.g[tc[c]] > bestd) {
      bestd = W.g[ac[c]] - W.g[tc[c]];
      t = tc[c];
      a = ac[c];
    }
}

// The pairwise step from a to t with the exact line search, then A(w) re-accumulated and factored.
// false: the iteration stops (no positive step, or A(w) numerically singular after the step, which
// is then undone).
inline bool relax_step(const SelectProblem& P, std::int64_t m, RelaxWork& W, RelaxGroups* Gr, std::int64_t t,
                       std::int64_t a, Mat6& A, Mat6& G, double& phi, Mat6& B, int& rb) {
  const double gmax = std::min(1.0 - W.w[t], W.w[a]);
  const double step = relax_line_search(P, A, t, a, gmax);
  if (!(step > 0)) return false;
  if (step >= gmax) {
    if (1.0 - W.w[t] <= W.w[a]) {
      W.w[a] -= 1.0 - W.w[t];
      W.w[t] = 1.0;
    } else {
      W.w[t] += W.w[a];
      W.w[a] = 0.0;
    }
  } else {
    W.w[t] += step;
    W.w[a] -= step;
  }
  Mat6 G2, A2, B2;
  double phi2;
  int rb2;
  if (!relax_factor(P, W.w, W.state, A2, G2, phi2, B2, rb2)) {
    // numerically singular after the step (should not happen): undo and stop
    if (step >= gmax) {
      if (Gr) relax_repair_groups(P, *Gr, W, true);
      else relax_repair(P, m, W, false, true);
    } else {
      W.w[t] -= step;
      W.w[a] += step;
    }
    relax_factor(P, W.w, W.state, A, G, phi, B, rb);
    return false;
  }
  A = A2;
  G = G2;
  phi = phi2;
  B = B2;
  rb = rb2;
  return true;
}

}  // namespace detail

// Solve the node relaxation from the warm start in W.w (repaired first).  inc: the incumbent's phi
// (+inf for none).  Stops when the bound proves f* >= inc (pruning), when converged to rel_tol, after
// a few iterations once f(w) < inc (pruning impossible), or after max_iter iterations.
// dl: checked every iteration (the bound stays valid: it is the best over the iterations done; at
// least one gradient evaluation is always made, so a bound is always returned).
inline void relax_solve(const SelectProblem& P, std::int64_t k, RelaxWork& W, double inc, double prune_slack,
                        std::int64_t max_iter, double rel_tol, bool use_g, RelaxResult& out,
                        const Deadline* dl = nullptr, std::int64_t below_max = 4, RelaxGroups* Gr = nullptr) {
  out = RelaxResult();
  std::int64_t nin = 0, nf = 0;
  for (std::int64_t i = 0; i < P.n; ++i) {
    if (W.state[i] == 1) ++nin;
    else if (W.state[i] == 0) ++nf;
  }
  const std::int64_t m = k - nin;
  out.m = m;
  Mat6 A, G, B;
  double phi;
  int rb = 6;
  if (!detail::relax_start(P, m, W, use_g, Gr, A, G, phi, B, rb)) {
    out.singular = true;
    return;
  }
  std::int64_t below = 0;
  for (std::int64_t it = 0;; ++it) {
    out.iters = it + 1;
    if (rb == 3) detail::relax_gradient<3>(P, W.state, B, W.g);
    else detail::relax_gradient<6>(P, W.state, B, W.g);
    double gm, gm1;
    const double lb = detail::relax_bound(P, m, nf, W, Gr, phi, gm, gm1);
    out.phi = phi;
    out.lb = lb;
    out.best_lb = std::max(out.best_lb, lb);
    out.g_m = gm;
    out.g_m1 = gm1;
    if (out.best_lb >= inc - prune_slack) return;
    if (phi - lb <= rel_tol * std::abs(phi)) return;
    // f(w) below the incumbent: pruning is impossible; stop after a few more iterations (node solves
    // only: with no incumbent (inc = +inf, the root relaxation) solve to rel_tol / max_iter)
    if (inc < std::numeric_limits<double>::infinity() && phi < inc - prune_slack && ++below > below_max) return;
    if (it + 1 >= max_iter) return;
    if (dl && dl->passed()) return;
    std::int64_t t, a;
    detail::relax_pair(P, W, Gr, t, a);
    if (t < 0 || a < 0 || t == a || !(W.g[t] < W.g[a])) return;  // stationary
    if (!detail::relax_step(P, m, W, Gr, t, a, A, G, phi, B, rb)) return;
  }
}

constexpr std::size_t relax_workspace_doubles(std::int64_t n) { return static_cast<std::size_t>(2 * n); }
constexpr std::size_t relax_workspace_ints(std::int64_t n) { return static_cast<std::size_t>(2 * n); }

// method "relaxation": solve the root relaxation (rel_tol, max_iter) from a greedy-forward vertex (or
// opt.initial when it has k points), round to the k largest
// weights, and report the rounded subset with the proven bound (R.phi_lower).
inline Status select_relaxation(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                                SelectResult& R) {
  Status s = check_problem(P, k, R, &opt);
  if (s != Status::ok) return R.status = s;
  const Deadline dl(opt.time_limit_s);
  RelaxWork W;
  W.w = ws.take_d(static_cast<std::size_t>(P.n));
  W.g = ws.take_d(static_cast<std::size_t>(P.n));
  W.state = ws.take_i(static_cast<std::size_t>(P.n));
  W.scratch = ws.take_i(static_cast<std::size_t>(P.n));
  if (!W.w || !W.g || !W.state || !W.scratch) return R.status = Status::capacity;
  for (std::int64_t i = 0; i < P.n; ++i) {
    W.state[i] = 0;
    W.w[i] = static_cast<double>(k) / P.n;
    W.g[i] = 0;
  }
  // warm start at a vertex: the given subset, or greedy forward selection (sparse starts make
  // pairwise Frank-Wolfe fast; the bound does not depend on the start).  It is kept in R.idx as the
  // first rounding candidate.
  for (std::int64_t i = 0; i < P.n; ++i) W.w[i] = 0;
  double best = std::numeric_limits<double>::infinity();
  Mat6 G;
  R.k = k;
  R.start = 1;
  if (opt.initial && opt.n_initial == k) {
    for (std::int64_t j = 0; j < k; ++j) {
      if (opt.initial[j] < 0 || opt.initial[j] >= P.n) return R.status = Status::invalid_input;
      W.w[opt.initial[j]] = 1.0;
      R.idx[j] = opt.initial[j];
    }
    if (evaluate_subset(P, R.idx, k, G, best) != Status::ok) best = std::numeric_limits<double>::infinity();
  } else {
    Mat6 G0;
    double phi0;
    if (detail::forward_from(P, W.scratch, 0, k, W.state, G0, phi0, &dl, W.g) == Status::ok) {
      for (std::int64_t j = 0; j < k; ++j) {
        W.w[W.scratch[j]] = 1.0;
        R.idx[j] = W.scratch[j];
      }
      best = phi0;
    } else {
      for (std::int64_t i = 0; i < P.n; ++i) W.w[i] = static_cast<double>(k) / P.n;
    }
    for (std::int64_t i = 0; i < P.n; ++i) W.state[i] = 0;
  }
  RelaxResult rr;
  const std::int64_t maxit = opt.max_iter > 0 ? opt.max_iter : 2000 + 4 * P.n;
  relax_solve(P, k, W, std::numeric_limits<double>::infinity(), 0.0, maxit, opt.rel_tol, false, rr, &dl);
  if (rr.singular) return R.status = Status::singular;  // even all points together fix no pose
  R.phi_lower = rr.best_lb;
  R.nodes = rr.iters;
  // Rounding candidates (the best non-singular one wins; R.start says which): 1 the warm start,
  // 0 the k largest weights, 2 the k/2 largest weights grown by greedy forward selection, 3 (only
  // when all of those are singular) the largest weights grown by greedy forward selection with the
  // kept prefix halved until the subset is non-singular; its last resort, the empty prefix, is plain
  // greedy forward selection, which always completes.  So the method never fails on a problem where
  // some k-subset fixes the pose and greedy finds one.
  auto heavier = [&](std::int64_t x, std::int64_t y) {
    return W.w[x] > W.w[y] || (W.w[x] == W.w[y] && W.g[x] < W.g[y]);
  };
  for (std::int64_t i = 0; i < P.n; ++i) W.scratch[i] = i;
  std::partial_sort(W.scratch, W.scratch + k, W.scratch + P.n, heavier);  // O(n log k)
  double phi;
  if (evaluate_subset(P, W.scratch, k, G, phi) == Status::ok && phi < best) {
    best = phi;
    R.start = 0;
    for (std::int64_t j = 0; j < k; ++j) R.idx[j] = W.scratch[j];
  }
  if (k >= 2 && !(best < std::numeric_limits<double>::infinity() && dl.passed())) {  // W.state: member flags
    const std::int64_t keep = k / 2;
    for (std::int64_t j = 0; j < keep; ++j) W.state[W.scratch[j]] = 1;
    if (detail::forward_from(P, W.scratch, keep, k, W.state, G, phi, &dl, W.g) == Status::ok && phi < best) {
      best = phi;
      R.start = 2;
      for (std::int64_t j = 0; j < k; ++j) R.idx[j] = W.scratch[j];
    }
    for (std::int64_t i = 0; i < P.n; ++i) W.state[i] = 0;
    for (std::int64_t i = 0; i < P.n; ++i) W.scratch[i] = i;  // the order again (the tail was overwritten)
    std::partial_sort(W.scratch, W.scratch + k, W.scratch + P.n, heavier);
  }
  s = best < std::numeric_limits<double>::infinity() ? Status::ok : Status::singular;
  if (s != Status::ok) {
    for (std::int64_t keep = k - 1; keep >= 0 && s != Status::ok; keep = keep > 1 ? keep / 2 : keep - 1) {
      for (std::int64_t i = 0; i < P.n; ++i) W.state[i] = 0;
      for (std::int64_t j = 0; j < keep; ++j) {
        R.idx[j] = W.scratch[j];
        W.state[R.idx[j]] = 1;
      }
      s = detail::forward_from(P, R.idx, keep, k, W.state, G, best, &dl, W.g);
    }
    for (std::int64_t i = 0; i < P.n; ++i) W.state[i] = 0;
    if (s != Status::ok) return R.status = s;
    R.start = 3;  // repaired
  }
  R.phi = best;
  sort_small(R.idx, k);
  if (dl.passed()) return R.status = Status::time_limit;
  return R.status = Status::ok;
}

}  // namespace hullnav
