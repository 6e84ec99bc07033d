// hullnav — planar convex hulls: Andrew's monotone chain, Graham's scan as the paper describes it,
// and Chan's algorithm (output-sensitive, and the paper's two-stage variant capped at k vertices).
//
// Every input has a defined answer (docs/hull.md):
//   * the strict hull: points on an edge (or coincident with a vertex) are not vertices;
//   * coincident points count once, as the smallest input index;
//   * all points collinear: the two end points; one distinct point: that point; n = 0: empty;
//   * any NaN or infinite coordinate: Status::invalid_input (nothing is written).
// Output: indices into the input, counter-clockwise in the given (x, y) coordinates, starting at
// the vertex with the lowest x (then the lowest y). With a cap k (Chan only) the output is the
// first k vertices met by the paper's wrap (clockwise in (x, y) from that same start vertex, as
// its (0, -inf) reference point implies), then listed counter-clockwise from the start vertex.
//
// All orientation tests use the exact predicate orient2d (predicates.hpp), so the answer is the
// exact hull of the given doubles. No heap allocation, no exceptions: the caller passes a
// workspace sized by hull_workspace_size().
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "predicates.hpp"
#include "status.hpp"

namespace hullnav {

enum class HullMethod : int { monotone = 0, graham = 1, chan = 2 };

struct HullPoint {
  double x, y;
  std::int64_t i;  // index into the caller's input
};

struct HullWorkspaceSize {
  std::int64_t points = 0;  // HullPoint elements
  std::int64_t ints = 0;    // std::int64_t elements
};

struct HullWorkspace {
  HullPoint* points = nullptr;
  std::int64_t n_points = 0;
  std::int64_t* ints = nullptr;
  std::int64_t n_ints = 0;
};

// Workspace needed by convex_hull for n points (k: the Chan cap, or -1 for none).
constexpr HullWorkspaceSize hull_workspace_size(std::int64_t n, HullMethod method, std::int64_t k = -1) {
  HullWorkspaceSize s;
  if (n < 0) n = 0;
  switch (method) {
    case HullMethod::monotone: s.points = 2 * n + 2; break;
    case HullMethod::graham: s.points = n + 1; break;
    case HullMethod::chan: {
      const std::int64_t m = (k > 0) ? k : 4;
      s.points = n + 1;
      s.ints = (n + m - 1) / m + 1;
      break;
    }
  }
  return s;
}

namespace hull_detail {

constexpr std::int64_t kAklMin = 24;  // prefilter from this many points on

inline bool same_xy(const HullPoint& a, const HullPoint& b) { return a.x == b.x && a.y == b.y; }

// (x, y, index) lexicographic order.
inline bool lex_less(const HullPoint& a, const HullPoint& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.i < b.i;
}

inline int orient(const HullPoint& a, const HullPoint& b, const HullPoint& c) {
  return orient2d(a.x, a.y, b.x, b.y, c.x, c.y);
}

// Copy the input into P, checking finiteness. Returns false on NaN/inf.
inline bool load(const double* xy, std::int64_t n, std::int64_t rs, std::int64_t cs, HullPoint* P) {
  bool ok = true;
  for (std::int64_t j = 0; j < n; ++j) {
    const double x = xy[j * rs], y = xy[j * rs + cs];
    ok &= std::isfinite(x) & std::isfinite(y);
    P[j].x = x;
    P[j].y = y;
    P[j].i = j;
  }
  return ok;
}

// Pass 1 of load_filtered: finiteness (the return value) and the extreme points e[8] with their
// values v[8], in CCW order of direction: min y, max x-y, max x, max x+y, max y, min x-y, min x, min x+y.
inline bool extremes8(const double* xy, std::int64_t n, std::int64_t rs, std::int64_t cs, std::int64_t* e, double* v) {
  for (int t = 0; t < 8; ++t) e[t] = 0;
  {
    const double x = xy[0], y = xy[cs];
    v[0] = y;
    v[1] = x - y;
    v[2] = x;
    v[3] = x + y;
    v[4] = y;
    v[5] = x - y;
    v[6] = x;
    v[7] = x + y;
  }
  bool finite = true;
  for (std::int64_t j = 0; j < n; ++j) {
    const double x = xy[j * rs], y = xy[j * rs + cs], d = x - y, s = x + y;
    finite &= std::isfinite(x) & std::isfinite(y);
    if (y < v[0]) {
      v[0] = y;
      e[0] = j;
    }
    if (d > v[1]) {
      v[1] = d;
      e[1] = j;
    }
    if (x > v[2]) {
      v[2] = x;
      e[2] = j;
    }
    if (s > v[3]) {
      v[3] = s;
      e[3] = j;
    }
    if (y > v[4]) {
      v[4] = y;
      e[4] = j;
    }
    if (d < v[5]) {
      v[5] = d;
      e[5] = j;
    }
    if (x < v[6]) {
      v[6] = x;
      e[6] = j;
    }
    if (s < v[7]) {
      v[7] = s;
      e[7] = j;
    }
  }
  return finite;
}

// Load with the Akl-Toussaint prefilter: points certified strictly inside the polygon of the 8
// extreme points in the directions 0, 45, ..., 315 degrees are interior to the hull, hence never
// vertices, and are not copied. "Certified": the orientation's sign is proven by a floating-point
// error bound (each edge's bound is precomputed from the bounding box: Shewchuk's ccwerrboundA
// applied to the largest products the box allows); uncertain points are kept. Points strictly
// inside an axis-aligned box whose corners are certified inside every edge are dropped with four
// comparisons. A point strictly left of every edge of a closed polygon over input points lies
// strictly inside their convex hull (the angles seen from it would otherwise increase all the way
// round), so no vertex is ever dropped, whatever the rounding in choosing the extremes.
// Returns the number of points written to P, or -1 on a NaN/inf coordinate.
inline std::int64_t load_filtered(const double* xy, std::int64_t n, std::int64_t rs, std::int64_t cs, HullPoint* P) {
  std::int64_t e[8];
  double v[8];
  const bool finite = extremes8(xy, n, rs, cs, e, v);
  if (!finite) return -1;
  double px[8], py[8];
  for (int t = 0; t < 8; ++t) {
    px[t] = xy[e[t] * rs];
    py[t] = xy[e[t] * rs + cs];
  }
  double ex[8], ey[8], dx[8], dy[8], mg[8];
  int m = 0;
  for (int t = 0; t < 8; ++t) {
    if (m > 0 && ex[m - 1] == px[t] && ey[m - 1] == py[t]) continue;
    ex[m] = px[t];
    ey[m] = py[t];
    ++m;
  }
  while (m > 1 && ex[m - 1] == ex[0] && ey[m - 1] == ey[0]) --m;
  std::int64_t w = 0;
  if (m < 3) {
    for (std::int64_t j = 0; j < n; ++j) {
      P[w].x = xy[j * rs];
      P[w].y = xy[j * rs + cs];
      P[w].i = j;
      ++w;
    }
    return w;
  }
  const double sx = v[2] - v[6], sy = v[4] - v[0];  // bounding box size
  const double A = 1.001 * detail::kCcwErrBoundA;
  for (int t = 0; t < m; ++t) {
    const int u = (t + 1 == m) ? 0 : t + 1;
    dx[t] = ex[u] - ex[t];
    dy[t] = ey[u] - ey[t];
    // |dx (y - ey)| + |dy (x - ex)| <= |dx| sy + |dy| sx (up to rounding, covered by 1.001 A).
    mg[t] = A * (std::fabs(dx[t]) * sy + std::fabs(dy[t]) * sx) + detail::kUnderflowSlack;
  }
  for (int t = m; t < 8; ++t) {  // pad with repeats of edge 0 (harmless for an "all edges" test)
    ex[t] = ex[0];
    ey[t] = ey[0];
    dx[t] = dx[0];
    dy[t] = dy[0];
    mg[t] = mg[0];
  }
  auto inside = [&](double x, double y) {
    bool in = true;
    for (int t = 0; t < 8; ++t) in &= (dx[t] * (y - ey[t]) - dy[t] * (x - ex[t])) > mg[t];
    return in;
  };
  // Inner box: right of the three left extremes, left of the three right ones, etc. If the closed
  // box lies in every closed edge half-plane (exact test of its corners), the open box lies in
  // every open one (the interior of a finite intersection is the intersection of the interiors).
  double bl = std::max(px[5], std::max(px[6], px[7])), br = std::min(px[1], std::min(px[2], px[3]));
  double bb = std::max(py[7], std::max(py[0], py[1])), bt = std::min(py[3], std::min(py[4], py[5]));
  bool box = bl < br && bb < bt;
  for (int t = 0; t < m && box; ++t) {
    const int u = (t + 1 == m) ? 0 : t + 1;
    box = orient2d(ex[t], ey[t], ex[u], ey[u], bl, bb) >= 0 && orient2d(ex[t], ey[t], ex[u], ey[u], br, bb) >= 0 &&
          orient2d(ex[t], ey[t], ex[u], ey[u], br, bt) >= 0 && orient2d(ex[t], ey[t], ex[u], ey[u], bl, bt) >= 0;
  }
  if (!box) bl = br = bb = bt = 0.0;  // empty box
  for (std::int64_t j = 0; j < n; ++j) {
    const double x = xy[j * rs], y = xy[j * rs + cs];
    if (x > bl && x < br && y > bb && y < bt) continue;
    if (inside(x, y)) continue;
    P[w].x = x;
    P[w].y = y;
    P[w].i = j;
    ++w;
  }
  return w;
}

// An unsigned key whose order is the order of the doubles (-0.0 and +0.0 map to the same key).
inline std::uint64_t order_key(double v) {
  v += 0.0;  // -0.0 -> +0.0
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return (u & 0x8000000000000000ull) ? ~u : (u | 0x8000000000000000ull);
}

constexpr std::int64_t kRadixMin = 512;  // radix sort from this many points on (measured crossover)

// Sort P[0..n) in lex_less order: a stable LSD radix sort on x (one histogram pass for all eight
// digits, digits shared by every key skipped), then runs of equal x ordered by (y, index).
// T: scratch for n points. No allocation: the histograms live on the stack (8 KiB).
inline void sort_lex(HullPoint* P, std::int64_t n, HullPoint* T) {
  if (n < kRadixMin || n > 0x7fffffff) {
    std::sort(P, P + n, lex_less);
    return;
  }
  std::uint32_t hist[8][256] = {};
  for (std::int64_t j = 0; j < n; ++j) {
    const std::uint64_t k = order_key(P[j].x);
    for (int b = 0; b < 8; ++b) ++hist[b][(k >> (8 * b)) & 255u];
  }
  HullPoint* src = P;
  HullPoint* dst = T;
  const std::uint64_t k0 = order_key(P[0].x);
  for (int b = 0; b < 8; ++b) {
    const unsigned sh = 8u * static_cast<unsigned>(b);
    if (hist[b][(k0 >> sh) & 255u] == static_cast<std::uint32_t>(n)) continue;  // one digit value
    std::uint32_t off[256];
    std::uint32_t acc = 0;
    for (int d = 0; d < 256; ++d) {
      off[d] = acc;
      acc += hist[b][d];
    }
    for (std::int64_t j = 0; j < n; ++j) dst[off[(order_key(src[j].x) >> sh) & 255u]++] = src[j];
    HullPoint* t = src;
    src = dst;
    dst = t;
  }
  if (src != P)
    for (std::int64_t j = 0; j < n; ++j) P[j] = src[j];
  for (std::int64_t j = 0; j < n;) {  // ties in x: by (y, index)
    std::int64_t e = j + 1;
    while (e < n && P[e].x == P[j].x) ++e;
    if (e - j > 1) std::sort(P + j, P + e, lex_less);
    j = e;
  }
}

// Andrew's monotone chain over P[0..n) (any order; sorted in place). Writes the CCW strict hull,
// starting at the lexicographically smallest point, as HullPoints into C (capacity n + 1; also
// the sort's scratch).
inline std::int64_t monotone_chain(HullPoint* P, std::int64_t n, HullPoint* C) {
  if (n == 0) return 0;
  sort_lex(P, n, C);
  std::int64_t u = 1;  // dedupe coincident points, keeping the smallest index (first after sort)
  for (std::int64_t j = 1; j < n; ++j)
    if (!same_xy(P[j], P[u - 1])) P[u++] = P[j];
  if (u == 1) {
    C[0] = P[0];
    return 1;
  }
  std::int64_t len = 0;
  for (std::int64_t j = 0; j < u; ++j) {
    while (len >= 2 && orient(C[len - 2], C[len - 1], P[j]) <= 0) --len;
    C[len++] = P[j];
  }
  const std::int64_t lower = len + 1;
  for (std::int64_t j = u - 2; j >= 0; --j) {
    while (len >= lower && orient(C[len - 2], C[len - 1], P[j]) <= 0) --len;
    C[len++] = P[j];
  }
  return len - 1;  // the last point repeats the first
}

// Graham's scan as the paper describes it, in place on P[0..n): the hull is left in P[0..h),
// CCW, starting at p0 = the point with the lowest x (then lowest y, then smallest index).
//  (1) sort the other points by the angle of p0->p measured from the downward direction (the
//      direction to the paper's (x0, -inf)), i.e. counter-clockwise about p0; on equal angles keep
//      only the farthest point; Q = {p0, p1}, q0 = p0, q1 = p1, q2 = p2;
//  (2) if q0, q1, q2 turn counter-clockwise go to (3), else (4);
//  (3) push q2; (q0, q1) <- (q1, q2); q2 <- the next point; go to (5);
//  (4) pop q1; q1 <- q0, q0 <- the point below it in Q; go to (2);
//  (5) if q2 is p0 (all points used) output Q, else go to (2).
inline std::int64_t graham_scan(HullPoint* P, std::int64_t n) {
  if (n == 0) return 0;
  std::int64_t lo = 0;
  for (std::int64_t j = 1; j < n; ++j)
    if (lex_less(P[j], P[lo])) lo = j;
  std::swap(P[0], P[lo]);
  const HullPoint p0 = P[0];
  std::int64_t r = 1;  // drop points coincident with p0 (p0 has the smallest index among them)
  for (std::int64_t j = 1; j < n; ++j)
    if (!same_xy(P[j], p0)) P[r++] = P[j];
  if (r == 1) return 1;
  // Every remaining point has x > x0, or x = x0 and y > y0: all lie in a half-plane about p0,
  // where "b is counter-clockwise of a" is a strict weak order.
  std::sort(P + 1, P + r, [&p0](const HullPoint& a, const HullPoint& b) {
    const int o = orient(p0, a, b);
    if (o != 0) return o > 0;
    // Same ray from p0: farther first (farther = lexicographically larger), then smaller index.
    if (a.x != b.x) return a.x > b.x;
    if (a.y != b.y) return a.y > b.y;
    return a.i < b.i;
  });
  std::int64_t m = 2;  // keep the first (farthest, smallest index) point of each ray
  for (std::int64_t j = 2; j < r; ++j)
    if (orient(p0, P[m - 1], P[j]) != 0) P[m++] = P[j];
  if (m == 2) return 2;  // all points on one ray from p0: the two end points
  std::int64_t top = 1;  // Q = P[0..top]
  for (std::int64_t j = 2; j < m; ++j) {
    while (top >= 1 && orient(P[top - 1], P[top], P[j]) <= 0) --top;
    P[++top] = P[j];
  }
  return top + 1;
}

// ---- Chan's algorithm ------------------------------------------------------------------------
// The wrap runs clockwise in (x, y) (the paper's: reference point (x0, -inf), largest angle), so
// it works on group hulls stored clockwise, with the mirrored orientation cw() = -orient().

inline int cw(const HullPoint& a, const HullPoint& b, const HullPoint& c) { return -orient(a, b, c); }

// Is cand a better next wrap vertex from cur than best? (all points must lie on the right of
// cur -> next; among collinear candidates the farthest; among coincident ones the smallest index)
inline bool wrap_better(const HullPoint& cur, const HullPoint& best, const HullPoint& cand) {
  const int o = cw(cur, best, cand);
  if (o != 0) return o < 0;
  // cur is a strict hull vertex, so collinear candidates lie on the same ray from cur.
  if (best.x != cur.x) {
    if (cand.x != best.x) return (best.x > cur.x) ? cand.x > best.x : cand.x < best.x;
  } else if (cand.y != best.y) {
    return (best.y > cur.y) ? cand.y > best.y : cand.y < best.y;
  }
  if (cand.x != best.x || cand.y != best.y) return false;
  return cand.i < best.i;
}

// Best wrap candidate from cur within one group hull G[0..h) (clockwise); -1 if every point
// coincides with cur.
inline std::int64_t wrap_linear(const HullPoint* G, std::int64_t h, const HullPoint& cur) {
  std::int64_t best = -1;
  for (std::int64_t j = 0; j < h; ++j) {
    if (same_xy(G[j], cur)) continue;
    if (best < 0 || wrap_better(cur, G[best], G[j])) best = j;
  }
  return best;
}

// Tangent from cur to a strictly convex group hull by binary search (O(log h)); the result is
// certified locally (both neighbours strictly on the inner side, which by convexity makes it the
// unique tangent vertex), and any zero orientation or failed certificate falls back to the
// linear scan, so the answer is always exact.
inline std::int64_t wrap_tangent(const HullPoint* G, std::int64_t h, const HullPoint& p) {
  if (h <= 4) return wrap_linear(G, h, p);
  // In the mirrored frame G is counter-clockwise; s(i) = cw(p, g_i, g_{i+1}) > 0 where the angle
  // seen from p increases. We want q with s(q-1) < 0 < s(q).
  const int s0 = cw(p, G[0], G[1]);
  const int sl = cw(p, G[h - 1], G[0]);
  if (s0 == 0 || sl == 0) return wrap_linear(G, h, p);
  if (s0 > 0 && sl < 0) return 0;
  std::int64_t lo = 1, hi = h - 1;  // smallest c in [1, h-1] with P(c) (P(h-1) holds)
  while (lo < hi) {
    const std::int64_t c = lo + (hi - lo) / 2;
    const int sc = cw(p, G[c], G[c + 1]);
    const int tc = cw(p, G[0], G[c]);
    if (sc == 0 || tc == 0) return wrap_linear(G, h, p);
    const bool pred = (s0 > 0) ? (sc > 0 && tc < 0) : (sc > 0 || tc > 0);
    if (pred) hi = c;
    else lo = c + 1;
  }
  const std::int64_t c = lo;
  const std::int64_t nx = (c + 1 == h) ? 0 : c + 1;
  if (cw(p, G[c - 1], G[c]) < 0 && cw(p, G[c], G[nx]) > 0) return c;
  return wrap_linear(G, h, p);
}

// One round of Chan's algorithm with groups of m consecutive input points. Writes up to `limit`
// wrap vertices (clockwise from p0) into out; returns the count, or -1 if the wrap did not close
// within `limit` vertices and capped == false.
inline std::int64_t chan_round(const double* xy, std::int64_t n, std::int64_t rs, std::int64_t cs, std::int64_t m,
                               std::int64_t limit, bool capped, const HullPoint& p0, HullPoint* P, std::int64_t* cnt,
                               std::int64_t* out) {
  const std::int64_t groups = (n + m - 1) / m;
  for (std::int64_t g = 0; g < groups; ++g) {
    const std::int64_t b = g * m, e = std::min(n, b + m);
    HullPoint* G = P + b;
    load(xy + b * rs, e - b, rs, cs, G);
    for (std::int64_t j = 0; j < e - b; ++j) G[j].i = b + j;
    const std::int64_t h = graham_scan(G, e - b);
    std::reverse(G, G + h);  // clockwise
    cnt[g] = h;
  }
  // Locate p0 in its group's hull.
  std::int64_t gc = p0.i / m, pc = 0;
  {
    const HullPoint* G = P + gc * m;
    while (pc < cnt[gc] && G[pc].i != p0.i) ++pc;
  }
  HullPoint cur = p0;
  std::int64_t count = 0;
  out[count++] = p0.i;
  for (;;) {
    if (capped && count >= limit) return count;
    std::int64_t bg = -1, bp = -1;
    for (std::int64_t g = 0; g < groups; ++g) {
      const HullPoint* G = P + g * m;
      const std::int64_t h = cnt[g];
      std::int64_t c;
      if (g == gc) {
        if (h == 1) continue;
        c = (pc + 1 == h) ? 0 : pc + 1;
      } else {
        c = wrap_tangent(G, h, cur);
        if (c < 0) continue;
      }
      if (bg < 0 || wrap_better(cur, P[bg * m + bp], G[c])) {
        bg = g;
        bp = c;
      }
    }
    if (bg < 0) return count;  // every point coincides with p0
    const HullPoint& nxt = P[bg * m + bp];
    if (same_xy(nxt, p0)) return count;  // the wrap closed
    if (count >= limit) return -1;      // more than `limit` vertices: a bigger m is needed
    out[count++] = nxt.i;
    cur = nxt;
    gc = bg;
    pc = bp;
  }
}

}  // namespace hull_detail

// Convex hull of n points xy[j * row_stride + {0, col_stride}] (element strides).
//   method: monotone (default; with an Akl-Toussaint prefilter for large n), graham, chan.
//   k: cap on the number of vertices, chan only (-1: none; the real output-sensitive algorithm).
//   out: capacity >= n (or >= min(n, k)); count receives the number of vertices.
inline Status convex_hull(const double* xy, std::int64_t n, HullMethod method, std::int64_t k, const HullWorkspace& ws,
                          std::int64_t* out, std::int64_t& count, std::int64_t row_stride = 2,
                          std::int64_t col_stride = 1) {
  using namespace hull_detail;
  count = 0;
  if (n < 0 || (n > 0 && (xy == nullptr || out == nullptr))) return Status::invalid_input;
  if (k == 0 || k < -1 || (k > 0 && method != HullMethod::chan)) return Status::invalid_input;
  const HullWorkspaceSize need = hull_workspace_size(n, method, k);
  if (ws.n_points < need.points || ws.n_ints < need.ints || (need.points && !ws.points) || (need.ints && !ws.ints))
    return Status::capacity;
  if (n == 0) return Status::ok;
  HullPoint* P = ws.points;
  if (method != HullMethod::monotone && !load(xy, n, row_stride, col_stride, P)) return Status::invalid_input;
  switch (method) {
    case HullMethod::monotone: {
      std::int64_t u = n;
      if (n >= kAklMin) {
        u = load_filtered(xy, n, row_stride, col_stride, P);
        if (u < 0) return Status::invalid_input;
      } else if (!load(xy, n, row_stride, col_stride, P)) {
        return Status::invalid_input;
      }
      HullPoint* C = P + n;
      const std::int64_t h = monotone_chain(P, u, C);
      for (std::int64_t j = 0; j < h; ++j) out[j] = C[j].i;
      count = h;
      return Status::ok;
    }
    case HullMethod::graham: {
      const std::int64_t h = graham_scan(P, n);
      for (std::int64_t j = 0; j < h; ++j) out[j] = P[j].i;
      count = h;
      return Status::ok;
    }
    case HullMethod::chan: {
      HullPoint p0 = P[0];
      for (std::int64_t j = 1; j < n; ++j)
        if (lex_less(P[j], p0)) p0 = P[j];
      std::int64_t h = -1;
      if (k > 0) {
        const std::int64_t m = std::min(k, n);
        h = chan_round(xy, n, row_stride, col_stride, m, k, true, p0, P, ws.ints, out);
      } else {
        for (int t = 1; h < 0; ++t) {
          // m = min(2^(2^t), n): 4, 16, 256, 65536, then n.
          std::int64_t m = n;
          if (t <= 5) m = std::min<std::int64_t>(n, std::int64_t{1} << (1 << t));
          h = chan_round(xy, n, row_stride, col_stride, m, m, false, p0, P, ws.ints, out);
          if (m == n && h < 0) return Status::not_converged;  // unreachable: the wrap closes
        }
      }
      std::reverse(out + 1, out + h);  // counter-clockwise from p0
      count = h;
      return Status::ok;
    }
  }
  return Status::invalid_input;
}

// ---- tolerance for noisy hulls ---------------------------------------------------------------
// Rounding level of simplify_hull, relative to the hull's coordinate scale.  Measured: the
// projections of exactly collinear grid edges (6x5, 10x8, 4x4 planar grids, 900 random poses of the
// paper's camera) sit up to 3.9e-16 of the scale off their neighbours' line; 1e-12 leaves a margin
// of 2 500 and is 1e-9 px on a 1000 px image, far below any detector's noise.
constexpr double kHullRoundingTol = 1e-12;

// Drop hull vertices that lie within `tol` (same units as xy, e.g. pixels) of the line through
// their two neighbours, in place on the hull `out[0..count)` from convex_hull.  Passes run round
// the polygon (each vertex judged against its current neighbours) until a full pass drops nothing,
// so on return every remaining vertex is farther than tol from the line through its neighbours.
// At least three vertices are kept.  Whatever tol (0 included), a vertex within kHullRoundingTol x
// the hull's coordinate scale (its largest |x| or |y|) of its neighbours' line is dropped too: that
// is rounding, not geometry (the projections of an exactly collinear target edge come out strictly
// convex by about 1e-16 of the coordinates, which the exact predicates honour), so the hull of an
// exactly collinear edge keeps only its end points while the hull of points in general position is
// unchanged.  The result is still counter-clockwise and starts at its lowest-x (then
// lowest-y) vertex.  The kept vertices are a subset of the exact hull's, chosen by floating-point
// distances; everything the exact predicates decided (which points are on the hull) stands.
// Several drops along one nearly straight run may together move the boundary by more than tol.
inline Status simplify_hull(const double* xy, std::int64_t* out, std::int64_t& count, double tol,
                            std::int64_t row_stride = 2, std::int64_t col_stride = 1) {
  if (!(tol >= 0.0) || !std::isfinite(tol)) return Status::invalid_input;
  if (count <= 3) return Status::ok;
  auto X = [&](std::int64_t i) { return xy[i * row_stride]; };
  auto Y = [&](std::int64_t i) { return xy[i * row_stride + col_stride]; };
  // the coordinate scale: distances are judged on coordinates divided by it (no underflow of tiny
  // coordinates), against the larger of tol and the rounding level
  double S = 0.0;
  for (std::int64_t j = 0; j < count; ++j) S = std::max(S, std::max(std::abs(X(out[j])), std::abs(Y(out[j]))));
  if (!(S > 0.0) || !std::isfinite(S)) return Status::ok;
  const double inv = 1.0 / S;
  const double rtol = std::max(tol * inv, kHullRoundingTol);  // in units of S
  auto near_line = [&](std::int64_t a, std::int64_t b, std::int64_t c) {
    const double ux = (X(c) - X(a)) * inv, uy = (Y(c) - Y(a)) * inv;
    const double vx = (X(b) - X(a)) * inv, vy = (Y(b) - Y(a)) * inv;
    const double L = std::hypot(ux, uy);
    const double cr = std::abs(ux * vy - uy * vx);
    return !(L > 0.0) ? std::hypot(vx, vy) <= rtol : cr <= rtol * L;
  };
  for (bool changed = true; changed && count > 3;) {
    changed = false;
    std::int64_t w = 0;  // compaction: out[0..w) kept so far in this pass
    for (std::int64_t j = 0; j < count; ++j) {
      const std::int64_t remaining = w + (count - j);  // vertices still in the polygon
      if (remaining <= 3) {
        out[w++] = out[j];
        continue;
      }
      const std::int64_t a = w > 0 ? out[w - 1] : out[count - 1];
      const std::int64_t c = j + 1 < count ? out[j + 1] : out[0];
      if (near_line(a, out[j], c)) {
        changed = true;
        continue;
      }
      out[w++] = out[j];
    }
    count = w;
  }
  // restart at the lowest (x, y) vertex
  std::int64_t s0 = 0;
  for (std::int64_t j = 1; j < count; ++j)
    if (X(out[j]) < X(out[s0]) || (X(out[j]) == X(out[s0]) && Y(out[j]) < Y(out[s0]))) s0 = j;
  std::rotate(out, out + s0, out + count);
  return Status::ok;
}

}  // namespace hullnav
