// hullnav — robust geometric predicates.
//
// orient2d(a, b, c) returns the sign of the determinant
//     | ax - cx   ay - cy |
//     | bx - cx   by - cy |
// i.e. +1 when a, b, c turn counter-clockwise (c lies left of the directed line a -> b), -1 when
// clockwise, 0 when exactly collinear.  The sign is exact for every triple of finite doubles.
//
// How: a floating-point filter with a proven error bound (Shewchuk 1997, "Adaptive precision
// floating-point arithmetic and fast robust geometric predicates", the bound ccwerrboundA =
// (3 + 16 eps) eps), widened by an absolute term that covers underflow in the two products.
// When the filter cannot certify the sign (|det| within the bound, or an intermediate overflowed)
// the determinant is evaluated exactly: it equals the sum of six products of input coordinates,
//     ax by - ax cy - cx by - ay bx + ay cx + bx cy,
// each of which is an exact 106-bit integer times a power of two; the positive and negative
// products are accumulated into two fixed-size big integers on the stack (at most 68 words: the
// whole exponent range of double) and compared.  No heap, no exceptions, no FMA or long double
// needed, and it does not depend on the rounding mode being anything but the default.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace hullnav {

namespace detail {

// Shewchuk's ccwerrboundA with eps = 2^-53.
constexpr double kCcwErrBoundA = (3.0 + 16.0 * 1.1102230246251565e-16) * 1.1102230246251565e-16;
// Absolute slack covering the (at most two) underflowing products: each loses < 2^-1074.
constexpr double kUnderflowSlack = 1e-300;

struct Decomposed {
  std::uint64_t mant;  // |v| = mant * 2^exp, mant < 2^53
  int exp;
  bool neg;
};

inline Decomposed decompose(double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  Decomposed d;
  d.neg = (bits >> 63) != 0;
  const int e = static_cast<int>((bits >> 52) & 0x7ff);
  const std::uint64_t f = bits & ((std::uint64_t{1} << 52) - 1);
  if (e == 0) {
    d.mant = f;
    d.exp = -1074;
  } else {
    d.mant = f | (std::uint64_t{1} << 52);
    d.exp = e - 1075;
  }
  return d;
}

// 64 x 64 -> 128 bit product, portable.
inline void mul64(std::uint64_t a, std::uint64_t b, std::uint64_t& lo, std::uint64_t& hi) {
  const std::uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
  const std::uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
  const std::uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
  lo = (p00 & 0xffffffffu) | (mid << 32);
  hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

constexpr int kBigWords = 68;  // (2 * 971 + 2148 + 106 + 2) bits / 64, rounded up, plus slack

inline void big_add_shifted(std::uint64_t* big, int words, std::uint64_t lo, std::uint64_t hi, int shift) {
  const int w = shift >> 6, b = shift & 63;
  std::uint64_t part[3];
  part[0] = lo << b;
  part[1] = b ? ((hi << b) | (lo >> (64 - b))) : hi;
  part[2] = b ? (hi >> (64 - b)) : 0;
  std::uint64_t carry = 0;
  for (int i = w; i < words; ++i) {
    const std::uint64_t add = (i - w < 3) ? part[i - w] : 0;
    if (i - w >= 3 && carry == 0) break;
    const std::uint64_t s1 = big[i] + add;
    const std::uint64_t c1 = s1 < add ? 1 : 0;
    const std::uint64_t s2 = s1 + carry;
    const std::uint64_t c2 = s2 < carry ? 1 : 0;
    big[i] = s2;
    carry = c1 + c2;
  }
}

// Exact sign of sum_i sgn_i * u_i * v_i over six products (finite doubles).
inline int exact_sign_of_products(const double* u, const double* v, const int* sgn, int count) {
  Decomposed du[6], dv[6];
  int emin = 1 << 20, emax = -(1 << 20);
  bool any = false;
  bool live[6];
  for (int i = 0; i < count; ++i) {
    du[i] = decompose(u[i]);
    dv[i] = decompose(v[i]);
    live[i] = du[i].mant != 0 && dv[i].mant != 0;
    if (!live[i]) continue;
    any = true;
    const int e = du[i].exp + dv[i].exp;
    if (e < emin) emin = e;
    if (e > emax) emax = e;
  }
  if (!any) return 0;
  const int words = (emax - emin + 106 + 4) / 64 + 2;
  std::uint64_t pos[kBigWords], neg[kBigWords];
  for (int i = 0; i < words; ++i) pos[i] = neg[i] = 0;
  for (int i = 0; i < count; ++i) {
    if (!live[i]) continue;
    std::uint64_t lo, hi;
    mul64(du[i].mant, dv[i].mant, lo, hi);
    const bool negative = (sgn[i] < 0) != (du[i].neg != dv[i].neg);
    big_add_shifted(negative ? neg : pos, words, lo, hi, du[i].exp + dv[i].exp - emin);
  }
  for (int i = words - 1; i >= 0; --i) {
    if (pos[i] != neg[i]) return pos[i] > neg[i] ? 1 : -1;
  }
  return 0;
}

}  // namespace detail

// Exact orientation, no filter (exposed for tests).
inline int orient2d_exact(double ax, double ay, double bx, double by, double cx, double cy) {
  // Cheap exact zero: both products have an exactly zero factor.
  if ((ax == cx || by == cy) && (ay == cy || bx == cx)) return 0;
  const double u[6] = {ax, ax, cx, ay, ay, bx};
  const double v[6] = {by, cy, by, bx, cx, cy};
  const int s[6] = {+1, -1, -1, -1, +1, +1};
  return detail::exact_sign_of_products(u, v, s, 6);
}

// The plain floating-point determinant (not robust; for callers that only need a hint).
inline double orient2d_fast(double ax, double ay, double bx, double by, double cx, double cy) {
  return (ax - cx) * (by - cy) - (ay - cy) * (bx - cx);
}

// Exact sign of the orientation of (a, b, c): +1 counter-clockwise, -1 clockwise, 0 collinear.
// Requires finite inputs (callers check; NaN/inf give an unspecified sign, never UB).
inline int orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  const double detleft = (ax - cx) * (by - cy);
  const double detright = (ay - cy) * (bx - cx);
  const double det = detleft - detright;
  const double errbound = detail::kCcwErrBoundA * (std::fabs(detleft) + std::fabs(detright)) + detail::kUnderflowSlack;
  if (det > errbound) return 1;
  if (-det > errbound) return -1;
  return orient2d_exact(ax, ay, bx, by, cx, cy);
}

}  // namespace hullnav
