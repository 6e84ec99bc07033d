// hullnav — best-improvement exchange (swap) local search ("exchange").
//
// Starts (opt.starts, a bit set; the best result wins; bit 8 adds opt.restarts perturbation restarts
// from the two best of them, see below): 1 = opt.initial (e.g. the image-plane hull) — trimmed to k points by greedy
// backward elimination when it has more, grown by greedy forward selection when it has fewer —
// 2 = greedy forward selection, 4 = greedy backward elimination from all points, 16 = the continuous
// relaxation rounded (select_relaxation).  0 means opt.initial when given, else backward.  A singular initial start
// falls back to the backward-greedy start.
//
// Each pass evaluates every swap (i out of S, j in S) exactly with two rank-2 steps on the current
// covariance G (precomputed V_j = G U_j for the k members):
//     add i:     V_i = G U_i, S_i = I + U_i^T V_i, W_i = V_i S_i^{-1}
//     remove j:  V' = (G_{+i}) U_j = V_j - W_i (U_i^T V_j),  S' = I - U_j^T V'
//     phi(S + i - j) = phi(S) + dphi_add(i) + dphi_remove(j | S + i)
// Candidates i are taken in order of phi(S + i) and skipped once phi(S + i) is no better than the
// best swap found, since a removal never lowers phi.  The best improving swap is applied, G is
// re-factorised from scratch (no drift), and the pass repeats until no swap improves phi by more
// than a relative 1e-12.
#pragma once

#include <algorithm>

#include "select_relax.hpp"

namespace hullnav {

// Points each perturbation restart drops and re-grows (see ExchangeRun::run_restarts).
constexpr std::int64_t kRestartDrop = 3;

// S, member, order (3n), the second track of the restarts (k <= n), the relaxation start (2n)
constexpr std::size_t exchange_workspace_ints(std::int64_t n) { return static_cast<std::size_t>(6 * n); }
constexpr std::size_t exchange_workspace_doubles(std::int64_t n, std::int64_t k) {
  return static_cast<std::size_t>(2 * n + 13 * k) + relax_workspace_doubles(n);
}

namespace detail {

// One local search's state: the subset S (k entries) and its flags, the scratch (order: n ints;
// addv, gv: n doubles; Vs: 13 k doubles, V_j = G U_j of the members then their gradients), the
// criterion's block.  The passes of exchange_from below.
struct ExchangePass {
  const SelectProblem& P;
  std::int64_t* S;
  const std::int64_t k;
  std::int64_t* member;
  std::int64_t* order;
  double* addv;
  double* gv;
  double* Vs;
  const Deadline& dl;
  const Criterion c;
  const bool tr;
  int r0 = 0, r1 = 0;

  ExchangePass(const SelectProblem& P_, std::int64_t* S_, std::int64_t k_, std::int64_t* member_, std::int64_t* order_,
               double* addv_, double* gv_, double* Vs_, const Deadline& dl_)
      : P(P_),
        S(S_),
        k(k_),
        member(member_),
        order(order_),
        addv(addv_),
        gv(gv_),
        Vs(Vs_),
        dl(dl_),
        c(P_.crit),
        tr(is_trace(P_.crit)) {
    crit_block(c, r0, r1);
  }

  // gradient of phi w.r.t. each point's weight: g_p = -||P G U_p||^2 (trace) or -tr(U_p^T G U_p)
  // (logdet).  By convexity of phi in A, phi(S + i - j) >= phi(S) + g_i - g_j: a rigorous prune.
  double grad(const Mat62& U, const Mat62& V) const {
    if (!tr) return -(U.transpose() * V).trace();
    double t = 0;
    for (int rr = r0; rr < r1; ++rr) t += V(rr, 0) * V(rr, 0) + V(rr, 1) * V(rr, 1);
    return -t;
  }

