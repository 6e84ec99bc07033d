// Bindings for the convex hull (hullnav/hull.hpp).
//
// hullnav.convex_hull is this function itself (no Python wrapper), and it reads and creates NumPy
// arrays through NumPy's C API: a hull of ten points takes a few hundred nanoseconds, so the
// per-call overhead of a Python layer and of nb::ndarray export would dominate it.
#include <cstring>
#include <vector>

#include "common.hpp"
#include "hullnav/hull.hpp"

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

namespace hullnav::py {

namespace {

bool numpy_ready() {
  static const bool ok = [] {
    if (_import_array() < 0) throw nb::python_error();
    return true;
  }();
  return ok;
}

HullMethod parse_method(nb::handle method) {
  const char* s = nullptr;
  if (PyUnicode_Check(method.ptr())) s = PyUnicode_AsUTF8(method.ptr());
  if (s) {
    if (std::strcmp(s, "monotone") == 0) return HullMethod::monotone;
    if (std::strcmp(s, "graham") == 0) return HullMethod::graham;
    if (std::strcmp(s, "chan") == 0) return HullMethod::chan;
  }
  PyErr_Clear();
  throw InvalidInput("convex_hull: method must be one of monotone, graham, chan; got " +
                     std::string(nb::repr(method).c_str()));
}

std::int64_t parse_k(nb::handle k, HullMethod m) {
  if (k.is_none()) return -1;
  if (PyBool_Check(k.ptr()) || !PyIndex_Check(k.ptr()))
    throw InvalidInput("convex_hull: k must be a positive integer or None, got " + std::string(nb::repr(k).c_str()));
  nb::object idx = nb::steal(PyNumber_Index(k.ptr()));
  if (!idx.is_valid()) throw nb::python_error();
  int overflow = 0;
  long long v = PyLong_AsLongLongAndOverflow(idx.ptr(), &overflow);
  if (overflow > 0) v = (1LL << 62);
  if (overflow < 0 || v < 1)
    throw InvalidInput("convex_hull: k must be a positive integer or None, got " + std::string(nb::repr(k).c_str()));
  if (m != HullMethod::chan)
    throw InvalidInput("convex_hull: k (a cap on the vertex count) applies to method='chan' only");
  return static_cast<std::int64_t>(v);
}

// A native-byte-order float64 (n, 2) array with 8-byte-aligned strides, or a converted copy (owned
// by `keep`; NumPy converts byte order and refuses complex and object data: only safe casts).
PyArrayObject* as_xy(nb::handle obj, nb::object& keep) {
  if (PyArray_CheckExact(obj.ptr())) {
    PyArrayObject* a = reinterpret_cast<PyArrayObject*>(obj.ptr());
    // Native byte order too: a '>f8' array has type NPY_DOUBLE but its bytes read as garbage.
    if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 2 && PyArray_DIM(a, 1) == 2 && PyArray_ISNOTSWAPPED(a) &&
        PyArray_ISALIGNED(a) && PyArray_STRIDE(a, 0) % 8 == 0 && PyArray_STRIDE(a, 1) % 8 == 0)
      return a;
  }
  PyObject* c = PyArray_FromAny(obj.ptr(), PyArray_DescrFromType(NPY_DOUBLE), 0, 0, NPY_ARRAY_CARRAY_RO, nullptr);
  if (!c) {
    std::string why;
    {
      nb::python_error e;  // fetches and clears the NumPy error
      why = nb::borrow<nb::str>(nb::str(e.value())).c_str();
    }
    throw InvalidInput("convex_hull: xy must be an (n, 2) array of numbers (" + why + ")");
  }
  keep = nb::steal(c);
  PyArrayObject* a = reinterpret_cast<PyArrayObject*>(c);
  if (PyArray_NDIM(a) == 1 && PyArray_DIM(a, 0) == 0) {
    npy_intp dims[2] = {0, 2};
    keep = nb::steal(PyArray_SimpleNew(2, dims, NPY_DOUBLE));
    return reinterpret_cast<PyArrayObject*>(keep.ptr());
  }
  if (PyArray_NDIM(a) != 2 || PyArray_DIM(a, 1) != 2) {
    std::string shape = "(";
    for (int i = 0; i < PyArray_NDIM(a); ++i) shape += (i ? ", " : "") + std::to_string(PyArray_DIM(a, i));
    if (PyArray_NDIM(a) == 1) shape += ",";
    throw InvalidInput("convex_hull: xy must have shape (n, 2), got " + shape + ")");
  }
  return a;
}

nb::object hull_py(nb::handle xy, nb::handle method, nb::handle k_, nb::handle tol_) {
  numpy_ready();
  const HullMethod hm = parse_method(method);
  const std::int64_t k = parse_k(k_, hm);
  double tol = 0.0;
  if (!tol_.is_none()) {
    if (PyBool_Check(tol_.ptr()) ||
        !(PyFloat_Check(tol_.ptr()) || PyIndex_Check(tol_.ptr()) || PyNumber_Check(tol_.ptr())))
      throw InvalidInput("convex_hull: tol_px must be a number >= 0, got " + std::string(nb::repr(tol_).c_str()));
    tol = PyFloat_AsDouble(tol_.ptr());
    if (tol == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      throw InvalidInput("convex_hull: tol_px must be a number >= 0, got " + std::string(nb::repr(tol_).c_str()));
    }
    if (!(tol >= 0.0) || !std::isfinite(tol))
      throw InvalidInput("convex_hull: tol_px must be finite and >= 0, got " + std::string(nb::repr(tol_).c_str()));
    if (tol > 0.0 && k > 0)
      throw InvalidInput("convex_hull: tol_px applies to the full hull, not to the capped wrap (k)");
  }
  nb::object keep;
  PyArrayObject* a = as_xy(xy, keep);
  const std::int64_t n = static_cast<std::int64_t>(PyArray_DIM(a, 0));
  const HullWorkspaceSize need = hull_workspace_size(n, hm, k);

  constexpr std::int64_t kSmall = 64;
  HullPoint small_pts[2 * kSmall + 2];
  std::int64_t small_ints[kSmall + 1];
  // Medium sizes reuse per-thread buffers; very large ones get buffers freed after the call, so
  // a single huge hull does not pin its workspace for the life of the thread.
  constexpr std::int64_t kKeep = std::int64_t{1} << 17;
  static thread_local std::vector<HullPoint> keep_pts;
  static thread_local std::vector<std::int64_t> keep_ints, keep_out;
  std::vector<HullPoint> tmp_pts;
  std::vector<std::int64_t> tmp_ints, tmp_out;
  const bool reuse = n <= kKeep;
  std::vector<HullPoint>& big_pts = reuse ? keep_pts : tmp_pts;
  std::vector<std::int64_t>& big_ints = reuse ? keep_ints : tmp_ints;
  std::vector<std::int64_t>& big_out = reuse ? keep_out : tmp_out;
  HullWorkspace ws;
  if (need.points <= 2 * kSmall + 2 && need.ints <= kSmall + 1) {
    ws = {small_pts, 2 * kSmall + 2, small_ints, kSmall + 1};
  } else {
    if (static_cast<std::int64_t>(big_pts.size()) < need.points) big_pts.resize(need.points);
    if (static_cast<std::int64_t>(big_ints.size()) < need.ints + 1) big_ints.resize(need.ints + 1);
    ws = {big_pts.data(), static_cast<std::int64_t>(big_pts.size()), big_ints.data(),
          static_cast<std::int64_t>(big_ints.size())};
  }
  std::int64_t small_out[kSmall];
  std::int64_t* out = small_out;
  if (n > kSmall) {
    if (static_cast<std::int64_t>(big_out.size()) < n) big_out.resize(n);
    out = big_out.data();
  }
  std::int64_t count = 0;
  const Status s = convex_hull(static_cast<const double*>(PyArray_DATA(a)), n, hm, k, ws, out, count,
                               PyArray_STRIDE(a, 0) / 8, PyArray_STRIDE(a, 1) / 8);
  if (s == Status::invalid_input) throw InvalidInput("convex_hull: coordinates must be finite (found NaN or inf)");
  check(s, "convex_hull");
  if (tol > 0.0)
    check(simplify_hull(static_cast<const double*>(PyArray_DATA(a)), out, count, tol, PyArray_STRIDE(a, 0) / 8,
                        PyArray_STRIDE(a, 1) / 8),
          "convex_hull");
  npy_intp dim = static_cast<npy_intp>(count);
  nb::object res = nb::steal(PyArray_SimpleNew(1, &dim, NPY_INT64));
  if (!res.is_valid()) throw nb::python_error();
  std::memcpy(PyArray_DATA(reinterpret_cast<PyArrayObject*>(res.ptr())), out,
              static_cast<size_t>(count) * sizeof(std::int64_t));
  return res;
}

// hullnav.convex_hull's doc string (numpydoc: the API reference is built from it).
constexpr const char* kConvexHullDoc = R"(Strict convex hull of planar points, counter-clockwise.

Defined answers for every input: points on an edge are not vertices; coincident points count once
(the smallest index); all points collinear give the two end points; one or two distinct points give
those points; no points give an empty array. Orientation tests are exact.

Parameters
----------
xy : array_like, shape (n, 2)
    The points: real numbers (converted to float64 where needed; complex data is refused).
method : {"monotone", "graham", "chan"}, optional
    "monotone" (Andrew's monotone chain, the default and fastest), "graham" (Graham's scan as the
    paper describes it) or "chan" (Chan's algorithm; with `k`, the paper's two-stage variant:
    groups of at most k points, Graham's scan in each, then a wrap over the group hulls from the
    lowest-x point that stops after k vertices).
k : int, optional
    Stop after k vertices (``method="chan"`` only).
tol_px : float, optional
    Drop vertices within tol_px of the line through their two neighbours, repeated round the
    polygon until none is (at least 3 vertices are kept; docs/hull.md "Tolerance"); for noisy
    measured points, where nearly collinear edge points otherwise become vertices. Default None
    (0): the strict exact hull, as the exact predicates decide it (a geometric primitive; the
    selection engine's hull, ``select(method="hull")``, also drops vertices within 1e-12 of the
    coordinate scale of their neighbours' line -- rounding, not geometry). A tolerance > 0 drops
    vertices within max(tol_px, that rounding level). Not with `k`.

Returns
-------
numpy.ndarray of int64, shape (h,)
    Indices into `xy` of the hull's vertices, counter-clockwise, starting at the vertex with the
    lowest x (then the lowest y).

Raises
------
InvalidInputError
    NaN or inf coordinates, a bad shape, an unknown method, a bad `k` or `tol_px`.
)";

}  // namespace

void register_hull(nb::module_& m) {
  m.def("convex_hull", &hull_py, nb::arg("xy").none(), nb::arg("method").none() = "monotone",
        nb::arg("k").none() = nb::none(), nb::arg("tol_px").none() = nb::none(), kConvexHullDoc);
  m.def(
      "orient2d",
      [](double ax, double ay, double bx, double by, double cx, double cy) { return orient2d(ax, ay, bx, by, cx, cy); },
      "Exact sign of the orientation of (a, b, c): +1 counter-clockwise, -1 clockwise, 0 collinear.");
  m.def(
      "orient2d_exact",
      [](double ax, double ay, double bx, double by, double cx, double cy) {
        return orient2d_exact(ax, ay, bx, by, cx, cy);
      },
      "orient2d without the floating-point filter (tests).");
}

}  // namespace hullnav::py
