// platform.hpp - what the mission needs from the machine it runs on: a tick counter,
// stack painting, and the semihosting command line. platform_mcu.cpp implements it on
// the MPS2 boards under QEMU; platform_host.cpp on the host, where nothing is measured
// (measures() is false) and the mission only prints its trace for the comparison.
#pragma once

#include <cstdint>

namespace board {

/// True on the emulated MCU (timer and stack figures are meaningful).
bool measures() noexcept;

/// Board name, e.g. "mps2-an500", or "host".
const char* name() noexcept;

/// Start the free-running tick counter (the CMSDK APB timer 0 at 0x40000000, 25 MHz).
void timer_start() noexcept;
/// Ticks since timer_start(). With QEMU's -icount shift=0 one instruction takes 1 ns of
/// virtual time, so one 25 MHz tick is 40 instructions.
std::uint32_t ticks() noexcept;
constexpr std::uint32_t kInstructionsPerTick = 40;

/// Runs a loop of exactly 2 * n + 1 instructions (subs; bne; and the final bx lr).
void known_loop(std::uint32_t n) noexcept;

/// Paint the `depth` bytes of stack below the caller's stack pointer (bounded by the
/// stack's limit) and return that stack pointer; stack_depth(sp, depth) then returns how
/// far below it the stack has been written since (`depth` itself: the paint was too shallow).
std::uintptr_t stack_paint(std::uint32_t depth) noexcept;
std::uint32_t stack_depth(std::uintptr_t sp, std::uint32_t depth) noexcept;
/// Bytes between the stack limit and the caller's stack pointer (what can be painted).
std::uint32_t stack_free() noexcept;

/// True when the emulator was started with the argument "fault": the mission then makes
/// a bad memory access on purpose, so the test sees that a fault ends the run nonzero.
bool fault_test_requested() noexcept;
void provoke_fault() noexcept;

}  // namespace board
