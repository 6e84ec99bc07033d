// Parity test of the selection engine (hullnav/engine.hpp) through a compiled C++ program, with the
// on-board flags (-fno-exceptions -Werror, no Python).  Reads selection calls on stdin, runs each
// through hullnav::select with static buffers inside an allocation guard (threads == 1), and prints
// the result so tests/test_engine_parity.py can compare it with hullnav.select.
//
// stdin:  N                                             number of calls
//         per call:
//           fx fy cx cy width height
//           R00 .. R22 (9)  tx ty tz  has_euler phi theta psi
//           m method k criterion attitude certify seed start both_below direction has_sigma has_image hull_tol_px
//           has_cov
//           m lines: x y z [sigma] [u v] [c00 c01 c10 c11]   (the point's 2x2 image covariance, px^2)
// stdout: per call one line
//           status reason k value pdop adop gdop has_bound lower_bound gap allocations idx...
#include <cinttypes>
#include <cstdio>

#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_guard.hpp"
#include "hullnav/engine.hpp"

using namespace hullnav;

constexpr std::int64_t kMax = 256;
static double g_pts[3 * kMax], g_sig[kMax], g_img[2 * kMax], g_cov[4 * kMax];
static std::int64_t g_idx[kMax];
// one static buffer for every call (max-area at m = kMax needs about 1.1 MB of it)
static StaticSelectWorkspace<std::size_t(4) << 20> g_ws;

int main() {
  int N;
  if (std::scanf("%d", &N) != 1) return 3;
  for (int c = 0; c < N; ++c) {
    SelectInput in;
    Camera& cam = in.camera;
    if (std::scanf("%lf %lf %lf %lf %lf %lf", &cam.fx, &cam.fy, &cam.cx, &cam.cy, &cam.width, &cam.height) != 6)
      return 3;
    double R[9], t[3], e[3];
    int has_euler;
    for (double& v : R)
      if (std::scanf("%lf", &v) != 1) return 3;
    if (std::scanf("%lf %lf %lf %d %lf %lf %lf", &t[0], &t[1], &t[2], &has_euler, &e[0], &e[1], &e[2]) != 7) return 3;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) in.pose.R(i, j) = R[3 * i + j];
      in.pose.t(i) = t[i];
    }
    if (has_euler) in.euler = e;
    long m, k;
    int method, crit, att, certify, start, direction, has_sigma, has_image, has_cov;
    unsigned long long seed;
    long both_below;
    double hull_tol;
    if (std::scanf("%ld %d %ld %d %d %d %llu %d %ld %d %d %d %lf %d", &m, &method, &k, &crit, &att, &certify, &seed,
                   &start, &both_below, &direction, &has_sigma, &has_image, &hull_tol, &has_cov) != 14 ||
        m < 0 || m > kMax)
      return 3;
    for (long i = 0; i < m; ++i) {
      if (std::scanf("%lf %lf %lf", &g_pts[3 * i], &g_pts[3 * i + 1], &g_pts[3 * i + 2]) != 3) return 3;
      if (has_sigma && std::scanf("%lf", &g_sig[i]) != 1) return 3;
      if (has_image && std::scanf("%lf %lf", &g_img[2 * i], &g_img[2 * i + 1]) != 2) return 3;
      if (has_cov &&
          std::scanf("%lf %lf %lf %lf", &g_cov[4 * i], &g_cov[4 * i + 1], &g_cov[4 * i + 2], &g_cov[4 * i + 3]) != 4)
        return 3;
    }
    in.points = g_pts;
    in.m = m;
    in.sigma_px = has_sigma ? g_sig : nullptr;
    in.image_xy = has_image ? g_img : nullptr;
    in.point_cov = has_cov ? g_cov : nullptr;
    SelectSettings s;
    s.method = static_cast<Method>(method);
    s.k = k;
    s.criterion = static_cast<Criterion>(crit);
    s.attitude = static_cast<Attitude>(att);
    s.certify = certify != 0;
    s.clamp_k = has_image != 0;
    s.seed = seed;
    s.threads = 1;
    s.start = static_cast<ExchangeStart>(start);
    s.both_below = both_below;
    s.direction = direction;
    s.hull_tol_px = hull_tol;
    const SelectWorkspaceSize need = select_workspace_size(s, m);
    if (need.bytes() > g_ws.kBytes) return 5;
    SelectWorkspace ws = g_ws.workspace(need);
    if (!ws.d || !ws.i || !ws.hp) return 5;
    SelectOutput out;
    out.indices = g_idx;
    long allocs;
    Status st;
    {
      NoAllocScope guard;
      Eigen::internal::set_is_malloc_allowed(false);
      st = select(in, s, ws, out);
      Eigen::internal::set_is_malloc_allowed(true);
      allocs = guard.allocations();
    }
    std::printf("%d %d %" PRId64 " %.17g %.17g %.17g %.17g %d %.17g %.17g %ld", static_cast<int>(st),
                static_cast<int>(out.reason), out.k, out.value, out.pdop, out.adop, out.gdop, out.has_bound ? 1 : 0,
                out.lower_bound, out.gap, allocs);
    if (st == Status::ok || st == Status::time_limit)
      for (std::int64_t j = 0; j < out.k; ++j) std::printf(" %" PRId64, out.indices[j]);
    std::printf("\n");
    // a workspace one element short (of each region in turn) must be refused, never overrun; so
    // must a buffer too small to carve (the empty workspace)
    for (int r = 0; r < 4; ++r) {
      SelectWorkspace small = ws;
      if (r == 0) small.nd = need.doubles - 1;
      if (r == 1) small.ni = need.ints - 1;
      if (r == 2) small.nhp = need.hull_points - 1;
      if (r == 3) {
        const std::size_t exact = need.bytes() - 3 * (SelectWorkspaceSize::kMaxAlign - 1);  // g_ws is aligned
        if (SelectWorkspace::carve(g_ws.data(), exact, need).d != ws.d) return 7;
        small = SelectWorkspace::carve(g_ws.data(), exact - 1, need);
        if (small.d || small.i || small.hp || small.nd || small.ni || small.nhp) return 7;
      }
      if ((r == 0 && !need.doubles) || (r == 1 && !need.ints) || (r == 2 && !need.hull_points)) continue;
      SelectOutput o2;
      o2.indices = g_idx;
      if (select(in, s, small, o2) != Status::capacity || o2.reason != SelectReason::capacity) return 6;
    }
  }
  return 0;
}
