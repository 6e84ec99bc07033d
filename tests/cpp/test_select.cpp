// On-board profile test of the selection headers: compiled with -fno-exceptions -Werror and no
// Python.  Reads problems on stdin, runs every algorithm single-threaded inside an allocation guard
// (plus brute force multithreaded outside it), and prints the results for Python to check.
//
// stdin:  fx fy cx cy width height
//         tx ty tz phi theta psi        (radians)
//         T                             (number of problems)
//         then per problem:  m k crit   followed by m lines  x y z
#include <cstdio>

#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_guard.hpp"
#include "hullnav/core.hpp"
#include "hullnav/select.hpp"

using namespace hullnav;

static double pts[3 * 512], H[12 * 512], xy[2 * 512], U[12 * 512];
static std::uint8_t vis[512];
static double wd[1 << 16];
static std::int64_t wi[1 << 16];
static std::int64_t idx[6][64];

int main() {
  Camera cam;
  double tx, ty, tz, phi, theta, psi;
  int T;
  if (std::scanf("%lf %lf %lf %lf %lf %lf", &cam.fx, &cam.fy, &cam.cx, &cam.cy, &cam.width, &cam.height) != 6) return 3;
  if (std::scanf("%lf %lf %lf %lf %lf %lf", &tx, &ty, &tz, &phi, &theta, &psi) != 6) return 3;
  if (std::scanf("%d", &T) != 1) return 3;
  Pose pose;
  pose.R = euler_paper(phi, theta, psi);
  pose.t = Vec3(tx, ty, tz);
  const Vec3 a(phi, theta, psi);
  Linearizer lin;
  if (Linearizer::make(cam, pose, Attitude::euler_paper, &a, lin) != Status::ok) return 4;
  for (int t = 0; t < T; ++t) {
    long m, k;
    int crit;
    if (std::scanf("%ld %ld %d", &m, &k, &crit) != 3 || m <= 0 || m > 512 || k > 64) return 3;
    for (long i = 0; i < 3 * m; ++i)
      if (std::scanf("%lf", &pts[i]) != 1) return 3;
    SelectResult R[6];
    Status s[6];
    long allocs;
    {
      NoAllocScope guard;
      Eigen::internal::set_is_malloc_allowed(false);
      linearise_points(lin, pts, m, H, xy, vis);
      make_weighted_rows(H, nullptr, m, U);
      const SelectProblem P{U, m, static_cast<Criterion>(crit)};
      for (int q = 0; q < 6; ++q) {
        SelectOptions o;
        o.threads = 1;
        o.direction = q == 4 ? 1 : -1;
        if (q == 1) o.starts = 2 | 4;
        Arena A{wd, sizeof(wd) / sizeof(double), 0, wi, sizeof(wi) / sizeof(std::int64_t), 0};
        R[q].idx = idx[q];
        switch (q) {
          case 0: s[q] = select_brute_force(P, k, o, A, R[q]); break;
          case 1: s[q] = select_exchange(P, k, o, A, R[q]); break;
          case 2: s[q] = select_optimal(P, k, o, A, R[q]); break;
          case 3: s[q] = select_relaxation(P, k, o, A, R[q]); break;
          case 4: s[q] = select_greedy(P, k, o, A, R[q]); break;
          default: {
            o.time_limit_s = 1e-12;
            s[q] = select_optimal(P, k, o, A, R[q]);
          }
        }
      }
      Eigen::internal::set_is_malloc_allowed(true);
      allocs = guard.allocations();
    }
    // multithreaded brute force (allocates only to start its threads)
    SelectResult Rm;
    std::int64_t im[64];
    Rm.idx = im;
    {
      const SelectProblem P{U, m, static_cast<Criterion>(crit)};
      SelectOptions o;
      o.threads = 2;
      Arena A{wd, sizeof(wd) / sizeof(double), 0, wi, sizeof(wi) / sizeof(std::int64_t), 0};
      select_brute_force(P, k, o, A, Rm);
    }
    // a capacity error, not a crash, when the workspace is too small
    Status cap;
    {
      const SelectProblem P{U, m, static_cast<Criterion>(crit)};
      SelectOptions o;
      Arena A{wd, 4, 0, wi, 4, 0};
      SelectResult Rc;
      std::int64_t ic[64];
      Rc.idx = ic;
      cap = select_optimal(P, k, o, A, Rc);
    }
    std::printf("problem %d allocations %ld capacity %d\n", t, allocs, static_cast<int>(cap));
    for (int q = 0; q < 6; ++q) {
      std::printf("result %d %d %.17g %.17g %ld", q, static_cast<int>(s[q]), R[q].phi, R[q].phi_lower,
                  static_cast<long>(R[q].nodes));
      for (long j = 0; j < k; ++j) std::printf(" %ld", static_cast<long>(R[q].idx[j]));
      std::printf("\n");
    }
    std::printf("result 6 %d %.17g %.17g 0\n", static_cast<int>(Rm.status), Rm.phi, Rm.phi_lower);
  }
  return 0;
}
