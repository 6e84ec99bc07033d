// hullnav — the selection engine's workspace: how much memory a call needs, and the caller's buffers.
//
// select_workspace_size(settings, m) says how many doubles, integers and hull points a call of
// hullnav::select with m input points needs (a constant expression for constant settings);
// SelectWorkspace points at the caller's buffers, SelectWorkspace::carve lays them out in one byte
// buffer, and StaticSelectWorkspace<Bytes> owns one (static storage, no heap).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hull.hpp"
#include "select.hpp"
#include "settings.hpp"

namespace hullnav {

// What a call needs: doubles, integers and hull points.  bytes(): one buffer that holds all three,
// each region aligned, from any start address (SelectWorkspace::carve, StaticSelectWorkspace).
struct SelectWorkspaceSize {
  std::size_t doubles = 0, ints = 0, hull_points = 0;

  // The most a region's alignment can cost: a buffer of bytes() bytes fits at any address.
  static constexpr std::size_t kMaxAlign = alignof(double) > alignof(std::int64_t)
                                               ? (alignof(double) > alignof(HullPoint) ? alignof(double)
                                                                                       : alignof(HullPoint))
                                               : (alignof(std::int64_t) > alignof(HullPoint) ? alignof(std::int64_t)
                                                                                             : alignof(HullPoint));
  constexpr std::size_t bytes() const {
    return sizeof(double) * doubles + sizeof(std::int64_t) * ints + sizeof(HullPoint) * hull_points +
           3 * (kMaxAlign - 1);
  }
};

// The caller's buffers for one call of hullnav::select.  carve() lays the three regions out in one
// byte buffer; or point d, i and hp at three separate arrays.
struct SelectWorkspace {
  double* d = nullptr;
  std::size_t nd = 0;
  std::int64_t* i = nullptr;
  std::size_t ni = 0;
  HullPoint* hp = nullptr;
  std::size_t nhp = 0;

