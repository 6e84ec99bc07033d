// On-board test of the camera model (camera.hpp), the distorted Jacobian (model.hpp), the hull
// tolerance (hull.hpp) and the estimator's starts (estimate.hpp): compiled with -fno-exceptions
// -Werror and no Python, self-checking (exit status 1 and a FAIL line on any failure), and with
// no heap allocation on the computation path.
//
// Prints one line per check: "ok NAME value" or "FAIL NAME value".
#include <cmath>
#include <cstdio>

#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_guard.hpp"
#include "hullnav/core.hpp"
#include "hullnav/estimate.hpp"

using namespace hullnav;

static int g_fail = 0;
static void expect(bool ok, const char* name, double value) {
  std::printf("%s %s %.6g\n", ok ? "ok" : "FAIL", name, value);
  if (!ok) ++g_fail;
}

// A camera like OpenCV's left*.jpg calibration (strong barrel distortion) plus rational terms.
static Camera distorted_camera(bool rational) {
  Camera c;
  c.fx = 536.07;
  c.fy = 536.02;
  c.cx = 342.37;
  c.cy = 235.54;
  c.width = 640;
  c.height = 480;
  c.skew = 0.7;
  const double d[8] = {-0.2651,
                       -0.0467,
                       0.00183,
                       -0.000315,
                       0.2523,
                       rational ? 0.05 : 0.0,
                       rational ? -0.02 : 0.0,
                       rational ? 0.01 : 0.0};
  for (int i = 0; i < 8; ++i) c.dist[i] = d[i];
  return c;
}

