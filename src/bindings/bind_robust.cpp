// Bindings for outlier rejection (cpp/include/hullnav/ransac.hpp): hullnav._core.reject_outliers.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "common.hpp"
#include "hullnav/ransac.hpp"
#include "model_glue.hpp"

namespace hullnav::py {

namespace {

const char* const kSettingNames[] = {"threshold_px", "confidence",    "min_iterations/max_iterations",
                                     "refine",       "lo_iterations", "min_inliers",
                                     "time_limit"};

struct PyRobust {
  std::string mask;  // m bytes, 1 for an inlier
  std::optional<PoseEx> pose;  // the consensus pose (refine > 0)
  PoseEx hypothesis;           // the best (locally optimised) minimal-sample hypothesis
  std::int64_t iterations, lo_runs, solutions, n_outside_domain, n_inliers, need;
  double rms_px, cost, seconds;
  std::string status;
};

PyRobust reject_outliers_py(const Camera& cam, CArr<double, 2> pts, CArr<double, 2> xy,
                            std::optional<CArr<double, 3>> point_cov, double threshold, double confidence,
                            std::int64_t min_iterations, std::int64_t max_iterations, int refine, int lo_iterations,
                            std::int64_t min_inliers, std::uint64_t seed, double time_limit) {
  const std::int64_t m = static_cast<std::int64_t>(pts.shape(0));
  if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
  if (xy.shape(0) != pts.shape(0) || xy.shape(1) != 2)
    throw InvalidInput("image_xy must have shape (m, 2) matching points (m = " + std::to_string(m) + ")");
  if (point_cov &&
      (static_cast<std::int64_t>(point_cov->shape(0)) != m || point_cov->shape(1) != 2 || point_cov->shape(2) != 2))
    throw InvalidInput("point_cov must have shape (" + std::to_string(m) + ", 2, 2)");
  RobustInput in;
  in.camera = cam;
  in.points = pts.data();
  in.image_xy = xy.data();
  in.point_cov = point_cov ? point_cov->data() : nullptr;
  in.m = m;
  RobustSettings set;
  set.threshold = threshold;
  set.confidence = confidence;
  set.min_iterations = min_iterations;
  set.max_iterations = max_iterations;
  set.refine = refine;
  set.lo_iterations = lo_iterations;
  set.min_inliers = min_inliers;
  set.seed = seed;
  set.time_limit_s = std::isinf(time_limit) && time_limit > 0 ? kNoTimeLimit : time_limit;
  const RobustWorkspaceSize sz = robust_workspace_size(m);
  std::vector<double> d(sz.doubles);
  std::vector<std::int64_t> iw(sz.ints);
  RobustWorkspace ws{d.data(), d.size(), iw.data(), iw.size()};
  std::vector<std::uint8_t> mask(m > 0 ? m : 1);
  RobustOutput out;
  out.mask = mask.data();
  Status s;
  {
    nb::gil_scoped_release release;
    s = reject_outliers(in, set, ws, out);
  }
  if (!usable(s)) {
    const std::string why = robust_reason_message(out.reason);
    switch (out.reason) {
      case RobustReason::bad_settings: {
        const std::int64_t w = out.reason_index;
        throw InvalidInput(std::string("invalid ") + (w >= 0 && w < 7 ? kSettingNames[w] : "setting"));
      }
      case RobustReason::not_finite:
      case RobustReason::bad_covariance:
        throw InvalidInput(why + (out.reason_index >= 0 ? " (row " + std::to_string(out.reason_index) + ")" : ""));
      case RobustReason::bad_camera: throw InvalidInput(why);
      case RobustReason::too_few_points:
        throw TooFewPoints("need at least 3 usable correspondences for P3P, got " +
                           std::to_string(m - out.n_outside_domain) + " of " + std::to_string(m) +
                           (out.n_outside_domain ? "; " + std::to_string(out.n_outside_domain) +
                                                       " outside the camera's invertible distortion domain (dropped "
                                                       "as outliers)"
                                                 : std::string()));
      case RobustReason::no_consensus: {
        char b[64];
        std::snprintf(b, sizeof b, "%g", threshold);
        throw TooFewPoints("no " + std::to_string(out.need) + " correspondences agree on a pose within " + b +
                           (point_cov ? " sigma" : " px") + " (" + std::to_string(out.iterations) +
                           " hypotheses drawn, " + std::to_string(m) + " correspondences" +
                           (out.n_outside_domain ? "; " + std::to_string(out.n_outside_domain) +
                                                       " outside the camera's invertible distortion domain (dropped "
                                                       "as outliers)"
                                                 : std::string()) +
                           ")");
      }
      default: raise(s, "reject_outliers");
    }
  }
  PyRobust r;
  r.mask.assign(reinterpret_cast<const char*>(mask.data()), static_cast<size_t>(m));
  if (out.has_pose) r.pose = make_pose(out.pose.t, out.pose.R, nullptr);
  r.hypothesis = make_pose(out.pose.t, out.pose.R, nullptr);
  r.iterations = out.iterations;
  r.lo_runs = out.lo_runs;
  r.solutions = out.solutions;
  r.n_outside_domain = out.n_outside_domain;
  r.n_inliers = out.n_inliers;
  r.need = out.need;
  r.rms_px = out.rms_px;
  r.cost = out.cost;
  r.seconds = out.seconds;
  r.status = s == Status::time_limit ? "time_limit" : "ok";
  return r;
}

}  // namespace

void register_robust(nb::module_& m) {
  nb::class_<PyRobust>(m, "RobustResult", "The raw result of the core's reject_outliers (private).")
      .def_prop_ro("mask", [](const PyRobust& r) { return nb::bytes(r.mask.data(), r.mask.size()); })
      .def_ro("pose", &PyRobust::pose)
      .def_ro("hypothesis", &PyRobust::hypothesis)
      .def_ro("iterations", &PyRobust::iterations)
      .def_ro("lo_runs", &PyRobust::lo_runs)
      .def_ro("solutions", &PyRobust::solutions)
      .def_ro("n_outside_domain", &PyRobust::n_outside_domain)
      .def_ro("n_inliers", &PyRobust::n_inliers)
      .def_ro("need", &PyRobust::need)
      .def_ro("rms_px", &PyRobust::rms_px)
      .def_ro("cost", &PyRobust::cost)
      .def_ro("seconds", &PyRobust::seconds)
      .def_ro("status", &PyRobust::status);
  m.def("reject_outliers", &reject_outliers_py, nb::arg("camera"), nb::arg("points"), nb::arg("image_xy"),
        nb::arg("point_cov") = nb::none(), nb::arg("threshold") = 3.0, nb::arg("confidence") = 0.999,
        nb::arg("min_iterations") = 50, nb::arg("max_iterations") = 5000, nb::arg("refine") = 5,
        nb::arg("lo_iterations") = 10, nb::arg("min_inliers") = 0, nb::arg("seed") = 0,
        nb::arg("time_limit") = INFINITY);
  m.def(
      "p3p",
      [](CArr<double, 2> bearings, CArr<double, 2> points) {
        if (bearings.shape(0) != 3 || bearings.shape(1) != 3 || points.shape(0) != 3 || points.shape(1) != 3)
          throw InvalidInput("p3p needs 3 bearings (3, 3) and 3 points (3, 3)");
        Vec3 y[3], X[3];
        for (int i = 0; i < 3; ++i) {
          y[i] = Vec3(bearings.data()[3 * i], bearings.data()[3 * i + 1], bearings.data()[3 * i + 2]);
          X[i] = Vec3(points.data()[3 * i], points.data()[3 * i + 1], points.data()[3 * i + 2]);
          if (!y[i].allFinite() || !X[i].allFinite()) throw InvalidInput("p3p: inputs must be finite");
          if (!(y[i].norm() > 0)) throw InvalidInput("p3p: a bearing is zero");
          y[i].normalize();
        }
        Mat3 R[4];
        Vec3 t[4];
        const int n = p3p(y, X, R, t);
        std::vector<std::pair<Mat3, Vec3>> out;
        for (int k = 0; k < n; ++k) out.emplace_back(R[k], t[k]);
        return out;
      },
      nb::arg("bearings"), nb::arg("points"),
      "P3P (Lambda Twist; ransac.hpp's minimal solver): 3 bearings and 3 target points -> up to 4 (R, t) "
      "with lambda_i b_i = R X_i + t. Private; for tests.");
}

}  // namespace hullnav::py
