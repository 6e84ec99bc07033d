// hullnav — the core's random numbers: splitmix64 and unbiased integers, in integer arithmetic only,
// so that every target and compiler draws the same sequence for a seed (no std:: distribution, whose
// algorithms differ between standard libraries).  Used by the random selection baseline (engine.hpp)
// and by the RANSAC sampler (ransac.hpp).
#pragma once

#include <cstdint>

namespace hullnav {

// splitmix64 (Steele, Lea & Flood 2014): a small, well-mixed generator; `x` is the state.
inline std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Uniform integer in [0, n) without modulo bias (Lemire's rejection); n >= 1.
inline std::uint64_t uniform_below(std::uint64_t& state, std::uint64_t n) {
  const std::uint64_t lim = (~std::uint64_t{0} - n + 1) % n;  // 2^64 mod n
  for (;;) {
    const std::uint64_t r = splitmix64(state);
    if (r >= lim) return r % n;
  }
}

}  // namespace hullnav
