// Bindings for the convex hull (hullnav/hull.hpp).
#include <vector>

#include "common.hpp"
#include "hullnav/hull.hpp"

namespace hullnav::py {

namespace {

using AnyArr = nb::ndarray<nb::ro, nb::device::cpu>;

// Hull of an (n, 2) float64 array (any strides). Returns None when xy is not a float64 (n, 2)
// array, so the Python wrapper can convert and retry (keeping the fast path free of conversions).
nb::object hull_py(nb::handle obj, int method, std::int64_t k) {
  AnyArr a;
  if (!nb::try_cast(obj, a, false)) return nb::none();
  if (a.dtype() != nb::dtype<double>() || a.ndim() != 2 || a.shape(1) != 2) return nb::none();
  if (method < 0 || method > 2) throw InvalidInput("convex_hull: unknown method");
  const std::int64_t n = static_cast<std::int64_t>(a.shape(0));
  const HullMethod hm = static_cast<HullMethod>(method);
  const HullWorkspaceSize need = hull_workspace_size(n, hm, k);

  constexpr std::int64_t kSmall = 128;
  HullPoint small_pts[2 * kSmall + 2];
  std::int64_t small_ints[kSmall + 1];
  std::int64_t small_out[kSmall];
  thread_local std::vector<HullPoint> big_pts;
  thread_local std::vector<std::int64_t> big_ints, big_out;
  HullWorkspace ws;
  std::int64_t* out;
  if (n <= kSmall) {
    ws.points = small_pts;
    ws.n_points = 2 * kSmall + 2;
    ws.ints = small_ints;
    ws.n_ints = kSmall + 1;
    out = small_out;
  } else {
    if (static_cast<std::int64_t>(big_pts.size()) < need.points) big_pts.resize(need.points);
    if (static_cast<std::int64_t>(big_ints.size()) < need.ints + 1) big_ints.resize(need.ints + 1);
    if (static_cast<std::int64_t>(big_out.size()) < n) big_out.resize(n);
    ws.points = big_pts.data();
    ws.n_points = static_cast<std::int64_t>(big_pts.size());
    ws.ints = big_ints.data();
    ws.n_ints = static_cast<std::int64_t>(big_ints.size());
    out = big_out.data();
  }
  std::int64_t count = 0;
  const Status s = convex_hull(static_cast<const double*>(a.data()), n, hm, k, ws, out, count,
                               a.stride(0), a.stride(1));
  if (s == Status::invalid_input) {
    if (k == 0 || k < -1 || (k > 0 && hm != HullMethod::chan))
      throw InvalidInput("convex_hull: k must be a positive integer (method='chan' only) or None");
    throw InvalidInput("convex_hull: coordinates must be finite (found NaN or inf)");
  }
  check(s, "convex_hull");
  std::int64_t* d;
  auto res = new_array<std::int64_t>({static_cast<size_t>(count)}, d);
  for (std::int64_t j = 0; j < count; ++j) d[j] = out[j];
  return nb::cast(res, nb::rv_policy::move);
}

int orient_py(double ax, double ay, double bx, double by, double cx, double cy) {
  return orient2d(ax, ay, bx, by, cx, cy);
}

}  // namespace

void register_hull(nb::module_& m) {
  m.def("convex_hull", &hull_py, nb::arg("xy"), nb::arg("method") = 0, nb::arg("k") = -1,
        "Convex hull indices (int64, CCW) of an (n, 2) float64 array; None if xy is not one.");
  m.def("orient2d", &orient_py, "Exact sign of the orientation of (a, b, c): +1 CCW, -1 CW, 0.");
  m.def("orient2d_exact",
        [](double ax, double ay, double bx, double by, double cx, double cy) {
          return orient2d_exact(ax, ay, bx, by, cx, cy);
        },
        "orient2d without the floating-point filter (tests).");
}

}  // namespace hullnav::py
