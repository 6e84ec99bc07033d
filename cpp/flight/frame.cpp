// hullnav flight check — the on-board path on a fixed set of frames, for every flight target.
//
// One program, built for the host (x86-64 Linux), for aarch64 Linux (run under qemu-aarch64) and for
// a bare-metal Cortex-M7 (MPS2 AN500 under qemu-system-arm, output over semihosting). Per frame:
//   1. generate the frame's target points, per-point noise and pose (a fixed integer LCG: the same
//      inputs on every target),
//   2. linearise every point at the predicted pose and keep the visible ones,
//   3. select with the paper's hull, with exchange (the hull and greedy starts) and with optimal under
//      a node and time budget -- all three through select_frame(), the one place that calls the
//      selection entry points,
//   4. evaluate the DOP of each selection, and
//   5. estimate the pose from the selected points' (noisy) image measurements.
// Everything lives in static buffers sized for kMax points: no heap, no exceptions, no RTTI. For each
// selection the program also measures its stack use (stack painting below the caller's frame) and its
// time in ticks of the platform's clock (under emulation: emulated time, not the time on a real core).
//
// Output: one record per line, doubles as the hex of their IEEE-754 bits (exact, and no printf, whose
// floating-point formatting allocates in newlib). cpp/flight/compare.py parses it.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "hullnav/core.hpp"
#include "hullnav/estimate.hpp"
#include "hullnav/hull.hpp"
#include "hullnav/select_bnb.hpp"
#include "platform.hpp"

using namespace hullnav;