  // V_j = G U_j and the gradient gS[a] (Vs + 12 k) of every member; returns the largest gradient.
  double members(const Mat6& G) {
    double* gS = Vs + 12 * k;
    double gmaxS = -std::numeric_limits<double>::infinity();
    for (std::int64_t a = 0; a < k; ++a) {
      Eigen::Map<Mat62> Vj(Vs + 12 * a);
      const Mat62 Uj = point_U(P.U, S[a]);
      Vj.noalias() = G * Uj;
      gS[a] = grad(Uj, Vj);
      gmaxS = std::max(gmaxS, gS[a]);
    }
    return gmaxS;
  }

  // phi(S + i) - phi(S) (addv) and the gradient (gv) of every non-member i, and order: the
  // non-members by addv (nc of them).  false: the deadline passed.
  bool additions(const Mat6& G, std::int64_t& nc) {
    nc = 0;
    for (std::int64_t i = 0; i < P.n; ++i) {
      if (member[i]) continue;
      if ((i & 1023) == 1023 && dl.passed()) return false;
      Rank2 r;
      const Mat62 Ui = point_U(P.U, i);
      rank2_delta(c, G, Ui, 1.0, r, -1.0);
      addv[i] = r.dphi;
      gv[i] = grad(Ui, r.V);
      order[nc++] = i;
    }
    std::sort(order, order + nc, [&](std::int64_t x, std::int64_t y) { return addv[x] < addv[y]; });
    return true;
  }

  // The best swap (i in, member a out) that changes phi by less than best (in: the threshold; out:
  // the change), bi = -1 when none.  false: the deadline passed.
  bool best_swap(const Mat6& G, std::int64_t nc, double gmaxS, double& best, std::int64_t& bi, std::int64_t& bj,
                 std::int64_t& evaluated) const {
    const double* gS = Vs + 12 * k;
    for (std::int64_t q = 0; q < nc; ++q) {
      if ((q & 31) == 31 && dl.passed()) return false;
      const std::int64_t i = order[q];
      const double da = addv[i];
      if (da >= best) break;  // phi(S+i-j) >= phi(S+i) = phi + da
      if (gv[i] - gmaxS >= best) continue;  // linear bound for every j
      const Mat62 Ui = point_U(P.U, i);
      const Mat62 Vi = G * Ui;
      Mat2 Si = Mat2::Identity();
      Si.noalias() += Ui.transpose() * Vi;
      Mat2 Sii;
      inv2_pd(Si, Sii, -1.0);
      const Mat62 Wi = Vi * Sii;
      for (std::int64_t a = 0; a < k; ++a) {
        if (gv[i] - gS[a] >= best) continue;
        ++evaluated;
        const Eigen::Map<const Mat62> Vj(Vs + 12 * a);
        const Mat2 Cij = Ui.transpose() * Vj;
        const Mat62 Vp = Vj - Wi * Cij;
        Mat2 Sp = Mat2::Identity();
        Sp.noalias() -= point_U(P.U, S[a]).transpose() * Vp;
        Mat2 Spi;
        double det;
        if (!inv2_pd(Sp, Spi, 1e-9, &det)) continue;
        double dr;
        if (tr) {
          dr = 0;
          for (int rr = r0; rr < r1; ++rr) {
            const double x = Vp(rr, 0), y = Vp(rr, 1);
            dr += Spi(0, 0) * x * x + 2 * Spi(0, 1) * x * y + Spi(1, 1) * y * y;
          }
        } else {
          dr = -std::log(det);
        }
        const double d = da + dr;
        if (d < best) {
          best = d;
          bi = i;
          bj = a;
        }
      }
    }
    return true;
  }

