// hullnav flight check — the on-board path on a fixed set of frames, for every flight target.
//
// One program, built for the host (x86-64 Linux), for aarch64 Linux (run under qemu-aarch64) and for
// a bare-metal Cortex-M7 (MPS2 AN500 under qemu-system-arm, output over semihosting). Per frame:
//   1. generate the frame's target points, per-point noise and pose (a fixed integer LCG: the same
//      inputs on every target),
//   2. project every point at the predicted pose (the measurements are simulated from it),
//   3. select with the paper's hull, with exchange (the hull and greedy starts) and with optimal under
//      a node and time budget -- all three through select_frame(), the one place that calls the
//      selection engine (hullnav::select, engine.hpp: linearise, classify, hull, method, DOP), and
//   4. estimate the pose from the selected points' (noisy) image measurements,
//   5. one robust frame (hullnav::robust_frame, frame.hpp): every point measured with noise, one in
//      seven a mismatch moved by 100-200 px; the P3P LO-MSAC consensus (the core's own sampler: the
//      same samples on every target), exchange among the inliers, the pose and its covariance.
// Everything lives in static buffers sized for kMax points: no heap, no exceptions, no RTTI. For each
// selection the program also measures its stack use (stack painting below the caller's frame) and its
// time in ticks of the platform's clock (under emulation: emulated time, not the time on a real core).
//
// Output: one record per line, doubles as the hex of their IEEE-754 bits (exact, and no printf, whose
// floating-point formatting allocates in newlib). tools/flight/compare.py parses it.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "hullnav/core.hpp"
#include "hullnav/engine.hpp"
#include "hullnav/estimate.hpp"
#include "hullnav/frame.hpp"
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
double g_pts[3 * kMax], g_sigma[kMax];                     // inputs
double g_H[12 * kMax], g_xy[2 * kMax];                     // linearisation (for the measurements)
std::uint8_t g_vis[kMax];
std::int64_t g_sel[kMax];                                  // a selection (input rows)
std::uint8_t g_sel_vis[kMax];
// The selection engine's workspace: one static buffer, sized at compile time by select_workspace_size
// for kMax points (the worst case k = kMax) and the largest need of the three methods used here.
constexpr SelectSettings method_settings(Method method) {
  SelectSettings set;
  set.method = method;
  return set;
}
constexpr SelectWorkspaceSize kWs =
    select_workspace_max(select_workspace_max(select_workspace_size(method_settings(Method::hull), kMax),
                                              select_workspace_size(method_settings(Method::exchange), kMax)),
                         select_workspace_size(method_settings(Method::optimal), kMax));
StaticSelectWorkspace<kWs.bytes()> g_ws;
double g_est_pts[3 * kMax], g_est_xy[2 * kMax], g_est_w[kMax], g_est_work[4 * kMax + 4];
// The robust frame's buffers: its workspace (consensus, engine, estimate), the measurements, the mask.
StaticFrameWorkspace<kMax, select_workspace_size(method_settings(Method::exchange), kMax).bytes()> g_frame_ws;
double g_meas[2 * kMax];
std::uint8_t g_mask[kMax];
std::int64_t g_frame_sel[kMax];

