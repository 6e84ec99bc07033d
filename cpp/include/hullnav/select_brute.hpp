// hullnav — exhaustive search over all k-subsets ("brute-force").
//
// The subsets are visited in revolving-door order (Knuth, TAOCP 7.2.1.3, Algorithm R; the order
// of Phatak's recursive method): consecutive subsets differ by one swap, so the covariance G of
// each follows from the previous one by one rank-2 update (add the incoming point) and one rank-2
// downdate (remove the outgoing one), ~350 flops instead of a fresh 6x6 inverse.
//
// Robustness: the downdate is refused when the 2x2 capacitance I - U^T G U has an eigenvalue below
// 1e-6 (the subset is singular or nearly so); that subset is then factorised from scratch with the
// rcond test of dop.hpp, and so is every subset after a singular one until a fresh factorisation
// succeeds.  G is also re-factorised every `refactor_every` steps to bound the drift.  The winner
// is re-evaluated from scratch at the end.
//
// Threads: the enumeration is split into contiguous rank ranges; each thread unranks its start
// (unrank_revolving_door) and walks its range.  Starting a thread allocates (setup only; POSIX
// threads, so a thread that cannot start is never thrown: its range runs in the calling thread);
// threads == 1 runs in the caller's thread with no allocation at all.
#pragma once

#include <atomic>

// Threads are optional: where the C++ library has none (bare metal: newlib's libstdc++ is built
// without gthreads, so std::thread cannot start a thread and hardware_concurrency() is not in the
// library), or with -DHULLNAV_NO_THREADS, brute force always runs in the caller's thread.
#if !defined(HULLNAV_NO_THREADS) && defined(__GLIBCXX__) && !defined(_GLIBCXX_HAS_GTHREADS)
#define HULLNAV_NO_THREADS 1
#endif
#ifndef HULLNAV_NO_THREADS
#include <thread>
#if defined(__unix__) || defined(__APPLE__)
// POSIX threads directly: pthread_create reports a thread that cannot start as an error code, where
// std::thread would throw (or abort without exceptions).  Such a thread's share of the enumeration
// then runs in the calling thread: the result is the same, nothing is thrown.
#include <pthread.h>
#define HULLNAV_PTHREADS 1
#endif
#endif

#include "select_common.hpp"

