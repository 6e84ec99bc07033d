// Fuzz driver for the core's entry points (issue #13): hullnav::select (every method, adversarial
// settings and points), the hull functions (convex_hull with every method, capped Chan, strides,
// simplify_hull), the DOP (information, invert_information, dop_of_subset) and the estimator
// (estimate_pose, with and without an initial pose).
//
// One input = a byte string; the first byte picks the entry point, the rest is decoded into the
// call's arguments through a palette of adversarial values (NaN, +-inf, +-DBL_MAX, subnormals, 1e154
// whose square overflows, -0, raw bit patterns) mixed with ordinary ones, and point-set shapes
// (random, duplicates, collinear, a tiny cluster, off the image, all behind the camera, planar and
// not).  Every buffer the core writes is a separate heap block of exactly the documented size, so
// AddressSanitizer reports any write outside it; workspaces are sometimes one element (or all) short
// and must then be refused with Status::capacity.
//
// Checked on every call (a violation prints the reason and aborts):
//   * the call returns, with a Status in range (and for select the returned status == out.status,
//     a reason code != none on every failure, none on success);
//   * a successful select: k within [need, m], distinct indices of candidate rows, finite DOPs,
//     k == the requested k (DOP-aware methods, no clamp), bound <= value up to rounding, a
//     deterministic answer on a second identical call (no time limit, one thread), no heap
//     allocation (Eigen's malloc check and the allocation counter, one thread);
//   * convex_hull: the exact strict hull (strictly convex CCW from the lowest (x, y) vertex, every
//     point inside or on it, the smallest index of coincident points), identical for monotone,
//     Graham and Chan and for every memory layout; capped Chan = the first k vertices of the wrap;
//     simplify_hull keeps a subset of >= 3 vertices (or the whole hull) from the same start vertex;
//   * the DOP and the estimator: a success has a finite covariance (and a finite pose).
//
// Two ways to run it:
//   * plain or under ASan/UBSan (g++ or clang++), with its own deterministic driver:
//         fuzz_core ITERATIONS [SEED]        random inputs; prints a summary of what was reached
//         fuzz_core --one ITERATION SEED     replays one input (the failure message names both)
//   * under libFuzzer (clang++ -fsanitize=fuzzer,address,undefined -DHULLNAV_LIBFUZZER ...): the
//     same LLVMFuzzerTestOneInput, coverage-guided.
#include <cfloat>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_guard.hpp"
#include "hullnav/engine.hpp"
#include "hullnav/estimate.hpp"
#include "hullnav/ransac.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define HULLNAV_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HULLNAV_SANITIZED 1
#endif
#endif
#ifndef HULLNAV_SANITIZED
#define HULLNAV_SANITIZED 0
#endif
#if HULLNAV_SANITIZED
#include <sanitizer/common_interface_defs.h>
#endif

using namespace hullnav;

