// Bindings for the camera, the pose, projection, the Jacobian and DOP.
#include <nanobind/eigen/dense.h>

#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <Eigen/Geometry>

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
    throw InvalidInput(std::string(who) +
                       ": distortion must have 4, 5 or 8 coefficients "
                       "(k1, k2, p1, p2[, k3[, k4, k5, k6]]), got " +
                       std::to_string(d.size()) + " (thin-prism and tilt terms are not modelled)");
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

// ---------------------------------------------------------------------------- doc strings
// numpydoc sections (the API reference is built from them); kept out of the registration
// functions so that each of those reads as the list of what it binds.
namespace doc {

constexpr const char* camera = R"(Pinhole camera with optional skew and OpenCV distortion.

Parameters
----------
focal_px : float
    Focal length along x (fx), pixels.
fy : float, optional
    Focal length along y, pixels (default: `focal_px`).
cx, cy : float, optional
    Principal point, pixels from the image's top-left corner (default: the image centre).
width, height : float, optional
    Image size in pixels; 0 (the default) means unbounded: every point in front is visible.
skew : float, optional
    Skew coefficient s of OpenCV's K (default 0).
distortion : sequence of float, optional
    OpenCV distortion coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6]]): 4, 5 or 8 values.

Raises
------
InvalidInputError
    A value that is not a finite real number, a focal length <= 0, a negative image size or a
    distortion vector of another length.

Notes
-----
``Camera.from_sensor``, ``Camera.from_opencv``, ``Camera.paper`` and ``hullnav.read_camera`` build
one from other descriptions.
)";

constexpr const char* from_opencv = R"(Camera from OpenCV's intrinsics.

Parameters
----------
K : array_like, shape (3, 3)
    The camera matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]``.
dist : array_like or None
    The distortion vector (k1, k2, p1, p2[, k3[, k4, k5, k6]]) as ``cv2.calibrateCamera`` returns
    it ((n,), (1, n) or (n, 1)), or None for none. Thin-prism and tilt terms are not modelled.
image_size : tuple of float
    The image size (width, height) in pixels, both > 0.

Returns
-------
Camera

Raises
------
InvalidInputError
    K not of that form or not finite, a distortion vector of another length, a bad image size.
)";

constexpr const char* to_opencv = R"(The camera in OpenCV's terms, for cv2 functions.

Returns
-------
K : numpy.ndarray, shape (3, 3)
    The camera matrix.
dist : numpy.ndarray, shape (5,) or (8,)
    The distortion coefficients (k1, k2, p1, p2, k3[, k4, k5, k6]); 8 values only when a rational term is non-zero.
image_size : tuple of float
    The image size (width, height) in pixels.
)";

constexpr const char* undistort_points = R"(Centred pixels to normalised undistorted coordinates.

Parameters
----------
xy : numpy.ndarray, shape (n, 2)
    Image points in pixels from the principal point (C-contiguous float64).

Returns
-------
numpy.ndarray, shape (n, 2)
    The coordinates (x_c / z_c, y_c / z_c); NaN where the distortion model cannot be inverted.
)";

constexpr const char* undistortion_jacobian = R"(The Jacobian of undistort_points: d(normalised) / d(centred pixels).

The inverse of the projection's 2x2 Jacobian d(centred pixels) / d(normalised) (skew and distortion)
at each point's undistorted position; a covariance C of a distorted image point maps to J C J^T in
normalised coordinates.

Parameters
----------
xy : numpy.ndarray, shape (n, 2)
    Image points in pixels from the principal point (C-contiguous float64).

Returns
-------
numpy.ndarray, shape (n, 2, 2)
    J per point (row-major: d x_n / d x, d x_n / d y; d y_n / d x, d y_n / d y); NaN where the
    point lies outside the distortion model's invertible domain.
)";

constexpr const char* distort_points = R"(Normalised coordinates to centred pixels, through skew and distortion.

Parameters
----------
xn : numpy.ndarray, shape (n, 2)
    Normalised coordinates (x_c / z_c, y_c / z_c) (C-contiguous float64).

Returns
-------
numpy.ndarray, shape (n, 2)
    Pixels from the principal point.
)";

constexpr const char* from_sensor = R"(Camera from sensor values, with the principal point at the image centre.

Parameters
----------
focal_length_mm : float
    Focal length, millimetres.
