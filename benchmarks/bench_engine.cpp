// Times hullnav::select inside C++ (the peer of hullnav.select from Python in bench_engine.py).
// stdin: n reps method  then n lines x y z.  Paper camera and pose.  stdout: median seconds per call
// for each of `reps` batches of calls, one line per batch set: "<median_s> <k> <pdop>".
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "hullnav/core.hpp"

using namespace hullnav;

int main() {
  long n, reps;
  int method;
  if (std::scanf("%ld %ld %d", &n, &reps, &method) != 3 || n <= 0) return 3;
  std::vector<double> pts(3 * n);
  for (double& v : pts)
    if (std::scanf("%lf", &v) != 1) return 3;
  const double deg = 3.14159265358979323846 / 180.0;
  const double ang[3] = {30 * deg, 10 * deg, 25 * deg};
  SelectInput in;
  in.camera = Camera::paper();
  in.pose.R = euler_paper(ang[0], ang[1], ang[2]);
  in.pose.t = Vec3(0.5, 1.0, 10.0);
  in.euler = ang;
  in.points = pts.data();
  in.m = n;
  SelectSettings s;
  s.method = static_cast<Method>(method);
  s.threads = 1;
  const SelectWorkspaceSize need = select_workspace_size(s, n);
  std::vector<double> wd(need.doubles);
  std::vector<std::int64_t> wi(need.ints), idx(n);
  std::vector<HullPoint> wh(need.hull_points);
  SelectWorkspace ws{wd.data(), wd.size(), wi.data(), wi.size(), wh.data(), wh.size()};
  SelectOutput out;
  out.indices = idx.data();
  std::vector<double> t;
  for (long r = 0; r < reps; ++r) {
    // batches of calls long enough for the clock
    long calls = 1;
    for (;;) {
      const auto t0 = std::chrono::steady_clock::now();
      for (long c = 0; c < calls; ++c)
        if (select(in, s, ws, out) != Status::ok) return 4;
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (dt > 2e-3 || calls > (1L << 24)) {
        t.push_back(dt / calls);
        break;
      }
      calls *= 4;
    }
  }
  std::sort(t.begin(), t.end());
  std::printf("%.9g %lld %.17g\n", t[t.size() / 2], static_cast<long long>(out.k), out.pdop);
  return 0;
}
