// hullnav flight check — Linux platform layer (host x86-64, or aarch64 under qemu-aarch64).
// Output goes through write(2), not stdio, so the program itself never asks for a buffer.
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include "platform.hpp"

namespace {
std::int64_t g_heap_calls = 0;
}

// Link with -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free: every heap call from the
// linked objects passes through here and is counted.
extern "C" {
void* __real_malloc(size_t);
void* __real_calloc(size_t, size_t);
void* __real_realloc(void*, size_t);
void __real_free(void*);
void* __wrap_malloc(size_t n) {
  ++g_heap_calls;
  return __real_malloc(n);
}
void* __wrap_calloc(size_t a, size_t b) {
  ++g_heap_calls;
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, size_t n) {
  ++g_heap_calls;
  return __real_realloc(p, n);
}
void __wrap_free(void* p) {
  if (p) ++g_heap_calls;
  __real_free(p);
}
}

namespace flight {

std::int64_t heap_calls() { return g_heap_calls; }


void write(const char* s, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(1, s, n);
    if (w <= 0) return;
    s += w;
    n -= static_cast<std::size_t>(w);
  }
}

std::uint64_t ticks() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

double tick_hz() { return 1e9; }

std::int64_t stack_high_water() { return -1; }
std::int64_t stack_size() { return -1; }
std::uintptr_t stack_top() { return 0; }

const char* target_name() {
#if defined(__aarch64__)
  return "aarch64-linux";
#elif defined(__x86_64__)
  return "host-x86_64";
#else
  return "host";
#endif
}

}  // namespace flight
