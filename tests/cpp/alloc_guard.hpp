// Test-only: counts heap allocations so a test can assert that a code path makes none.
#pragma once
#include <cstdlib>
#include <new>

namespace test_alloc {
inline long& count() {
  static long c = 0;
  return c;
}
inline bool& armed() {
  static bool a = false;
  return a;
}
}  // namespace test_alloc

void* operator new(std::size_t n) {
  if (test_alloc::armed()) ++test_alloc::count();
  void* p = std::malloc(n ? n : 1);
  if (!p) std::abort();
  return p;
}
void* operator new[](std::size_t n) {
  if (test_alloc::armed()) ++test_alloc::count();
  void* p = std::malloc(n ? n : 1);
  if (!p) std::abort();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

// Arm the counter for the lifetime of a scope.
struct NoAllocScope {
  NoAllocScope() {
    test_alloc::count() = 0;
    test_alloc::armed() = true;
  }
  ~NoAllocScope() { test_alloc::armed() = false; }
  long allocations() const { return test_alloc::count(); }
};
