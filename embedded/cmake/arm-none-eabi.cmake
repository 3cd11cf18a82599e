# CMake toolchain file for bare-metal Arm Cortex-M with the GNU Arm Embedded toolchain
# (Debian: gcc-arm-none-eabi, libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-dev).
#   cmake -S embedded -B build-embedded -DCMAKE_TOOLCHAIN_FILE=embedded/cmake/arm-none-eabi.cmake
# The CPU and FPU flags are per target (embedded/CMakeLists.txt builds a Cortex-M7 and a
# Cortex-M4F image from one configure), so this file only names the tools.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJDUMP arm-none-eabi-objdump)
set(CMAKE_SIZE arm-none-eabi-size)

# No startup code or semihosting is configured yet when CMake probes the compilers:
# test them by building a static library, not by linking an executable.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Header-only Eigen is architecture-independent: find the host's copy (Debian's
# libeigen3-dev under /usr) even though the target system is "Generic".
list(APPEND CMAKE_PREFIX_PATH /usr)
