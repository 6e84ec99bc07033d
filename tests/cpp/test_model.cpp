// On-board profile test of the model headers: compiled with -fno-exceptions -Werror and no
// Python. Reads a scenario on stdin, prints the projection, Jacobian and DOP for Python to
// compare, and checks that the computation path makes no heap allocation.
//
// stdin:  fx fy cx cy width height
//         tx ty tz phi theta psi        (radians)
//         m
//         x y z      (m lines)
#include <cstdio>

#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_guard.hpp"
#include "hullnav/core.hpp"
#include "hullnav/estimate.hpp"

using namespace hullnav;

int main() {
  Camera cam;
  double tx, ty, tz, phi, theta, psi;
  long m;
  if (std::scanf("%lf %lf %lf %lf %lf %lf", &cam.fx, &cam.fy, &cam.cx, &cam.cy, &cam.width, &cam.height) != 6) return 3;
  if (std::scanf("%lf %lf %lf %lf %lf %lf", &tx, &ty, &tz, &phi, &theta, &psi) != 6) return 3;
  if (std::scanf("%ld", &m) != 1 || m <= 0 || m > 4096) return 3;
  static double pts[3 * 4096], H[12 * 4096], xy[2 * 4096];
  static std::uint8_t vis[4096];
  for (long i = 0; i < 3 * m; ++i)
    if (std::scanf("%lf", &pts[i]) != 1) return 3;

  // per-point covariances (px^2): cov_i = [a_i b_i; b_i d_i], a_i = 0.5 + 0.1 (i mod 7), d_i = 0.3 + 0.2 (i mod 5),
  // b_i = 0.2 sqrt(a_i d_i) (-1)^i; and sigma^2 I with sigma = 0.7 against the weights 1 / sigma^2
  static double cov[4 * 4096], iso[4 * 4096], w[4096];
  for (long i = 0; i < m; ++i) {
    const double a = 0.5 + 0.1 * (i % 7), dd = 0.3 + 0.2 * (i % 5), b = 0.2 * std::sqrt(a * dd) * (i % 2 ? -1 : 1);
    cov[4 * i] = a;
    cov[4 * i + 1] = cov[4 * i + 2] = b;
    cov[4 * i + 3] = dd;
    iso[4 * i] = iso[4 * i + 3] = 0.49;
    iso[4 * i + 1] = iso[4 * i + 2] = 0.0;
    w[i] = 1.0 / 0.49;
  }
  Dop d, dc, di, dw;
  Mat6 G;
  Status s1, s2, s3, s4, s5, s6, s7;
  Estimate est, estc;
  long allocs;
  {
    NoAllocScope guard;
    Eigen::internal::set_is_malloc_allowed(false);
    Pose pose;
    pose.R = euler_paper(phi, theta, psi);
    pose.t = Vec3(tx, ty, tz);
    const Vec3 a(phi, theta, psi);
    Linearizer lin;
    s1 = Linearizer::make(cam, pose, Attitude::euler_paper, &a, lin);
    s2 = linearise_points(lin, pts, m, H, xy, vis);
    s3 = dop_of_subset(H, nullptr, nullptr, m, m, d, G);
    // pose estimation from the (noise-free) projections, cold start, both planar candidates
    static double work[4 * 4096];
    EstimateOptions opt;
    Estimate second;
    s4 = estimate_pose(cam, pts, xy, nullptr, m, false, opt, est, &second, work);
    // the same with per-point covariances: DOP (anisotropic; sigma^2 I vs weights) and the estimate
    Mat6 Gc;
    s5 = dop_of_subset_cov(H, cov, nullptr, m, m, dc, Gc);
    s6 = dop_of_subset_cov(H, iso, nullptr, m, m, di, Gc);
    dop_of_subset(H, w, nullptr, m, m, dw, Gc);
    s7 = estimate_pose(cam, pts, xy, PointNoise{nullptr, cov}, m, false, opt, estc, nullptr, work);
    Eigen::internal::set_is_malloc_allowed(true);
    allocs = guard.allocations();
  }
  std::printf("status %d %d %d\n", static_cast<int>(s1), static_cast<int>(s2), static_cast<int>(s3));
  std::printf("allocations %ld\n", allocs);
  std::printf("estimate %d %.17g %.17g %.17g %.17g\n", static_cast<int>(s4), est.pose.t(0), est.pose.t(1),
              est.pose.t(2), est.rms);
  std::printf("dop %.17g %.17g %.17g\n", d.pdop, d.adop, d.gdop);
  std::printf("dopcov %d %.17g %.17g %.17g\n", static_cast<int>(s5), dc.pdop, dc.adop, dc.gdop);
  std::printf("dopiso %d %.17g %.17g %.17g %.17g %.17g %.17g\n", static_cast<int>(s6), di.pdop, di.adop, di.gdop,
              dw.pdop, dw.adop, dw.gdop);
  std::printf("estcov %d %.17g %.17g %.17g %.17g\n", static_cast<int>(s7), estc.pose.t(0), estc.pose.t(1),
              estc.pose.t(2), estc.rms);
  {  // refusals: a non-symmetric, an indefinite covariance; weights and covariances together
    static double bad[4 * 4096], work2[4 * 4096];
    for (long i = 0; i < 4 * m; ++i) bad[i] = cov[i];
    bad[1] += 0.1;
    Dop db;
    Mat6 Gb;
    const int r1 = static_cast<int>(dop_of_subset_cov(H, bad, nullptr, m, m, db, Gb));
    bad[1] = bad[2] = 10.0;
    const int r2 = static_cast<int>(dop_of_subset_cov(H, bad, nullptr, m, m, db, Gb));
    Estimate eb;
    const int r3 = static_cast<int>(
        estimate_pose(cam, pts, xy, PointNoise{w, cov}, m, false, EstimateOptions{}, eb, nullptr, work2));
    std::printf("covrefused %d %d %d\n", r1, r2, r3);
  }
  for (long i = 0; i < m; ++i) {
    std::printf("point %d %.17g %.17g", static_cast<int>(vis[i]), xy[2 * i], xy[2 * i + 1]);
    for (int j = 0; j < 12; ++j) std::printf(" %.17g", H[12 * i + j]);
    std::printf("\n");
  }
  // Degenerate geometry must come back as a status, not a crash or a NaN.
  {
    double line[12] = {0, 0, 0, 0.1, 0, 0, 0.2, 0, 0, 0.3, 0, 0};
    Pose pose;
    pose.R = euler_paper(phi, theta, psi);
    pose.t = Vec3(tx, ty, tz);
    Linearizer lin;
    Linearizer::make(cam, pose, Attitude::euler_paper, nullptr, lin);
    double Hl[48], xyl[8];
    std::uint8_t vl[4];
    linearise_points(lin, line, 4, Hl, xyl, vl);
    Dop dl;
    Mat6 Gl;
    std::printf("collinear %d\n", static_cast<int>(dop_of_subset(Hl, nullptr, nullptr, 4, 4, dl, Gl)));
    std::printf("three %d\n", static_cast<int>(dop_of_subset(H, nullptr, nullptr, 3, m, dl, Gl)));
  }
  return 0;
}
