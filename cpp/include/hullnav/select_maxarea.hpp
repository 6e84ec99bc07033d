// hullnav — the largest-area k-gon among the vertices of a convex polygon ("max-area").
//
// The exact form of the paper's capped hull: of the h hull vertices keep the k that span the largest
// area.  Dynamic programme over the vertices in counter-clockwise order: with v0 the lowest-numbered
// vertex of the polygon, the area is the fan sum of triangles (v0, v_i, v_j) over consecutive chosen
// vertices, so
//     best[c][j] = max_{v0 < i < j} best[c-1][i] + area(v0, v_i, v_j),   best[2][j] = 0,
// and the answer is max over v0 and j of best[k][j].  O(k h^3) time in all (h is the hull size, small
// in practice: ~ (8/3) ln n for uniform points), O(k h) workspace, no allocation.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "status.hpp"

namespace hullnav {

constexpr std::size_t max_area_workspace_doubles(std::int64_t h, std::int64_t k) {
  return static_cast<std::size_t>((k + 1) * h);
}
constexpr std::size_t max_area_workspace_ints(std::int64_t h, std::int64_t k) {
  return static_cast<std::size_t>((k + 1) * h);
}

// xy: h x 2 (the hull, counter-clockwise).  out: k indices into 0..h-1 (ascending).  area: its area.
inline Status max_area_kgon(const double* xy, std::int64_t h, std::int64_t k, double* best, std::int64_t* back,
                            std::int64_t* out, double& area) {
  if (!xy || h < 3 || k < 3 || k > h || !best || !back || !out) return Status::invalid_input;
  for (std::int64_t i = 0; i < 2 * h; ++i)
    if (!std::isfinite(xy[i])) return Status::invalid_input;
  auto tri = [&](std::int64_t a, std::int64_t b, std::int64_t c) {
    const double ax = xy[2 * a], ay = xy[2 * a + 1];
    return 0.5 * ((xy[2 * b] - ax) * (xy[2 * c + 1] - ay) - (xy[2 * b + 1] - ay) * (xy[2 * c] - ax));
  };
  const double ninf = -std::numeric_limits<double>::infinity();
  area = ninf;
  std::int64_t bv0 = -1;
  for (std::int64_t v0 = 0; v0 + k <= h; ++v0) {
    // best[c*h + j], c = 2..k
    for (std::int64_t j = 0; j < h; ++j) {
      for (std::int64_t c = 0; c <= k; ++c) best[c * h + j] = ninf;
      if (j > v0) best[2 * h + j] = 0.0;
    }
    for (std::int64_t c = 3; c <= k; ++c)
      for (std::int64_t j = v0 + c - 1; j < h; ++j) {
        double bj = ninf;
        std::int64_t bi = -1;
        for (std::int64_t i = v0 + c - 2; i < j; ++i) {
          const double v = best[(c - 1) * h + i];
          if (v == ninf) continue;
          const double t = v + tri(v0, i, j);
          if (t > bj) {
            bj = t;
            bi = i;
          }
        }
        best[c * h + j] = bj;
        back[c * h + j] = bi;
      }
    std::int64_t bj = -1;
    double ba = ninf;
    for (std::int64_t j = v0 + k - 1; j < h; ++j)
      if (best[k * h + j] > ba) {
        ba = best[k * h + j];
        bj = j;
      }
    if (ba > area) {
      area = ba;
      bv0 = v0;
      // reconstruct now (the tables are overwritten by the next v0)
      std::int64_t j = bj;
      for (std::int64_t c = k; c >= 3; --c) {
        out[c - 1] = j;
        j = back[c * h + j];
      }
      out[1] = j;
      out[0] = v0;
    }
  }
  return bv0 >= 0 ? Status::ok : Status::invalid_input;
}

}  // namespace hullnav
