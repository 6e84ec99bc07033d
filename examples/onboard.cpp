// On-board use of the hullnav core: one frame of feature selection with no heap and no exceptions.
//
//   g++ -std=c++17 -O2 -fno-exceptions -I cpp/include -I <eigen3> examples/onboard.cpp -o onboard
//
// Given the target-frame points of the matched features and the current pose estimate, project
// and linearise them, take the paper's convex hull, improve it with the DOP-aware exchange and
// certify the exact optimum by branch and bound. Every buffer is static; every call returns a
// Status. Prints the points and each selection so tests/test_examples.py can compare with Python.
#include <cstdint>
#include <cstdio>

#include "hullnav/core.hpp"
#include "hullnav/hull.hpp"
#include "hullnav/select.hpp"

using namespace hullnav;

constexpr std::int64_t kMax = 64;

// Static working memory, sized for kMax points.
static double g_pts[3 * kMax], g_H[12 * kMax], g_xy[2 * kMax], g_U[12 * kMax];
static std::uint8_t g_vis[kMax];
static HullPoint g_hull_pts[2 * kMax];
static std::int64_t g_hull_ints[8 * kMax], g_hull[kMax], g_sel[kMax];
static double g_arena_d[64 * kMax * kMax];
static std::int64_t g_arena_i[64 * kMax];

static int report(const char* name, Status s, const SelectResult& r, const Linearizer& lin) {
  if (s != Status::ok) {
    std::printf("%s error %s\n", name, status_message(s));
    return 1;
  }
  Dop d;
  Mat6 G;
  dop_of_subset(g_H, nullptr, r.idx, r.k, kMax, d, G);
  (void)lin;
  std::printf("%s %.17g %.17g", name, d.pdop, d.adop);
  for (std::int64_t j = 0; j < r.k; ++j) std::printf(" %lld", static_cast<long long>(r.idx[j]));
  std::printf("\n");
  return 0;
}

int main() {
  // 30 pseudo-random points on a 1 m x 1 m planar target (a fixed LCG: no <random> needed).
  const std::int64_t n = 30;
  std::uint64_t state = 2019;
  auto uniform = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0) - 0.5;
  };
  for (std::int64_t i = 0; i < n; ++i) {
    g_pts[3 * i] = uniform();
    g_pts[3 * i + 1] = uniform();
    g_pts[3 * i + 2] = 0.0;
  }
  std::printf("points");
  for (std::int64_t i = 0; i < 3 * n; ++i) std::printf(" %.17g", g_pts[i]);
  std::printf("\n");

  // The paper's Table 1 camera and pose.
  const Camera cam = Camera::paper();
  const double deg = 3.14159265358979323846 / 180.0;
  const Vec3 angles(30 * deg, 10 * deg, 25 * deg);
  Pose pose;
  pose.R = euler_paper(angles(0), angles(1), angles(2));
  pose.t = Vec3(0.5, 1.0, 10.0);
  Linearizer lin;
  if (Linearizer::make(cam, pose, Attitude::euler_paper, &angles, lin) != Status::ok) return 1;
  linearise_points(lin, g_pts, n, g_H, g_xy, g_vis);
  for (std::int64_t i = 0; i < n; ++i)
    if (g_vis[i] != visible) return 2;  // (a real system would drop them)

  // The paper's selection: the image-plane convex hull.
  HullWorkspace hw;
  hw.points = g_hull_pts;
  hw.n_points = 2 * kMax;
  hw.ints = g_hull_ints;
  hw.n_ints = 8 * kMax;
  std::int64_t h = 0;
  if (convex_hull(g_xy, n, HullMethod::monotone, -1, hw, g_hull, h) != Status::ok) return 3;

  // DOP-aware selection of the hull's size, started from the hull.
  SelectProblem P;
  P.U = g_U;
  P.n = n;
  P.crit = Criterion::pdop;
  make_weighted_rows(g_H, nullptr, n, g_U);
  SelectOptions opt;
  opt.initial = g_hull;
  opt.n_initial = h;
  opt.threads = 1;
  SelectResult hull_r;
  hull_r.idx = g_hull;
  hull_r.k = h;
  int bad = report("hull", Status::ok, hull_r, lin);

  Arena ws{g_arena_d, sizeof(g_arena_d) / sizeof(double), 0, g_arena_i, sizeof(g_arena_i) / sizeof(std::int64_t), 0};
  SelectResult ex;
  ex.idx = g_sel;
  ex.k = h;
  bad |= report("exchange", select_exchange(P, h, opt, ws, ex), ex, lin);

  ws.ud = ws.ui = 0;
  SelectResult opt_r;
  opt_r.idx = g_sel;
  opt_r.k = h;
  bad |= report("optimal", select_optimal(P, h, opt, ws, opt_r), opt_r, lin);
  return bad;
}
