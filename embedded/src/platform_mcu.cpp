// platform_mcu.cpp - platform.hpp on the MPS2 boards (QEMU mps2-an500 / mps2-an386).
#include <cstring>

#include "platform.hpp"

#ifndef QUAV_BOARD
#error "QUAV_BOARD (the board name) must be defined"
#endif

extern "C" {
extern std::uint32_t __stack_limit;
}

namespace {

// CMSDK APB timer 0 (ARM DDI 0479, Cortex-M System Design Kit): a 32-bit down-counter.
struct CmsdkTimer {
  volatile std::uint32_t ctrl;    // 0x00: bit 0 enable
  volatile std::uint32_t value;   // 0x04: current value
  volatile std::uint32_t reload;  // 0x08: reload value
  volatile std::uint32_t intstatus;
};
CmsdkTimer& timer0() { return *reinterpret_cast<CmsdkTimer*>(0x40000000u); }

constexpr std::uint32_t kPaint = 0xA5A5A5A5u;

std::uint32_t semihost(std::uint32_t op, void* arg) {
  register std::uint32_t r0 __asm__("r0") = op;
  register void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

namespace board {

bool measures() noexcept { return true; }
const char* name() noexcept { return QUAV_BOARD; }

void timer_start() noexcept {
  CmsdkTimer& t = timer0();
  t.ctrl = 0;
  t.reload = 0xFFFFFFFFu;
  t.value = 0xFFFFFFFFu;
  t.ctrl = 1;
}

std::uint32_t ticks() noexcept { return 0xFFFFFFFFu - timer0().value; }

}  // namespace board

// Exactly 2n + 1 instructions: n times (subs, bne), then bx lr (n >= 1).
extern "C" __attribute__((naked, noinline)) void quav_known_loop(std::uint32_t) {
  __asm__ volatile(
      "1: subs r0, r0, #1\n"
      "bne 1b\n"
      "bx lr\n");
}

// Paints [max(sp - depth, __stack_limit), sp) with kPaint, sp being the caller's stack
// pointer (the function pushes nothing), and returns sp.
extern "C" __attribute__((naked, noinline)) std::uintptr_t quav_stack_paint(std::uint32_t) {
  __asm__ volatile(
      "mov r1, sp\n"
      "subs r2, r1, r0\n"
      "ldr r3, =__stack_limit\n"
      "cmp r2, r3\n"
      "it lo\n"
      "movlo r2, r3\n"
      "ldr r3, =0xA5A5A5A5\n"
      "1: cmp r2, r1\n"
      "bhs 2f\n"
      "str r3, [r2], #4\n"
      "b 1b\n"
      "2: mov r0, r1\n"
      "bx lr\n"
      ".ltorg\n");
}

namespace board {

void known_loop(std::uint32_t n) noexcept { quav_known_loop(n); }

std::uintptr_t stack_paint(std::uint32_t depth) noexcept { return quav_stack_paint(depth); }

std::uint32_t stack_depth(std::uintptr_t sp, std::uint32_t depth) noexcept {
  // The lowest painted word that no longer holds the paint is the deepest the stack
  // reached; a result of `depth` means the paint was too shallow.
  const std::uintptr_t limit = reinterpret_cast<std::uintptr_t>(&__stack_limit);
  const std::uint32_t* p = reinterpret_cast<const std::uint32_t*>(sp - depth < limit ? limit : sp - depth);
  const std::uint32_t* top = reinterpret_cast<const std::uint32_t*>(sp);
  while (p < top && *p == kPaint) ++p;
  return std::uint32_t(sp - reinterpret_cast<std::uintptr_t>(p));
}

std::uint32_t stack_free() noexcept {
  std::uintptr_t sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  return std::uint32_t(sp - reinterpret_cast<std::uintptr_t>(&__stack_limit));
}

bool fault_test_requested() noexcept {
  // SYS_GET_CMDLINE (0x15): QEMU passes "-semihosting-config ...,arg=<prog>,arg=fault".
  static char buf[128];
  struct {
    char* ptr;
    std::uint32_t len;
  } block = {buf, sizeof(buf)};
  if (semihost(0x15, &block) != 0) return false;
  return std::strstr(buf, "fault") != nullptr;
}

void provoke_fault() noexcept {
  // Nothing is mapped at 0xF0000000 on MPS2: the load raises a BusFault, escalated to
  // HardFault (the configurable faults are not enabled), whose handler exits with 3.
  volatile std::uint32_t* bad = reinterpret_cast<volatile std::uint32_t*>(0xF0000000u);
  (void)*bad;
}

}  // namespace board
