// hullnav — best-improvement exchange (swap) local search ("exchange").
//
// Starts (opt.starts, a bit set; the best result wins; bit 8 adds opt.restarts perturbation restarts
// from the two best of them, see below): 1 = opt.initial (e.g. the image-plane hull) — trimmed to k points by greedy
// backward elimination when it has more, grown by greedy forward selection when it has fewer —
// 2 = greedy forward selection, 4 = greedy backward elimination from all points, 16 = the continuous
// relaxation rounded (select_relaxation).  0 means opt.initial when given, else backward.  A singular initial start falls back to the backward-greedy start.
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

// S, member, order (3n), the second track of the restarts (k <= n), the relaxation start (2n)
inline std::size_t exchange_workspace_ints(std::int64_t n) { return static_cast<std::size_t>(6 * n); }
inline std::size_t exchange_workspace_doubles(std::int64_t n, std::int64_t k) {
  return static_cast<std::size_t>(2 * n + 13 * k) + relax_workspace_doubles(n);
}

namespace detail {

// Local search from S (k entries, a non-singular subset).  member: n flags.  order: n ints,
// addv: n doubles, Vs: 12 k doubles of scratch.
inline Status exchange_from(const SelectProblem& P, std::int64_t* S, std::int64_t k, std::int64_t* member,
                            std::int64_t* order, double* addv, double* gv, double* Vs, const Deadline& dl, Mat6& G,
                            double& phi, std::int64_t& evaluated, std::int64_t& passes) {
  Status s = evaluate_subset(P, S, k, G, phi);
  if (s != Status::ok) return s;
  const Criterion c = P.crit;
  int r0, r1;
  crit_block(c, r0, r1);
  const bool tr = is_trace(c);
  const std::int64_t max_pass = 50 * k + 100;
  for (passes = 0; passes < max_pass; ++passes) {
    if (dl.passed()) return Status::time_limit;
    // V_j for members
    // gradient of phi w.r.t. each point's weight: g_p = -||P G U_p||^2 (trace) or -tr(U_p^T G U_p)
    // (logdet).  By convexity of phi in A, phi(S + i - j) >= phi(S) + g_i - g_j: a rigorous prune.
    auto grad = [&](const Mat62& U, const Mat62& V) {
      if (!tr) return -(U.transpose() * V).trace();
      double t = 0;
      for (int rr = r0; rr < r1; ++rr) t += V(rr, 0) * V(rr, 0) + V(rr, 1) * V(rr, 1);
      return -t;
    };
    double* gS = Vs + 12 * k;
    double gmaxS = -std::numeric_limits<double>::infinity();
    for (std::int64_t a = 0; a < k; ++a) {
      Eigen::Map<Mat62> Vj(Vs + 12 * a);
      const Mat62 Uj = point_U(P.U, S[a]);
      Vj.noalias() = G * Uj;
      gS[a] = grad(Uj, Vj);
      gmaxS = std::max(gmaxS, gS[a]);
    }
    std::int64_t nc = 0;
    for (std::int64_t i = 0; i < P.n; ++i) {
      if (member[i]) continue;
      if ((i & 1023) == 1023 && dl.passed()) return Status::time_limit;  // S, G, phi: the current subset
      Rank2 r;
      const Mat62 Ui = point_U(P.U, i);
      rank2_delta(c, G, Ui, 1.0, r, -1.0);
      addv[i] = r.dphi;
      gv[i] = grad(Ui, r.V);
      order[nc++] = i;
    }
    std::sort(order, order + nc, [&](std::int64_t x, std::int64_t y) { return addv[x] < addv[y]; });
    const double thresh = 1e-12 * std::max(std::abs(phi), tr ? 0.0 : 1.0);
    double best = -thresh;  // best change of phi found (must be < -thresh)
    std::int64_t bi = -1, bj = -1;
    for (std::int64_t q = 0; q < nc; ++q) {
      if ((q & 31) == 31 && dl.passed()) return Status::time_limit;  // S, G, phi: the current subset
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
    if (bi < 0) return Status::ok;
    const std::int64_t out = S[bj];
    S[bj] = bi;
    member[out] = 0;
    member[bi] = 1;
    Mat6 G2;
    double phi2;
    if (evaluate_subset(P, S, k, G2, phi2) != Status::ok || !(phi2 < phi)) {
      // numerical disagreement: undo and stop
      S[bj] = out;
      member[out] = 1;
      member[bi] = 0;
      return Status::ok;
    }
    G = G2;
    phi = phi2;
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

// Exchange under a given deadline (select_optimal shares its deadline with its incumbent search).
inline Status exchange_with_deadline(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                                     SelectResult& R, const Deadline& dl) {
  Status s = check_problem(P, k, R);
  if (s != Status::ok) return R.status = s;
  std::int64_t* S = ws.take_i(static_cast<std::size_t>(P.n));
  std::int64_t* member = ws.take_i(static_cast<std::size_t>(P.n));
  std::int64_t* order = ws.take_i(static_cast<std::size_t>(P.n));
  double* addv = ws.take_d(static_cast<std::size_t>(P.n));
  double* gv = ws.take_d(static_cast<std::size_t>(P.n));
  double* Vs = ws.take_d(static_cast<std::size_t>(13 * k));
  std::int64_t* S2 = ws.take_i(static_cast<std::size_t>(k));  // the second-best start (restart track 2)
  if (!S || !member || !order || !addv || !gv || !Vs || !S2) return R.status = Status::capacity;
  double phi2 = std::numeric_limits<double>::infinity();
  int starts = opt.starts;
  if (starts == 0) starts = (opt.initial && opt.n_initial > 0) ? 1 : 4;
  if (!(opt.initial && opt.n_initial > 0)) starts &= ~1;
  if (starts == 0) starts = 4;
  bool any = false;
  Status last = Status::singular;
  R.evaluated = 0;
  R.phi = std::numeric_limits<double>::infinity();
  for (int b = 1; b <= 16; b <<= 1) {
    if (!(starts & b) || b == 8) continue;
    SelectOptions so = opt;
    if (b != 1) so.initial = nullptr, so.n_initial = 0;
    if (b == 16) {  // the relaxation, rounded (select_relaxation, in the arena above this call's)
      const std::size_t ui = ws.ui, ud = ws.ud;
      SelectResult Rr;
      Rr.idx = S;
      so.time_limit_s = dl.left();
      so.max_iter = 0;
      s = select_relaxation(P, k, so, ws, Rr);
      ws.ui = ui;
      ws.ud = ud;
      if (s != Status::ok && s != Status::time_limit) { last = s; continue; }
      for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
      for (std::int64_t j = 0; j < k; ++j) member[S[j]] = 1;
    } else if (b == 2) {  // forward greedy start
      for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
      Mat6 G0;
      double phi0;
      s = detail::forward_from(P, S, 0, k, member, G0, phi0, &dl, addv);
      if (s != Status::ok) { last = s; continue; }
    } else {
      Mat6 G0;
      double phi0;
      s = detail::exchange_start(P, k, so, S, member, G0, phi0, dl, addv);
      if (s != Status::ok) { last = s; continue; }
    }
    Mat6 G;
    double phi;
    std::int64_t passes = 0;
    s = detail::exchange_from(P, S, k, member, order, addv, gv, Vs, dl, G, phi, R.evaluated, passes);
    if (s != Status::ok && s != Status::time_limit) { last = s; continue; }
    last = s;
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
    if (s == Status::time_limit || dl.passed()) {
      last = Status::time_limit;
      break;
    }
  }
  // Perturbation restarts (bit 8; iterated local search) on two tracks: odd restarts from the best
  // start's local optimum, even ones from the second-best start's (when there is one; measured: on
  // two-lines n = 60 the restarts from the best start stayed 0.3 % above the optimum that restarts
  // from the forward start reach).  Each restart drops q = 1..3 members of its track's subset
  // chosen by a fixed-seed LCG, re-grows q points by greedy forward selection (the dropped points
  // excluded), searches again, and replaces the track's subset when better.  Deterministic.
  if (any && (starts & 8) && last != Status::time_limit && k > 1 && P.n > k) {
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
      const std::int64_t q = std::min<std::int64_t>(1 + t % 3, std::min<std::int64_t>(k - 1, P.n - k));
      const bool second = (t & 1) && phi2 < std::numeric_limits<double>::infinity();
      const std::int64_t* base = second ? S2 : R.idx;
      for (std::int64_t i = 0; i < P.n; ++i) member[i] = 0;
      for (std::int64_t j = 0; j < k; ++j) {
        S[j] = base[j];
        member[S[j]] = 1;
      }
      std::int64_t dropped[3];
      for (std::int64_t d = 0; d < q; ++d) {  // move q random members to the end, then cut them
        const std::int64_t j = rnd(k - d);
        std::swap(S[j], S[k - 1 - d]);
        dropped[d] = S[k - 1 - d];
      }
      Mat6 G0;
      double phi0;
      s = detail::forward_from(P, S, k - q, k, member, G0, phi0, &dl, addv);  // dropped stay flagged
      for (std::int64_t d = 0; d < q; ++d) member[dropped[d]] = 0;
      if (s != Status::ok) continue;
      Mat6 G;
      double phi;
      std::int64_t passes = 0;
      s = detail::exchange_from(P, S, k, member, order, addv, gv, Vs, dl, G, phi, R.evaluated, passes);
      if (s != Status::ok && s != Status::time_limit) continue;
      if (second) {
        if (phi < phi2 * (1.0 - 1e-12)) {
          phi2 = phi;
          for (std::int64_t j = 0; j < k; ++j) S2[j] = S[j];
        }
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
      if (s == Status::time_limit) {
        last = Status::time_limit;
        break;
      }
    }
  }
  if (!any) return R.status = last;
  sort_small(R.idx, k);
  R.k = k;
  return R.status = (last == Status::time_limit ? Status::time_limit : Status::ok);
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
