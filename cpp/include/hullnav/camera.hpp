// hullnav — camera intrinsics: pinhole with skew and OpenCV's lens-distortion model.
//
// Image coordinates throughout hullnav are "centred pixels": (x, y) = (u - cx, v - cy), where
// (u, v) are OpenCV pixel coordinates (from the top-left corner of the top-left pixel's centre,
// x along rows to the right, y down) of the real, distorted image.  For a camera without
// distortion and skew these are exactly the paper's O(x, y) frame: x = f_x x_c / z_c.
//
// With distortion (OpenCV's model, coefficients in OpenCV's order k1 k2 p1 p2 k3 k4 k5 k6):
//   normalised      x_n = x_c / z_c,  y_n = y_c / z_c,  r^2 = x_n^2 + y_n^2
//   radial          f = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
//   distorted       x_d = x_n f + 2 p1 x_n y_n + p2 (r^2 + 2 x_n^2)
//                   y_d = y_n f + p1 (r^2 + 2 y_n^2) + 2 p2 x_n y_n
//   centred pixels  x = f_x x_d + s y_d,   y = f_y y_d          (s: skew, K[0][1] in OpenCV)
// The pixel grid is needed for visibility: a point is inside the image when
// 0 <= cx + x <= width and 0 <= cy + y <= height.  See docs/model.md for the Jacobian.
#pragma once

#include <cmath>

namespace hullnav {

struct Camera {
  double fx = 1.0;      // focal length along x, pixels
  double fy = 1.0;      // focal length along y, pixels
  double cx = 0.0;      // principal point, pixels from the image's left edge
  double cy = 0.0;      // principal point, pixels from the image's top edge
  double width = 0.0;   // image width, pixels (0: unbounded)
  double height = 0.0;  // image height, pixels (0: unbounded)
  double skew = 0.0;    // K[0][1], pixels
  double dist[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // OpenCV order: k1 k2 p1 p2 k3 k4 k5 k6

  // Sensor values: focal length in millimetres, pixel pitch in micrometres.
  static Camera from_sensor(double focal_mm, double pixel_x_um, double pixel_y_um, double w, double h) {
    Camera c;
    c.fx = focal_mm * 1e3 / pixel_x_um;
    c.fy = focal_mm * 1e3 / pixel_y_um;
    c.width = w;
    c.height = h;
    c.cx = 0.5 * w;
    c.cy = 0.5 * h;
    return c;
  }

  // The paper's Table 1 camera: 3.8 mm, 8.9 um x 8.9 um pixels, 1280 x 768.
  static Camera paper() { return from_sensor(3.8, 8.9, 8.9, 1280.0, 768.0); }

  bool valid() const {
    bool ok = std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0 && std::isfinite(cx) && std::isfinite(cy) &&
              std::isfinite(width) && std::isfinite(height) && width >= 0 && height >= 0 && std::isfinite(skew);
    for (double d : dist) ok = ok && std::isfinite(d);
    return ok;
  }

  bool distorted() const {
    for (double d : dist)
      if (d != 0.0) return true;
    return false;
  }
  bool pinhole() const { return skew == 0.0 && !distorted(); }

  // Distort normalised coordinates; J (row-major 2x2, optional) = d(x_d, y_d)/d(x_n, y_n).
  void distort(double xn, double yn, double& xd, double& yd, double* J = nullptr) const {
    const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4], k4 = dist[5], k5 = dist[6],
                 k6 = dist[7];
    const double r2 = xn * xn + yn * yn, r4 = r2 * r2, r6 = r4 * r2;
    const double a = 1.0 + k1 * r2 + k2 * r4 + k3 * r6;
    const double b = 1.0 + k4 * r2 + k5 * r4 + k6 * r6;
    const double f = a / b;
    xd = xn * f + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn);
    yd = yn * f + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn;
    if (J) {
      const double da = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4;
      const double db = k4 + 2.0 * k5 * r2 + 3.0 * k6 * r4;
      const double fp = (da * b - a * db) / (b * b);  // df / d(r^2)
      const double cross = 2.0 * xn * yn * fp + 2.0 * p1 * xn + 2.0 * p2 * yn;
      J[0] = f + 2.0 * xn * xn * fp + 2.0 * p1 * yn + 6.0 * p2 * xn;
      J[1] = cross;
      J[2] = cross;
      J[3] = f + 2.0 * yn * yn * fp + 6.0 * p1 * yn + 2.0 * p2 * xn;
    }
  }

  // Normalised (x_n, y_n) -> centred pixels (x, y); J (2x2, optional) = d(x, y)/d(x_n, y_n).
  void to_pixels(double xn, double yn, double& x, double& y, double* J = nullptr) const {
    if (pinhole()) {
      x = fx * xn;
      y = fy * yn;
      if (J) {
        J[0] = fx;
        J[1] = 0.0;
        J[2] = 0.0;
        J[3] = fy;
      }
      return;
    }
    double xd, yd, D[4];
    distort(xn, yn, xd, yd, J ? D : nullptr);
    x = fx * xd + skew * yd;
    y = fy * yd;
    if (J) {
      J[0] = fx * D[0] + skew * D[2];
      J[1] = fx * D[1] + skew * D[3];
      J[2] = fy * D[2];
      J[3] = fy * D[3];
    }
  }

  // Centred pixels -> normalised coordinates (Newton on the distortion, no allocation).
  // Returns false when the iteration does not reach 1e-12 (outside the model's invertible domain).
  bool undistort(double x, double y, double& xn, double& yn) const {
    const double yd = y / fy, xd = (x - skew * yd) / fx;
    xn = xd;
    yn = yd;
    if (!distorted()) return std::isfinite(xn) && std::isfinite(yn);
    for (int it = 0; it < 50; ++it) {
      double ex, ey, J[4];
      distort(xn, yn, ex, ey, J);
      ex -= xd;
      ey -= yd;
      if (!(std::abs(ex) + std::abs(ey) > 1e-15)) return true;
      const double det = J[0] * J[3] - J[1] * J[2];
      if (!(det > 0.0) || !std::isfinite(det)) return false;
      xn -= (J[3] * ex - J[1] * ey) / det;
      yn -= (-J[2] * ex + J[0] * ey) / det;
      if (!std::isfinite(xn) || !std::isfinite(yn)) return false;
    }
    double ex, ey;
    distort(xn, yn, ex, ey);
    return std::abs(ex - xd) + std::abs(ey - yd) <= 1e-12;
  }

  // Is the image point (centred pixels) inside the image?
  bool in_image(double x, double y) const {
    const double u = cx + x, v = cy + y;
    const bool okx = width <= 0 || (u >= 0.0 && u <= width);
    const bool oky = height <= 0 || (v >= 0.0 && v <= height);
    return okx && oky;
  }
};

}  // namespace hullnav