// One robust frame on measurements simulated from the predicted image points g_xy.
int robust_section(const FrameSpec& F, const Camera& cam, std::uint64_t& t_sum) {
  const std::int64_t m = F.m;
  Lcg noise{F.seed * 77 + 5};
  for (std::int64_t i = 0; i < m; ++i) {
    g_meas[2 * i] = g_xy[2 * i] + (noise.uniform() - 0.5);
    g_meas[2 * i + 1] = g_xy[2 * i + 1] + (noise.uniform() - 0.5);
    if (i % 7 == 3) {  // a mismatch
      g_meas[2 * i] += (noise.uniform() < 0.5 ? -1.0 : 1.0) * (100.0 + 100.0 * noise.uniform());
      g_meas[2 * i + 1] += (noise.uniform() < 0.5 ? -1.0 : 1.0) * (100.0 + 100.0 * noise.uniform());
    }
  }
  FrameSettings set;
  set.robust.seed = F.seed;
  set.select.method = Method::exchange;
  set.select.criterion = F.crit;
  set.select.threads = 1;
  FrameWorkspace ws = g_frame_ws.workspace(set.select, m);
  FrameInput fi;
  fi.camera = cam;
  fi.points = g_pts;
  fi.image_xy = g_meas;
  fi.m = m;
  FrameOutput out;
  out.consensus.mask = g_mask;
  out.selection.indices = g_frame_sel;
  stack_paint();
  const std::uint64_t r0 = flight::ticks();
  const Status s = robust_frame(fi, set, ws, out);
  const std::uint64_t r1 = flight::ticks();
  t_sum += r1 - r0;
  const std::int64_t st = stack_used();
  put("robust");
  put_kv("status", static_cast<int>(s));
  put_kv("stage", static_cast<int>(out.stage));
  put_kv("n_inliers", out.consensus.n_inliers);
  put_kv("iterations", out.consensus.iterations);
  put_kv("lo_runs", out.consensus.lo_runs);
  put_kv("ticks", static_cast<std::int64_t>(r1 - r0));
  put_kv("stack", st);
  put(" mask");
  for (std::int64_t i = 0; i < m; ++i) put(g_mask[i] ? " 1" : " 0");
  put(" idx");
  for (std::int64_t j = 0; j < out.selection.k; ++j) {
    put(" ");
    put_i64(g_frame_sel[j]);
  }
  put(" xy");
  for (std::int64_t j = 0; j < 2 * m; ++j) put_hex(g_meas[j]);
  put(" R");
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) put_hex(out.estimate.pose.R(a, b));
  put(" t");
  for (int a = 0; a < 3; ++a) put_hex(out.estimate.pose.t(a));
  put_kx("rms", out.estimate.rms);
  put_kx("pdop", std::sqrt(out.estimate.G(0, 0) + out.estimate.G(1, 1) + out.estimate.G(2, 2)));
  put_kx("adop", std::sqrt(out.estimate.G(3, 3) + out.estimate.G(4, 4) + out.estimate.G(5, 5)));
  endl();
  return usable(s) ? 0 : 1;
}

// ---------------------------------------------------------------------------------------------
// The selection: the only function that calls the core's selection entry point, hullnav::select
// (engine.hpp), with the settings a flight program would use.
const Method kMethods[] = {Method::hull, Method::exchange, Method::optimal};

SelectSettings frame_settings(Method method, const FrameSpec& F) {
  SelectSettings set;
  set.method = method;
  set.k = 0;                  // the hull size (the paper's convention; raised to 4 / 6 for exchange, optimal)
  set.criterion = F.crit;
  set.attitude = Attitude::euler_paper;
  set.threads = 1;
  if (method == Method::optimal) {  // the budget: a time limit and a node limit
    set.time_limit_s = F.time_limit_s;
    if (F.max_nodes > 0) set.max_nodes = F.max_nodes;  // 0 in a frame: the engine's default
    set.gap_tol = 0.0;  // a completed search is proven exact: its bound is the optimum on every target
  }
  return set;
}

