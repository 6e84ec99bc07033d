// Bindings for the camera, the pose, projection, the Jacobian and DOP.
#include <nanobind/eigen/dense.h>

#include <Eigen/Geometry>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "common.hpp"
#include "hullnav/core.hpp"
#include "model_glue.hpp"

namespace hullnav::py {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

// Result of a single DOP evaluation.
struct DopResult {
  Dop dop;
  Mat6 cov;  // covariance: sigma^2 G (scalar sigma) or (H^T W H)^{-1} (per-point sigma)
  Mat6 G;    // (H^T W H)^{-1} with W = I (scalar sigma) or diag(1/sigma_i^2)
  bool weighted = false;
  double sigma = 1.0;
  std::int64_t n_points = 0;
  std::vector<std::int64_t> used;
};

struct DopBatch {
  std::int64_t B = 0, k = 0;
  std::vector<double> pdop, adop, gdop, G;
  std::vector<std::uint8_t> valid;
  double sigma = 1.0;
  bool weighted = false;
};


// One real number (Python or NumPy int/float; not bool, str, complex or None), else InvalidInput
// naming the argument: a camera built from bad values is an input error, not a TypeError.
double read_num(nb::handle h, const char* what) {
  double v = 0.0;
  if (h.is_none() || PyBool_Check(h.ptr()) || PyUnicode_Check(h.ptr()) || PyBytes_Check(h.ptr()) ||
      PyComplex_Check(h.ptr()) || !nb::try_cast(h, v))
    throw InvalidInput(std::string(what) + " must be a real number, got " + nb::repr(h).c_str());
  return v;
}

std::optional<double> read_opt_num(nb::handle h, const char* what) {
  if (h.is_none()) return std::nullopt;
  return read_num(h, what);
}

// Accept any sequence (list, tuple, numpy array) for small fixed-size inputs.
template <int N>
Eigen::Matrix<double, N, 1> read_vec(nb::handle h, const char* what) {
  std::vector<double> v;
  if (!nb::try_cast(h, v) || v.size() != N)
    throw InvalidInput(std::string(what) + ": expected " + std::to_string(N) + " numbers");
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out(i) = v[i];
  if (!out.allFinite()) throw InvalidInput(std::string(what) + ": values must be finite");
  return out;
}

Mat3 read_mat3(nb::handle h, const char* what) {
  std::vector<std::vector<double>> v;
  if (!nb::try_cast(h, v) || v.size() != 3 || v[0].size() != 3 || v[1].size() != 3 || v[2].size() != 3)
    throw InvalidInput(std::string(what) + ": expected a 3x3 matrix");
  Mat3 R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = v[i][j];
  return R;
}

void set_distortion(Camera& cam, const std::vector<double>& d, const char* who) {
  if (!(d.empty() || d.size() == 4 || d.size() == 5 || d.size() == 8))
    throw InvalidInput(std::string(who) + ": distortion must have 4, 5 or 8 coefficients "
                       "(k1, k2, p1, p2[, k3[, k4, k5, k6]]), got " + std::to_string(d.size()) +
                       " (thin-prism and tilt terms are not modelled)");
  for (double v : d)
    if (!std::isfinite(v)) throw InvalidInput(std::string(who) + ": distortion coefficients must be finite");
  for (int i = 0; i < 8; ++i) cam.dist[i] = i < static_cast<int>(d.size()) ? d[i] : 0.0;
}

NpF64 vec_to_np(const std::vector<double>& v, std::initializer_list<size_t> shape) {
  double* d;
  auto a = new_array<double>(shape, d);
  std::copy(v.begin(), v.end(), d);
  return a;
}

}  // namespace