namespace {

// ---- input decoding ----------------------------------------------------------------------------

struct Src {
  const std::uint8_t* p;
  std::size_t n;
  std::uint8_t u8() {
    if (!n) return 0;
    --n;
    return *p++;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = (v << 8) | u8();
    return v;
  }
  std::uint64_t u64() { return (std::uint64_t(u32()) << 32) | u32(); }
  double unit() { return u32() / 4294967296.0; }             // [0, 1)
  double sym() { return 2.0 * unit() - 1.0; }                // [-1, 1)
  int below(int k) { return k > 0 ? static_cast<int>(u8() % k) : 0; }
  bool one_in(int k) { return below(k) == 0; }
  // an adversarial double: mostly ordinary values near `scale`, sometimes a special one
  double dbl(double scale = 1.0) {
    const int c = u8();
    if (c < 200) return scale * sym();
    switch (c % 16) {
      case 0: return 0.0;
      case 1: return -0.0;
      case 2: return std::numeric_limits<double>::quiet_NaN();
      case 3: return std::numeric_limits<double>::infinity();
      case 4: return -std::numeric_limits<double>::infinity();
      case 5: return DBL_MAX;
      case 6: return -DBL_MAX;
      case 7: return DBL_MIN;
      case 8: return std::numeric_limits<double>::denorm_min();
      case 9: return 1e300 * sym();
      case 10: return 1e-300 * sym();
      case 11: return 1e154 * sym();
      case 12: {
        double v;
        const std::uint64_t b = u64();
        std::memcpy(&v, &b, sizeof v);
        return v;
      }
      case 13: return scale * 1e8 * sym();
      case 14: return scale * 1e-9 * sym();
      default: return scale;
    }
  }
  // a double that is ordinary most of the time (1 in `rare` special)
  double mostly(double scale, int rare = 24) { return one_in(rare) ? dbl(scale) : scale * sym(); }
};

// the input being run (the deterministic driver's iteration and seed), named in every failure report
std::uint64_t g_iter = 0, g_seed = 0;
void print_replay() {
  std::fprintf(stderr, "replay: fuzz_core --one %" PRIu64 " %" PRIu64 "\n", g_iter, g_seed);
  std::fflush(stderr);
}

char g_ctx[256] = "";  // what the current call was (printed with a violation)

[[noreturn]] void violation(const char* what, const char* detail = "") {
  std::fprintf(stderr, "FUZZ VIOLATION: %s %s\n  call: %s\n", what, detail, g_ctx);
  print_replay();
  std::fflush(stderr);
  std::abort();
}
#define CHECK(cond, what)                \
  do {                                   \
    if (!(cond)) violation(what, #cond); \
  } while (0)

// a heap block of exactly n elements (n may be 0): ASan reports any access outside it
template <class T>
struct Buf {
  T* p = nullptr;
  std::size_t n = 0;
  explicit Buf(std::size_t count) : n(count) {
    p = static_cast<T*>(std::malloc(count ? count * sizeof(T) : 1));
    if (!p) std::abort();
    std::memset(static_cast<void*>(p), 0xA5, count * sizeof(T));
  }
  ~Buf() { std::free(p); }
  Buf(const Buf&) = delete;
  Buf& operator=(const Buf&) = delete;
};

// A workspace whose regions are the separate blocks d, i and h (whole).
SelectWorkspace separate_blocks(Buf<double>& d, Buf<std::int64_t>& i, Buf<HullPoint>& h) {
  SelectWorkspace ws;
  ws.d = d.p;
  ws.nd = d.n;
  ws.i = i.p;
  ws.ni = i.n;
  ws.hp = h.p;
  ws.nhp = h.n;
  return ws;
}

// ---- statistics (printed by the driver, checked by tests/test_fuzz.py) ------------------------

struct Stats {
  long calls[5] = {0, 0, 0, 0, 0};              // select, hull, dop, estimate, reject_outliers
  long select_status[16] = {};                  // by Status
  long select_reason[32] = {};                  // by SelectReason
  long select_ok_method[kMethodCount] = {};     // successes per method
  long select_capacity_short = 0;               // short workspaces refused
  long hull_ok = 0, hull_checked_polygons = 0, hull_capped = 0, hull_simplified = 0, hull_capacity = 0;
  long hull_invalid = 0;
  long dop_ok = 0, dop_fail = 0;
  long est_ok = 0, est_fail = 0;
  long robust_ok = 0, robust_fail = 0, robust_capacity = 0;
  double max_overrun_s = 0;                     // time-limited select: wall time - limit
};
Stats g;

int clamp_status(Status s) {
  const int v = static_cast<int>(s);
  return v >= 0 && v < 16 ? v : 15;
}

// ---- shared generators ---------------------------------------------------------------------------

Camera make_camera(Src& s) {
  Camera c = Camera::paper();
  const int mode = s.below(12);
  if (mode == 0) {  // unbounded image
    c.width = c.height = 0;
  } else if (mode == 1) {  // lens distortion and skew, ordinary or wild
    for (double& d : c.dist) d = s.one_in(3) ? s.dbl(0.5) : 0.05 * s.sym();
    c.skew = s.mostly(2.0);
  } else if (mode == 2) {  // every intrinsic adversarial
    c.fx = s.dbl(430.0);
    c.fy = s.dbl(430.0);
    c.cx = s.dbl(640.0);
    c.cy = s.dbl(384.0);
    c.width = s.dbl(1280.0);
    c.height = s.dbl(768.0);
  } else if (mode == 3) {  // a tiny image: most points off it
    c.width = 2.0 + 8.0 * s.unit();
    c.height = 2.0 + 8.0 * s.unit();
    c.cx = 0.5 * c.width;
    c.cy = 0.5 * c.height;
  }
  return c;
}

Pose make_pose(Src& s, double euler[3]) {
  Pose p;
  const int mode = s.below(16);
  euler[0] = 0.6 * s.sym();
  euler[1] = 0.6 * s.sym();
  euler[2] = 3.1 * s.sym();
  if (mode == 0) euler[1] = (s.one_in(2) ? 1 : -1) * 1.5707963267948966;  // gimbal lock
  if (mode == 1) euler[s.below(3)] = s.dbl(3.0);
  p.R = euler_paper(euler[0], euler[1], euler[2]);
  p.t = Vec3(0.5 * s.sym(), 0.5 * s.sym(), 10.0 + 5.0 * s.sym());
  if (mode == 2) p.t(2) = -p.t(2);                      // everything behind the camera
  if (mode == 3) p.t(s.below(3)) = s.dbl(10.0);         // adversarial translation
  if (mode == 4) p.R(s.below(3), s.below(3)) = s.dbl(); // not a rotation / not finite
  if (mode == 5) p.t(2) = 1e-9 * s.unit();              // the camera on the target
  return p;
}

// m x 3 target points in one of several adversarial shapes
void make_points(Src& s, double* P, std::int64_t m, bool& planar_hint) {
  const int shape = s.below(10);
  planar_hint = shape < 5;
  const double scale = shape == 7 ? 1e-9 : (shape == 8 ? 1e4 : 1.0);
  for (std::int64_t i = 0; i < m; ++i) {
    double* q = P + 3 * i;
    q[0] = scale * s.sym();
    q[1] = scale * s.sym();
    q[2] = planar_hint ? 0.0 : 0.3 * scale * s.sym();
    if (shape == 1 && i > 0 && s.one_in(2)) {  // duplicates of earlier points
      const std::int64_t j = s.below(static_cast<int>(i));
      for (int c = 0; c < 3; ++c) q[c] = P[3 * j + c];
    }
    if (shape == 2) {  // collinear (planar)
      const double u = s.sym();
      q[0] = u;
      q[1] = 0.5 * u;
    }
    if (shape == 3 && i > 0) {  // one point repeated
      for (int c = 0; c < 3; ++c) q[c] = P[c];
    }
    if (shape == 6) {  // collinear in 3-D
      const double u = s.sym();
      q[0] = u;
      q[1] = -u;
      q[2] = 0.2 * u;
    }
  }
  // sprinkle adversarial coordinates
  if (s.one_in(4)) {
    const int hits = 1 + s.below(3);
    for (int h = 0; h < hits && m > 0; ++h) P[3 * (s.u32() % m) + s.below(3)] = s.dbl(10.0);
  }
}

// ---- select --------------------------------------------------------------------------------------

void fuzz_select(Src& s) {
  ++g.calls[0];
  const int msel = s.below(8);
  const std::int64_t m = msel == 0 ? s.below(8) : (msel == 1 ? 40 + s.below(60) : s.below(28));
  SelectInput in;
  in.camera = make_camera(s);
  double euler[3];
  in.pose = make_pose(s, euler);
  if (s.one_in(2)) in.euler = euler;
  Buf<double> pts(3 * m);
  bool planar;
  make_points(s, pts.p, m, planar);
  in.points = pts.p;
  in.m = m;
  Buf<double> sig(m), img(2 * m);
  if (s.one_in(4)) {
    for (std::int64_t i = 0; i < m; ++i) sig.p[i] = s.one_in(30) ? s.dbl() : 0.2 + 2.0 * s.unit();
    in.sigma_px = sig.p;
  }
  if (s.one_in(4)) {
    for (std::int64_t i = 0; i < 2 * m; ++i) img.p[i] = s.one_in(40) ? s.dbl(500.0) : 600.0 * s.sym();
    in.image_xy = img.p;
  }
  const int nc = s.one_in(6) ? s.below(static_cast<int>(m) + 3) : 0;
  Buf<std::int64_t> cand(nc);
  if (nc > 0) {
    for (int q = 0; q < nc; ++q) cand.p[q] = s.one_in(12) ? static_cast<std::int64_t>(s.u32()) - 5 : q;
    if (s.one_in(6) && nc > 1) cand.p[nc - 1] = cand.p[0];  // a repeat
    in.candidates = cand.p;
    in.n_candidates = nc;
  }
  if (s.one_in(40)) in.n_candidates = -1;

  SelectSettings set;
  set.method = static_cast<Method>(s.one_in(20) ? static_cast<int>(s.u8()) - 128 : s.below(kMethodCount));
  switch (s.below(10)) {
    case 0: set.k = 0; break;
    case 1: set.k = 3; break;
    case 2: set.k = 4; break;
    case 3: set.k = 6; break;
    case 4: set.k = m; break;
    case 5: set.k = m + 1; break;
    case 6: set.k = s.one_in(2) ? -1 : std::numeric_limits<std::int64_t>::max(); break;
    default: set.k = m > 0 ? s.below(static_cast<int>(m) + 1) : 0; break;
  }
  set.criterion = static_cast<Criterion>(s.one_in(20) ? 4 + s.below(3) : s.below(4));
  set.attitude = static_cast<Attitude>(s.one_in(20) ? 2 : s.below(2));
  set.certify = s.one_in(3);
  set.clamp_k = s.one_in(4);
  const double limits[] = {kNoTimeLimit, kNoTimeLimit, kNoTimeLimit,
                           0.02,         0.002,        1e-300,
                           0.0,          -1.0,         std::numeric_limits<double>::quiet_NaN(),
                           1e300,        5e9,          DBL_MAX};
  set.time_limit_s = limits[s.below(12)];
  if (s.one_in(8)) set.gap_tol = s.dbl(1e-3);
  else if (s.one_in(4)) set.gap_tol = 0.0;
  set.seed = s.u64();
  set.threads = s.one_in(10) ? (s.one_in(2) ? 2 : -1) : 1;
  set.start = static_cast<ExchangeStart>(s.one_in(12) ? 4 + s.below(3) : s.below(4));
  if (s.one_in(8)) set.both_below = s.one_in(2) ? -1 : 0;
  if (s.one_in(6)) set.restarts = s.one_in(2) ? s.below(3) : 999 + s.below(4);
  if (s.one_in(3)) set.direction = s.one_in(8) ? 0 : 1;
  if (s.one_in(6)) set.max_nodes = s.one_in(3) ? -1 : 1 + s.below(200);
  if (s.one_in(8)) set.max_subsets = s.dbl(1e4);
  if (s.one_in(8)) set.rel_tol = s.dbl(1e-3);
  if (s.one_in(8)) set.max_iter = s.one_in(3) ? -1 : s.below(30);
  if (s.one_in(6)) set.hull_tol_px = s.dbl(2.0);
  // bounded running time: an exhaustive search without a time limit is kept small
  // a limit of a second or more bounds nothing a fuzz run can wait for: cap the subsets as without one
  const bool no_limit = !(set.time_limit_s > 0 && set.time_limit_s < 1.0);
  if (no_limit && set.method == Method::brute_force && m > 16 && set.max_subsets > 2e4) set.max_subsets = 2e4;
  if (no_limit && set.method == Method::optimal && m > 16 && set.max_nodes == 0) set.max_nodes = 3000;

  // the workspace: exact, or short by one element of one kind, or empty; its regions in separate
  // heap blocks of exactly those sizes (ASan reports an access past any region), or (shortk 3..7)
  // carved from one heap block of exactly their bytes (SelectWorkspace::carve; shortk 3: one byte
  // short, so carve gives the empty workspace)
  const SelectWorkspaceSize need = select_workspace_size(set, m);
  SelectWorkspaceSize have = need;
  const int shortk = s.below(12);
  bool is_short = false;
  if (shortk == 0 && need.doubles) {
    have.doubles -= 1;
    is_short = true;
  }
  if (shortk == 1 && need.ints) {
    have.ints -= 1;
    is_short = true;
  }
  if (shortk == 2 && need.hull_points) {
    have.hull_points -= 1;
    is_short = true;
  }
  const bool carved = shortk >= 3 && shortk <= 7;
  const bool carve_short = shortk == 3 && (need.doubles || need.ints);
  if (carve_short) is_short = true;
  // malloc's blocks are aligned for every region: the regions' bytes without bytes()'s padding
  const std::size_t exact_bytes = have.bytes() - 3 * (SelectWorkspaceSize::kMaxAlign - 1);
  Buf<unsigned char> block(carved ? exact_bytes - (carve_short ? 1 : 0) : 0);
  Buf<double> wd(carved ? 0 : have.doubles);
  Buf<std::int64_t> wi(carved ? 0 : have.ints);
  Buf<HullPoint> whp(carved ? 0 : have.hull_points);
  const SelectWorkspace ws0 = carved ? SelectWorkspace::carve(block.p, block.n, have) : separate_blocks(wd, wi, whp);
  if (carved)
    CHECK((ws0.d == nullptr) == carve_short, "carve: a buffer of the regions' bytes not carved (or a short one)");
  SelectWorkspace ws = ws0;
  Buf<std::int64_t> idx(m);
  Buf<std::uint8_t> vis(m);
  SelectOutput out;
  out.indices = idx.p;
  if (s.one_in(2)) out.visibility = vis.p;
  if (s.one_in(60)) out.indices = nullptr;

  const bool one_thread = set.method != Method::brute_force || set.threads == 1;
  Status st;
  long allocs = 0;
  if (one_thread) {
    NoAllocScope guard;
    Eigen::internal::set_is_malloc_allowed(false);
    st = select(in, set, ws, out);
    Eigen::internal::set_is_malloc_allowed(true);
    allocs = guard.allocations();
  } else {
    st = select(in, set, ws, out);
  }
  std::snprintf(g_ctx, sizeof g_ctx,
                "select method %d k %lld m %lld crit %d tl %g certify %d clamp %d short %d -> "
                "status %d reason %d k %lld",
                static_cast<int>(set.method), static_cast<long long>(set.k), static_cast<long long>(m),
                static_cast<int>(set.criterion), set.time_limit_s, set.certify ? 1 : 0, set.clamp_k ? 1 : 0,
                is_short ? 1 : 0, static_cast<int>(st), static_cast<int>(out.reason), static_cast<long long>(out.k));
  CHECK(allocs == 0, "select allocated on the heap");
  CHECK(st == out.status, "select: returned status != out.status");
  const int si = clamp_status(st);
  CHECK(si <= static_cast<int>(Status::time_limit), "select: status out of range");
  ++g.select_status[si];
  const int ri = static_cast<int>(out.reason);
  CHECK(ri >= 0 && ri < kSelectReasonCount, "select: reason out of range");
  ++g.select_reason[ri];
  const bool good = st == Status::ok || st == Status::time_limit;  // time_limit: a complete subset
  if (!good) {
    CHECK(out.reason != SelectReason::none, "select: a failure without a reason code");
    CHECK(out.reason_index >= -1, "select: reason_index");
    if (is_short && out.reason == SelectReason::capacity) ++g.select_capacity_short;
    if (!is_short)
      CHECK(out.reason != SelectReason::capacity, "select: capacity refused with the documented workspace");
    return;
  }
  CHECK(!is_short, "select: a short workspace was accepted");
  CHECK(out.reason == SelectReason::none, "select: success with a reason code");
  ++g.select_ok_method[static_cast<int>(set.method)];
  CHECK(out.k >= out.need && out.k <= m && out.k <= out.n_candidates, "select: k out of range");
  const bool dop_method = set.method != Method::hull && set.method != Method::chan;
  if (dop_method && set.k > 0 && !set.clamp_k) CHECK(out.k == set.k, "select: k != the requested k");
  if (set.method == Method::chan && set.k > 0) CHECK(out.k <= set.k, "select: chan returned more than k");
  for (std::int64_t a = 0; a < out.k; ++a) {
    const std::int64_t r = out.indices[a];
    CHECK(r >= 0 && r < m, "select: index out of range");
    for (std::int64_t b = 0; b < a; ++b) CHECK(out.indices[b] != r, "select: repeated index");
    if (out.visibility) {
      CHECK(out.visibility[r] == visible || (in.image_xy && out.visibility[r] == outside_image),
            "select: selected a point that is not a candidate");
    }
    if (nc > 0) {
      bool listed = false;
      for (int q = 0; q < nc; ++q) listed |= cand.p[q] == r;
      CHECK(listed, "select: selected a row outside the candidate list");
    }
  }
  CHECK(std::isfinite(out.pdop) && std::isfinite(out.adop) && std::isfinite(out.gdop) && out.pdop >= 0 &&
            out.adop >= 0 && out.gdop >= 0,
        "select: DOP not finite");
  CHECK(std::isfinite(out.value) && std::isfinite(out.phi), "select: value not finite");
  if (out.has_bound && std::isfinite(out.lower_bound)) {
    const double tol =
        is_trace(set.criterion) ? 1e-6 * std::fabs(out.value) + 1e-300 : 1e-6 * (1 + std::fabs(out.value));
    CHECK(out.lower_bound <= out.value + tol, "select: the lower bound exceeds the value");
  }
  CHECK(std::isfinite(out.seconds) && out.seconds >= 0, "select: seconds");
  if (set.time_limit_s > 0 && set.time_limit_s < 1e7) {
    const double over = out.seconds - set.time_limit_s;
    if (over > g.max_overrun_s) g.max_overrun_s = over;
    CHECK(over < 2.0, "select: ran more than 2 s past its time limit");
  }
  // determinism: the same call again gives the same answer (no time limit, one thread)
  if (no_limit && set.threads == 1 && s.one_in(3)) {
    Buf<std::int64_t> idx2(m);
    SelectOutput o2;
    o2.indices = idx2.p;
    const Status st2 = select(in, set, ws, o2);
    CHECK(st2 == st && o2.k == out.k, "select: not deterministic (status or k)");
    for (std::int64_t a = 0; a < out.k; ++a) CHECK(idx2.p[a] == out.indices[a], "select: not deterministic (indices)");
    CHECK(o2.value == out.value || (std::isnan(o2.value) && std::isnan(out.value)),
          "select: not deterministic (value)");
  }
}

// ---- hull ----------------------------------------------------------------------------------------

struct XY {
  const double* p;
  std::int64_t rs, cs;
  double x(std::int64_t i) const { return p[i * rs]; }
  double y(std::int64_t i) const { return p[i * rs + cs]; }
};

int orient_idx(const XY& P, std::int64_t a, std::int64_t b, std::int64_t c) {
  return orient2d(P.x(a), P.y(a), P.x(b), P.y(b), P.x(c), P.y(c));
}

// the exact strict hull of P (oracle, O(n h)): checks the output of an uncapped convex_hull
void check_hull(const XY& P, std::int64_t n, const std::int64_t* H, std::int64_t h) {
  CHECK(h >= 0 && h <= n, "hull: count out of range");
  if (n == 0) {
    CHECK(h == 0, "hull: empty input, non-empty hull");
    return;
  }
  for (std::int64_t a = 0; a < h; ++a) {
    CHECK(H[a] >= 0 && H[a] < n, "hull: index out of range");
    for (std::int64_t b = 0; b < a; ++b) CHECK(H[a] != H[b], "hull: repeated index");
    for (std::int64_t j = 0; j < H[a]; ++j)
      CHECK(!(P.x(j) == P.x(H[a]) && P.y(j) == P.y(H[a])), "hull: a coincident point with a smaller index exists");
  }
  // the start vertex: lowest x, then lowest y
  for (std::int64_t j = 0; j < n; ++j)
    CHECK(P.x(j) > P.x(H[0]) || (P.x(j) == P.x(H[0]) && P.y(j) >= P.y(H[0])), "hull: wrong start vertex");
  bool all_same = true;
  for (std::int64_t j = 1; j < n; ++j) all_same &= P.x(j) == P.x(0) && P.y(j) == P.y(0);
  if (all_same) {
    CHECK(h == 1, "hull: one distinct point, not one vertex");
    return;
  }
  CHECK(h >= 2, "hull: two distinct points, fewer than two vertices");
  if (h == 2) {  // all collinear: the two end points, every point on the segment
    for (std::int64_t j = 0; j < n; ++j) {
      CHECK(orient_idx(P, H[0], H[1], j) == 0, "hull: two vertices but points off their line");
      const double lo = std::fmin(P.x(H[0]), P.x(H[1])), hi = std::fmax(P.x(H[0]), P.x(H[1]));
      const double ylo = std::fmin(P.y(H[0]), P.y(H[1])), yhi = std::fmax(P.y(H[0]), P.y(H[1]));
      CHECK(P.x(j) >= lo && P.x(j) <= hi && P.y(j) >= ylo && P.y(j) <= yhi,
            "hull: a collinear point beyond the end points");
    }
    return;
  }
  ++g.hull_checked_polygons;
  for (std::int64_t a = 0; a < h; ++a) {
    const std::int64_t b = (a + 1) % h, c = (a + 2) % h;
    CHECK(orient_idx(P, H[a], H[b], H[c]) > 0, "hull: not strictly convex counter-clockwise");
    for (std::int64_t j = 0; j < n; ++j) CHECK(orient_idx(P, H[a], H[b], j) >= 0, "hull: a point outside the hull");
  }
}

void fuzz_hull(Src& s) {
  ++g.calls[1];
  const int nsel = s.below(8);
  const std::int64_t n = nsel == 0 ? s.below(6) : (nsel == 1 ? 500 + s.below(200) : s.below(80));
  // layout: 0 row-major (2, 1), 1 column-major (1, n), 2 padded rows (3, 1)
  const int layout = s.below(3);
  const std::int64_t rs = layout == 0 ? 2 : (layout == 1 ? 1 : 3), cs = layout == 1 ? (n > 0 ? n : 1) : 1;
  const std::size_t len = n > 0 ? static_cast<std::size_t>((n - 1) * rs + cs + 1) : 0;
  Buf<double> buf(len);
  const XY P{buf.p, rs, cs};
  const int shape = s.below(10);
  const double scale = shape == 5 ? 1e300 : (shape == 6 ? 1e-300 : (shape == 7 ? 1e15 : 1.0));
  for (std::int64_t i = 0; i < n; ++i) {
    double x = scale * s.sym(), y = scale * s.sym();
    if (shape == 1) {
      x = std::floor(4 * x);
      y = std::floor(4 * y);
    }     // a small grid: collinear runs, duplicates
    if (shape == 2) y = 0.25 * x + 1.0;                                   // collinear (rounded)
    if (shape == 3 && i > 0) {
      x = buf.p[0];
      y = buf.p[cs];
    }             // one point
    if (shape == 4) {
      const double a = 6.283185307179586 * s.unit();
      x = std::cos(a);
      y = std::sin(a);
    }  // a circle
    if (shape == 8) {
      x = 1.0 + std::ldexp(static_cast<double>(s.below(4)), -52);
      y = 1.0 + std::ldexp(static_cast<double>(s.below(4)), -52);
    }  // ulp grid
    buf.p[i * rs] = x;
    buf.p[i * rs + cs] = y;
  }
  bool has_bad = false;
  if (s.one_in(6) && n > 0) {
    const std::int64_t j = s.u32() % n;
    buf.p[j * rs + (s.one_in(2) ? 0 : cs)] = s.dbl(scale);
  }
  for (std::int64_t i = 0; i < n; ++i) has_bad |= !std::isfinite(P.x(i)) || !std::isfinite(P.y(i));

  const HullMethod methods[3] = {HullMethod::monotone, HullMethod::graham, HullMethod::chan};
  Buf<std::int64_t> ref(n);
  std::int64_t href = -1;
  for (HullMethod meth : methods) {
    HullWorkspaceSize need = hull_workspace_size(n, meth, -1);
    bool is_short = false;
    if (s.one_in(10) && need.points > 0) {
      need.points -= 1;
      is_short = true;
    }
    Buf<HullPoint> wp(need.points);
    Buf<std::int64_t> wi(need.ints);
    Buf<std::int64_t> out(n);
    const HullWorkspace ws{wp.p, need.points, wi.p, need.ints};
    std::int64_t h = -7;
    const Status st = convex_hull(buf.p, n, meth, -1, ws, out.p, h, rs, cs);
    std::snprintf(g_ctx, sizeof g_ctx, "convex_hull method %d n %lld layout %d shape %d short %d -> status %d h %lld",
                  static_cast<int>(meth), static_cast<long long>(n), layout, shape, is_short ? 1 : 0,
                  static_cast<int>(st), static_cast<long long>(h));
    if (is_short) {  // checked before anything else, n = 0 included
      CHECK(st == Status::capacity, "hull: short workspace not refused");
      ++g.hull_capacity;
      continue;
    }
    if (has_bad) {
      CHECK(st == Status::invalid_input, "hull: a NaN/inf coordinate was accepted");
      ++g.hull_invalid;
      return;
    }
    CHECK(st == Status::ok, "hull: failed on finite input");
    ++g.hull_ok;
    check_hull(P, n, out.p, h);
    if (href < 0) {
      href = h;
      for (std::int64_t j = 0; j < h; ++j) ref.p[j] = out.p[j];
    } else {
      CHECK(h == href, "hull: methods disagree on the count");
      for (std::int64_t j = 0; j < h; ++j) CHECK(out.p[j] == ref.p[j], "hull: methods disagree");
    }
  }
  if (href < 0 || n == 0) return;
  // Chan capped at k: the first k vertices of the clockwise wrap from the start vertex, output
  // capacity min(n, k) exactly
  {
    const std::int64_t k = s.one_in(4) ? href + s.below(3) : 1 + s.below(static_cast<int>(href) + 2);
    const HullWorkspaceSize need = hull_workspace_size(n, HullMethod::chan, k);
    Buf<HullPoint> wp(need.points);
    Buf<std::int64_t> wi(need.ints);
    const std::int64_t cap = k < n ? k : n;
    Buf<std::int64_t> out(cap);
    const HullWorkspace ws{wp.p, need.points, wi.p, need.ints};
    std::int64_t h = -7;
    const Status st = convex_hull(buf.p, n, HullMethod::chan, k, ws, out.p, h, rs, cs);
    std::snprintf(g_ctx, sizeof g_ctx, "capped chan n %lld k %lld hull %lld layout %d shape %d -> status %d h %lld",
                  static_cast<long long>(n), static_cast<long long>(k), static_cast<long long>(href), layout, shape,
                  static_cast<int>(st), static_cast<long long>(h));
    CHECK(st == Status::ok, "capped chan failed");
    ++g.hull_capped;
    const std::int64_t want = k < href ? k : href;
    CHECK(h == want, "capped chan: count != min(k, h)");
    CHECK(out.p[0] == ref.p[0], "capped chan: wrong start vertex");
    for (std::int64_t j = 1; j < h; ++j) {  // vertices ref[href - h + 1 .. href - 1], counter-clockwise
      CHECK(out.p[j] == ref.p[href - h + j], "capped chan: not the first k vertices of the wrap");
    }
  }
  // simplify_hull: a subset of the hull from the same start vertex
  {
    const double tols[] = {0.0,
                           1e-3,
                           0.1,
                           1.0,
                           1e300,
                           -1.0,
                           std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()};
    const double tol = tols[s.below(8)] * (scale >= 1.0 ? scale : 1.0);
    Buf<std::int64_t> hv(href);
    for (std::int64_t j = 0; j < href; ++j) hv.p[j] = ref.p[j];
    std::int64_t cnt = href;
    const Status st = simplify_hull(buf.p, hv.p, cnt, tol, rs, cs);
    std::snprintf(g_ctx, sizeof g_ctx, "simplify_hull n %lld hull %lld tol %g shape %d -> status %d count %lld",
                  static_cast<long long>(n), static_cast<long long>(href), tol, shape, static_cast<int>(st),
                  static_cast<long long>(cnt));
    if (!(tol >= 0.0) || !std::isfinite(tol)) {
      CHECK(st == Status::invalid_input, "simplify_hull accepted a bad tolerance");
      return;
    }
    CHECK(st == Status::ok, "simplify_hull failed");
    ++g.hull_simplified;
    CHECK(cnt <= href && cnt >= (href < 3 ? href : 3), "simplify_hull: count");
    // restarted at its lowest (x, y) vertex
    for (std::int64_t j = 1; j < cnt; ++j)
      CHECK(P.x(hv.p[j]) > P.x(hv.p[0]) || (P.x(hv.p[j]) == P.x(hv.p[0]) && P.y(hv.p[j]) > P.y(hv.p[0])),
            "simplify_hull: not started at the lowest vertex");
    // the kept vertices, in the hull's cyclic order
    std::int64_t pos = 0;
    while (pos < href && ref.p[pos] != hv.p[0]) ++pos;
    CHECK(pos < href, "simplify_hull: a vertex that is not on the hull");
    for (std::int64_t j = 1, walked = 0; j < cnt; ++j) {
      do {
        pos = (pos + 1) % href;
        ++walked;
      } while (ref.p[pos] != hv.p[j] && walked < href);
      CHECK(ref.p[pos] == hv.p[j], "simplify_hull: not a cyclically ordered subset of the hull");
    }
    // nothing left within max(tol, rounding) of its neighbours' line (the documented postcondition, the
    // same formula: coordinates divided by the exact hull's scale S, tolerance max(tol / S, kHullRoundingTol))
    double S = 0.0;
    for (std::int64_t j = 0; j < href; ++j)
      S = std::max(S, std::max(std::fabs(P.x(ref.p[j])), std::fabs(P.y(ref.p[j]))));
    if (cnt > 3 && S > 0.0 && std::isfinite(S)) {
      const double inv = 1.0 / S, rtol = std::max(tol * inv, kHullRoundingTol);
      for (std::int64_t j = 0; j < cnt; ++j) {
        const std::int64_t a = hv.p[(j + cnt - 1) % cnt], b = hv.p[j], c = hv.p[(j + 1) % cnt];
        const double ux = (P.x(c) - P.x(a)) * inv, uy = (P.y(c) - P.y(a)) * inv;
        const double vx = (P.x(b) - P.x(a)) * inv, vy = (P.y(b) - P.y(a)) * inv;
        const double L = std::hypot(ux, uy), cr = std::fabs(ux * vy - uy * vx);
        CHECK(!(!(L > 0.0) ? std::hypot(vx, vy) <= rtol : cr <= rtol * L), "simplify_hull: a kept vertex within tol");
      }
    }
  }
}

// ---- DOP -----------------------------------------------------------------------------------------

void fuzz_dop(Src& s) {
  ++g.calls[2];
  const std::int64_t m = s.below(24);
  Buf<double> H(12 * m), w(m);
  const double hs = s.one_in(6) ? 1e150 : (s.one_in(6) ? 1e-150 : 100.0);
  const bool rank_def = s.one_in(5);
  for (std::int64_t i = 0; i < 12 * m; ++i) H.p[i] = s.mostly(hs, 40);
  if (rank_def)  // a zero column: singular whatever the subset
    for (std::int64_t i = 0; i < 2 * m; ++i) H.p[6 * i + 2] = 0.0;
  const bool use_w = s.one_in(3);
  for (std::int64_t i = 0; i < m; ++i) w.p[i] = s.one_in(20) ? s.dbl() : 0.1 + s.unit();
  const std::int64_t k = s.one_in(8) ? static_cast<std::int64_t>(s.below(40)) - 4 : m;
  Buf<std::int64_t> idx(k > 0 ? k : 0);
  const bool use_idx = s.one_in(2) && k > 0;
  for (std::int64_t j = 0; j < k && use_idx; ++j)
    idx.p[j] = s.one_in(20) ? static_cast<std::int64_t>(s.u32()) - 7 : (m > 0 ? s.below(static_cast<int>(m)) : 0);
  const bool idx_ok_range = [&] {
    if (use_idx) {
      for (std::int64_t j = 0; j < k; ++j)
        if (idx.p[j] < 0 || idx.p[j] >= m) return false;
      return true;
    }
    return k <= m;
  }();
  if (!idx_ok_range && k >= 4 && !use_idx) return;  // idx == nullptr with k > m reads past H: caller error, documented
  Dop d;
  Mat6 G = Mat6::Constant(-12345.0);
  const std::int64_t minp = s.one_in(4) ? s.below(8) : 4;
  Status st;
  {
    NoAllocScope guard;
    Eigen::internal::set_is_malloc_allowed(false);
    st = dop_of_subset(H.p, use_w ? w.p : nullptr, use_idx ? idx.p : nullptr, k, m, d, G, minp);
    Eigen::internal::set_is_malloc_allowed(true);
    CHECK(guard.allocations() == 0, "dop allocated on the heap");
  }
  std::snprintf(g_ctx, sizeof g_ctx, "dop_of_subset m %lld k %lld idx %d weights %d min_points %lld -> status %d",
                static_cast<long long>(m), static_cast<long long>(k), use_idx ? 1 : 0, use_w ? 1 : 0,
                static_cast<long long>(minp), static_cast<int>(st));
  CHECK(clamp_status(st) <= static_cast<int>(Status::time_limit), "dop: status out of range");
  if (st != Status::ok) {
    ++g.dop_fail;
    return;
  }
  ++g.dop_ok;
  CHECK(idx_ok_range, "dop: accepted an index out of range");
  CHECK(k >= minp, "dop: fewer points than min_points accepted");
  CHECK(G.allFinite(), "dop: ok with a covariance that is not finite");
  CHECK(std::isfinite(d.pdop) && std::isfinite(d.adop) && std::isfinite(d.gdop),
        "dop: ok with a DOP that is not finite");
  CHECK(d.rcond > kSingularRcond && d.rcond <= 1.0 + 1e-12, "dop: rcond out of range");
}

// ---- estimator -----------------------------------------------------------------------------------

void fuzz_estimate(Src& s) {
  ++g.calls[3];
  const std::int64_t m = s.below(20);
  Camera cam = make_camera(s);
  double euler[3];
  const Pose truth = make_pose(s, euler);
  Buf<double> P(3 * m), xy(2 * m), w(m), work(4 * m);
  bool planar;
  make_points(s, P.p, m, planar);
  Linearizer lin;
  const bool lin_ok = Linearizer::make_for_projection(cam, truth, lin) == Status::ok;
  const double noise = s.one_in(3) ? 0.0 : 0.5 * s.unit();
  for (std::int64_t i = 0; i < m; ++i) {
    Vec2 q(0.0, 0.0);
    if (!lin_ok || lin.project(Vec3(P.p[3 * i], P.p[3 * i + 1], P.p[3 * i + 2]), q) != Status::ok) {
      q = Vec2(300.0 * s.sym(), 300.0 * s.sym());
    }
    xy.p[2 * i] = q(0) + noise * s.sym();
    xy.p[2 * i + 1] = q(1) + noise * s.sym();
  }
  if (s.one_in(6) && m > 0) xy.p[s.u32() % (2 * m)] = s.dbl(500.0);
  const bool use_w = s.one_in(3);
  for (std::int64_t i = 0; i < m; ++i) w.p[i] = s.one_in(15) ? s.dbl() : 0.1 + s.unit();
  EstimateOptions opt;
  opt.max_iterations = s.one_in(8) ? s.below(5) - 2 : 5 + s.below(40);
  if (s.one_in(8)) opt.tolerance = s.dbl(1e-9);
  opt.covariance_chart = static_cast<Attitude>(s.below(2));
  const bool use_initial = s.one_in(3);
  Estimate best, second;
  if (use_initial) {
    double e2[3];
    best.pose = s.one_in(2) ? truth : make_pose(s, e2);
  }
  Estimate* sec = s.one_in(2) ? &second : nullptr;
  Status st;
  {
    NoAllocScope guard;
    Eigen::internal::set_is_malloc_allowed(false);
    st = estimate_pose(cam, P.p, xy.p, use_w ? w.p : nullptr, m, use_initial, opt, best, sec, work.p);
    Eigen::internal::set_is_malloc_allowed(true);
    CHECK(guard.allocations() == 0, "estimate_pose allocated on the heap");
  }
  std::snprintf(g_ctx, sizeof g_ctx, "estimate_pose m %lld initial %d weights %d iterations %d -> status %d cost %g",
                static_cast<long long>(m), use_initial ? 1 : 0, use_w ? 1 : 0, opt.max_iterations, static_cast<int>(st),
                best.cost);
  CHECK(clamp_status(st) <= static_cast<int>(Status::time_limit), "estimate_pose: status out of range");
  if (st != Status::ok && st != Status::not_converged) {
    ++g.est_fail;
    return;
  }
  ++g.est_ok;
  CHECK(best.pose.R.allFinite() && best.pose.t.allFinite(), "estimate_pose: a result with a pose that is not finite");
  CHECK(best.G.allFinite(), "estimate_pose: a result with a covariance that is not finite");
  CHECK(std::isfinite(best.rms) && best.rms >= 0 && std::isfinite(best.cost), "estimate_pose: rms/cost not finite");
  CHECK(best.iterations >= 0, "estimate_pose: iterations");
  if (sec && second.iterations >= 0) CHECK(second.pose.t.allFinite(), "estimate_pose: runner-up not finite");
}


// ---- outlier rejection ---------------------------------------------------------------------------

void fuzz_robust(Src& s) {
  ++g.calls[4];
  const std::int64_t m = s.below(48);
  Camera cam = make_camera(s);
  double euler[3];
  const Pose truth = make_pose(s, euler);
  Buf<double> P(3 * m), xy(2 * m), cov(4 * m);
  bool planar;
  make_points(s, P.p, m, planar);
  Linearizer lin;
  const bool lin_ok = Linearizer::make_for_projection(cam, truth, lin) == Status::ok;
  const double noise = s.one_in(3) ? 0.0 : 2.0 * s.unit();
  for (std::int64_t i = 0; i < m; ++i) {
    Vec2 q(0.0, 0.0);
    if (!lin_ok || lin.project(Vec3(P.p[3 * i], P.p[3 * i + 1], P.p[3 * i + 2]), q) != Status::ok || s.one_in(4)) {
      q = Vec2(400.0 * s.sym(), 400.0 * s.sym());  // a mismatch
    }
    xy.p[2 * i] = q(0) + noise * s.sym();
    xy.p[2 * i + 1] = q(1) + noise * s.sym();
  }
  if (s.one_in(8) && m > 0) xy.p[s.u32() % (2 * m)] = s.dbl(500.0);
  if (s.one_in(12) && m > 0) P.p[s.u32() % (3 * m)] = s.dbl(1.0);
  const bool use_cov = s.one_in(3);
  for (std::int64_t i = 0; i < m; ++i) {
    const double a = 0.1 + s.unit(), c = 0.1 + s.unit(), b = 0.5 * std::sqrt(a * c) * s.sym();
    cov.p[4 * i] = a;
    cov.p[4 * i + 1] = cov.p[4 * i + 2] = b;
    cov.p[4 * i + 3] = c;
    if (s.one_in(20)) cov.p[4 * i + s.below(4)] = s.dbl(1.0);
  }
  RobustSettings set;
  set.threshold = s.one_in(10) ? s.dbl(3.0) : 0.5 + 5.0 * s.unit();
  set.confidence = s.one_in(10) ? s.dbl(1.0) : 0.5 + 0.4999 * s.unit();
  set.min_iterations = s.one_in(10) ? static_cast<std::int64_t>(s.u32()) - 5 : 1 + s.below(60);
  set.max_iterations = s.one_in(10) ? static_cast<std::int64_t>(s.u32()) - 5 : 1 + s.below(400);
  set.refine = s.one_in(10) ? s.below(3000) - 1000 : s.below(6);
  set.lo_iterations = s.one_in(10) ? s.below(3000) - 1000 : s.below(12);
  set.min_inliers = s.one_in(10) ? s.below(100) - 10 : 0;
  set.seed = s.u64();
  if (s.one_in(6)) set.time_limit_s = s.one_in(2) ? s.dbl(0.001) : 1e-4 * s.unit();
  const RobustWorkspaceSize need = robust_workspace_size(m);
  const bool short_ws = s.one_in(12);
  Buf<double> wd(short_ws && need.doubles ? need.doubles - 1 : need.doubles);
  Buf<std::int64_t> wi(need.ints);
  Buf<std::uint8_t> mask(m);
  RobustWorkspace ws{wd.p, wd.n, wi.p, wi.n};
  RobustInput in;
  in.camera = cam;
  in.points = P.p;
  in.image_xy = xy.p;
  in.point_cov = use_cov ? cov.p : nullptr;
  in.m = m;
  RobustOutput out;
  out.mask = mask.p;
  Status st;
  {
    NoAllocScope guard;
    Eigen::internal::set_is_malloc_allowed(false);
    st = reject_outliers(in, set, ws, out);
    Eigen::internal::set_is_malloc_allowed(true);
    CHECK(guard.allocations() == 0, "reject_outliers allocated on the heap");
  }
  std::snprintf(g_ctx, sizeof g_ctx, "reject_outliers m %lld cov %d min %lld max %lld -> status %d reason %d",
                static_cast<long long>(m), use_cov ? 1 : 0, static_cast<long long>(set.min_iterations),
                static_cast<long long>(set.max_iterations), static_cast<int>(st), static_cast<int>(out.reason));
  CHECK(clamp_status(st) <= static_cast<int>(Status::time_limit), "reject_outliers: status out of range");
  if (short_ws && need.doubles)
    CHECK(st == Status::capacity || st == Status::invalid_input, "short workspace accepted");
  if (st == Status::capacity) ++g.robust_capacity;
  if (!usable(st)) {
    ++g.robust_fail;
    return;
  }
  ++g.robust_ok;
  std::int64_t n = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    CHECK(mask.p[i] <= 1, "reject_outliers: mask not 0/1");
    n += mask.p[i];
  }
  CHECK(n == out.n_inliers, "reject_outliers: n_inliers != the mask's count");
  CHECK(n >= out.need && out.need >= 3, "reject_outliers: a consensus below its support");
  CHECK(out.pose.R.allFinite() && out.pose.t.allFinite(), "reject_outliers: pose not finite");
  CHECK(std::isfinite(out.rms_px) && out.rms_px >= 0, "reject_outliers: rms not finite");
  CHECK(out.iterations >= 1 &&
            out.iterations <= (set.min_iterations > set.max_iterations ? set.min_iterations : set.max_iterations),
        "reject_outliers: iterations out of bounds");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Src s{data, size};
  switch (s.u8() % 5) {
    case 0: fuzz_select(s); break;
    case 1: fuzz_hull(s); break;
    case 2: fuzz_dop(s); break;
    case 3: fuzz_estimate(s); break;
    default: fuzz_robust(s); break;
  }
  return 0;
}

#ifndef HULLNAV_LIBFUZZER
namespace {

std::uint64_t mix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint8_t g_bytes[4096];

void on_signal(int sig) {
  print_replay();  // not async-signal-safe, but the process is about to die anyway
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void one(std::uint64_t it, std::uint64_t seed) {
  std::uint64_t st = seed * 0x100000001B3ull ^ it;
  const std::size_t len = 64 + mix(st) % (sizeof g_bytes - 64);
  for (std::size_t i = 0; i < len; ++i) g_bytes[i] = static_cast<std::uint8_t>(mix(st) >> 56);
  g_bytes[0] = static_cast<std::uint8_t>(it % 5);  // the entry points in turn
  g_iter = it;
  g_seed = seed;
  LLVMFuzzerTestOneInput(g_bytes, len);
}

}  // namespace

int main(int argc, char** argv) {
#if HULLNAV_SANITIZED
  __sanitizer_set_death_callback(print_replay);  // an ASan/UBSan report names the input too
#endif
  std::signal(SIGSEGV, on_signal);
  std::signal(SIGFPE, on_signal);
  if (argc == 4 && std::strcmp(argv[1], "--one") == 0) {
    one(std::strtoull(argv[2], nullptr, 10), std::strtoull(argv[3], nullptr, 10));
    std::printf("ok\n");
    return 0;
  }
  const std::uint64_t iters = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1000;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  for (std::uint64_t it = 0; it < iters; ++it) one(it, seed);
  std::printf("calls %ld %ld %ld %ld %ld\n", g.calls[0], g.calls[1], g.calls[2], g.calls[3], g.calls[4]);
  std::printf("select_status");
  for (long v : g.select_status) std::printf(" %ld", v);
  std::printf("\nselect_reason");
  for (long v : g.select_reason) std::printf(" %ld", v);
  std::printf("\nselect_ok_method");
  for (long v : g.select_ok_method) std::printf(" %ld", v);
  std::printf("\nselect_capacity_short %ld\n", g.select_capacity_short);
  std::printf("hull %ld %ld %ld %ld %ld %ld\n", g.hull_ok, g.hull_checked_polygons, g.hull_capped, g.hull_simplified,
              g.hull_capacity, g.hull_invalid);
  std::printf("dop %ld %ld\nestimate %ld %ld\n", g.dop_ok, g.dop_fail, g.est_ok, g.est_fail);
  std::printf("robust %ld %ld %ld\n", g.robust_ok, g.robust_fail, g.robust_capacity);
  std::printf("max_overrun_s %.6f\n", g.max_overrun_s);
  return 0;
}
#endif