Status select_frame(Method method, const FrameSpec& F, const SelectInput& in, SelectOutput& out) {
  const SelectSettings set = frame_settings(method, F);
  SelectWorkspace ws = g_ws.workspace(set, in.m);  // the call's exact need, from the static buffer
  out.indices = g_sel;
  out.visibility = g_sel_vis;
  return hullnav::select(in, set, ws, out);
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
  for (std::int64_t i = 0; i < m; ++i) g_sigma[i] = F.per_point_sigma ? 0.5 + 1.5 * rng.uniform() : 1.0;
  const double deg = 3.14159265358979323846 / 180.0;
  const double angles[3] = {F.ang_deg[0] * deg, F.ang_deg[1] * deg, F.ang_deg[2] * deg};
  Pose pose;
  pose.R = euler_paper(angles[0], angles[1], angles[2]);
  pose.t = Vec3(F.t[0], F.t[1], F.t[2]);
  const Camera cam = Camera::paper();

  put("frame ");
  put_i64(f);
  put_kv("m", m);
  put_kv("crit", static_cast<int>(F.crit));
  put_kv("planar", F.planar ? 1 : 0);
  put_kv("per_point_sigma", F.per_point_sigma ? 1 : 0);
  put_kv("max_nodes", F.max_nodes);
  put_kv("seed", static_cast<std::int64_t>(F.seed));
  put_kx("time_limit", F.time_limit_s);
  endl();
  put("pose");
  for (int j = 0; j < 3; ++j) put_hex(pose.t(j));
  for (int j = 0; j < 3; ++j) put_hex(angles[j]);
  endl();
  put("points");
  for (std::int64_t i = 0; i < 3 * m; ++i) put_hex(g_pts[i]);
  endl();
  put("sigma");
  for (std::int64_t i = 0; i < m; ++i) put_hex(g_sigma[i]);
  endl();

  // The predicted image coordinates (the measurements below are simulated from them).
  const std::uint64_t t_lin0 = flight::ticks();
  Linearizer lin;
  const Vec3 ang(angles[0], angles[1], angles[2]);
  Status s = Linearizer::make(cam, pose, Attitude::euler_paper, &ang, lin);
  if (s == Status::ok) s = linearise_points(lin, g_pts, m, g_H, g_xy, g_vis);
  const std::uint64_t t_lin1 = flight::ticks();
  t_sum += t_lin1 - t_lin0;
  put("visible");
  put_kv("status", static_cast<int>(s));
  put_kv("ticks", static_cast<std::int64_t>(t_lin1 - t_lin0));
  put(" idx");
  for (std::int64_t i = 0; i < m; ++i)
    if (g_vis[i] == visible) {
      put(" ");
      put_i64(i);
    }
  endl();
  if (s != Status::ok) return 1;

  SelectInput in;
  in.camera = cam;
  in.pose = pose;
  in.euler = angles;
  in.points = g_pts;
  in.m = m;
  in.sigma_px = F.per_point_sigma ? g_sigma : nullptr;
  int bad = 0;
  for (int mi = 0; mi < 3; ++mi) {
    const Method method = kMethods[mi];
    SelectOutput r;
    stack_paint();
    const std::uint64_t t0 = flight::ticks();
    s = select_frame(method, F, in, r);  // linearise, classify, hull, method, DOP
    const std::uint64_t t1 = flight::ticks();
    t_sum += t1 - t0;
    const std::int64_t st = stack_used();
    put("select ");
    put(method_name(method));
    put_kv("status", static_cast<int>(s));
    put_kv("reason", static_cast<int>(r.reason));
    put_kv("k", r.k);
    put_kv("n_candidates", r.n_candidates);
    put_kv("hull_size", r.hull_size);
    put_kv("nodes", r.nodes);
    put_kv("ticks", static_cast<std::int64_t>(t1 - t0));
    put_kv("stack", st);
    put_kx("pdop", r.pdop);
    put_kx("adop", r.adop);
    put_kx("gdop", r.gdop);
    put_kx("phi", r.phi);
    put_kv("has_bound", r.has_bound ? 1 : 0);
    put_kx("lower_bound", r.lower_bound);
    put(" idx");
    for (std::int64_t j = 0; j < r.k; ++j) {
      put(" ");
      put_i64(g_sel[j]);
    }
    endl();
    if (s != Status::ok && s != Status::time_limit) {
      bad = 1;
      continue;
    }

    // Pose from the selected points' measurements (noise-free projection + sigma-scaled noise).
    const std::int64_t k = r.k;
    Lcg noise{F.seed * 31 + static_cast<std::uint64_t>(mi)};
    for (std::int64_t j = 0; j < k; ++j) {
      const std::int64_t i = g_sel[j];
      for (int c = 0; c < 3; ++c) g_est_pts[3 * j + c] = g_pts[3 * i + c];
      g_est_xy[2 * j] = g_xy[2 * i] + g_sigma[i] * (noise.uniform() - 0.5);
      g_est_xy[2 * j + 1] = g_xy[2 * i + 1] + g_sigma[i] * (noise.uniform() - 0.5);
      g_est_w[j] = 1.0 / (g_sigma[i] * g_sigma[i]);
    }
    EstimateOptions eo;
    Estimate est;
    stack_paint();
    const std::uint64_t e0 = flight::ticks();
    const Status se = estimate_pose(cam, g_est_pts, g_est_xy, F.per_point_sigma ? g_est_w : nullptr, k, false, eo, est,
                                    nullptr, g_est_work);
    const std::uint64_t e1 = flight::ticks();
    t_sum += e1 - e0;
    const std::int64_t est_stack = stack_used();
    put("estimate ");
    put(method_name(method));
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
  bad |= robust_section(F, cam, t_sum);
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
    for (const Method method : kMethods) {
      const SelectSettings set = method_settings(method);
      put(" ");
      put(method_name(method));
      put(" ");
      put_i64(static_cast<std::int64_t>(select_workspace_size(set, nn).bytes()));
    }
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