  // Apply the swap and re-factorise from scratch (no drift).  false: the exact phi disagrees (the
  // swap is undone).
  bool apply(std::int64_t bi, std::int64_t bj, Mat6& G, double& phi) {
    const std::int64_t out = S[bj];
    S[bj] = bi;
    member[out] = 0;
    member[bi] = 1;
    Mat6 G2;
    double phi2;
    if (evaluate_subset(P, S, k, G2, phi2) != Status::ok || !(phi2 < phi)) {
      S[bj] = out;
      member[out] = 1;
      member[bi] = 0;
      return false;
    }
    G = G2;
    phi = phi2;
    return true;
  }
};

// Local search from S (k entries, a non-singular subset).  member: n flags.  order: n ints,
// addv: n doubles, Vs: 13 k doubles of scratch.  On time_limit, S, G and phi are the current subset.
inline Status exchange_from(const SelectProblem& P, std::int64_t* S, std::int64_t k, std::int64_t* member,
                            std::int64_t* order, double* addv, double* gv, double* Vs, const Deadline& dl, Mat6& G,
                            double& phi, std::int64_t& evaluated, std::int64_t& passes) {
  Status s = evaluate_subset(P, S, k, G, phi);
  if (s != Status::ok) return s;
  ExchangePass X(P, S, k, member, order, addv, gv, Vs, dl);
  const std::int64_t max_pass = 50 * k + 100;
  for (passes = 0; passes < max_pass; ++passes) {
    if (dl.passed()) return Status::time_limit;
    const double gmaxS = X.members(G);
    std::int64_t nc = 0;
    if (!X.additions(G, nc)) return Status::time_limit;
    const double thresh = 1e-12 * std::max(std::abs(phi), X.tr ? 0.0 : 1.0);
    double best = -thresh;  // best change of phi found (must be < -thresh)
    std::int64_t bi = -1, bj = -1;
    if (!X.best_swap(G, nc, gmaxS, best, bi, bj, evaluated)) return Status::time_limit;
    if (bi < 0) return Status::ok;
    if (!X.apply(bi, bj, G, phi)) return Status::ok;  // numerical disagreement: stop
  }
  return Status::ok;
}

// Build a k-point start from opt.initial (trim / grow) or by backward greedy from all points.
inline Status exchange_start(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, std::int64_t* S,
                             std::int64_t* member, Mat6& G, double& phi, const Deadline& dl, double* scratch) {
  for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
  Status s = Status::singular;
  if (opt.initial && opt.n_initial > 0) {
    std::int64_t m = 0;
    for (std::int64_t j = 0; j < opt.n_initial; ++j) {
      const std::int64_t i = opt.initial[j];
      if (i < 0 || i >= P.n || member[i]) return Status::invalid_input;
      member[i] = 1;
      S[m++] = i;
    }
    if (m > k) {
      s = backward_from(P, S, m, k, G, phi, &dl, scratch);
      for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
      for (std::int64_t j = 0; j < k; ++j) member[S[j]] = 1;
    } else if (m < k) {
      s = forward_from(P, S, m, k, member, G, phi, &dl, scratch);
    } else {
      s = evaluate_subset(P, S, k, G, phi);
    }
    if (s == Status::ok) return s;
    for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
  }
  for (std::int64_t i = 0; i < P.n; ++i) S[i] = i;
  s = backward_from(P, S, P.n, k, G, phi, &dl, scratch);
  if (s != Status::ok) return s;
  for (std::int64_t j = 0; j < k; ++j) member[S[j]] = 1;
  return Status::ok;
}

}  // namespace detail

namespace detail {

// One exchange call: the starts (each searched by exchange_from, the best in R, the second best in
// S2 for the restarts' second track) and then the perturbation restarts.
struct ExchangeRun {
  const SelectProblem& P;
  const std::int64_t k;
  const SelectOptions& opt;
  Arena& ws;
  SelectResult& R;
  const Deadline& dl;
  std::int64_t *S = nullptr, *member = nullptr, *order = nullptr, *S2 = nullptr;
  double *addv = nullptr, *gv = nullptr, *Vs = nullptr;
  double phi2 = std::numeric_limits<double>::infinity();  // the second-best start's phi (S2)
  bool any = false;                                       // some start completed
  Status last = Status::singular;

  bool take() {
    const std::size_t N = static_cast<std::size_t>(P.n);
    S = ws.take_i(N);
    member = ws.take_i(N);
    order = ws.take_i(N);
    addv = ws.take_d(N);
    gv = ws.take_d(N);
    Vs = ws.take_d(static_cast<std::size_t>(13 * k));
    S2 = ws.take_i(static_cast<std::size_t>(k));  // the second-best start (restart track 2)
    return S && member && order && addv && gv && Vs && S2;
  }

  Status search(Mat6& G, double& phi, std::int64_t& passes) {
    return exchange_from(P, S, k, member, order, addv, gv, Vs, dl, G, phi, R.evaluated, passes);
  }

