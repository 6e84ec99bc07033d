// hullnav — status codes returned by every core function.
//
// The core never throws and never allocates on its computation path: every function that can
// fail returns a Status, and the caller (the Python binding, or flight software) decides what
// to do with it.
#pragma once

namespace hullnav {

enum class Status : int {
  ok = 0,
  invalid_input = 1,      // NaN/inf, wrong sizes, an index out of range, a duplicate index
  behind_camera = 2,      // a point with z_c <= 0: the pinhole model does not apply
  too_few_points = 3,     // fewer points than the pose has degrees of freedom allow
  singular = 4,           // H^T H numerically singular (e.g. collinear points)
  gimbal_lock = 5,        // Euler angles cannot be extracted / attitude columns degenerate
  not_converged = 6,      // an iterative method stopped before its tolerance
  capacity = 7,           // a caller-provided buffer is too small
  time_limit = 8,         // a time limit stopped the search (the result is still valid)
};

inline const char* status_message(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::invalid_input: return "invalid input";
    case Status::behind_camera: return "a point lies behind the camera (z_c <= 0)";
    case Status::too_few_points: return "too few points to determine the pose";
    case Status::singular: return "geometry cannot give a pose: H^T H is numerically singular";
    case Status::gimbal_lock: return "Euler attitude is at gimbal lock (|theta| = 90 deg)";
    case Status::not_converged: return "iteration did not converge";
    case Status::capacity: return "output buffer too small";
    case Status::time_limit: return "time limit reached";
  }
  return "unknown status";
}

// A result a caller may use: ok, or time_limit (a limit stopped the search; the result is still valid).
constexpr bool usable(Status s) { return s == Status::ok || s == Status::time_limit; }

}  // namespace hullnav
