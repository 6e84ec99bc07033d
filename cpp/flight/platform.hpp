// hullnav flight check — the few things the frame program needs from its platform.
//
// platform_linux.cpp implements them on Linux (host and aarch64 under qemu-user); startup_m7.cpp on
// the bare-metal Cortex-M7 (MPS2 AN500 under qemu-system-arm, output over Arm semihosting).
#pragma once

#include <cstddef>
#include <cstdint>

namespace flight {

// Write n bytes to the console (stdout, or the semihosting console). No allocation.
void write(const char* s, std::size_t n);

// A monotonic tick counter and its rate.
std::uint64_t ticks();
double tick_hz();

// Stack painting pattern, shared by the startup code (whole stack at reset) and the frame program
// (below the caller's frame before each measured call).
constexpr std::uint32_t kStackPattern = 0xA5C3E1F7u;

// High-water mark of the stack (bytes below its top still not holding the pattern) and the stack
// reserved, in bytes; the address of the stack's top. Bare metal only: -1 / 0 where the platform
// cannot tell (Linux).
std::int64_t stack_high_water();
std::int64_t stack_size();
std::uintptr_t stack_top();

// Calls into the C heap (malloc, calloc, realloc, free) since start. Linux: counted by wrapping the
// symbols at link time (-Wl,--wrap=malloc,...). Bare metal: the heap is a trap that stops the run,
// so a finished run had none.
std::int64_t heap_calls();

// Name of the target, printed in the first line of the output.
const char* target_name();

}  // namespace flight
