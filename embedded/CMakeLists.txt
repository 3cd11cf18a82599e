# quavctl on bare-metal Cortex-M: the mission firmware (src/mission.cpp) for QEMU's
# mps2-an500 (Cortex-M7, double-precision FPU, as on an STM32H7) and mps2-an386
# (Cortex-M4F, single-precision FPU, as on an STM32F4), each in float and double.
#   cmake -S embedded -B build-embedded -DCMAKE_TOOLCHAIN_FILE=embedded/cmake/arm-none-eabi.cmake
#   cmake --build build-embedded -j2
# scripts/embedded.sh builds, runs (qemu-system-arm -icount shift=0) and checks them.
cmake_minimum_required(VERSION 3.18)
project(quavctl_firmware LANGUAGES C CXX)

if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "embedded/ is firmware: configure it with "
                      "-DCMAKE_TOOLCHAIN_FILE=${CMAKE_CURRENT_SOURCE_DIR}/cmake/arm-none-eabi.cmake")
endif()

# The library exactly as a firmware project consumes it: the quavctl::quavctl target
# (headers + Eigen), no tests or benchmarks.
set(QUAVCTL_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(QUAVCTL_BUILD_BENCHMARKS OFF CACHE BOOL "" FORCE)
add_subdirectory(.. quavctl EXCLUDE_FROM_ALL)

# What quavctl needs from a firmware build: C++17, no exceptions, no RTTI. The rest is
# ordinary firmware practice (sections for --gc-sections, frame sizes for the record).
set(QUAV_FW_CXX_FLAGS -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit)
set(QUAV_FW_COMMON_FLAGS -O2 -mthumb -ffunction-sections -fdata-sections -fstack-usage
    -Wall -Wextra -Wdouble-promotion)

# The math policy of every image (include/quavctl/fast_pow.hpp): exact (the default) or fast.
option(QUAV_FW_MATH_FAST "Build the firmware with the fast math policy (QUAVCTL_MATH_FAST)" OFF)
if(QUAV_FW_MATH_FAST)
  add_compile_definitions(QUAVCTL_MATH_FAST)
endif()

# quav_firmware(<name> <board> <cpu> <fpu> <scalar> [extra definitions...])
function(quav_firmware name board cpu fpu scalar)
  add_executable(${name} src/mission.cpp src/controller_api.cpp src/platform_mcu.cpp src/startup.c)
  target_link_libraries(${name} PRIVATE quavctl::quavctl)
  set(arch -mcpu=${cpu} -mfpu=${fpu} -mfloat-abi=hard -mthumb)
  target_compile_options(${name} PRIVATE ${arch} ${QUAV_FW_COMMON_FLAGS}
                         $<$<COMPILE_LANGUAGE:CXX>:${QUAV_FW_CXX_FLAGS}>)
  # EIGEN_NO_DEBUG: no eigen_assert in firmware (they would pull in newlib's assert/printf).
  target_compile_definitions(${name} PRIVATE QUAV_SCALAR=${scalar} QUAV_BOARD="${board}" EIGEN_NO_DEBUG ${ARGN})
  # Linked by the C driver: header-only C++ without exceptions or RTTI needs no libstdc++.
  # newlib-nano with semihosting (librdimon) for printf and the exit status; our own
  # startup (src/startup.c) instead of newlib's crt0.
  target_link_options(${name} PRIVATE ${arch} -nostartfiles --specs=nano.specs --specs=rdimon.specs
                      -u _printf_float -Wl,--gc-sections
                      -L${CMAKE_CURRENT_SOURCE_DIR}/boards -T${CMAKE_CURRENT_SOURCE_DIR}/boards/${board}.ld
                      -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${name}.map)
  target_link_libraries(${name} PRIVATE m)
  set_target_properties(${name} PROPERTIES LINKER_LANGUAGE C SUFFIX .elf
                        LINK_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/boards/${board}.ld;${CMAKE_CURRENT_SOURCE_DIR}/boards/sections.ld")
endfunction()

quav_firmware(mission_m7_float  mps2-an500 cortex-m7 fpv5-d16    float)
quav_firmware(mission_m7_double mps2-an500 cortex-m7 fpv5-d16    double)
quav_firmware(mission_m4f_float  mps2-an386 cortex-m4 fpv4-sp-d16 float)
# software double: the first second of the flight only (src/mission.cpp)
quav_firmware(mission_m4f_double mps2-an386 cortex-m4 fpv4-sp-d16 double QUAV_CONTROL_STEPS=1000)
