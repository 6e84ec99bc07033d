// Bindings for pose estimation (cpp/include/hullnav/estimate.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <vector>

#include "common.hpp"
#include "hullnav/estimate.hpp"
#include "model_glue.hpp"

namespace hullnav::py {

namespace {
struct PyEstimate {
  PoseEx pose;
  Mat6 covariance;
  double rms, cost;
  int iterations;
  bool converged;
};

PyEstimate to_py(const Estimate& e, double sigma, bool weighted) {
  PyEstimate r;
  r.pose = make_pose(e.pose.t, e.pose.R, nullptr);
  r.covariance = weighted ? e.G : Mat6(sigma * sigma * e.G);
  r.rms = e.rms;
  r.cost = e.cost;
  r.iterations = e.iterations;
  r.converged = e.converged;
  return r;
}
}  // namespace

void register_estimate(nb::module_& m) {
  nb::class_<PyEstimate>(m, "PoseEstimate", "A pose estimated from 2-D/3-D correspondences.")
      .def_ro("pose", &PyEstimate::pose)
      .def_prop_ro("covariance", [](const PyEstimate& e) { return e.covariance; },
                   "6x6 covariance of (t, attitude) at the solution: sigma^2 (H^T H)^-1 (or (H^T W H)^-1 for per-point sigma).")
      .def_ro("reprojection_rms", &PyEstimate::rms, "RMS reprojection residual over all coordinates, px.")
      .def_ro("cost", &PyEstimate::cost)
      .def_ro("iterations", &PyEstimate::iterations)
      .def_ro("converged", &PyEstimate::converged)
      .def("__repr__", [](const PyEstimate& e) {
        return "PoseEstimate(position=[" + std::to_string(e.pose.pose.t(0)) + ", " + std::to_string(e.pose.pose.t(1)) +
               ", " + std::to_string(e.pose.pose.t(2)) + "], rms=" + std::to_string(e.rms) +
               " px, iterations=" + std::to_string(e.iterations) + ")";
      });

  m.def(
      "estimate_pose",
      [](const Camera& cam, CArr<double, 2> pts, CArr<double, 2> xy, std::optional<PoseEx> initial, double sigma,
         std::optional<CArr<double, 1>> sigmas, int attitude, bool both, int max_iterations) {
        const std::int64_t n = static_cast<std::int64_t>(pts.shape(0));
        if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
        if (xy.shape(0) != pts.shape(0) || xy.shape(1) != 2)
          throw InvalidInput("image_xy must have shape (m, 2) matching points (m = " + std::to_string(n) + ")");
        if (n < 4) throw TooFewPoints("pose estimation needs at least 4 correspondences, got " + std::to_string(n));
        if (!cam.valid()) throw InvalidInput("invalid camera");
        std::vector<double> w;
        if (sigmas) {
          if (static_cast<std::int64_t>(sigmas->shape(0)) != n) throw InvalidInput("sigma_px: need one value per point");
          w.resize(n);
          for (std::int64_t i = 0; i < n; ++i) {
            const double s = sigmas->data()[i];
            if (!(s > 0) || !std::isfinite(s)) throw InvalidInput("sigma_px must be finite and > 0");
            w[i] = 1.0 / (s * s);
          }
        } else if (!(sigma > 0) || !std::isfinite(sigma)) {
          throw InvalidInput("sigma_px must be finite and > 0");
        }
        EstimateOptions opt;
        opt.max_iterations = max_iterations;
        opt.covariance_chart = attitude == 0 ? Attitude::euler_paper : Attitude::rotvec_camera;
        Estimate best, second;
        if (initial) best.pose = initial->pose;
        std::vector<double> work(4 * n + 4);
        Status s;
        {
          nb::gil_scoped_release release;
          s = estimate_pose(cam, pts.data(), xy.data(), w.empty() ? nullptr : w.data(), n, initial.has_value(), opt,
                            best, both ? &second : nullptr, work.data());
        }
        if (s == Status::too_few_points)
          throw TooFewPoints("a general (non-coplanar) target needs at least 6 correspondences without an initial pose; "
                             "got " + std::to_string(n) + " (pass initial=...)");
        if (s == Status::not_converged)
          throw NotConverged("pose estimation did not converge in " + std::to_string(max_iterations) + " iterations");
        if (s == Status::behind_camera)
          throw Degenerate("pose estimation failed: no pose with every point in front of the camera fits these "
                           "correspondences (near-degenerate geometry or inconsistent matches)");
        check(s, "pose estimation");
        std::vector<PyEstimate> out;
        out.push_back(to_py(best, sigma, sigmas.has_value()));
        if (both && second.iterations >= 0 && second.converged) out.push_back(to_py(second, sigma, sigmas.has_value()));
        return out;
      },
      nb::arg("camera"), nb::arg("points"), nb::arg("image_xy"), nb::arg("initial") = nb::none(),
      nb::arg("sigma") = 1.0, nb::arg("sigmas") = nb::none(), nb::arg("attitude") = 0, nb::arg("both") = false,
      nb::arg("max_iterations") = 50);
}

}  // namespace hullnav::py
