// On-board profile test of the hull headers: compiled with -fno-exceptions -Werror and no Python.
// Reads point sets on stdin and prints each method's hull for Python to compare with the
// extension; checks that the hull path makes no heap allocation.
//
// stdin:  count of point sets, then per set:  n k  followed by n lines "x y" (k <= 0: no cap)
// stdout: per set:  "set <status...> <allocations>" then one line per method: "<name> i0 i1 ..."
#include <cstdio>
#include <vector>

#include "alloc_guard.hpp"
#include "hullnav/hull.hpp"

using namespace hullnav;

static void print(const char* name, const std::int64_t* v, std::int64_t c) {
  std::printf("%s", name);
  for (std::int64_t j = 0; j < c; ++j) std::printf(" %lld", static_cast<long long>(v[j]));
  std::printf("\n");
}

int main() {
  int sets;
  if (std::scanf("%d", &sets) != 1) return 3;
  for (int s = 0; s < sets; ++s) {
    long n, k;
    if (std::scanf("%ld %ld", &n, &k) != 2 || n < 0) return 3;
    std::vector<double> xy(2 * static_cast<size_t>(n) + 2);
    for (long i = 0; i < 2 * n; ++i)
      if (std::scanf("%lf", &xy[i]) != 1) return 3;
    const HullMethod methods[4] = {HullMethod::monotone, HullMethod::graham, HullMethod::chan, HullMethod::chan};
    const std::int64_t caps[4] = {-1, -1, -1, k > 0 ? k : -1};
    const char* names[4] = {"monotone", "graham", "chan", "chan_k"};
    // Workspaces sized by the API, allocated before the guarded region.
    std::vector<HullPoint> pts[4];
    std::vector<std::int64_t> ints[4], out[4];
    HullWorkspace ws[4];
    for (int m = 0; m < 4; ++m) {
      const HullWorkspaceSize need = hull_workspace_size(n, methods[m], caps[m]);
      pts[m].resize(need.points + 1);
      ints[m].resize(need.ints + 1);
      out[m].resize(n + 1);
      ws[m] = {pts[m].data(), need.points, ints[m].data(), need.ints};
    }
    std::int64_t count[4] = {0, 0, 0, 0};
    Status st[4];
    long allocs;
    {
      NoAllocScope guard;
      for (int m = 0; m < 4; ++m)
        st[m] = convex_hull(xy.data(), n, methods[m], caps[m], ws[m], out[m].data(), count[m]);
      allocs = guard.allocations();
    }
    // A too-small workspace is reported, not overrun.
    HullWorkspace tiny = ws[0];
    tiny.n_points = n > 0 ? 1 : 0;
    std::int64_t c2 = 0;
    const Status cap =
        n > 0 ? convex_hull(xy.data(), n, HullMethod::monotone, -1, tiny, out[0].data(), c2) : Status::capacity;
    std::printf("set %d %d %d %d %d %ld\n", static_cast<int>(st[0]), static_cast<int>(st[1]), static_cast<int>(st[2]),
                static_cast<int>(st[3]), static_cast<int>(cap), allocs);
    for (int m = 0; m < 4; ++m) print(names[m], out[m].data(), st[m] == Status::ok ? count[m] : 0);
  }
  // Exact predicate spot checks: values where the naive determinant gets the sign wrong or
  // overflows / underflows.
  const double t = 1e-300, big = 1e300;
  std::printf("orient %d %d %d %d %d\n", orient2d(0.5, 0.5, 12.0, 12.0, 24.0, 24.0),  // collinear: 0
              orient2d(0.5 + 0x1p-53, 0.5, 12.0, 12.0, 24.0, 24.0),  // naive gets 0
              orient2d(-big, -big, big, big, -big, big),  // overflow: +1
              orient2d(0.0, 0.0, t, 0.0, 0.0, 5e-324),  // underflow: +1
              orient2d(0.0, 0.0, 4.9e-324, 4.9e-324, 9.9e-324, 9.9e-324));  // subnormal line: 0
  return 0;
}