pixel_size_um : float or tuple of float
    Pixel pitch in micrometres: one value, or (x, y).
width, height : float
    Image size, pixels.

Returns
-------
Camera

Raises
------
InvalidInputError
    A value that is not finite and > 0.
)";

constexpr const char* paper = R"(The paper's Table 1 camera: 3.8 mm, 8.9 um x 8.9 um pixels, 1280 x 768.

Returns
-------
Camera
)";

constexpr const char* pose = R"(Relative pose of the target in the camera frame.

Position t (m) of the target origin in the camera frame and the target-to-camera rotation R, so a
target point maps as S^c = R S^t + t. Build one with :meth:`Pose.from_matrix`,
:meth:`Pose.from_euler` or :meth:`Pose.from_quaternion`; calling ``Pose(position, rotation)``
directly is deprecated (it is :meth:`Pose.from_matrix`).
)";

constexpr const char* from_matrix = R"(Pose from a position and a rotation matrix.

Parameters
----------
position : array_like, shape (3,)
    Position t, metres: the target origin in the camera frame.
rotation : array_like, shape (3, 3)
    Rotation R, target to camera (orthonormal, det +1).

Returns
-------
Pose

Raises
------
InvalidInputError
    Values that are not finite, or R not a proper rotation matrix.
)";

constexpr const char* from_euler = R"(Pose from a position and the paper's Euler angles (phi, theta, psi).

The angles are a 3-2-1 sequence of frame rotations, R = R1(phi) R2(theta) R3(psi) (docs/model.md).

Parameters
----------
position : array_like, shape (3,)
    Position t, metres: the target origin in the camera frame.
angles : array_like, shape (3,)
    The angles (phi, theta, psi), in degrees or radians as `degrees` says.
degrees : bool, optional
    True: `angles` are degrees; False: radians (scipy's ``Rotation.from_euler`` convention).
    Not giving it reads degrees and emits a DeprecationWarning: the default becomes False
    (radians) in the next release.
angles_deg : array_like, shape (3,), optional
    Deprecated keyword for `angles` in degrees (``degrees=True``).

Returns
-------
Pose

Raises
------
InvalidInputError
    Values that are not 3 finite numbers.
)";

constexpr const char* from_euler_rad = R"(Deprecated: use ``Pose.from_euler(position, angles, degrees=False)``.

Parameters
----------
position : array_like, shape (3,)
    Position t, metres.
angles_rad : array_like, shape (3,)
    The angles (phi, theta, psi), radians.

Returns
-------
Pose
)";

constexpr const char* from_quaternion = R"(Pose from a position and a unit quaternion.

Parameters
----------
position : array_like, shape (3,)
    Position t, metres: the target origin in the camera frame.
quaternion : array_like, shape (4,)
    The quaternion (w, x, y, z), Hamilton convention, rotating target-frame vectors into the camera frame.

Returns
-------
Pose

Raises
------
InvalidInputError
    Values that are not finite, or not a unit quaternion.
)";

constexpr const char* dop = R"(Dilution of precision of one point set.

Returned by :func:`hullnav.dop`. With G = (H^T W H)^-1: ``pdop`` = sqrt(tr G_pos) in m/px,
``adop`` = sqrt(tr G_att) in rad/px, ``gdop`` = sqrt(tr G) (docs/model.md).
)";

constexpr const char* dop_batch = R"(DOP of B subsets of size k.

Returned by :func:`hullnav.dop` for a (B, k) `subset`; each attribute is an array over the B rows.
)";

}  // namespace doc

// A DeprecationWarning attributed to the Python line that made the call (stack level 1 from a C++
// function is its caller); raises if the warning filters turn it into an error.
void deprecated(const char* message) {
  if (PyErr_WarnEx(PyExc_DeprecationWarning, message, 1) < 0) throw nb::python_error();
}

Mat3 camera_matrix(const Camera& c) {
  Mat3 K;
  K << c.fx, c.skew, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0;
  return K;
}

// ------------------------------------------------------------------------------------ Camera

void camera_init(Camera* c, nb::handle fx_, nb::handle fy_, nb::handle cx_, nb::handle cy_, nb::handle width_,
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
    throw InvalidInput(
        "Camera: focal lengths must be finite and > 0, image size finite and >= 0, "
        "skew and distortion finite");
  new (c) Camera(cam);
}

