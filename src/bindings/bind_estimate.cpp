// Bindings for pose estimation (cpp/include/hullnav/estimate.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Eigenvalues>

#include "common.hpp"
#include "hullnav/estimate.hpp"
#include "model_glue.hpp"

namespace hullnav::py {

namespace {
std::string fmt_g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

struct PyEstimate {
  PoseEx pose;
  Mat6 covariance;                             // the pixel-noise part: sigma^2 (H^T H)^-1 or (H^T W H)^-1
  Mat6 covariance_calibration = Mat6::Zero();  // the calibration part (set by the caller; zero by default)
  double rms, cost;
  int iterations;
  bool converged;
  std::string chart;
  int candidate;
  double rms_ratio;   // reprojection RMS / stated sigma (weighted: RMS of the whitened residuals)
  bool fit_ok;        // rms_ratio <= kFitRatio
  std::int64_t n_points;
};

// A pose whose reprojection RMS is this many times the stated sigma is flagged (fit_ok = False).
// For Gaussian noise the whitened RMS over 2m coordinates is about sqrt((2m - 6) / 2m) < 1, and
// above 3 only with negligible probability for m >= 4; anything above is an inconsistent model:
// wrong camera, wrong pixel convention, wrong matches, or a wrong sigma.
constexpr double kFitRatio = 3.0;

PyEstimate to_py(const Estimate& e, double sigma, bool weighted, std::int64_t m) {
  PyEstimate r;
  r.pose = make_pose(e.pose.t, e.pose.R, nullptr);
  r.covariance = weighted ? e.G : Mat6(sigma * sigma * e.G);
  r.rms = e.rms;
  r.cost = e.cost;
  r.iterations = e.iterations;
  r.converged = e.converged;
  r.chart = e.chart == Attitude::euler_paper ? "euler" : "rotvec";
  r.candidate = e.candidate;
  r.n_points = m;
  r.rms_ratio = weighted ? std::sqrt(e.cost / (2.0 * double(m))) : e.rms / sigma;
  r.fit_ok = r.rms_ratio <= kFitRatio;
  return r;
}

// A calibration covariance as the caller gives it: 6x6, finite, symmetric (to 1e-9 relative) and positive
// semi-definite (to rounding); stored symmetrised.
Mat6 check_calibration_covariance(const Mat6& C) {
  if (!C.allFinite()) throw InvalidInput("covariance_calibration must be finite (6x6)");
  const double scale = C.cwiseAbs().maxCoeff();
  if ((C - C.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    throw InvalidInput("covariance_calibration must be symmetric (6x6)");
  const Mat6 S = 0.5 * (C + C.transpose());
  Eigen::SelfAdjointEigenSolver<Mat6> es(S, Eigen::EigenvaluesOnly);
  if (es.eigenvalues()(0) < -1e-12 * scale) throw InvalidInput("covariance_calibration must be positive semi-definite");
  return S;
}

std::vector<PyEstimate> estimate_pose_py(const Camera& cam, CArr<double, 2> pts, CArr<double, 2> xy,
                                         std::optional<PoseEx> initial, double sigma,
                                         std::optional<CArr<double, 1>> sigmas, int attitude, bool both,
                                         int max_iterations, std::optional<CArr<double, 3>> point_cov) {
  const std::int64_t n = static_cast<std::int64_t>(pts.shape(0));
  if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
  if (xy.shape(0) != pts.shape(0) || xy.shape(1) != 2)
    throw InvalidInput("image_xy must have shape (m, 2) matching points (m = " + std::to_string(n) + ")");
  if (n < (initial ? 3 : 4))
    throw TooFewPoints("pose estimation needs at least 4 correspondences (3 with an initial pose), got " +
                       std::to_string(n));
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
  PointNoise noise{w.empty() ? nullptr : w.data(), nullptr};
  if (point_cov) {
    if (static_cast<std::int64_t>(point_cov->shape(0)) != n || point_cov->shape(1) != 2 || point_cov->shape(2) != 2)
      throw InvalidInput("point_cov must have shape (" + std::to_string(n) + ", 2, 2)");
    if (sigmas) throw InvalidInput("give sigma_px or point_cov, not both");
    for (std::int64_t i = 0; i < n; ++i) {
      double L[3];
      if (!point_cov_factor(point_cov->data() + 4 * i, L))
        throw InvalidInput(
            "point_cov must be finite, symmetric and positive definite (eigenvalues in [1e-12, 1e12] px^2); bad at "
            "point " +
            std::to_string(i));
    }
    noise.cov = point_cov->data();
  }
  const bool weighted = sigmas.has_value() || point_cov.has_value();
  EstimateOptions opt;
  opt.max_iterations = max_iterations;
  opt.covariance_chart = attitude == 0 ? Attitude::euler_paper : Attitude::rotvec_camera;
  Estimate best, second;
  if (initial) best.pose = initial->pose;
  std::vector<double> work(4 * n + 4);
  Status s;
  {
    nb::gil_scoped_release release;
    s = estimate_pose(cam, pts.data(), xy.data(), noise, n, initial.has_value(), opt, best, both ? &second : nullptr,
                      work.data());
  }
  if (s == Status::too_few_points)
    throw TooFewPoints(
        "a general (non-coplanar) target needs at least 6 correspondences without an initial pose; "
        "got " +
        std::to_string(n) + " (pass initial=...)");
  if (s == Status::not_converged)
    throw NotConverged("pose estimation did not converge in " + std::to_string(max_iterations) + " iterations");
  if (s == Status::behind_camera)
    throw Degenerate(
        "pose estimation failed: no pose with every point in front of the camera fits these "
        "correspondences (near-degenerate geometry or inconsistent matches)");
  check(s, "pose estimation");
  std::vector<PyEstimate> out;
  out.push_back(to_py(best, sigma, weighted, n));
  if (both && second.iterations >= 0 && second.converged) out.push_back(to_py(second, sigma, weighted, n));
  return out;
}

void register_pose_estimate(nb::module_& m) {
  nb::class_<PyEstimate>(m, "PoseEstimate",
                         "A pose estimated from 2-D/3-D correspondences (returned by :func:`hullnav.estimate_pose`).")
      .def_ro("pose", &PyEstimate::pose, "The estimated :class:`Pose`.")
      .def_prop_ro(
          "covariance", [](const PyEstimate& e) { return Mat6(e.covariance + e.covariance_calibration); },
          "6x6 covariance of (t, attitude) at the solution: covariance_pixels + covariance_calibration.")
      .def_prop_ro(
          "covariance_pixels", [](const PyEstimate& e) { return e.covariance; },
          "The pixel-noise part of the covariance: sigma^2 (H^T H)^-1, or (H^T W H)^-1 for per-point sigma "
          "(W = diag(1/sigma_i^2)) or per-point covariances (W = blockdiag(C_i^-1)).")
      .def_prop_rw(
          "covariance_calibration", [](const PyEstimate& e) { return e.covariance_calibration; },
          [](PyEstimate& e, const Mat6& C) { e.covariance_calibration = check_calibration_covariance(C); },
          "The calibration part of the covariance (6x6, in covariance_attitude's chart): zeros unless set; "
          "assign a symmetric positive semi-definite 6x6 array (e.g. from hullnav.core.calibration).")
      .def("__copy__", [](const PyEstimate& e) { return PyEstimate(e); })
      .def(
          "__deepcopy__", [](const PyEstimate& e, nb::handle) { return PyEstimate(e); }, nb::arg("memo"))
      .def_ro("reprojection_rms", &PyEstimate::rms, "RMS reprojection residual over all coordinates, px.")
      .def_ro("cost", &PyEstimate::cost,
              "Sum of squared reprojection residuals at the solution, px^2 (weighted by 1/sigma_i^2 for "
              "per-point sigma).")
      .def_ro("iterations", &PyEstimate::iterations, "Levenberg-Marquardt iterations run.")
      .def_ro("converged", &PyEstimate::converged, "True when the refinement converged within max_iterations.")
      .def_ro("covariance_attitude", &PyEstimate::chart,
              "The attitude chart of the covariance: the requested one, or 'rotvec' where the Euler chart is "
              "singular at the solution (gimbal lock).")
      .def_ro("candidate", &PyEstimate::candidate,
              "Which start won: 4 SQPnP, 5 its planar mirror, 6 another SQPnP minimum; the fallbacks 0 "
              "DLT/homography, 1 its planar mirror, 2 plane-fit homography, 3 its mirror; -1 the initial pose.")
      .def_ro("rms_ratio", &PyEstimate::rms_ratio,
              "reprojection RMS / sigma_px (per-point sigma: RMS of the whitened residuals); about 1 for a "
              "consistent fit.")
      .def_ro("fit_ok", &PyEstimate::fit_ok,
              "False when rms_ratio > 3: the pose does not fit the correspondences at the stated sigma "
              "(wrong camera or pixel convention, mismatches, or sigma too small). Never a plain success.")
      .def_prop_ro(
          "ok", [](const PyEstimate& e) { return e.converged && e.fit_ok; }, "converged and fit_ok.")
      .def_prop_ro(
          "warning",
          [](const PyEstimate& e) -> std::string {
            if (e.fit_ok) return "";
            return "reprojection RMS " + fmt_g(e.rms) + " px is " + fmt_g(e.rms_ratio) +
                   " x the stated sigma: the pose does not fit (check the camera, pixels='opencv' vs 'centered', "
                   "the matches, sigma_px)";
          },
          "Why the fit is poor (the PoorFitWarning text), or '' when fit_ok.")
      .def("__repr__", [](const PyEstimate& e) {
        return "PoseEstimate(position=[" + std::to_string(e.pose.pose.t(0)) + ", " + std::to_string(e.pose.pose.t(1)) +
               ", " + std::to_string(e.pose.pose.t(2)) + "], rms=" + std::to_string(e.rms) +
               " px, iterations=" + std::to_string(e.iterations) + (e.fit_ok ? "" : ", POOR FIT") + ")";
      });
}

}  // namespace

void register_estimate(nb::module_& m) {
  register_pose_estimate(m);
  m.def("estimate_pose", &estimate_pose_py, nb::arg("camera"), nb::arg("points"), nb::arg("image_xy"),
        nb::arg("initial") = nb::none(), nb::arg("sigma") = 1.0, nb::arg("sigmas") = nb::none(),
        nb::arg("attitude") = 0, nb::arg("both") = false, nb::arg("max_iterations") = 50,
        nb::arg("point_cov") = nb::none());
}

}  // namespace hullnav::py