  // The regions of `size` in buffer[0, bytes): the doubles, then the integers, then the hull points,
  // each at its type's alignment.  A buffer that cannot hold them (size.bytes() always suffices), or
  // none, gives the empty workspace: hullnav::select then returns Status::capacity (reason capacity).
  static SelectWorkspace carve(void* buffer, std::size_t bytes, const SelectWorkspaceSize& size);
};

namespace engine_detail {

// Region at the next multiple of `align` from base + off, `count` elements of `elem` bytes; false
// when it does not end within `bytes` (no overflow).
inline bool carve_region(std::uintptr_t base, std::size_t bytes, std::size_t align, std::size_t elem, std::size_t count,
                         std::size_t& off, std::size_t& at) {
  const std::size_t pad = (align - (base + off) % align) % align;
  if (pad > bytes - off) return false;
  off += pad;
  if (count > (bytes - off) / elem) return false;
  at = off;
  off += elem * count;
  return true;
}

}  // namespace engine_detail

inline SelectWorkspace SelectWorkspace::carve(void* buffer, std::size_t bytes, const SelectWorkspaceSize& size) {
  if (!buffer) return SelectWorkspace{};
  const std::uintptr_t base = reinterpret_cast<std::uintptr_t>(buffer);
  std::size_t off = 0, od = 0, oi = 0, oh = 0;
  using engine_detail::carve_region;
  if (!carve_region(base, bytes, alignof(double), sizeof(double), size.doubles, off, od) ||
      !carve_region(base, bytes, alignof(std::int64_t), sizeof(std::int64_t), size.ints, off, oi) ||
      !carve_region(base, bytes, alignof(HullPoint), sizeof(HullPoint), size.hull_points, off, oh))
    return SelectWorkspace{};
  unsigned char* p = static_cast<unsigned char*>(buffer);
  SelectWorkspace ws;
  ws.d = reinterpret_cast<double*>(p + od);
  ws.nd = size.doubles;
  ws.i = reinterpret_cast<std::int64_t*>(p + oi);
  ws.ni = size.ints;
  ws.hp = reinterpret_cast<HullPoint*>(p + oh);
  ws.nhp = size.hull_points;
  return ws;
}

namespace engine_detail {

constexpr std::int64_t clamp_k_max(std::int64_t m, std::int64_t k) { return (k <= 0 || k > m) ? m : k; }

// The brute-force threads a call starts: threads, or hardware concurrency for 0 (at run time), at
// most kMaxBruteThreads.
inline int resolve_threads(int threads) {
  int T = threads > 0 ? threads : hardware_threads();
  if (T < 1) T = 1;
  if (T > kMaxBruteThreads) T = kMaxBruteThreads;
  return T;
}

// The threads the workspace reserves for: threads (at most kMaxBruteThreads), and kMaxBruteThreads
// for 0, since hardware concurrency is known only at run time -- so the size is a constant
// expression, the same on every machine, and holds whatever resolve_threads gives.
constexpr int workspace_threads(int threads) {
  return threads > 0 && threads < kMaxBruteThreads ? threads : kMaxBruteThreads;
}

// Method arena (after the engine's own buffers): enough for the algorithm, its exchange incumbent
// and greedy starts, and a certify relaxation (run after the method, in the same memory).  Linear
// in n for every method but max-area, whose dynamic programme needs (k + 1) h entries.
constexpr void method_arena(Method method, std::int64_t n, std::int64_t k, int T, std::size_t& nd, std::size_t& ni) {
  nd = optimal_workspace_doubles(n, k) + relax_workspace_doubles(n) + greedy_workspace_doubles(n) + 64;
  ni = optimal_workspace_ints(n, k) + greedy_workspace_ints(n) + 2 * static_cast<std::size_t>(n) + 64;
  if (method == Method::brute_force) ni += brute_force_workspace_ints(k, T);
  if (method == Method::max_area) {
    nd += max_area_workspace_doubles(n, k);
    ni += max_area_workspace_ints(n, k) + static_cast<std::size_t>(k);
  }
}

}  // namespace engine_detail

// Workspace for a call with m input points, for settings.method: a constant expression for constant
// settings (a static buffer: StaticSelectWorkspace<select_workspace_size(settings, kMax).bytes()>).
// k: the settings' k (0, the hull size, sizes for the worst case k = m).  Linear in m except for
// max-area (quadratic); brute force adds 2k + 2 integers per thread (threads = 0 reserves for
// kMaxBruteThreads).
constexpr SelectWorkspaceSize select_workspace_size(const SelectSettings& s, std::int64_t m) {
  SelectWorkspaceSize w;
  if (m < 0) m = 0;
  const std::int64_t k = engine_detail::clamp_k_max(m, s.k);
  const int T = s.method == Method::brute_force ? engine_detail::workspace_threads(s.threads) : 1;
  std::size_t nd = 0, ni = 0;
  engine_detail::method_arena(s.method, m, k, T, nd, ni);
  const std::size_t M = static_cast<std::size_t>(m);
  w.doubles = 12 * M + 2 * M + 2 * M + nd;  // rows, image coordinates, hull coordinates, method arena
  // hull points: the monotone chain's (the largest); hull ints: Chan's groups for any cap k >= 1
  w.hull_points = static_cast<std::size_t>(hull_workspace_size(m, HullMethod::monotone).points);
  w.ints = 4 * M + (M + 2) + ni;  // map, hull, selection, flags, Chan's groups, method arena
  return w;
}

// The larger of two needs, region by region (one buffer for calls of several methods or sizes).
constexpr SelectWorkspaceSize select_workspace_max(const SelectWorkspaceSize& a, const SelectWorkspaceSize& b) {
  SelectWorkspaceSize w;
  w.doubles = a.doubles > b.doubles ? a.doubles : b.doubles;
  w.ints = a.ints > b.ints ? a.ints : b.ints;
  w.hull_points = a.hull_points > b.hull_points ? a.hull_points : b.hull_points;
  return w;
}

// A static, aligned buffer of Bytes bytes for the engine (no heap):
//
//     constexpr hullnav::SelectSettings kSettings = ...;
//     static hullnav::StaticSelectWorkspace<hullnav::select_workspace_size(kSettings, kMax).bytes()> buf;
//     hullnav::SelectWorkspace ws = buf.workspace(settings, m);   // any m <= kMax
//
// workspace() carves the exact need of one call; it is the empty workspace (select returns
// Status::capacity) when the need exceeds Bytes.
template <std::size_t Bytes>
class StaticSelectWorkspace {
 public:
  static constexpr std::size_t kBytes = Bytes;
  SelectWorkspace workspace(const SelectWorkspaceSize& size) { return SelectWorkspace::carve(buffer_, Bytes, size); }
  SelectWorkspace workspace(const SelectSettings& s, std::int64_t m) { return workspace(select_workspace_size(s, m)); }
  unsigned char* data() { return buffer_; }

 private:
  alignas(SelectWorkspaceSize::kMaxAlign) unsigned char buffer_[Bytes];
};

}  // namespace hullnav