Camera camera_from_opencv(nb::handle K_, nb::handle dist_, nb::handle size_) {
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
  if (!cam.valid()) throw InvalidInput("Camera.from_opencv: fx, fy must be finite and > 0, everything finite");
  return cam;
}

Camera camera_from_sensor(nb::handle focal_mm_, nb::handle pixel_um, nb::handle width_, nb::handle height_) {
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
  if (!(focal_mm > 0) || !(px > 0) || !(py > 0) || !std::isfinite(focal_mm) || !std::isfinite(px) || !std::isfinite(py))
    throw InvalidInput("Camera.from_sensor: focal length and pixel size must be finite and > 0");
  if (!(width > 0) || !(height > 0) || !std::isfinite(width) || !std::isfinite(height))
    throw InvalidInput("Camera.from_sensor: image width and height must be finite and > 0");
  return Camera::from_sensor(focal_mm, px, py, width, height);
}

nb::tuple camera_to_opencv(const Camera& c) {
  const bool rational = c.dist[5] != 0.0 || c.dist[6] != 0.0 || c.dist[7] != 0.0;
  const size_t nd = rational ? 8 : 5;
  double* d;
  auto a = new_array<double>({nd}, d);
  for (size_t i = 0; i < nd; ++i) d[i] = c.dist[i];
  return nb::make_tuple(camera_matrix(c), a, nb::make_tuple(c.width, c.height));
}

NpF64 camera_undistort(const Camera& c, CArr<double, 2> xy) {
  if (xy.shape(1) != 2) throw InvalidInput("undistort_points: xy must have shape (n, 2)");
  const size_t n = xy.shape(0);
  double* o;
  auto a = new_array<double>({n, 2}, o);
  for (size_t i = 0; i < n; ++i)
    if (!c.undistort(xy.data()[2 * i], xy.data()[2 * i + 1], o[2 * i], o[2 * i + 1])) o[2 * i] = o[2 * i + 1] = NAN;
  return a;
}

NpF64 camera_distort(const Camera& c, CArr<double, 2> xn) {
  if (xn.shape(1) != 2) throw InvalidInput("distort_points: xn must have shape (n, 2)");
  const size_t n = xn.shape(0);
  double* o;
  auto a = new_array<double>({n, 2}, o);
  for (size_t i = 0; i < n; ++i) c.to_pixels(xn.data()[2 * i], xn.data()[2 * i + 1], o[2 * i], o[2 * i + 1]);
  return a;
}

// d(normalised undistorted)/d(centred pixels) at each image point: the inverse of to_pixels' Jacobian
// at the undistorted point (NaN where the point is outside the invertible domain).
NpF64 camera_undistort_jacobian(const Camera& c, CArr<double, 2> xy) {
  if (xy.shape(1) != 2) throw InvalidInput("undistortion_jacobian: xy must have shape (n, 2)");
  const size_t n = xy.shape(0);
  double* o;
  auto a = new_array<double>({n, 2, 2}, o);
  for (size_t i = 0; i < n; ++i) {
    double xn, yn, x, y, D[4];
    double* J = o + 4 * i;
    if (!c.undistort(xy.data()[2 * i], xy.data()[2 * i + 1], xn, yn)) {
      for (int j = 0; j < 4; ++j) J[j] = NAN;
      continue;
    }
    c.to_pixels(xn, yn, x, y, D);
    const double det = D[0] * D[3] - D[1] * D[2];
    J[0] = D[3] / det;
    J[1] = -D[1] / det;
    J[2] = -D[2] / det;
    J[3] = D[0] / det;
  }
  return a;
}

std::string camera_repr(const Camera& c) {
  std::string r = "Camera(fx=" + fmt(c.fx) + ", fy=" + fmt(c.fy) + ", cx=" + fmt(c.cx) + ", cy=" + fmt(c.cy) +
                  ", width=" + fmt(c.width) + ", height=" + fmt(c.height);
  if (c.skew != 0.0) r += ", skew=" + fmt(c.skew);
  if (c.distorted()) {
    r += ", distortion=[";
    for (int i = 0; i < 8; ++i) r += (i ? ", " : "") + fmt(c.dist[i]);
    r += "]";
  }
  return r + ")";
}

// -------------------------------------------------------------------------------------- Pose

