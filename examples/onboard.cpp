// On-board use of the hullnav core: one frame of feature selection with no heap and no exceptions.
//
//   g++ -std=c++17 -O2 -fno-exceptions -fno-rtti -I cpp/include -I <eigen3> examples/onboard.cpp -o onboard
//   (or, from CMake: find_package(hullnav CONFIG REQUIRED) + target_link_libraries(app PRIVATE hullnav::core))
//
// Given the target-frame points of the matched features and the current pose estimate, one call of
// hullnav::select per method runs the whole selection policy — visibility, k = hull size, the
// method, the DOP of the result — exactly as hullnav.select does in Python: the paper's convex hull,
// the DOP-aware exchange, and the exact optimum by branch and bound with a time budget.  Every
// buffer is static, sized at compile time for kMax points; every call returns a Status.  Prints the
// points and each selection so that tests/test_examples.py can compare them with Python.
#include <cstdint>
#include <cstdio>

#include "hullnav/core.hpp"

using namespace hullnav;

constexpr std::int64_t kMax = 64;
static double g_pts[3 * kMax];

// One selection: the settings, then the call with its buffers (static, sized at compile time by
// select_workspace_size for kMax points; every method but brute force and max-area needs the same
// as the default settings).
static int run(const char* name, Method method, const SelectInput& in) {
  SelectSettings s;
  s.method = method;      // k = 0: the hull size, the paper's convention; threads = 1: no thread
  s.time_limit_s = 0.05;  // a frame budget for the search (optimal stops with a certified gap)

  static StaticSelectWorkspace<select_workspace_size(SelectSettings{}, kMax).bytes()> buffer;
  static std::int64_t sel[kMax];
  SelectWorkspace ws = buffer.workspace(s, in.m);  // empty (Status::capacity) if in.m > kMax
  SelectOutput out;
  out.indices = sel;
  const Status st = select(in, s, ws, out);
  if (!usable(st)) {
    std::printf("%s error %s: %s\n", name, status_message(st), reason_message(out.reason));
    return 1;
  }

  std::printf("%s %.17g %.17g", name, out.pdop, out.adop);
  for (std::int64_t j = 0; j < out.k; ++j) std::printf(" %lld", static_cast<long long>(out.indices[j]));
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
  const double deg = 3.14159265358979323846 / 180.0;
  const double angles[3] = {30 * deg, 10 * deg, 25 * deg};
  SelectInput in;
  in.camera = Camera::paper();
  in.pose.R = euler_paper(angles[0], angles[1], angles[2]);
  in.pose.t = Vec3(0.5, 1.0, 10.0);
  in.euler = angles;  // linearise at exactly these Euler angles
  in.points = g_pts;
  in.m = n;

  int bad = 0;
  bad |= run("hull", Method::hull, in);
  bad |= run("exchange", Method::exchange, in);
  bad |= run("optimal", Method::optimal, in);
  return bad;
}
