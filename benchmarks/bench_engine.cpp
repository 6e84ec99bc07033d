// Times hullnav::select inside C++ (the peer of hullnav.select from Python in bench_engine.py).
// stdin: n reps method  then n lines x y z.  Paper camera and pose.  stdout: median seconds per call
// for each of `reps` batches of calls, one line per batch set: "<median_s> <k> <pdop>".
//
// Time-limit mode (argv[1] == "tl"): stdin n reps limit_s then n lines x y z; for every DOP-aware
// method (and hull / all as the fixed costs) one line "<method> <min_s> <median_s> <max_s> <status>
// <method_s>": the whole hullnav::select call's wall time over reps calls (brute force at k = 5).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "hullnav/core.hpp"

using namespace hullnav;

// The paper's Table 1 camera and pose over n points read from stdin (x y z each); false on bad input.
static const double kDeg = 3.14159265358979323846 / 180.0;
static const double kPaperAngles[3] = {30 * kDeg, 10 * kDeg, 25 * kDeg};

static bool read_paper_input(long n, std::vector<double>& pts, SelectInput& in) {
  pts.assign(3 * n, 0.0);
  for (double& v : pts)
    if (std::scanf("%lf", &v) != 1) return false;
  in.camera = Camera::paper();
  in.pose.R = euler_paper(kPaperAngles[0], kPaperAngles[1], kPaperAngles[2]);
  in.pose.t = Vec3(0.5, 1.0, 10.0);
  in.euler = kPaperAngles;
  in.points = pts.data();
  in.m = n;
  return true;
}

// One call's buffers: the workspace carved from one byte buffer sized by select_workspace_size (the
// benchmark may use the heap; flight code uses StaticSelectWorkspace), and the output indices.
struct CallBuffers {
  std::vector<unsigned char> bytes;
  SelectWorkspace ws;
  std::vector<std::int64_t> idx;
  CallBuffers(const SelectSettings& s, long n) : idx(n) {
    const SelectWorkspaceSize need = select_workspace_size(s, n);
    bytes.resize(need.bytes());
    ws = SelectWorkspace::carve(bytes.data(), bytes.size(), need);
  }
};

static int time_limit_mode() {
  long n, reps;
  double limit;
  if (std::scanf("%ld %ld %lf", &n, &reps, &limit) != 3 || n <= 0) return 3;
  std::vector<double> pts;
  SelectInput in;
  if (!read_paper_input(n, pts, in)) return 3;
  const Method methods[] = {Method::hull,       Method::all,     Method::greedy,     Method::exchange,
                            Method::relaxation, Method::optimal, Method::brute_force};
  for (Method meth : methods) {
    SelectSettings s;
    s.method = meth;
    s.threads = 1;
    if (meth == Method::brute_force) s.k = 5;
    if (meth != Method::hull && meth != Method::all) s.time_limit_s = limit;
    CallBuffers buf(s, n);
    SelectOutput out;
    out.indices = buf.idx.data();
    std::vector<double> t;
    bool limited = false;
    double msec = 0;
    for (long r = 0; r < reps; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const Status st = select(in, s, buf.ws, out);
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (st != Status::ok && st != Status::time_limit) return 4;
      limited = limited || st == Status::time_limit;
      msec = std::max(msec, out.seconds);
    }
    std::sort(t.begin(), t.end());
    std::printf("%s %.9g %.9g %.9g %s %.9g\n", method_name(meth), t.front(), t[t.size() / 2], t.back(),
                limited ? "time_limit" : "ok", msec);
  }
  return 0;
}

// Branch-and-bound mode (argv[1] == "bnb"): stdin n reps gap_tol tx ty tz phi theta psi (deg), then n
// lines x y z; k = hull size.  stdout: "<min_s> <nodes> <value> <status> <proven> <k> <gap>".
static int bnb_mode() {
  long n, reps;
  double gap, t[3], e[3];
  if (std::scanf("%ld %ld %lf %lf %lf %lf %lf %lf %lf", &n, &reps, &gap, &t[0], &t[1], &t[2], &e[0], &e[1], &e[2]) != 9)
    return 3;
  std::vector<double> pts(3 * n);
  for (double& v : pts)
    if (std::scanf("%lf", &v) != 1) return 3;
  const double deg = 3.14159265358979323846 / 180.0;
  const double ang[3] = {e[0] * deg, e[1] * deg, e[2] * deg};
  SelectInput in;
  in.camera = Camera::paper();
  in.pose.R = euler_paper(ang[0], ang[1], ang[2]);
  in.pose.t = Vec3(t[0], t[1], t[2]);
  in.euler = ang;
  in.points = pts.data();
  in.m = n;
  SelectSettings s;
  s.method = Method::optimal;
  s.threads = 1;
  s.gap_tol = gap;
  s.time_limit_s = 5.0;
  CallBuffers buf(s, n);
  SelectOutput out;
  out.indices = buf.idx.data();
  double best = 1e9;
  Status st = Status::ok;
  for (long r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    st = select(in, s, buf.ws, out);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (st != Status::ok && st != Status::time_limit) return 4;
  }
  std::printf("%.6g %lld %.12g %s %d %lld %.3g\n", best, static_cast<long long>(out.nodes), out.value,
              st == Status::ok ? "ok" : "time_limit", out.proven_optimal ? 1 : 0, static_cast<long long>(out.k),
              out.gap);
  return 0;
}

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "tl") return time_limit_mode();
  if (argc > 1 && std::string(argv[1]) == "bnb") return bnb_mode();
  long n, reps;
  int method;
  if (std::scanf("%ld %ld %d", &n, &reps, &method) != 3 || n <= 0) return 3;
  std::vector<double> pts;
  SelectInput in;
  if (!read_paper_input(n, pts, in)) return 3;
  SelectSettings s;
  s.method = static_cast<Method>(method);
  s.threads = 1;
  CallBuffers buf(s, n);
  SelectOutput out;
  out.indices = buf.idx.data();
  std::vector<double> t;
  for (long r = 0; r < reps; ++r) {
    // batches of calls long enough for the clock
    long calls = 1;
    for (;;) {
      const auto t0 = std::chrono::steady_clock::now();
      for (long c = 0; c < calls; ++c)
        if (select(in, s, buf.ws, out) != Status::ok) return 4;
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