namespace {

constexpr std::int64_t kMax = 64;  // points per frame this build reserves static memory for

// ---------------------------------------------------------------------------------------------
// Output: a line buffer flushed through flight::write.
char g_line[4096];
std::size_t g_len = 0;

void flush() {
  if (g_len) flight::write(g_line, g_len);
  g_len = 0;
}
void put(const char* s) {
  while (*s) {
    if (g_len == sizeof(g_line)) flush();
    g_line[g_len++] = *s++;
  }
}
void put_u64(std::uint64_t v) {
  char b[24];
  int n = 0;
  do {
    b[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v);
  char r[24];
  for (int j = 0; j < n; ++j) r[j] = b[n - 1 - j];
  r[n] = 0;
  put(r);
}
void put_i64(std::int64_t v) {
  if (v < 0) {
    put("-");
    put_u64(static_cast<std::uint64_t>(-(v + 1)) + 1);
  } else {
    put_u64(static_cast<std::uint64_t>(v));
  }
}
void put_hex(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  char b[18];
  b[0] = ' ';
  for (int j = 0; j < 16; ++j) b[1 + j] = "0123456789abcdef"[(u >> (60 - 4 * j)) & 15];
  b[17] = 0;
  put(b);
}
void put_kv(const char* key, std::int64_t v) {
  put(" ");
  put(key);
  put(" ");
  put_i64(v);
}
void put_kx(const char* key, double v) {
  put(" ");
  put(key);
  put_hex(v);
}
void endl() {
  put("\n");
  flush();
}

// ---------------------------------------------------------------------------------------------
// Stack measurement by painting: fill kPaint bytes below the caller's frame with a pattern, run the
// call, then find the deepest word that changed. Reported as bytes below the painted top (the call's
// true use from the caller's stack pointer is at most kPaintGap bytes more). Where the platform knows
// its stack top (bare metal), g_max_depth collects the deepest point reached from the top.
constexpr std::size_t kPaint = 40 * 1024;
constexpr std::size_t kPaintGap = 256;
constexpr std::uint32_t kPattern = flight::kStackPattern;
std::uintptr_t g_paint_top = 0;
std::int64_t g_max_depth = 0;

__attribute__((noinline)) void stack_paint() {
  const std::uintptr_t top =
      (reinterpret_cast<std::uintptr_t>(__builtin_frame_address(0)) - kPaintGap) & ~std::uintptr_t(15);
  g_paint_top = top;
  volatile std::uint32_t* p = reinterpret_cast<volatile std::uint32_t*>(top - kPaint);
  for (std::size_t j = 0; j < kPaint / 4; ++j) p[j] = kPattern;
}

__attribute__((noinline)) std::int64_t stack_used() {
  volatile std::uint32_t* p = reinterpret_cast<volatile std::uint32_t*>(g_paint_top - kPaint);
  std::size_t j = 0;
  while (j < kPaint / 4 && p[j] == kPattern) ++j;
  const std::int64_t used = static_cast<std::int64_t>(kPaint - 4 * j);
  if (const std::uintptr_t top = flight::stack_top()) {
    const std::int64_t depth = static_cast<std::int64_t>(top - (g_paint_top - static_cast<std::uintptr_t>(used)));
    if (depth > g_max_depth) g_max_depth = depth;
  }
  return used;
}

// ---------------------------------------------------------------------------------------------
// The frames. Deterministic inputs from a 64-bit LCG (integer arithmetic: identical everywhere).
struct FrameSpec {
  std::int64_t m;          // input points
  bool planar;             // all points at z = 0
  double half;             // points uniform in [-half, half]^2 (x, y)
  double zspread;          // non-planar: z uniform in [-zspread/2, zspread/2]
  double t[3];             // pose position, m
  double ang_deg[3];       // paper Euler angles, degrees
  Criterion crit;
  bool per_point_sigma;    // sigma_i in [0.5, 2) px, else 1 px for all
  std::int64_t max_nodes;  // optimal: node budget (0: the core's default)
  double time_limit_s;     // optimal: time budget
  std::uint64_t seed;
};

const FrameSpec kFrames[] = {
    {30, true, 0.5, 0.0, {0.5, 1.0, 10.0}, {30, 10, 25}, Criterion::pdop, false, 0, 30.0, 2019},
    {64, true, 4.0, 0.0, {0.0, 0.0, 4.0}, {5, -8, 40}, Criterion::pdop, true, 0, 30.0, 7},
    {40, false, 0.6, 0.4, {0.2, -0.3, 6.0}, {-20, 15, 60}, Criterion::gdop, true, 0, 30.0, 11},
    {64, false, 1.0, 0.5, {0.0, 0.5, 8.0}, {10, 5, -30}, Criterion::adop, false, 4, 30.0, 13},
    {48, true, 1.5, 0.0, {1.0, 0.0, 12.0}, {45, -20, 0}, Criterion::logdet, true, 0, 30.0, 17},
    {16, true, 0.3, 0.0, {0.0, 0.0, 3.0}, {0, 0, 90}, Criterion::pdop, false, 0, 30.0, 23},
};

struct Lcg {
  std::uint64_t s;
  double uniform() {  // [0, 1)
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0);
  }
};

// ---------------------------------------------------------------------------------------------
// Static memory: everything the on-board path needs for kMax points.
double g_pts[3 * kMax], g_sigma[kMax], g_w[kMax];          // inputs
double g_H[12 * kMax], g_xy[2 * kMax];                     // linearisation of all points
std::uint8_t g_vis[kMax];
std::int64_t g_visidx[kMax];                               // visible -> input index
double g_Hv[12 * kMax], g_xyv[2 * kMax], g_wv[kMax];       // visible points
double g_U[12 * kMax];                                     // weighted rows
HullPoint g_hull_pts[2 * kMax + 2];
std::int64_t g_hull[kMax];
std::int64_t g_sel[kMax];
double g_arena_d[4096];
std::int64_t g_arena_i[2048];
double g_est_pts[3 * kMax], g_est_xy[2 * kMax], g_est_w[kMax], g_est_work[4 * kMax + 4];

// ---------------------------------------------------------------------------------------------
// The selection: the only function that calls the core's selection entry points.
enum class Method : int { hull = 0, exchange = 1, optimal = 2 };
const char* const kMethodName[] = {"hull", "exchange", "optimal"};

struct FrameProblem {
  const double* U;      // weighted rows of the visible points
  const double* H;      // unweighted rows (for the DOP)
  const double* w;      // weights or nullptr
  std::int64_t n;       // visible points
  const std::int64_t* hull;
  std::int64_t h;       // hull size
  std::int64_t need;    // 4 planar, 6 otherwise
  Criterion crit;
  std::int64_t max_nodes;
  double time_limit_s;
};

struct FrameResult {
  std::int64_t* idx;    // indices into the visible points
  std::int64_t k = 0;
  double phi = 0, phi_lower = -INFINITY;
  std::int64_t nodes = 0;
  Status status = Status::ok;
};

Status select_frame(Method method, const FrameProblem& fp, FrameResult& out) {
  if (method == Method::hull) {  // the paper's selection: the whole hull, counter-clockwise
    for (std::int64_t j = 0; j < fp.h; ++j) out.idx[j] = fp.hull[j];
    out.k = fp.h;
    return out.status = (fp.h >= fp.need ? Status::ok : Status::too_few_points);
  }
  SelectProblem P;
  P.U = fp.U;
  P.n = fp.n;
  P.crit = fp.crit;
  SelectOptions opt;
  opt.initial = fp.hull;
  opt.n_initial = fp.h;
  opt.threads = 1;
  // The Python policy (hullnav.select): starts hull + forward greedy, + backward for n <= 40.
  opt.starts = (fp.h > 0 ? 1 : 0) | 2 | (fp.n <= 40 ? 4 : 0);
  const std::int64_t k = fp.h > fp.need ? fp.h : fp.need;
  if (k > fp.n) return out.status = Status::too_few_points;
  Arena ws{g_arena_d, sizeof(g_arena_d) / sizeof(double), 0, g_arena_i, sizeof(g_arena_i) / sizeof(std::int64_t), 0};
  SelectResult R;
  R.idx = out.idx;
  R.k = k;
  Status s;
  if (method == Method::exchange) {
    s = select_exchange(P, k, opt, ws, R);
  } else {
    if (fp.max_nodes > 0) opt.max_nodes = fp.max_nodes;
    opt.time_limit_s = fp.time_limit_s;
    s = select_optimal(P, k, opt, ws, R);
  }
  out.k = R.k;
  out.phi = R.phi;
  out.phi_lower = R.phi_lower;
  out.nodes = R.nodes;
  return out.status = s;
}

// ---------------------------------------------------------------------------------------------
// Workspace bookkeeping: bytes of static memory the whole on-board path needs for n points with k
// selected (the frame arrays above plus the selection arena), from the core's size functions.
std::int64_t frame_workspace_bytes(std::int64_t n, std::int64_t k) {
  const std::int64_t d = 3 * n + 2 * n + 12 * n + 2 * n + 12 * n + 2 * n + n + 12 * n +  // inputs .. U
                         static_cast<std::int64_t>(optimal_workspace_doubles(n, k) + relax_workspace_doubles(n)) +
                         3 * n + 2 * n + n + 4 * n + 4;                                   // estimation
  const std::int64_t i = 3 * n + static_cast<std::int64_t>(optimal_workspace_ints(n, k) + greedy_workspace_ints(n));
  const std::int64_t hp = hull_workspace_size(n, HullMethod::monotone).points;
  return 8 * d + 8 * i + static_cast<std::int64_t>(sizeof(HullPoint)) * hp + n /* vis */;
}

int run_frame(int f, const FrameSpec& F) {
  const std::int64_t m = F.m;
  std::uint64_t t_sum = 0;  // ticks of the on-board path (not of the printing)
  Lcg rng{F.seed};
  for (std::int64_t i = 0; i < m; ++i) {
    g_pts[3 * i] = (2.0 * rng.uniform() - 1.0) * F.half;
    g_pts[3 * i + 1] = (2.0 * rng.uniform() - 1.0) * F.half;
    g_pts[3 * i + 2] = F.planar ? 0.0 : (rng.uniform() - 0.5) * F.zspread;
  }
  for (std::int64_t i = 0; i < m; ++i) {
    g_sigma[i] = F.per_point_sigma ? 0.5 + 1.5 * rng.uniform() : 1.0;
    g_w[i] = 1.0 / (g_sigma[i] * g_sigma[i]);
  }
  const double deg = 3.14159265358979323846 / 180.0;
  const Vec3 angles(F.ang_deg[0] * deg, F.ang_deg[1] * deg, F.ang_deg[2] * deg);
  Pose pose;
  pose.R = euler_paper(angles(0), angles(1), angles(2));
  pose.t = Vec3(F.t[0], F.t[1], F.t[2]);
  const Camera cam = Camera::paper();

  put("frame ");
  put_i64(f);
  put_kv("m", m);
  put_kv("crit", static_cast<int>(F.crit));
  put_kv("planar", F.planar ? 1 : 0);
  put_kv("per_point_sigma", F.per_point_sigma ? 1 : 0);
  put_kv("max_nodes", F.max_nodes);
  put_kx("time_limit", F.time_limit_s);
  endl();
  put("pose");
  for (int j = 0; j < 3; ++j) put_hex(pose.t(j));
  for (int j = 0; j < 3; ++j) put_hex(angles(j));
  endl();
  put("points");
  for (std::int64_t i = 0; i < 3 * m; ++i) put_hex(g_pts[i]);
  endl();
  put("sigma");
  for (std::int64_t i = 0; i < m; ++i) put_hex(g_sigma[i]);
  endl();

  // 2. Linearise and keep the visible points.
  const std::uint64_t t_lin0 = flight::ticks();
  Linearizer lin;
  Status s = Linearizer::make(cam, pose, Attitude::euler_paper, &angles, lin);
  if (s != Status::ok) {
    put("error linearizer ");
    put(status_message(s));
    endl();
    return 1;
  }
  linearise_points(lin, g_pts, m, g_H, g_xy, g_vis);
  std::int64_t n = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    if (g_vis[i] != visible) continue;
    g_visidx[n] = i;
    for (int j = 0; j < 12; ++j) g_Hv[12 * n + j] = g_H[12 * i + j];
    g_xyv[2 * n] = g_xy[2 * i];
    g_xyv[2 * n + 1] = g_xy[2 * i + 1];
    g_wv[n] = g_w[i];
    ++n;
  }
  const double* wv = F.per_point_sigma ? g_wv : nullptr;
  s = make_weighted_rows(g_Hv, wv, n, g_U);
  const std::uint64_t t_lin1 = flight::ticks();
  t_sum += t_lin1 - t_lin0;
  put("visible");
  put_kv("n", n);
  put_kv("status", static_cast<int>(s));
  put_kv("ticks", static_cast<std::int64_t>(t_lin1 - t_lin0));
  put(" idx");
  for (std::int64_t j = 0; j < n; ++j) {
    put(" ");
    put_i64(g_visidx[j]);
  }
  endl();
  if (s != Status::ok) return 1;