PoseEx pose_from_matrix(nb::handle position_, nb::handle R_) {
  const Vec3 position = read_vec<3>(position_, "Pose.from_matrix: position");
  const Mat3 R = read_mat3(R_, "Pose.from_matrix: rotation");
  if (!position.allFinite()) throw InvalidInput("Pose.from_matrix: position must be finite");
  if (!is_rotation(R)) throw InvalidInput("Pose.from_matrix: not a proper rotation matrix (orthonormal, det +1)");
  return make_pose(position, R, nullptr);
}

// Pose(position, rotation): deprecated; the same as Pose.from_matrix (with its own messages).
void pose_init(PoseEx* p, nb::handle position_, nb::handle rotation_) {
  deprecated(
      "hullnav.Pose(position, rotation) is deprecated and will be removed in the next release; "
      "use hullnav.Pose.from_matrix(position, rotation)");
  const Vec3 position = read_vec<3>(position_, "Pose: position");
  const Mat3 rotation = read_mat3(rotation_, "Pose: rotation");
  if (!position.allFinite()) throw InvalidInput("Pose: position must be finite");
  if (!is_rotation(rotation))
    throw InvalidInput("Pose: rotation must be a proper rotation matrix (orthonormal, det +1)");
  new (p) PoseEx(make_pose(position, rotation, nullptr));
}

PoseEx euler_pose(const Vec3& position, const Vec3& a) {
  return make_pose(position, euler_paper(a(0), a(1), a(2)), &a);
}

// Pose.from_euler(position, angles, degrees=None, *, angles_deg=None).  degrees=None keeps the old
// meaning (degrees) for one release with a DeprecationWarning; angles_deg= is the old keyword.
PoseEx pose_from_euler(nb::handle position_, nb::handle angles_, std::optional<bool> degrees, nb::handle old_) {
  if (!old_.is_none()) {
    if (!angles_.is_none()) throw InvalidInput("Pose.from_euler: give angles or angles_deg, not both");
    if (degrees && !*degrees)
      throw InvalidInput("Pose.from_euler: angles_deg= are degrees; degrees=False contradicts it");
    deprecated(
        "Pose.from_euler(position, angles_deg=...) is deprecated; use "
        "Pose.from_euler(position, angles, degrees=True)");
    angles_ = old_;
    degrees = true;
  }
  if (angles_.is_none()) throw InvalidInput("Pose.from_euler: angles are required");
  const Vec3 position = read_vec<3>(position_, "Pose.from_euler: position");
  const Vec3 angles = read_vec<3>(angles_, "Pose.from_euler: angles");
  if (!position.allFinite()) throw InvalidInput("Pose.from_euler: position must be finite");
  if (!angles.allFinite()) throw InvalidInput("Pose.from_euler: angles must be finite");
  if (!degrees) {
    deprecated(
        "Pose.from_euler(position, angles) without degrees= reads the angles in degrees in this release; "
        "the default becomes degrees=False (radians, as scipy's Rotation.from_euler) in the next: "
        "pass degrees=True to keep degrees");
    degrees = true;
  }
  return euler_pose(position, *degrees ? Vec3(angles * kDeg) : angles);
}

PoseEx pose_from_euler_rad(nb::handle position_, nb::handle angles_) {
  deprecated(
      "Pose.from_euler_rad(position, angles) is deprecated and will be removed in the next release; "
      "use Pose.from_euler(position, angles, degrees=False)");
  const Vec3 position = read_vec<3>(position_, "Pose.from_euler_rad: position");
  const Vec3 a = read_vec<3>(angles_, "Pose.from_euler_rad: angles_rad");
  if (!position.allFinite() || !a.allFinite()) throw InvalidInput("Pose.from_euler_rad: values must be finite");
  return euler_pose(position, a);
}

PoseEx pose_from_quaternion(nb::handle position_, nb::handle q_) {
  const Vec3 position = read_vec<3>(position_, "Pose.from_quaternion: position");
  const Eigen::Matrix<double, 4, 1> q = read_vec<4>(q_, "Pose.from_quaternion: quaternion");
  if (!position.allFinite()) throw InvalidInput("Pose.from_quaternion: position must be finite");
  Mat3 R;
  if (matrix_from_quaternion(q.data(), R) != Status::ok)
    throw InvalidInput("Pose.from_quaternion: need a finite unit quaternion (w, x, y, z)");
  return make_pose(position, R, nullptr);
}