namespace hullnav {

// Threads the machine offers (0 = unknown); 1 without thread support.
inline int hardware_threads() {
#ifdef HULLNAV_NO_THREADS
  return 1;
#else
  return static_cast<int>(std::thread::hardware_concurrency());
#endif
}

// The combination of rank r in revolving-door order: c[0..k-1] ascending, elements of 0..n-1.
// R(n,k) = R(n-1,k) followed by R(n-1,k-1) reversed with n-1 added.
inline void unrank_revolving_door(std::int64_t n, std::int64_t k, std::int64_t r, std::int64_t* c) {
  std::int64_t m = 0;  // number written (from the top, descending)
  while (k > 0 && k < n) {
    const std::int64_t a = binom_sat(n - 1, k);
    if (r < a) {
      n -= 1;
    } else {
      const std::int64_t r2 = r - a;
      c[m++] = n - 1;
      r = binom_sat(n - 1, k - 1) - 1 - r2;
      n -= 1;
      k -= 1;
    }
  }
  if (k == n)
    for (std::int64_t e = n - 1; e >= 0; --e) c[m++] = e;
  // reverse to ascending
  for (std::int64_t a = 0, b = m - 1; a < b; ++a, --b) {
    const std::int64_t t = c[a];
    c[a] = c[b];
    c[b] = t;
  }
}

// One step of Algorithm R.  c is 1-based: c[1..t] ascending, c[t+1] == n.  Requires n > t > 1.
// Writes the element that left and the one that entered; returns false after the last subset.
inline bool revolving_door_next(std::int64_t* c, std::int64_t t, std::int64_t& out, std::int64_t& in) {
  std::int64_t j;
  if (t & 1) {
    if (c[1] + 1 < c[2]) {
      out = c[1];
      in = ++c[1];
      return true;
    }
    j = 2;
    goto R4;
  } else {
    if (c[1] > 0) {
      out = c[1];
      in = --c[1];
      return true;
    }
    j = 2;
    goto R5;
  }
R4:
  if (c[j] >= j) {
    out = c[j];
    in = j - 2;
    c[j] = c[j - 1];
    c[j - 1] = j - 2;
    return true;
  }
  ++j;
R5:
  if (c[j] + 1 < c[j + 1]) {
    out = j - 2;
    c[j - 1] = c[j];
    in = ++c[j];
    return true;
  }
  ++j;
  if (j <= t) goto R4;
  return false;
}

namespace detail {

struct BruteRange {
  std::int64_t r0 = 0, count = 0;
  std::int64_t* c = nullptr;     // k + 2
  std::int64_t* best = nullptr;  // k
  double best_phi = std::numeric_limits<double>::infinity();
  std::int64_t evaluated = 0;
  bool stopped = false;
};

inline void brute_range(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, const Deadline& dl,
                        std::atomic<bool>* stop, BruteRange& R) {
  const std::int64_t n = P.n;
  const bool tr = is_trace(P.crit);
  std::int64_t* c = R.c;
  unrank_revolving_door(n, k, R.r0, c + 1);
  c[k + 1] = n;
  Mat6 G;
  double phi;
  bool valid = evaluate_subset(P, c + 1, k, G, phi) == Status::ok;
  std::int64_t since = 0;
  const std::int64_t period = opt.refactor_every > 0 ? opt.refactor_every : 32;
  // Drift control.  Each rank-2 step G' = G -+ V S^-1 V^T adds a rounding error of about
  // eps * max(|G|, |G'|) to the entries of G, and it stays (absolute) when a later step shrinks G:
  // after passing through a badly conditioned subset (large G) the error relative to a good subset
  // is large.  err accumulates 8 eps max(tr G, tr G') per step since the last fresh factorisation;
  // the current subset is re-factorised when err exceeds 1e-9 of its scale (phi for the trace
  // criteria, tr G for logdet).  Candidates within 1e-7 (relative) of the best are re-evaluated
  // from scratch before they are compared, and only fresh values are stored: the best is exact.
  constexpr double eps8 = 8.0 * std::numeric_limits<double>::epsilon();
  double err = 0.0;
  double trG = valid ? G.trace() : 0.0;
  auto consider_fresh = [&](double v) {
    if (v < R.best_phi) {
      R.best_phi = v;
      for (std::int64_t j = 0; j < k; ++j) R.best[j] = c[1 + j];
    }
  };
  auto near_best = [&](double v) { return v <= R.best_phi + 1e-7 * std::abs(R.best_phi) + (tr ? 0.0 : 1e-9); };
  if (valid) consider_fresh(phi);
  R.evaluated = 1;
  const bool trivial = !(n > k && k > 1);
  for (std::int64_t step = 1; step < R.count && !trivial; ++step) {
    if ((step & 1023) == 0) {
      if (stop->load(std::memory_order_relaxed)) {
        R.stopped = true;
        return;
      }
      if (dl.passed()) {
        stop->store(true);
        R.stopped = true;
        return;
      }
    }
    std::int64_t out, in;
    if (!revolving_door_next(c, k, out, in)) break;
    ++R.evaluated;
    bool fresh = !valid || ++since >= period;
    if (!fresh) {
      Rank2 a, b;
      rank2_delta(P.crit, G, point_U(P.U, in), 1.0, a);
      rank2_apply(G, a, 1.0);
      const double tr1 = G.trace();
      if (rank2_delta(P.crit, G, point_U(P.U, out), -1.0, b, 1e-6)) {
        rank2_apply(G, b, -1.0);
        const double tr2 = G.trace();
        err += eps8 * (std::max(trG, tr1) + std::max(tr1, tr2));
        trG = tr2;
        if (tr) phi = trace_block(P.crit, G);
        else phi += a.dphi + b.dphi;
        if (err > 1e-9 * (tr ? phi : trG) || !(phi > -std::numeric_limits<double>::infinity())) fresh = true;
        else if (near_best(phi)) fresh = true;  // compare fresh values only
      } else {
        fresh = true;
      }
    }
    if (fresh) {
      since = 0;
      err = 0.0;
      valid = evaluate_subset(P, c + 1, k, G, phi) == Status::ok;
      if (!valid) continue;
      trG = G.trace();
      consider_fresh(phi);
    }
  }
}

}  // namespace detail

// Workspace: integers only, threads * (2k + 2).
constexpr std::size_t brute_force_workspace_ints(std::int64_t k, int threads) {
  return static_cast<std::size_t>(threads) * static_cast<std::size_t>(2 * k + 2);
}

constexpr int kMaxBruteThreads = 64;

// Exhaustive search.  opt.threads: 0 = std::thread::hardware_concurrency().  Status time_limit when
// the deadline stopped it (R.idx then holds the best subset seen).  R.evaluated: subsets visited.
inline Status select_brute_force(const SelectProblem& P, std::int64_t k, const SelectOptions& opt, Arena& ws,
                                 SelectResult& R) {
  Status s = check_problem(P, k, R, &opt);
  if (s != Status::ok) return R.status = s;
  R.proven = false;
  std::int64_t total = binom_sat(P.n, k);
  // C(n, k) >= 2^62 (saturated): no rank fits an int64, so the ranges cannot be split.  One thread
  // walks from rank 0 (the door's step test ends it at the last subset); at ~1e8 subsets/s, 2^62
  // steps is ~1 500 years, so in practice the deadline (or the caller's patience) ends it.
  const bool saturated = total >= (std::int64_t(1) << 62);
  if (saturated) total = std::numeric_limits<std::int64_t>::max();
  int T = opt.threads > 0 ? opt.threads : hardware_threads();
  if (T < 1) T = 1;
  if (T > kMaxBruteThreads) T = kMaxBruteThreads;
  if (total < 20000 || saturated) T = 1;
#ifdef HULLNAV_NO_THREADS
  T = 1;
#endif
  detail::BruteRange ranges[kMaxBruteThreads];
  for (int t = 0; t < T; ++t) {
    ranges[t].r0 = total / T * t + std::min<std::int64_t>(t, total % T);
    ranges[t].count = total / T + (t < total % T ? 1 : 0);
    ranges[t].c = ws.take_i(static_cast<std::size_t>(k + 2));
    ranges[t].best = ws.take_i(static_cast<std::size_t>(k));
    if (!ranges[t].c || !ranges[t].best) return R.status = Status::capacity;
  }
  const Deadline dl(opt.time_limit_s);
  std::atomic<bool> stop(false);
  if (T == 1) {
    detail::brute_range(P, k, opt, dl, &stop, ranges[0]);
  } else {
#if defined(HULLNAV_PTHREADS)
    struct Job {
      const SelectProblem* P;
      std::int64_t k;
      const SelectOptions* opt;
      const Deadline* dl;
      std::atomic<bool>* stop;
      detail::BruteRange* range;
    };
    Job jobs[kMaxBruteThreads];
    pthread_t th[kMaxBruteThreads];
    bool started[kMaxBruteThreads] = {};
    void* (*body)(void*) = [](void* p) -> void* {
      Job* j = static_cast<Job*>(p);
      detail::brute_range(*j->P, j->k, *j->opt, *j->dl, j->stop, *j->range);
      return nullptr;
    };
    for (int t = 1; t < T; ++t) {
      jobs[t] = Job{&P, k, &opt, &dl, &stop, &ranges[t]};
      started[t] = pthread_create(&th[t], nullptr, body, &jobs[t]) == 0;  // hullnav: allocation-ok (setup only)
    }
    detail::brute_range(P, k, opt, dl, &stop, ranges[0]);
    for (int t = 1; t < T; ++t) {
      if (started[t]) pthread_join(th[t], nullptr);
      else detail::brute_range(P, k, opt, dl, &stop, ranges[t]);  // could not start: run its range here
    }
#elif !defined(HULLNAV_NO_THREADS)
    std::thread th[kMaxBruteThreads];  // hullnav: allocation-ok (setup only; threads == 1 never gets here)
    for (int t = 1; t < T; ++t)
      th[t] = std::thread([&, t] { detail::brute_range(P, k, opt, dl, &stop, ranges[t]); });  // hullnav: allocation-ok
    detail::brute_range(P, k, opt, dl, &stop, ranges[0]);
    for (int t = 1; t < T; ++t) th[t].join();
#endif
  }
  int bt = -1;
  R.evaluated = 0;
  bool stopped = false;
  for (int t = 0; t < T; ++t) {
    R.evaluated += ranges[t].evaluated;
    stopped = stopped || ranges[t].stopped;
    if (ranges[t].best_phi < std::numeric_limits<double>::infinity() &&
        (bt < 0 || ranges[t].best_phi < ranges[bt].best_phi))
      bt = t;
  }
  R.k = k;
  if (bt < 0) return R.status = stopped ? Status::time_limit : Status::singular;
  for (std::int64_t j = 0; j < k; ++j) R.idx[j] = ranges[bt].best[j];
  Mat6 G;
  s = evaluate_subset(P, R.idx, k, G, R.phi);
  if (s != Status::ok) return R.status = s;
  if (!stopped) R.phi_lower = R.phi;
  R.proven = !stopped;
  return R.status = stopped ? Status::time_limit : Status::ok;
}

}  // namespace hullnav
