// hullnav — pinhole camera intrinsics.
//
// Image coordinates throughout hullnav are in pixels measured from the principal point
// (x to the right along image rows, y down along columns), exactly the paper's O(x, y) frame.
// The pixel grid is only needed for visibility: a point is inside the image when
// 0 <= cx + x <= width and 0 <= cy + y <= height.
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

  // Sensor values: focal length in millimetres, pixel pitch in micrometres.
  static Camera from_sensor(double focal_mm, double pixel_x_um, double pixel_y_um, double w,
                            double h) {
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
    return std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0 && std::isfinite(cx) &&
           std::isfinite(cy) && std::isfinite(width) && std::isfinite(height) && width >= 0 &&
           height >= 0;
  }

  // Is the image point (pixels from the principal point) inside the image?
  bool in_image(double x, double y) const {
    const double u = cx + x, v = cy + y;
    const bool okx = width <= 0 || (u >= 0.0 && u <= width);
    const bool oky = height <= 0 || (v >= 0.0 && v <= height);
    return okx && oky;
  }
};

}  // namespace hullnav
