// platform_host.cpp - the host side of platform.hpp: nothing is measured on the host.
#include "platform.hpp"

namespace board {
bool measures() noexcept { return false; }
const char* name() noexcept { return "host"; }
void timer_start() noexcept {}
std::uint32_t ticks() noexcept { return 0; }
void known_loop(std::uint32_t) noexcept {}
std::uintptr_t stack_paint(std::uint32_t) noexcept { return 0; }
std::uint32_t stack_depth(std::uintptr_t, std::uint32_t) noexcept { return 0; }
std::uint32_t stack_free() noexcept { return 0; }
bool fault_test_requested() noexcept { return false; }
void provoke_fault() noexcept {}
}  // namespace board
