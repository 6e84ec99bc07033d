// On-board use of the hullnav core: one frame of feature selection with no heap and no exceptions.
//
//   g++ -std=c++17 -O2 -fno-exceptions -fno-rtti -I cpp/include -I <eigen3> examples/onboard.cpp -o onboard
//   (or, from CMake: find_package(hullnav CONFIG REQUIRED) + target_link_libraries(app PRIVATE hullnav::core))
//
// Given the target-frame points of the matched features and the current pose estimate, one call of
// hullnav::select per method runs the whole selection policy — visibility, k = hull size, the
// method, the DOP of the result — exactly as hullnav.select does in Python: the paper's convex hull,
// the DOP-aware exchange, and the exact optimum by branch and bound with a time budget.  Every
// buffer is static, sized at compile time for kMax points; every call returns a Status.  Then one
// robust frame (hullnav::robust_frame, frame.hpp): measured points with six mismatches in, the P3P
// consensus, the DOP-aware selection among the inliers and the pose with its covariance out, in one
// call -- what hullnav.pose_from_image does in Python.  Prints the points, each selection and the
// frame so that tests/test_examples.py can compare them with Python.
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "hullnav/core.hpp"
#include "hullnav/frame.hpp"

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

// One robust frame: the measurements are the projections at the pose, 0.3 px of LCG noise, and six
// mismatches moved by 150-250 px; one call gives the consensus, the selection and the pose.
static int frame(const SelectInput& in, std::uint64_t& state) {
  auto uniform = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0) - 0.5;
  };
  static double xy[2 * kMax];
  for (std::int64_t i = 0; i < in.m; ++i) {
    const Vec3 X(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]);
    const Vec3 c = in.pose.R * X + in.pose.t;
    in.camera.to_pixels(c(0) / c(2), c(1) / c(2), xy[2 * i], xy[2 * i + 1]);
    xy[2 * i] += 0.6 * uniform();
    xy[2 * i + 1] += 0.6 * uniform();
  }
  for (std::int64_t i = 3; i < in.m; i += 5) {  // rows 3, 8, 13, 18, 23, 28
    xy[2 * i] += (uniform() < 0 ? -1 : 1) * (150 + 200 * (uniform() + 0.5) / 2);
    xy[2 * i + 1] += (uniform() < 0 ? -1 : 1) * (150 + 200 * (uniform() + 0.5) / 2);
  }
  std::printf("measured");
  for (std::int64_t i = 0; i < 2 * in.m; ++i) std::printf(" %.17g", xy[i]);
  std::printf("\n");

  FrameSettings set;                  // consensus: 3 px, confidence 0.999, seed 0; clamp_k, 1 px hull tolerance
  set.select.method = Method::exchange;
  static StaticFrameWorkspace<kMax, select_workspace_size(SelectSettings{}, kMax).bytes()> buffer;
  static std::uint8_t mask[kMax];
  static std::int64_t sel[kMax];
  FrameWorkspace ws = buffer.workspace(set.select, in.m);
  FrameInput fi;
  fi.camera = in.camera;
  fi.points = in.points;
  fi.image_xy = xy;
  fi.m = in.m;
  FrameOutput out;
  out.consensus.mask = mask;
  out.selection.indices = sel;
  const Status st = robust_frame(fi, set, ws, out);
  if (!usable(st)) {
    std::printf("frame error %s at stage %d\n", status_message(st), static_cast<int>(out.stage));
    return 1;
  }
  std::printf("inliers");
  for (std::int64_t i = 0; i < in.m; ++i) std::printf(" %d", mask[i]);
  std::printf("\nframe %.17g %.17g", out.selection.pdop, out.selection.adop);
  for (std::int64_t j = 0; j < out.selection.k; ++j) std::printf(" %lld", static_cast<long long>(sel[j]));
  std::printf("\npose %.17g %.17g %.17g", out.estimate.pose.t(0), out.estimate.pose.t(1), out.estimate.pose.t(2));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) std::printf(" %.17g", out.estimate.pose.R(r, c));
  std::printf("\nsigma");
  for (int j = 0; j < 6; ++j) std::printf(" %.17g", std::sqrt(out.estimate.G(j, j)));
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
  bad |= frame(in, state);
  return bad;
}