Eigen::Matrix<double, 4, 1> pose_quaternion(const PoseEx& p) {
  Eigen::Quaterniond q(p.pose.R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return Eigen::Matrix<double, 4, 1>(q.w(), q.x(), q.y(), q.z());
}

std::string pose_repr(const PoseEx& p) {
  std::string s = "Pose(position=[" + fmt(p.pose.t(0)) + ", " + fmt(p.pose.t(1)) + ", " + fmt(p.pose.t(2)) + "]";
  if (p.has_angles)
    s += ", euler_deg=[" + fmt(p.angles(0) / kDeg) + ", " + fmt(p.angles(1) / kDeg) + ", " + fmt(p.angles(2) / kDeg) +
         "]";
  return s + ")";
}

// ------------------------------------------------------------------- projection and Jacobian

nb::tuple project_py(const Camera& cam, const PoseEx& pose, CArr<double, 2> pts) {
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
}

nb::tuple linearise_py(const Camera& cam, const PoseEx& pose, CArr<double, 2> pts, int attitude) {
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
}

// ------------------------------------------------------------------------------------- DOP

using OptCov = std::optional<CArr<double, 3>>;  // per-point covariances, (m, 2, 2)

// The checks dop and dop_batch share: points (m, 3) and one sigma or one per point, or covariances.
std::int64_t check_dop_inputs(const CArr<double, 2>& pts, double sigma, const std::optional<CArr<double, 1>>& sigmas,
                              const OptCov& cov) {
  const std::int64_t m = static_cast<std::int64_t>(pts.shape(0));
  if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
  if (sigmas && static_cast<std::int64_t>(sigmas->shape(0)) != m)
    throw InvalidInput("sigma_px: need one value per point (" + std::to_string(m) + ")");
  if (!sigmas && !(sigma > 0 && std::isfinite(sigma))) throw InvalidInput("sigma_px must be finite and > 0");
  if (cov && (static_cast<std::int64_t>(cov->shape(0)) != m || cov->shape(1) != 2 || cov->shape(2) != 2))
    throw InvalidInput("point_cov must have shape (" + std::to_string(m) + ", 2, 2)");
  if (cov && sigmas) throw InvalidInput("give sigma_px or point_cov, not both");
  return m;
}

// The used points' DOP: weighted by sigma (sel.w) or whitened by their covariances (sel.cov).
Status dop_of_selected(const Selected& sel, const std::int64_t* idx, std::int64_t k, std::int64_t n, Dop& d, Mat6& G) {
  if (!sel.cov.empty()) return dop_of_subset_cov(sel.H.data(), sel.cov.data(), idx, k, n, d, G);
  return dop_of_subset(sel.H.data(), sel.w.empty() ? nullptr : sel.w.data(), idx, k, n, d, G);
}

DopResult dop_py(const Camera& cam, const PoseEx& pose, CArr<double, 2> pts,
                 std::optional<CArr<std::int64_t, 1>> subset, double sigma, std::optional<CArr<double, 1>> sigmas,
                 int attitude, bool only_visible, OptCov cov) {
  Linearizer lin;
  make_linearizer(cam, pose, attitude, lin);
  const std::int64_t m = check_dop_inputs(pts, sigma, sigmas, cov);
  DopResult r;
  r.n_points = m;
  r.sigma = sigma;
  r.weighted = sigmas.has_value() || cov.has_value();
  Selected sel;
  gather(lin, pts, subset ? subset->data() : nullptr, subset ? static_cast<std::int64_t>(subset->shape(0)) : -1,
         only_visible, sigmas ? sigmas->data() : nullptr, sel, true, cov ? cov->data() : nullptr);
  r.used = std::move(sel.used);
  const std::int64_t k = static_cast<std::int64_t>(r.used.size());
  Status s = dop_of_selected(sel, nullptr, k, k, r.dop, r.G);
  if (s == Status::too_few_points)
    throw TooFewPoints("need at least 4 usable points for a pose, got " + std::to_string(k));
  check(s, "DOP");
  r.cov = r.weighted ? r.G : Mat6(sigma * sigma * r.G);
  return r;
}

// Row r of a batch: the rows of `all` its subset uses (idx), or the status and why not.
Status batch_row_indices(const Selected& all, const std::int64_t* row, std::int64_t k, std::int64_t m,
                         std::vector<std::int64_t>& idx, std::string& why) {
  for (std::int64_t j = 0; j < k; ++j) {
    const std::int64_t i = row[j];
    if (i < 0 || i >= m) {
      why = "index " + std::to_string(i) + " out of range";
      return Status::invalid_input;
    }
    if (all.slot[i] < 0) {
      why = "point " + std::to_string(i) + " " + visibility_name(all.vis[i]);
      return Status::behind_camera;
    }
    idx[j] = all.slot[i];
    for (std::int64_t q = 0; q < j; ++q)
      if (idx[q] == idx[j]) {
        why = "duplicate index " + std::to_string(i);
        return Status::invalid_input;  // (the reason names the first duplicate)
      }
  }
  return Status::ok;
}

DopBatch dop_batch_py(const Camera& cam, const PoseEx& pose, CArr<double, 2> pts, CArr<std::int64_t, 2> subsets,
                      double sigma, std::optional<CArr<double, 1>> sigmas, int attitude, bool mask_errors, OptCov cov) {
  Linearizer lin;
  make_linearizer(cam, pose, attitude, lin);
  const std::int64_t m = check_dop_inputs(pts, sigma, sigmas, cov);
  Selected all;
  gather(lin, pts, nullptr, -1, /*only_visible=*/true, sigmas ? sigmas->data() : nullptr, all,
         /*require_all=*/false, cov ? cov->data() : nullptr);
  // all.slot[i]: position of point i in all.H, or -1 when point i is not usable.
  DopBatch b;
  b.B = static_cast<std::int64_t>(subsets.shape(0));
  b.k = static_cast<std::int64_t>(subsets.shape(1));
  b.sigma = sigma;
  b.weighted = sigmas.has_value() || cov.has_value();
  b.pdop.assign(b.B, NAN);
  b.adop.assign(b.B, NAN);
  b.gdop.assign(b.B, NAN);
  b.G.assign(36 * b.B, NAN);
  b.valid.assign(b.B, 0);
  const std::int64_t* S = subsets.data();
  std::vector<std::int64_t> idx(b.k);
  const std::int64_t nused = static_cast<std::int64_t>(all.used.size());
  nb::gil_scoped_release release;
  for (std::int64_t r = 0; r < b.B; ++r) {
    std::string why;
    Status s = batch_row_indices(all, S + r * b.k, b.k, m, idx, why);
    Dop d;
    Mat6 G;
    if (s == Status::ok) {
      s = dop_of_selected(all, idx.data(), b.k, nused, d, G);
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
  return b;
}

void register_camera(nb::module_& m) {
  nb::class_<Camera>(m, "Camera", doc::camera)
      .def("__init__", &camera_init, nb::arg("focal_px").none(), nb::arg("fy").none() = nb::none(),
           nb::arg("cx").none() = nb::none(), nb::arg("cy").none() = nb::none(), nb::arg("width").none() = 0.0,
           nb::arg("height").none() = 0.0, nb::arg("skew").none() = 0.0, nb::arg("distortion") = nb::none())
      .def_static("from_opencv", &camera_from_opencv, nb::arg("K"), nb::arg("dist").none(), nb::arg("image_size"),
                  doc::from_opencv)
      .def_static("from_sensor", &camera_from_sensor, nb::arg("focal_length_mm").none(),
                  nb::arg("pixel_size_um").none(), nb::arg("width").none(), nb::arg("height").none(), doc::from_sensor)
      .def_static("paper", &Camera::paper, doc::paper)
      .def_ro("fx", &Camera::fx, "Focal length along x, pixels.")
      .def_ro("fy", &Camera::fy, "Focal length along y, pixels.")
      .def_ro("cx", &Camera::cx, "Principal point x, pixels from the image's left edge.")
      .def_ro("cy", &Camera::cy, "Principal point y, pixels from the image's top edge.")
      .def_ro("width", &Camera::width, "Image width, pixels (0: unbounded).")
      .def_ro("height", &Camera::height, "Image height, pixels (0: unbounded).")
      .def_ro("skew", &Camera::skew, "Skew coefficient s of K.")
      .def_prop_ro(
          "focal_px",
          [](const Camera& c) {
            deprecated("Camera.focal_px is deprecated and will be removed in the next release; use Camera.fx");
            return c.fx;
          },
          "Deprecated: the same as `fx`.")
      .def_prop_ro(
          "distortion",
          [](const Camera& c) {
            Eigen::Matrix<double, 8, 1> d;
            for (int i = 0; i < 8; ++i) d(i) = c.dist[i];
            return d;
          },
          "OpenCV distortion coefficients (k1, k2, p1, p2, k3, k4, k5, k6), shape (8,).")
      .def_prop_ro("K", &camera_matrix, "OpenCV's 3x3 camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]].")
      .def_prop_ro(
          "is_pinhole", [](const Camera& c) { return c.pinhole(); },
          "True without skew and distortion (the paper's camera).")
      .def("to_opencv", &camera_to_opencv, doc::to_opencv)
      .def("undistort_points", &camera_undistort, nb::arg("xy"), doc::undistort_points)
      .def("distort_points", &camera_distort, nb::arg("xn"), doc::distort_points)
      .def("undistortion_jacobian", &camera_undistort_jacobian, nb::arg("xy"), doc::undistortion_jacobian)
      .def("__repr__", &camera_repr);
}

void register_pose(nb::module_& m) {
  nb::class_<PoseEx>(m, "Pose", doc::pose)
      .def("__init__", &pose_init, nb::arg("position"), nb::arg("rotation"),
           "Deprecated: use Pose.from_matrix(position, rotation).")
      .def_static("from_matrix", &pose_from_matrix, nb::arg("position"), nb::arg("rotation"), doc::from_matrix)
      .def_static("from_euler", &pose_from_euler, nb::arg("position"), nb::arg("angles").none() = nb::none(),
                  nb::arg("degrees").none() = nb::none(), nb::kw_only(), nb::arg("angles_deg").none() = nb::none(),
                  doc::from_euler)
      .def_static("from_euler_rad", &pose_from_euler_rad, nb::arg("position"), nb::arg("angles_rad"),
                  doc::from_euler_rad)
      .def_static("from_quaternion", &pose_from_quaternion, nb::arg("position"), nb::arg("quaternion"),
                  doc::from_quaternion)
      .def_prop_ro(
          "position", [](const PoseEx& p) { return p.pose.t; },
          "t, metres, shape (3,): the target origin in the camera frame.")
      .def_prop_ro(
          "rotation", [](const PoseEx& p) { return p.pose.R; },
          "R, shape (3, 3): target-frame vectors to camera-frame vectors.")
      .def_prop_ro(
          "euler_rad",
          [](const PoseEx& p) -> std::optional<Vec3> {
            if (p.has_angles) return p.angles;
            return std::nullopt;
          },
          "The paper's (phi, theta, psi) in radians, shape (3,), or None at gimbal lock.")
      .def_prop_ro(
          "euler_deg",
          [](const PoseEx& p) -> std::optional<Vec3> {
            deprecated(
                "Pose.euler_deg is deprecated and will be removed in the next release; "
                "use numpy.degrees(Pose.euler_rad)");
            if (p.has_angles) return Vec3(p.angles / kDeg);
            return std::nullopt;
          },
          "Deprecated: ``numpy.degrees(euler_rad)``.")
      .def_prop_ro("quaternion", &pose_quaternion, "Unit quaternion (w, x, y, z) with w >= 0, shape (4,).")
      .def("__repr__", &pose_repr);
}

void register_projection(nb::module_& m) {
  m.def("project", &project_py, nb::arg("camera"), nb::arg("pose"), nb::arg("points"),
        "Project points (no attitude chart involved): returns (xy (m,2) centred pixels, visibility (m,) uint8).");
  m.def("linearise", &linearise_py, nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("attitude") = 0,
        "Project and linearise points: returns (H (m,2,6), xy (m,2), visibility (m,) uint8 with "
        "0 visible, 1 outside the image, 2 behind the camera, 3 not finite).");
}

void register_dop(nb::module_& m) {
  nb::class_<DopResult>(m, "Dop", doc::dop)
      .def_prop_ro(
          "pdop", [](const DopResult& r) { return r.dop.pdop; }, "Position DOP, m/px.")
      .def_prop_ro(
          "adop", [](const DopResult& r) { return r.dop.adop; }, "Attitude DOP, rad/px.")
      .def_prop_ro(
          "gdop", [](const DopResult& r) { return r.dop.gdop; }, "Geometric DOP, sqrt(tr G).")
      .def_prop_ro(
          "rcond", [](const DopResult& r) { return r.dop.rcond; },
          "Reciprocal condition estimate of the Jacobi-scaled information matrix.")
      .def_prop_ro(
          "covariance", [](const DopResult& r) { return r.cov; },
          "6x6 covariance of (t, attitude): sigma^2 G, or (H^T W H)^-1 for per-point sigma.")
      .def_prop_ro(
          "G", [](const DopResult& r) { return r.G; }, "(H^T W H)^-1 (W = I for scalar sigma).")
      .def_prop_ro(
          "position_sigma", [](const DopResult& r) { return std::sqrt(r.cov(0, 0) + r.cov(1, 1) + r.cov(2, 2)); },
          "sqrt of the position block's trace of the covariance, metres.")
      .def_prop_ro(
          "attitude_sigma", [](const DopResult& r) { return std::sqrt(r.cov(3, 3) + r.cov(4, 4) + r.cov(5, 5)); },
          "sqrt of the attitude block's trace of the covariance, radians.")
      .def_ro("weighted", &DopResult::weighted, "True for per-point sigma (the weighted DOP).")
      .def_ro("n_points", &DopResult::n_points, "Points passed in.")
      .def_prop_ro(
          "n_used", [](const DopResult& r) { return (std::int64_t)r.used.size(); }, "Points used.")
      .def_prop_ro(
          "indices",
          [](const DopResult& r) {
            std::int64_t* d;
            auto a = new_array<std::int64_t>({r.used.size()}, d);
            std::copy(r.used.begin(), r.used.end(), d);
            return a;
          },
          nb::rv_policy::move, "Indices of the points used.")
      .def("__repr__", [](const DopResult& r) {
        return "Dop(pdop=" + fmt(r.dop.pdop) + ", adop=" + fmt(r.dop.adop) + ", gdop=" + fmt(r.dop.gdop) +
               ", n_used=" + std::to_string(r.used.size()) + ")";
      });
  m.def("dop", &dop_py, nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("subset") = nb::none(),
        nb::arg("sigma") = 1.0, nb::arg("sigmas") = nb::none(), nb::arg("attitude") = 0,
        nb::arg("only_visible") = false, nb::arg("point_cov") = nb::none());
}

void register_dop_batch(nb::module_& m) {
  nb::class_<DopBatch>(m, "DopBatch", doc::dop_batch)
      .def_prop_ro(
          "pdop", [](const DopBatch& b) { return vec_to_np(b.pdop, {(size_t)b.B}); }, nb::rv_policy::move,
          "Position DOP per row, m/px, shape (B,); NaN where not valid.")
      .def_prop_ro(
          "adop", [](const DopBatch& b) { return vec_to_np(b.adop, {(size_t)b.B}); }, nb::rv_policy::move,
          "Attitude DOP per row, rad/px, shape (B,); NaN where not valid.")
      .def_prop_ro(
          "gdop", [](const DopBatch& b) { return vec_to_np(b.gdop, {(size_t)b.B}); }, nb::rv_policy::move,
          "Geometric DOP per row, shape (B,); NaN where not valid.")
      .def_prop_ro(
          "covariance",
          [](const DopBatch& b) {
            std::vector<double> c(b.G);
            if (!b.weighted)
              for (double& x : c) x *= b.sigma * b.sigma;
            return vec_to_np(c, {(size_t)b.B, 6, 6});
          },
          nb::rv_policy::move, "Covariance per row, shape (B, 6, 6) (as Dop.covariance).")
      .def_prop_ro(
          "valid",
          [](const DopBatch& b) {
            bool* d;
            auto a = new_array<bool>({(size_t)b.B}, d);
            for (std::int64_t i = 0; i < b.B; ++i) d[i] = b.valid[i] != 0;
            return a;
          },
          nb::rv_policy::move, "Rows whose geometry gives a pose, shape (B,) bool (errors='mask').")
      .def("__len__", [](const DopBatch& b) { return b.B; })
      .def("__repr__",
           [](const DopBatch& b) { return "DopBatch(B=" + std::to_string(b.B) + ", k=" + std::to_string(b.k) + ")"; });
  m.def("dop_batch", &dop_batch_py, nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("subsets"),
        nb::arg("sigma") = 1.0, nb::arg("sigmas") = nb::none(), nb::arg("attitude") = 0, nb::arg("mask_errors") = false,
        nb::arg("point_cov") = nb::none());
}

}  // namespace

// One registration function per class or function group.
void register_model(nb::module_& m) {
  register_camera(m);
  register_pose(m);
  register_projection(m);
  register_dop(m);
  register_dop_batch(m);
}

}  // namespace hullnav::py