  // Start b (1 initial, 2 forward greedy, 4 backward greedy, 16 the rounded relaxation) into S and
  // member; ok, or the start's error.
  Status build_start(int b) {
    SelectOptions so = opt;
    if (b != 1) so.initial = nullptr, so.n_initial = 0;
    Mat6 G0;
    double phi0;
    if (b == 16) {  // the relaxation, rounded (select_relaxation, in the arena above this call's)
      const std::size_t ui = ws.ui, ud = ws.ud;
      SelectResult Rr;
      Rr.idx = S;
      so.time_limit_s = dl.left();
      so.max_iter = 0;
      const Status s = select_relaxation(P, k, so, ws, Rr);
      ws.ui = ui;
      ws.ud = ud;
      if (s != Status::ok && s != Status::time_limit) return s;
      for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
      for (std::int64_t j = 0; j < k; ++j) member[S[j]] = 1;
      return Status::ok;
    }
    if (b == 2) {  // forward greedy start
      for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
      return forward_from(P, S, 0, k, member, G0, phi0, &dl, addv);
    }
    return exchange_start(P, k, so, S, member, G0, phi0, dl, addv);
  }

  // A start's local optimum (phi, S): the new best (the old best becomes the second), or the second.
  void keep(int b, double phi, std::int64_t passes) {
    if (phi < R.phi) {
      if (R.phi < std::numeric_limits<double>::infinity()) {  // the old best becomes the second
        for (std::int64_t j = 0; j < k; ++j) S2[j] = R.idx[j];
        phi2 = R.phi;
      }
      any = true;
      R.phi = phi;
      R.nodes = passes;
      R.start = b;
      for (std::int64_t j = 0; j < k; ++j) R.idx[j] = S[j];
    } else if (phi < phi2 && phi > R.phi * (1.0 + 1e-12)) {
      for (std::int64_t j = 0; j < k; ++j) S2[j] = S[j];
      phi2 = phi;
    }
  }

  // Every start in the bit set (bit 8, the restarts, excepted), each searched; stops at the deadline.
  void run_starts(int starts) {
    for (int b = 1; b <= 16; b <<= 1) {
      if (!(starts & b) || b == 8) continue;
      Status s = build_start(b);
      if (s != Status::ok) {
        last = s;
        continue;
      }
      Mat6 G;
      double phi;
      std::int64_t passes = 0;
      s = search(G, phi, passes);
      if (s != Status::ok && s != Status::time_limit) {
        last = s;
        continue;
      }
      last = s;
      keep(b, phi, passes);
      if (s == Status::time_limit || dl.passed()) {
        last = Status::time_limit;
        break;
      }
    }
  }

