// hullnav flight check — bare-metal Cortex-M7 startup and platform layer for the Arm MPS2 AN500
// machine model (qemu-system-arm -M mps2-an500): vector table, reset handler, semihosting console,
// a 64-bit tick counter on the CMSDK APB timer 0, steady_clock::now() on that timer, and the few
// hooks the C library asks for. Linked with -nostartfiles against mps2_an500.ld and no syscall stubs
// (no librdimon, no libnosys): a call that needs an operating system (a heap through _sbrk, a file)
// fails to link instead of hiding in the image.
//
// Memory map used (AN500): 0x00000000 4 MiB ZBT SSRAM1 as "flash" (vectors, code, constants, the
// initial values of .data); 0x20000000 4 MiB ZBT SSRAM2/3 as RAM (stack first, then .data, .bss).
#include <chrono>
#include <cstddef>
#include <cstdint>

#include "platform.hpp"

extern "C" {
// Linker-script symbols.
extern std::uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _sstack[], _estack[];
extern void (*__preinit_array_start[])(), (*__preinit_array_end[])();
extern void (*__init_array_start[])(), (*__init_array_end[])();
int main();
void Reset_Handler();
void Default_Handler();
}

namespace {

// ---------------------------------------------------------------------------------------------
// Arm semihosting (bkpt 0xAB on M-profile).
constexpr std::uint32_t SYS_WRITE0 = 0x04, SYS_EXIT = 0x18;
constexpr std::uint32_t ADP_Stopped_ApplicationExit = 0x20026, ADP_Stopped_RunTimeErrorUnknown = 0x20023;

inline std::uint32_t semihost(std::uint32_t op, const void* arg) {
  register std::uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void put_z(const char* s) { semihost(SYS_WRITE0, s); }

[[noreturn]] void semihost_exit(int code) {
  // AArch32 SYS_EXIT takes the reason itself in r1; QEMU exits 0 for ApplicationExit, 1 otherwise.
  semihost(SYS_EXIT,
           reinterpret_cast<const void*>(code == 0 ? ADP_Stopped_ApplicationExit : ADP_Stopped_RunTimeErrorUnknown));
  for (;;) __asm__ volatile("wfi");
}

// ---------------------------------------------------------------------------------------------
// CMSDK APB timer 0: a 32-bit down-counter at PCLK = 25 MHz, extended to 64 bits in software.
struct CmsdkTimer {
  volatile std::uint32_t ctrl, value, reload, intstatus;
};
CmsdkTimer* const kTimer0 = reinterpret_cast<CmsdkTimer*>(0x40000000u);
constexpr double kTimerHz = 25e6;
std::uint32_t g_timer_last = 0xFFFFFFFFu;
std::uint64_t g_timer_acc = 0;

void timer_start() {
  kTimer0->ctrl = 0;
  kTimer0->reload = 0xFFFFFFFFu;
  kTimer0->value = 0xFFFFFFFFu;
  kTimer0->ctrl = 1;  // enable, no interrupt
  g_timer_last = kTimer0->value;
}

// ---------------------------------------------------------------------------------------------
// Stack painting over the whole stack region: the program's high-water mark at exit.
using flight::kStackPattern;

__attribute__((noinline)) void paint_stack() {
  const std::uintptr_t here = reinterpret_cast<std::uintptr_t>(__builtin_frame_address(0)) - 64;
  for (std::uint32_t* p = _sstack; reinterpret_cast<std::uintptr_t>(p) < here; ++p)
    *reinterpret_cast<volatile std::uint32_t*>(p) = kStackPattern;
}

}  // namespace

namespace flight {

void write(const char* s, std::size_t n) {
  char buf[257];
  while (n > 0) {
    const std::size_t c = n < 256 ? n : 256;
    for (std::size_t j = 0; j < c; ++j) buf[j] = s[j];
    buf[c] = 0;
    put_z(buf);
    s += c;
    n -= c;
  }
}

std::uint64_t ticks() {
  const std::uint32_t now = kTimer0->value;
  g_timer_acc += static_cast<std::uint32_t>(g_timer_last - now);  // down-counter, modulo 2^32
  g_timer_last = now;
  return g_timer_acc;
}

double tick_hz() { return kTimerHz; }

const char* target_name() { return "cortex-m7-mps2-an500"; }

std::int64_t stack_high_water() {
  const std::uint32_t* p = _sstack;
  while (p < _estack && *p == kStackPattern) ++p;
  return static_cast<std::int64_t>(reinterpret_cast<std::uintptr_t>(_estack) - reinterpret_cast<std::uintptr_t>(p));
}

std::int64_t heap_calls() { return 0; }  // the heap is a trap: a finished run made no call

std::uintptr_t stack_top() { return reinterpret_cast<std::uintptr_t>(_estack); }

std::int64_t stack_size() {
  return static_cast<std::int64_t>(reinterpret_cast<std::uintptr_t>(_estack) -
                                   reinterpret_cast<std::uintptr_t>(_sstack));
}

}  // namespace flight

// The core's time limits read std::chrono::steady_clock. libstdc++'s own now() (chrono.o) is built
// with exceptions and calls gettimeofday(); this platform's definition replaces it, so neither the
// personality routine nor an OS call enters the image.
namespace std {
namespace chrono {
inline namespace _V2 {
steady_clock::time_point steady_clock::now() noexcept {
  const std::uint64_t t = flight::ticks();
  return time_point(duration(static_cast<duration::rep>(t * 40u)));  // 25 MHz ticks -> ns
}
}  // namespace _V2
}  // namespace chrono
}  // namespace std

extern "C" {

// newlib's assert() (Eigen's eigen_assert) calls this; its own version formats with fiprintf.
[[noreturn]] void __assert_func(const char* file, int line, const char* func, const char* expr) {
  (void)line;
  put_z("\nassertion failed: ");
  put_z(expr);
  put_z(" in ");
  put_z(func ? func : "?");
  put_z(" at ");
  put_z(file);
  put_z("\n");
  semihost_exit(1);
}

// The heap is poisoned: a call to malloc/free stops the program with a message. Eigen's generic
// kernels keep a heap fallback for temporaries above EIGEN_STACK_ALLOCATION_LIMIT (128 KiB) that the
// core's fixed-size 6x6 / 9x9 / 12x12 matrices never take; these definitions keep newlib's allocator
// (and its _sbrk) out of the image and turn any real allocation into a failed run.
[[noreturn]] static void heap_trap(const char* what) {
  put_z("\nheap use: ");
  put_z(what);
  put_z(" called on the flight path\n");
  semihost_exit(1);
}
void* malloc(std::size_t) { heap_trap("malloc"); }
void free(void* p) {
  if (p) heap_trap("free");
}
void* calloc(std::size_t, std::size_t) { heap_trap("calloc"); }
void* realloc(void*, std::size_t) { heap_trap("realloc"); }

[[noreturn]] void abort() {
  put_z("\nabort\n");
  semihost_exit(1);
}

[[noreturn]] void _exit(int code) { semihost_exit(code); }

void Default_Handler() {
  put_z("\nfault: unexpected exception or interrupt\n");
  semihost_exit(1);
}

__attribute__((noreturn)) void Reset_Handler() {
  // Enable the FPU (CP10, CP11 full access) before any floating-point instruction.
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u) |= (0xFu << 20);
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  for (std::uint32_t *s = _sidata, *d = _sdata; d < _edata;) *d++ = *s++;
  for (std::uint32_t* d = _sbss; d < _ebss;) *d++ = 0;
  paint_stack();
  timer_start();
  for (auto p = __preinit_array_start; p < __preinit_array_end; ++p) (*p)();
  for (auto p = __init_array_start; p < __init_array_end; ++p) (*p)();
  const int rc = main();
  semihost_exit(rc);
}

// The vector table: initial stack pointer, reset, and the Cortex-M7 system exceptions.
// clang-format off
__attribute__((section(".isr_vector"), used)) void (*const g_vectors[16 + 32])() = {
    reinterpret_cast<void (*)()>(_estack),
    Reset_Handler,
    Default_Handler,  // NMI
    Default_Handler,  // HardFault
    Default_Handler,  // MemManage
    Default_Handler,  // BusFault
    Default_Handler,  // UsageFault
    nullptr, nullptr, nullptr, nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    Default_Handler,  // SysTick
    // 32 device interrupts (AN500): none is enabled; any that fires is a fault.
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler,
};
// clang-format on

}  // extern "C"