  // 3a. The image-plane hull of the visible points.
  HullWorkspace hw;
  hw.points = g_hull_pts;
  hw.n_points = 2 * kMax + 2;
  std::int64_t h = 0;
  stack_paint();
  const std::uint64_t t_h0 = flight::ticks();
  s = convex_hull(g_xyv, n, HullMethod::monotone, -1, hw, g_hull, h);
  const std::uint64_t t_h1 = flight::ticks();
  t_sum += t_h1 - t_h0;
  const std::int64_t hull_stack = stack_used();
  put("hullcall");
  put_kv("status", static_cast<int>(s));
  put_kv("h", h);
  put_kv("ticks", static_cast<std::int64_t>(t_h1 - t_h0));
  put_kv("stack", hull_stack);
  endl();
  if (s != Status::ok) return 1;

  FrameProblem fp{g_U, g_Hv, wv, n, g_hull, h, F.planar ? 4 : 6, F.crit, F.max_nodes, F.time_limit_s};
  int bad = 0;
  for (int mi = 0; mi < 3; ++mi) {
    const Method method = static_cast<Method>(mi);
    FrameResult r;
    r.idx = g_sel;
    stack_paint();
    const std::uint64_t t0 = flight::ticks();
    s = select_frame(method, fp, r);
    const std::uint64_t t1 = flight::ticks();
    t_sum += t1 - t0;
    const std::int64_t st = stack_used();
    // 4. DOP of the selection.
    Dop d;
    Mat6 G;
    const Status sd = (s == Status::ok || s == Status::time_limit)
                          ? dop_of_subset(g_Hv, wv, r.idx, r.k, n, d, G)
                          : s;
    put("select ");
    put(kMethodName[mi]);
    put_kv("status", static_cast<int>(s));
    put_kv("dop_status", static_cast<int>(sd));
    put_kv("k", r.k);
    put_kv("nodes", r.nodes);
    put_kv("ticks", static_cast<std::int64_t>(t1 - t0));
    put_kv("stack", st);
    put_kx("pdop", d.pdop);
    put_kx("adop", d.adop);
    put_kx("gdop", d.gdop);
    put_kx("phi", r.phi);
    put_kx("phi_lower", r.phi_lower);
    put(" idx");
    for (std::int64_t j = 0; j < r.k; ++j) {  // input indices
      put(" ");
      put_i64(g_visidx[r.idx[j]]);
    }
    endl();
    if (sd != Status::ok) {
      bad = 1;
      continue;
    }

    // 5. Pose from the selected points' measurements (noise-free projection + sigma-scaled noise).
    const std::int64_t k = r.k;
    Lcg noise{F.seed * 31 + static_cast<std::uint64_t>(mi)};
    for (std::int64_t j = 0; j < k; ++j) {
      const std::int64_t v = r.idx[j], i = g_visidx[v];
      for (int c = 0; c < 3; ++c) g_est_pts[3 * j + c] = g_pts[3 * i + c];
      g_est_xy[2 * j] = g_xyv[2 * v] + g_sigma[i] * (noise.uniform() - 0.5);
      g_est_xy[2 * j + 1] = g_xyv[2 * v + 1] + g_sigma[i] * (noise.uniform() - 0.5);
      g_est_w[j] = g_w[i];
    }
    EstimateOptions eo;
    Estimate est;
    stack_paint();
    const std::uint64_t e0 = flight::ticks();
    const Status se = estimate_pose(cam, g_est_pts, g_est_xy, F.per_point_sigma ? g_est_w : nullptr, k, false, eo,
                                    est, nullptr, g_est_work);
    const std::uint64_t e1 = flight::ticks();
    t_sum += e1 - e0;
    const std::int64_t est_stack = stack_used();
    put("estimate ");
    put(kMethodName[mi]);
    put_kv("status", static_cast<int>(se));
    put_kv("iterations", est.iterations);
    put_kv("ticks", static_cast<std::int64_t>(e1 - e0));
    put_kv("stack", est_stack);
    put(" xy");
    for (std::int64_t j = 0; j < 2 * k; ++j) put_hex(g_est_xy[j]);
    put(" R");
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) put_hex(est.pose.R(a, b));
    put(" t");
    for (int a = 0; a < 3; ++a) put_hex(est.pose.t(a));
    put_kx("rms", est.rms);
    put_kx("pdop", std::sqrt(est.G(0, 0) + est.G(1, 1) + est.G(2, 2)));
    put_kx("adop", std::sqrt(est.G(3, 3) + est.G(4, 4) + est.G(5, 5)));
    endl();
    if (se != Status::ok) bad = 1;
  }
  put("frame_end");
  put_kv("ticks", static_cast<std::int64_t>(t_sum));
  endl();
  return bad;
}

}  // namespace