int main() {
  long allocs;
  double jac_err = 0, jac_err_rv = 0, undist_err = 0, est_err = 0, est3_err = 0, rv_ok = 0;
  std::int64_t h_exact = 0, h_tol = 0, h_tol0 = 0;
  Status s_est = Status::ok, s_est3 = Status::ok, s_gl = Status::ok, s_proj = Status::ok;
  bool gl_rotvec = false;
  static double grid[2 * 54];
  static std::int64_t hull[64];
  static HullPoint hp[256];
  static std::int64_t hints[256];
  static double pts[3 * 54], xy[2 * 54], work[4 * 54 + 4];
  {
    NoAllocScope guard;
    Eigen::internal::set_is_malloc_allowed(false);
    for (int rational = 0; rational < 2; ++rational) {
      const Camera cam = distorted_camera(rational != 0);
      Pose pose;
      pose.R = euler_paper(0.3, -0.4, 0.2);
      pose.t = Vec3(-0.05, 0.03, 0.45);
      for (int att = 0; att < 2; ++att) {
        Linearizer lin;
        Linearizer::make(cam, pose, att ? Attitude::rotvec_camera : Attitude::euler_paper, nullptr, lin);
        const Vec3 a0 = att ? Vec3::Zero() : Vec3(0.3, -0.4, 0.2);
        for (int i = 0; i < 20; ++i) {
          const Vec3 p(0.025 * (i % 5) - 0.05, 0.025 * (i / 5) - 0.04, 0.01 * (i % 3));
          Mat26 H;
          Vec2 q = Vec2::Zero();
          lin.jacobian(p, H, q);
          for (int k = 0; k < 6; ++k) {
            const double h = 1e-6;
            Vec2 qp, qm;
            Pose pp = pose, pm = pose;
            if (k < 3) {
              pp.t(k) += h;
              pm.t(k) -= h;
            } else if (att == 0) {
              Vec3 ap = a0, am = a0;
              ap(k - 3) += h;
              am(k - 3) -= h;
              pp.R = euler_paper(ap(0), ap(1), ap(2));
              pm.R = euler_paper(am(0), am(1), am(2));
            } else {
              pp.R = rodrigues(h * Vec3::Unit(k - 3)) * pose.R;
              pm.R = rodrigues(-h * Vec3::Unit(k - 3)) * pose.R;
            }
            Linearizer lp, lm;
            Linearizer::make_for_projection(cam, pp, lp);
            Linearizer::make_for_projection(cam, pm, lm);
            lp.project(p, qp);
            lm.project(p, qm);
            const Vec2 fd = (qp - qm) / (2 * h);
            const double e = (fd - H.col(k)).norm() / (1.0 + H.col(k).norm());
            if (att == 0) jac_err = std::max(jac_err, e);
            else jac_err_rv = std::max(jac_err_rv, e);
          }
          // undistort inverts the projection
          double xn, yn;
          cam.undistort(q(0), q(1), xn, yn);
          const Vec3 s = lin.to_camera(p);
          undist_err = std::max(undist_err, std::hypot(xn - s(0) / s(2), yn - s(1) / s(2)));
        }
      }
    }
    // hull of an exact projected 9 x 6 grid (OpenCV's chessboard) through the distorted camera:
    // the exact hull keeps the rows' bowed edge points; with a 1 px tolerance only the 4 corners
    // remain? (distortion bows the edges by pixels: the tolerance is measured in docs) -- here a
    // pinhole camera, where rounding alone makes extra vertices.
    {
      Camera pin = Camera::paper();
      Pose pose;
      pose.R = euler_paper(0.35, 0.2, 0.5);
      pose.t = Vec3(0.1, -0.05, 1.3);
      Linearizer lin;
      Linearizer::make_for_projection(pin, pose, lin);
      for (int i = 0; i < 54; ++i) {
        Vec2 q = Vec2::Zero();
        lin.project(Vec3(0.025 * (i % 9), 0.025 * (i / 9), 0.0), q);
        grid[2 * i] = q(0);
        grid[2 * i + 1] = q(1);
      }
      HullWorkspace ws{hp, 256, hints, 256};
      convex_hull(grid, 54, HullMethod::monotone, -1, ws, hull, h_exact);
      h_tol0 = h_exact;
      simplify_hull(grid, hull, h_tol0, 0.0);  // in place: the hull is taken again for the next one
      convex_hull(grid, 54, HullMethod::monotone, -1, ws, hull, h_tol);
      simplify_hull(grid, hull, h_tol, 1e-6);
    }
    // cold start from raw distorted pixels of a planar board
    {
      const Camera cam = distorted_camera(false);
      Pose truth;
      truth.R = euler_paper(0.5, -0.3, 1.2);
      truth.t = Vec3(-0.08, -0.05, 0.42);
      Linearizer lin;
      Linearizer::make_for_projection(cam, truth, lin);
      for (int i = 0; i < 54; ++i) {
        pts[3 * i] = 0.025 * (i % 9);
        pts[3 * i + 1] = 0.025 * (i / 9);
        pts[3 * i + 2] = 0.0;
        Vec2 q = Vec2::Zero();
        lin.project(Vec3(pts[3 * i], pts[3 * i + 1], 0.0), q);
        xy[2 * i] = q(0);
        xy[2 * i + 1] = q(1);
      }
      EstimateOptions opt;
      Estimate best;
      s_est = estimate_pose(cam, pts, xy, nullptr, 54, false, opt, best, nullptr, work);
      est_err = (best.pose.t - truth.t).norm() + (best.pose.R - truth.R).norm();
      // three points with an initial guess: refinement only
      Estimate e3;
      e3.pose.R = rodrigues(Vec3(0.01, -0.02, 0.01)) * truth.R;
      e3.pose.t = truth.t + Vec3(0.005, -0.003, 0.01);
      static double p3[9], x3[6];
      const int pick[3] = {0, 8, 49};
      for (int j = 0; j < 3; ++j) {
        for (int c = 0; c < 3; ++c) p3[3 * j + c] = pts[3 * pick[j] + c];
        for (int c = 0; c < 2; ++c) x3[2 * j + c] = xy[2 * pick[j] + c];
      }
      s_est3 = estimate_pose(cam, p3, x3, nullptr, 3, true, opt, e3, nullptr, work);
      est3_err = (e3.pose.t - truth.t).norm();
      // at theta = 90 deg: projection works, the covariance falls back to the rotvec chart
      Pose gl;
      gl.R = euler_paper(0.2, 1.5707963267948966, 0.1);
      gl.t = Vec3(0.0, 0.0, 0.5);
      Linearizer lp;
      s_proj = Linearizer::make_for_projection(cam, gl, lp);
      for (int i = 0; i < 54; ++i) {
        const Vec3 p(0.025 * (i % 9) - 0.1, 0.025 * (i / 9) - 0.06, 0.02 * (i % 2));
        pts[3 * i] = p(0);
        pts[3 * i + 1] = p(1);
        pts[3 * i + 2] = p(2);
        Vec2 q = Vec2::Zero();
        lp.project(p, q);
        xy[2 * i] = q(0);
        xy[2 * i + 1] = q(1);
      }
      Estimate eg;
      s_gl = estimate_pose(cam, pts, xy, nullptr, 54, false, opt, eg, nullptr, work);
      gl_rotvec = eg.chart == Attitude::rotvec_camera;
      rv_ok = (eg.pose.t - gl.t).norm();
    }
    allocs = guard.allocations();
  }
  expect(allocs == 0, "no_heap_allocation", double(allocs));
  expect(jac_err < 1e-6, "jacobian_vs_finite_differences_euler", jac_err);
  expect(jac_err_rv < 1e-6, "jacobian_vs_finite_differences_rotvec", jac_err_rv);
  expect(undist_err < 1e-12, "undistort_inverts_distort", undist_err);
  expect(h_exact > 4 && h_tol0 == 4, "hull_tol_zero_drops_rounding_vertices", double(h_tol0));
  expect(h_tol == 4, "hull_tol_grid_has_4_corners", double(h_tol));
  expect(s_est == Status::ok && est_err < 1e-9, "cold_start_distorted_pixels", est_err);
  expect(s_est3 == Status::ok && est3_err < 1e-9, "three_points_with_initial", est3_err);
  expect(s_proj == Status::ok, "projection_at_gimbal_lock", double(static_cast<int>(s_proj)));
  expect(s_gl == Status::ok && gl_rotvec && rv_ok < 1e-9, "estimate_at_gimbal_lock_rotvec_covariance", rv_ok);
  std::printf("exact_hull_vertices %lld\n", static_cast<long long>(h_exact));
  return g_fail ? 1 : 0;
}
