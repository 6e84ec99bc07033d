// hullnav — the selection engine's workspace: how much memory a call needs, and the caller's buffers.
//
// select_workspace_size(settings, m) says how many doubles, integers and hull points a call of
// hullnav::select with m input points needs; SelectWorkspace points at the caller's buffers.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hull.hpp"
#include "select.hpp"
#include "settings.hpp"

namespace hullnav {

struct SelectWorkspaceSize {
  std::size_t doubles = 0, ints = 0, hull_points = 0;
};

struct SelectWorkspace {
  double* d = nullptr;
  std::size_t nd = 0;
  std::int64_t* i = nullptr;
  std::size_t ni = 0;
  HullPoint* hp = nullptr;
  std::size_t nhp = 0;
};

namespace engine_detail {

inline std::int64_t clamp_k_max(std::int64_t m, std::int64_t k) { return (k <= 0 || k > m) ? m : k; }

inline int resolve_threads(int threads) {
  int T = threads > 0 ? threads : hardware_threads();
  if (T < 1) T = 1;
  if (T > kMaxBruteThreads) T = kMaxBruteThreads;
  return T;
}

// Method arena (after the engine's own buffers): enough for the algorithm, its exchange incumbent
// and greedy starts, and a certify relaxation (run after the method, in the same memory).  Linear
// in n for every method but max-area, whose dynamic programme needs (k + 1) h entries.
inline void method_arena(Method method, std::int64_t n, std::int64_t k, int T, std::size_t& nd, std::size_t& ni) {
  nd = optimal_workspace_doubles(n, k) + relax_workspace_doubles(n) + greedy_workspace_doubles(n) + 64;
  ni = optimal_workspace_ints(n, k) + greedy_workspace_ints(n) + 2 * static_cast<std::size_t>(n) + 64;
  if (method == Method::brute_force) ni += brute_force_workspace_ints(k, T);
  if (method == Method::max_area) {
    nd += max_area_workspace_doubles(n, k);
    ni += max_area_workspace_ints(n, k) + static_cast<std::size_t>(k);
  }
}

}  // namespace engine_detail

// Workspace for a call with m input points, for settings.method.  k: the settings' k (0, the hull
// size, sizes for the worst case k = m).  Linear in m except for max-area (quadratic); brute force
// adds 2k + 2 integers per thread.
inline SelectWorkspaceSize select_workspace_size(const SelectSettings& s, std::int64_t m) {
  SelectWorkspaceSize w;
  if (m < 0) m = 0;
  const std::int64_t k = engine_detail::clamp_k_max(m, s.k);
  const int T = s.method == Method::brute_force ? engine_detail::resolve_threads(s.threads) : 1;
  std::size_t nd, ni;
  engine_detail::method_arena(s.method, m, k, T, nd, ni);
  const std::size_t M = static_cast<std::size_t>(m);
  w.doubles = 12 * M + 2 * M + 2 * M + nd;  // rows, image coordinates, hull coordinates, method arena
  // hull points: the monotone chain's (the largest); hull ints: Chan's groups for any cap k >= 1
  w.hull_points = static_cast<std::size_t>(hull_workspace_size(m, HullMethod::monotone).points);
  w.ints = 4 * M + (M + 2) + ni;  // map, hull, selection, flags, Chan's groups, method arena
  return w;
}

}  // namespace hullnav