int main() {
  const std::int64_t heap0 = flight::heap_calls();
  put("target ");
  put(flight::target_name());
  put(" kmax ");
  put_i64(kMax);
  put(" tick_hz");
  put_hex(flight::tick_hz());
  put(" paint ");
  put_u64(kPaint);
  endl();
  for (std::int64_t nn : {64, 256, 1024}) {
    put("workspace");
    put_kv("n", nn);
    put_kv("k", nn);
    put_kv("bytes", frame_workspace_bytes(nn, nn));
    put_kv("optimal_doubles", static_cast<std::int64_t>(optimal_workspace_doubles(nn, nn) + relax_workspace_doubles(nn)));
    put_kv("optimal_ints", static_cast<std::int64_t>(optimal_workspace_ints(nn, nn) + greedy_workspace_ints(nn)));
    endl();
  }
  int bad = 0;
  int f = 0;
  for (const FrameSpec& F : kFrames) bad |= run_frame(f++, F);
  put("stack_total");
  put_kv("max_call_depth", flight::stack_top() ? g_max_depth : -1);
  put_kv("high_water_since_last_paint", flight::stack_high_water());
  put_kv("reserved", flight::stack_size());
  endl();
  put("heap");
  put_kv("calls", flight::heap_calls() - heap0);
  endl();
  put(bad ? "end fail" : "end ok");
  endl();
  return bad;
}