  // Perturbation restarts (bit 8; iterated local search) on two tracks: odd restarts from the best
  // start's local optimum, even ones from the second-best start's (when there is one; measured: on
  // two-lines n = 60 the restarts from the best start stayed 0.3 % above the optimum that restarts
  // from the forward start reach).  Each restart drops q = kRestartDrop = 3 members of its track's
  // subset (fewer when k or n - k is smaller) chosen by a fixed-seed LCG, re-grows q points by greedy
  // forward selection (the dropped points excluded), searches again, and replaces the track's subset
  // when better.  Deterministic.  Measured (benchmarks/bench_exchange_defaults.py, 13 families,
  // n = 60 and 200, 12 instances each, k = hull size): the restarts that found a better subset were
  // almost all the q = 3 ones of the former 1, 2, 3 cycle.  Default 2 restarts of q = 3: worst family
  // mean zeta 1.00028, max 1.0027 (the former 8-cycle: 1.00030, 1.0036) at 20.6 x one dop call from
  // Python at n = 60 (the 8-cycle: 31-39 x); 3 and 4 restarts: 1.00026 / 1.0019 and 1.00018 / 1.00075
  // at 25 x (docs/benchmarks.md, "Exchange's default").
  void run_restarts() {
    std::uint64_t x = 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(P.n * 131 + k);
    auto rnd = [&](std::int64_t m) {
      x = x * 6364136223846793005ull + 1442695040888963407ull;
      return static_cast<std::int64_t>((x >> 33) % static_cast<std::uint64_t>(m));
    };
    for (int t = 0; t < opt.restarts; ++t) {
      if (dl.passed()) {
        last = Status::time_limit;
        break;
      }
      const std::int64_t q = std::min<std::int64_t>(kRestartDrop, std::min<std::int64_t>(k - 1, P.n - k));
      const bool second = (t & 1) && phi2 < std::numeric_limits<double>::infinity();
      const std::int64_t* base = second ? S2 : R.idx;
      for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
      for (std::int64_t j = 0; j < k; ++j) {
        S[j] = base[j];
        member[S[j]] = 1;
      }
      std::int64_t dropped[kRestartDrop];
      for (std::int64_t d = 0; d < q; ++d) {  // move q random members to the end, then cut them
        const std::int64_t j = rnd(k - d);
        std::swap(S[j], S[k - 1 - d]);
        dropped[d] = S[k - 1 - d];
      }
      Mat6 G0;
      double phi0;
      Status s = forward_from(P, S, k - q, k, member, G0, phi0, &dl, addv);  // dropped stay flagged
      for (std::int64_t d = 0; d < q; ++d) member[dropped[d]] = 0;
      if (s != Status::ok) continue;
      Mat6 G;
      double phi;
      std::int64_t passes = 0;
      s = search(G, phi, passes);
      if (s != Status::ok && s != Status::time_limit) continue;
      keep_restart(second, phi, passes);
      if (s == Status::time_limit) {
        last = Status::time_limit;
        break;
      }
    }
  }

  // A restart's local optimum (phi, S) on its track: replaces the track's subset when better, and
  // becomes the best when better than the best (from either track; the tracks then swap).
  void keep_restart(bool second, double phi, std::int64_t passes) {
    if (second && phi < phi2 * (1.0 - 1e-12)) {
      phi2 = phi;
      for (std::int64_t j = 0; j < k; ++j) S2[j] = S[j];
    }
    if (phi < R.phi * (1.0 - 1e-12)) {  // a new best (from either track)
      if (!second) {
        R.phi = phi;
        for (std::int64_t j = 0; j < k; ++j) R.idx[j] = S[j];
      } else {  // the tracks swap: the best stays in R
        for (std::int64_t j = 0; j < k; ++j) std::swap(R.idx[j], S2[j]);
        std::swap(R.phi, phi2);
      }
      R.nodes = passes;
      R.start = 8;
    }
  }
};

}  // namespace detail

// Exchange under a given deadline (select_optimal shares its deadline with its incumbent search).
inline Status exchange_with_deadline(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                                     SelectResult& R, const Deadline& dl) {
  Status s = check_problem(P, k, R);
  if (s != Status::ok) return R.status = s;
  detail::ExchangeRun X{P, k, opt, ws, R, dl};
  if (!X.take()) return R.status = Status::capacity;
  int starts = opt.starts;
  if (starts == 0) starts = (opt.initial && opt.n_initial > 0) ? 1 : 4;
  if (!(opt.initial && opt.n_initial > 0)) starts &= ~1;
  if (starts == 0) starts = 4;
  R.evaluated = 0;
  R.phi = std::numeric_limits<double>::infinity();
  X.run_starts(starts);
  if (X.any && (starts & 8) && X.last != Status::time_limit && k > 1 && P.n > k) X.run_restarts();
  if (!X.any) return R.status = X.last;
  sort_small(R.idx, k);
  R.k = k;
  return R.status = (X.last == Status::time_limit ? Status::time_limit : Status::ok);
}

// Status time_limit (with the best complete subset so far) when opt.time_limit_s stopped it; every
// phase (greedy starts, each pass, every 32 candidates of a pass) checks the deadline.
inline Status select_exchange(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                              SelectResult& R) {
  Status s = check_problem(P, k, R, &opt);
  if (s != Status::ok) return R.status = s;
  const Deadline dl(opt.time_limit_s);
  return exchange_with_deadline(P, k, opt, ws, R, dl);
}

}  // namespace hullnav