void register_model(nb::module_& m) {
  nb::class_<Camera>(m, "Camera",
                     "Pinhole camera. Focal lengths in pixels; principal point (cx, cy) in pixels "
                     "from the image's top-left corner; width and height in pixels (0: unbounded).")
      .def(
          "__init__",
          [](Camera* c, nb::handle fx_, nb::handle fy_, nb::handle cx_, nb::handle cy_, nb::handle width_,
             nb::handle height_, nb::handle skew_, std::optional<std::vector<double>> distortion) {
            const double fx = read_num(fx_, "Camera: focal_px");
            const std::optional<double> fy = read_opt_num(fy_, "Camera: fy"), cx = read_opt_num(cx_, "Camera: cx"),
                                        cy = read_opt_num(cy_, "Camera: cy");
            const double width = read_num(width_, "Camera: width"), height = read_num(height_, "Camera: height");
            const double skew = read_num(skew_, "Camera: skew");
            Camera cam;
            cam.fx = fx;
            cam.fy = fy ? *fy : fx;
            cam.width = width;
            cam.height = height;
            cam.cx = cx ? *cx : 0.5 * width;
            cam.cy = cy ? *cy : 0.5 * height;
            cam.skew = skew;
            if (distortion) set_distortion(cam, *distortion, "Camera");
            if (!cam.valid())
              throw InvalidInput("Camera: focal lengths must be finite and > 0, image size finite and >= 0, "
                                 "skew and distortion finite");
            new (c) Camera(cam);
          },
          nb::arg("focal_px").none(), nb::arg("fy").none() = nb::none(), nb::arg("cx").none() = nb::none(),
          nb::arg("cy").none() = nb::none(), nb::arg("width").none() = 0.0, nb::arg("height").none() = 0.0,
          nb::arg("skew").none() = 0.0, nb::arg("distortion") = nb::none())
      .def_static(
          "from_opencv",
          [](nb::handle K_, nb::handle dist_, nb::handle size_) {
            const Mat3 K = read_mat3(K_, "Camera.from_opencv: K");
            if (!K.allFinite()) throw InvalidInput("Camera.from_opencv: K must be finite");
            if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0)
              throw InvalidInput("Camera.from_opencv: K must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]]");
            Camera cam;
            cam.fx = K(0, 0);
            cam.fy = K(1, 1);
            cam.skew = K(0, 1);
            cam.cx = K(0, 2);
            cam.cy = K(1, 2);
            std::vector<double> d;
            if (!dist_.is_none()) {
              std::vector<std::vector<double>> d2;
              if (nb::try_cast(dist_, d2)) {  // (1, n) or (n, 1) as OpenCV returns it
                for (auto& r : d2) d.insert(d.end(), r.begin(), r.end());
              } else if (!nb::try_cast(dist_, d)) {
                throw InvalidInput("Camera.from_opencv: dist must be a sequence of 4, 5 or 8 numbers (or None)");
              }
            }
            set_distortion(cam, d, "Camera.from_opencv");
            std::vector<double> sz;
            if (!nb::try_cast(size_, sz) || sz.size() != 2)
              throw InvalidInput("Camera.from_opencv: image_size must be (width, height) in pixels");
            cam.width = sz[0];
            cam.height = sz[1];
            if (!(cam.width > 0) || !(cam.height > 0))
              throw InvalidInput("Camera.from_opencv: image_size must be (width, height), both > 0");
            if (!cam.valid())
              throw InvalidInput("Camera.from_opencv: fx, fy must be finite and > 0, everything finite");
            return cam;
          },
          nb::arg("K"), nb::arg("dist").none(), nb::arg("image_size"),
          "Camera from OpenCV's intrinsics: K (3x3, [[fx, s, cx], [0, fy, cy], [0, 0, 1]]), the distortion "
          "vector (k1, k2, p1, p2[, k3[, k4, k5, k6]]) as cv2.calibrateCamera returns it (or None), and "
          "image_size (width, height) in pixels. Thin-prism and tilt terms are not modelled.")
      .def_ro("skew", &Camera::skew)
      .def_prop_ro("distortion", [](const Camera& c) {
        Eigen::Matrix<double, 8, 1> d;
        for (int i = 0; i < 8; ++i) d(i) = c.dist[i];
        return d;
      }, "OpenCV distortion coefficients (k1, k2, p1, p2, k3, k4, k5, k6).")
      .def_prop_ro("K", [](const Camera& c) {
        Mat3 K;
        K << c.fx, c.skew, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0;
        return K;
      }, "OpenCV's 3x3 camera matrix.")
      .def("to_opencv", [](const Camera& c) {
        Mat3 K;
        K << c.fx, c.skew, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0;
        const bool rational = c.dist[5] != 0.0 || c.dist[6] != 0.0 || c.dist[7] != 0.0;
        const size_t nd = rational ? 8 : 5;
        double* d;
        auto a = new_array<double>({nd}, d);
        for (size_t i = 0; i < nd; ++i) d[i] = c.dist[i];
        return nb::make_tuple(K, a, nb::make_tuple(c.width, c.height));
      }, "(K (3x3), dist (5 or 8: k1, k2, p1, p2, k3[, k4, k5, k6]), (width, height)) for cv2 functions.")
      .def_prop_ro("is_pinhole", [](const Camera& c) { return c.pinhole(); },
                   "True without skew and distortion (the paper's camera).")
      .def("undistort_points", [](const Camera& c, CArr<double, 2> xy) {
        if (xy.shape(1) != 2) throw InvalidInput("undistort_points: xy must have shape (n, 2)");
        const size_t n = xy.shape(0);
        double* o;
        auto a = new_array<double>({n, 2}, o);
        for (size_t i = 0; i < n; ++i)
          if (!c.undistort(xy.data()[2 * i], xy.data()[2 * i + 1], o[2 * i], o[2 * i + 1]))
            o[2 * i] = o[2 * i + 1] = NAN;
        return a;
      }, nb::arg("xy"), "Centred pixels (n, 2) -> normalised undistorted coordinates (x_c/z_c, y_c/z_c); "
                        "NaN where the distortion model cannot be inverted.")
      .def("distort_points", [](const Camera& c, CArr<double, 2> xn) {
        if (xn.shape(1) != 2) throw InvalidInput("distort_points: xn must have shape (n, 2)");
        const size_t n = xn.shape(0);
        double* o;
        auto a = new_array<double>({n, 2}, o);
        for (size_t i = 0; i < n; ++i) c.to_pixels(xn.data()[2 * i], xn.data()[2 * i + 1], o[2 * i], o[2 * i + 1]);
        return a;
      }, nb::arg("xn"), "Normalised coordinates (n, 2) -> centred pixels, through skew and distortion.")
      .def_static(
          "from_sensor",
          [](nb::handle focal_mm_, nb::handle pixel_um, nb::handle width_, nb::handle height_) {
            const double focal_mm = read_num(focal_mm_, "Camera.from_sensor: focal_length_mm");
            const double width = read_num(width_, "Camera.from_sensor: width");
            const double height = read_num(height_, "Camera.from_sensor: height");
            double px, py;
            std::vector<double> t;
            if (PyIndex_Check(pixel_um.ptr()) || PyFloat_Check(pixel_um.ptr()) || pixel_um.is_none() ||
                PyUnicode_Check(pixel_um.ptr()) || PyBool_Check(pixel_um.ptr())) {
              px = py = read_num(pixel_um, "Camera.from_sensor: pixel_size_um");
            } else if (nb::try_cast(pixel_um, t) && t.size() == 2) {
              px = t[0];
              py = t[1];
            } else if (double v = 0.0; !PyComplex_Check(pixel_um.ptr()) && nb::try_cast(pixel_um, v)) {
              px = py = v;  // a NumPy float scalar
            } else {
              throw InvalidInput(std::string("Camera.from_sensor: pixel_size_um must be a number or (px, py), got ") +
                                 nb::repr(pixel_um).c_str());
            }
            if (!(focal_mm > 0) || !(px > 0) || !(py > 0) || !std::isfinite(focal_mm) ||
                !std::isfinite(px) || !std::isfinite(py))
              throw InvalidInput("Camera.from_sensor: focal length and pixel size must be finite and > 0");
            if (!(width > 0) || !(height > 0) || !std::isfinite(width) || !std::isfinite(height))
              throw InvalidInput("Camera.from_sensor: image width and height must be finite and > 0");
            return Camera::from_sensor(focal_mm, px, py, width, height);
          },
          nb::arg("focal_length_mm").none(), nb::arg("pixel_size_um").none(), nb::arg("width").none(),
          nb::arg("height").none(),
          "Camera from sensor values: focal length (mm), pixel pitch (um, one value or (x, y)), "
          "image size (px). Principal point at the image centre.")
      .def_static("paper", &Camera::paper,
                  "The paper's Table 1 camera: 3.8 mm, 8.9 um x 8.9 um pixels, 1280 x 768.")
      .def_ro("fx", &Camera::fx)
      .def_ro("fy", &Camera::fy)
      .def_ro("cx", &Camera::cx)
      .def_ro("cy", &Camera::cy)
      .def_ro("width", &Camera::width)
      .def_ro("height", &Camera::height)
      .def_prop_ro("focal_px", [](const Camera& c) { return c.fx; })
      .def("__repr__", [](const Camera& c) {
        std::string r = "Camera(fx=" + fmt(c.fx) + ", fy=" + fmt(c.fy) + ", cx=" + fmt(c.cx) +
                        ", cy=" + fmt(c.cy) + ", width=" + fmt(c.width) + ", height=" + fmt(c.height);
        if (c.skew != 0.0) r += ", skew=" + fmt(c.skew);
        if (c.distorted()) {
          r += ", distortion=[";
          for (int i = 0; i < 8; ++i) r += (i ? ", " : "") + fmt(c.dist[i]);
          r += "]";
        }
        return r + ")";
      });

  nb::class_<PoseEx>(m, "Pose",
                     "Relative pose: position t (m) of the target origin in the camera frame and "
                     "the target-to-camera rotation (S^c = R S^t + t).")
      .def(
          "__init__",
          [](PoseEx* p, nb::handle position_, nb::handle rotation_) {
            const Vec3 position = read_vec<3>(position_, "Pose: position");
            const Mat3 rotation = read_mat3(rotation_, "Pose: rotation");
            if (!position.allFinite()) throw InvalidInput("Pose: position must be finite");
            if (!is_rotation(rotation))
              throw InvalidInput("Pose: rotation must be a proper rotation matrix (orthonormal, det +1)");
            new (p) PoseEx(make_pose(position, rotation, nullptr));
          },
          nb::arg("position"), nb::arg("rotation"))
      .def_static(
          "from_euler",
          [](nb::handle position_, nb::handle angles_) {
            const Vec3 position = read_vec<3>(position_, "Pose.from_euler: position");
            const Vec3 angles_deg = read_vec<3>(angles_, "Pose.from_euler: angles_deg");
            if (!position.allFinite()) throw InvalidInput("Pose.from_euler: position must be finite");
            if (!angles_deg.allFinite()) throw InvalidInput("Pose.from_euler: angles must be finite");
            const Vec3 a = angles_deg * kDeg;
            return make_pose(position, euler_paper(a(0), a(1), a(2)), &a);
          },
          nb::arg("position"), nb::arg("angles_deg"),
          "Pose from position (m) and the paper's Euler angles (phi, theta, psi) in degrees.")
      .def_static(
          "from_euler_rad",
          [](nb::handle position_, nb::handle angles_) {
            const Vec3 position = read_vec<3>(position_, "Pose.from_euler_rad: position");
            const Vec3 a = read_vec<3>(angles_, "Pose.from_euler_rad: angles_rad");
            if (!position.allFinite() || !a.allFinite()) throw InvalidInput("Pose.from_euler_rad: values must be finite");
            return make_pose(position, euler_paper(a(0), a(1), a(2)), &a);
          },
          nb::arg("position"), nb::arg("angles_rad"))
      .def_static(
          "from_matrix",
          [](nb::handle position_, nb::handle R_) {
            const Vec3 position = read_vec<3>(position_, "Pose.from_matrix: position");
            const Mat3 R = read_mat3(R_, "Pose.from_matrix: rotation");
            if (!position.allFinite()) throw InvalidInput("Pose.from_matrix: position must be finite");
            if (!is_rotation(R))
              throw InvalidInput("Pose.from_matrix: not a proper rotation matrix (orthonormal, det +1)");
            return make_pose(position, R, nullptr);
          },
          nb::arg("position"), nb::arg("rotation"))
      .def_static(
          "from_quaternion",
          [](nb::handle position_, nb::handle q_) {
            const Vec3 position = read_vec<3>(position_, "Pose.from_quaternion: position");
            const Eigen::Matrix<double, 4, 1> q = read_vec<4>(q_, "Pose.from_quaternion: quaternion");
            if (!position.allFinite()) throw InvalidInput("Pose.from_quaternion: position must be finite");
            Mat3 R;
            if (matrix_from_quaternion(q.data(), R) != Status::ok)
              throw InvalidInput("Pose.from_quaternion: need a finite unit quaternion (w, x, y, z)");
            return make_pose(position, R, nullptr);
          },
          nb::arg("position"), nb::arg("quaternion"),
          "Pose from position (m) and a unit quaternion (w, x, y, z), Hamilton convention, "
          "rotating target-frame vectors into the camera frame.")
      .def_prop_ro("position", [](const PoseEx& p) { return p.pose.t; })
      .def_prop_ro("rotation", [](const PoseEx& p) { return p.pose.R; })
      .def_prop_ro(
          "euler_rad",
          [](const PoseEx& p) -> std::optional<Vec3> {
            if (p.has_angles) return p.angles;
            return std::nullopt;
          },
          "The paper's (phi, theta, psi) in radians, or None at gimbal lock.")
      .def_prop_ro(
          "euler_deg",
          [](const PoseEx& p) -> std::optional<Vec3> {
            if (p.has_angles) return Vec3(p.angles / kDeg);
            return std::nullopt;
          })
      .def_prop_ro("quaternion", [](const PoseEx& p) {
        Eigen::Quaterniond q(p.pose.R);
        q.normalize();
        if (q.w() < 0) q.coeffs() = -q.coeffs();
        return Eigen::Matrix<double, 4, 1>(q.w(), q.x(), q.y(), q.z());
      }, "Unit quaternion (w, x, y, z) with w >= 0.")
      .def("__repr__", [](const PoseEx& p) {
        std::string s = "Pose(position=[" + fmt(p.pose.t(0)) + ", " + fmt(p.pose.t(1)) + ", " +
                        fmt(p.pose.t(2)) + "]";
        if (p.has_angles)
          s += ", euler_deg=[" + fmt(p.angles(0) / kDeg) + ", " + fmt(p.angles(1) / kDeg) + ", " +
               fmt(p.angles(2) / kDeg) + "]";
        return s + ")";
      });

  m.def(
      "project",
      [](const Camera& cam, const PoseEx& pose, CArr<double, 2> pts) {
        Linearizer lin;
        check(Linearizer::make_for_projection(cam, pose.pose, lin), "pose");
        const size_t n = pts.shape(0);
        if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
        double* xy;
        std::uint8_t* vis;
        auto axy = new_array<double>({n, 2}, xy);
        auto av = new_array<std::uint8_t>({n}, vis);
        project_points(lin, pts.data(), static_cast<std::int64_t>(n), xy, vis);
        return nb::make_tuple(axy, av);
      },
      nb::arg("camera"), nb::arg("pose"), nb::arg("points"),
      "Project points (no attitude chart involved): returns (xy (m,2) centred pixels, visibility (m,) uint8).");

  m.def(
      "linearise",
      [](const Camera& cam, const PoseEx& pose, CArr<double, 2> pts, int attitude) {
        Linearizer lin;
        make_linearizer(cam, pose, attitude, lin);
        const size_t n = pts.shape(0);
        if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
        double *H, *xy;
        std::uint8_t* vis;
        auto aH = new_array<double>({n, 2, 6}, H);
        auto axy = new_array<double>({n, 2}, xy);
        auto av = new_array<std::uint8_t>({n}, vis);
        linearise_points(lin, pts.data(), static_cast<std::int64_t>(n), H, xy, vis);
        return nb::make_tuple(aH, axy, av);
      },
      nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("attitude") = 0,
      "Project and linearise points: returns (H (m,2,6), xy (m,2), visibility (m,) uint8 with "
      "0 visible, 1 outside the image, 2 behind the camera, 3 not finite).");

  nb::class_<DopResult>(m, "Dop",
                        "Dilution of precision of one point set. pdop in m/px, adop in rad/px.")
      .def_prop_ro("pdop", [](const DopResult& r) { return r.dop.pdop; })
      .def_prop_ro("adop", [](const DopResult& r) { return r.dop.adop; })
      .def_prop_ro("gdop", [](const DopResult& r) { return r.dop.gdop; })
      .def_prop_ro("rcond", [](const DopResult& r) { return r.dop.rcond; },
                   "Reciprocal condition estimate of the Jacobi-scaled information matrix.")
      .def_prop_ro("covariance", [](const DopResult& r) { return r.cov; },
                   "6x6 covariance of (t, attitude): sigma^2 G, or (H^T W H)^-1 for per-point sigma.")
      .def_prop_ro("G", [](const DopResult& r) { return r.G; }, "(H^T W H)^-1 (W = I for scalar sigma).")
      .def_prop_ro("position_sigma", [](const DopResult& r) {
        return std::sqrt(r.cov(0, 0) + r.cov(1, 1) + r.cov(2, 2));
      }, "sqrt of the position block's trace of the covariance, metres.")
      .def_prop_ro("attitude_sigma", [](const DopResult& r) {
        return std::sqrt(r.cov(3, 3) + r.cov(4, 4) + r.cov(5, 5));
      }, "sqrt of the attitude block's trace of the covariance, radians.")
      .def_ro("weighted", &DopResult::weighted)
      .def_ro("n_points", &DopResult::n_points)
      .def_prop_ro("n_used", [](const DopResult& r) { return (std::int64_t)r.used.size(); })
      .def_prop_ro("indices", [](const DopResult& r) {
        std::int64_t* d;
        auto a = new_array<std::int64_t>({r.used.size()}, d);
        std::copy(r.used.begin(), r.used.end(), d);
        return a;
      }, nb::rv_policy::move, "Indices of the points used.")
      .def("__repr__", [](const DopResult& r) {
        return "Dop(pdop=" + fmt(r.dop.pdop) + ", adop=" + fmt(r.dop.adop) + ", gdop=" +
               fmt(r.dop.gdop) + ", n_used=" + std::to_string(r.used.size()) + ")";
      });

  m.def(
      "dop",
      [](const Camera& cam, const PoseEx& pose, CArr<double, 2> pts,
         std::optional<CArr<std::int64_t, 1>> subset, double sigma,
         std::optional<CArr<double, 1>> sigmas, int attitude, bool only_visible) {
        Linearizer lin;
        make_linearizer(cam, pose, attitude, lin);
        const std::int64_t m = static_cast<std::int64_t>(pts.shape(0));
        if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
        if (sigmas && static_cast<std::int64_t>(sigmas->shape(0)) != m)
          throw InvalidInput("sigma_px: need one value per point (" + std::to_string(m) + ")");
        if (!sigmas && !(sigma > 0 && std::isfinite(sigma)))
          throw InvalidInput("sigma_px must be finite and > 0");
        DopResult r;
        r.n_points = m;
        r.sigma = sigma;
        r.weighted = sigmas.has_value();
        Selected sel;
        gather(lin, pts, subset ? subset->data() : nullptr,
               subset ? static_cast<std::int64_t>(subset->shape(0)) : -1, only_visible,
               sigmas ? sigmas->data() : nullptr, sel);
        r.used = std::move(sel.used);
        const std::int64_t k = static_cast<std::int64_t>(r.used.size());
        Status s = dop_of_subset(sel.H.data(), sel.w.empty() ? nullptr : sel.w.data(), nullptr, k, k,
                                 r.dop, r.G);
        if (s == Status::too_few_points)
          throw TooFewPoints("need at least 4 usable points for a pose, got " + std::to_string(k));
        check(s, "DOP");
        r.cov = r.weighted ? r.G : Mat6(sigma * sigma * r.G);
        return r;
      },
      nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("subset") = nb::none(),
      nb::arg("sigma") = 1.0, nb::arg("sigmas") = nb::none(), nb::arg("attitude") = 0,
      nb::arg("only_visible") = false);

  nb::class_<DopBatch>(m, "DopBatch", "DOP of B subsets of size k (arrays of shape (B,)).")
      .def_prop_ro("pdop", [](const DopBatch& b) { return vec_to_np(b.pdop, {(size_t)b.B}); }, nb::rv_policy::move)
      .def_prop_ro("adop", [](const DopBatch& b) { return vec_to_np(b.adop, {(size_t)b.B}); }, nb::rv_policy::move)
      .def_prop_ro("gdop", [](const DopBatch& b) { return vec_to_np(b.gdop, {(size_t)b.B}); }, nb::rv_policy::move)
      .def_prop_ro("covariance", [](const DopBatch& b) {
        std::vector<double> c(b.G);
        if (!b.weighted)
          for (double& x : c) x *= b.sigma * b.sigma;
        return vec_to_np(c, {(size_t)b.B, 6, 6});
      }, nb::rv_policy::move)
      .def_prop_ro("valid", [](const DopBatch& b) {
        bool* d;
        auto a = new_array<bool>({(size_t)b.B}, d);
        for (std::int64_t i = 0; i < b.B; ++i) d[i] = b.valid[i] != 0;
        return a;
      }, nb::rv_policy::move)
      .def("__len__", [](const DopBatch& b) { return b.B; })
      .def("__repr__", [](const DopBatch& b) {
        return "DopBatch(B=" + std::to_string(b.B) + ", k=" + std::to_string(b.k) + ")";
      });

  m.def(
      "dop_batch",
      [](const Camera& cam, const PoseEx& pose, CArr<double, 2> pts, CArr<std::int64_t, 2> subsets,
         double sigma, std::optional<CArr<double, 1>> sigmas, int attitude, bool mask_errors) {
        Linearizer lin;
        make_linearizer(cam, pose, attitude, lin);
        const std::int64_t m = static_cast<std::int64_t>(pts.shape(0));
        if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
        if (sigmas && static_cast<std::int64_t>(sigmas->shape(0)) != m)
          throw InvalidInput("sigma_px: need one value per point (" + std::to_string(m) + ")");
        if (!sigmas && !(sigma > 0 && std::isfinite(sigma)))
          throw InvalidInput("sigma_px must be finite and > 0");
        Selected all;
        gather(lin, pts, nullptr, -1, /*only_visible=*/true, sigmas ? sigmas->data() : nullptr, all,
               /*require_all=*/false);
        // all.slot[i]: position of point i in all.H, or -1 when point i is not usable.
        DopBatch b;
        b.B = static_cast<std::int64_t>(subsets.shape(0));
        b.k = static_cast<std::int64_t>(subsets.shape(1));
        b.sigma = sigma;
        b.weighted = sigmas.has_value();
        b.pdop.assign(b.B, NAN);
        b.adop.assign(b.B, NAN);
        b.gdop.assign(b.B, NAN);
        b.G.assign(36 * b.B, NAN);
        b.valid.assign(b.B, 0);
        const std::int64_t* S = subsets.data();
        std::vector<std::int64_t> idx(b.k);
        const std::int64_t nused = static_cast<std::int64_t>(all.used.size());
        {
          nb::gil_scoped_release release;
          for (std::int64_t r = 0; r < b.B; ++r) {
            Status s = Status::ok;
            std::string why;
            for (std::int64_t j = 0; j < b.k && s == Status::ok; ++j) {
              const std::int64_t i = S[r * b.k + j];
              if (i < 0 || i >= m) { s = Status::invalid_input; why = "index " + std::to_string(i) + " out of range"; break; }
              if (all.slot[i] < 0) { s = Status::behind_camera; why = "point " + std::to_string(i) + " " + visibility_name(all.vis[i]); break; }
              idx[j] = all.slot[i];
              for (std::int64_t q = 0; q < j; ++q)
                if (idx[q] == idx[j]) { s = Status::invalid_input; why = "duplicate index " + std::to_string(i); }
            }
            Dop d;
            Mat6 G;
            if (s == Status::ok) {
              s = dop_of_subset(all.H.data(), all.w.empty() ? nullptr : all.w.data(), idx.data(), b.k,
                                nused, d, G);
              if (s != Status::ok) why = "";
            }
            if (s != Status::ok) {
              if (mask_errors) continue;
              nb::gil_scoped_acquire acquire;
              if (s == Status::behind_camera) throw VisibilityErr("subset row " + std::to_string(r) + ": " + why);
              raise(s, "subset row " + std::to_string(r) + (why.empty() ? "" : " (" + why + ")"));
            }
            b.pdop[r] = d.pdop;
            b.adop[r] = d.adop;
            b.gdop[r] = d.gdop;
            std::copy(G.data(), G.data() + 36, b.G.begin() + 36 * r);
            b.valid[r] = 1;
          }
        }
        return b;
      },
      nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("subsets"),
      nb::arg("sigma") = 1.0, nb::arg("sigmas") = nb::none(), nb::arg("attitude") = 0,
      nb::arg("mask_errors") = false);
}

}  // namespace hullnav::py
