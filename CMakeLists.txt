cmake_minimum_required(VERSION 3.18)
include(cmake/quavctlVersion.cmake)  # QUAVCTL_VERSION from include/quavctl/version.hpp, the one place it is written
project(quavctl VERSION ${QUAVCTL_VERSION} LANGUAGES CXX
        DESCRIPTION "Adaptive sliding-mode cascaded flight control for quadrotors with time-varying load")

# ccache when installed (scripts/setup.sh installs it): a rebuild of unchanged sources is a
# cache hit. The sloppiness lets it cache the precompiled headers of the tests and the
# translation units that include them. QUAVCTL_CCACHE=OFF, or a launcher of your own, wins.
option(QUAVCTL_CCACHE "Compile through ccache when it is installed" ON)
if(QUAVCTL_CCACHE AND NOT SKBUILD AND NOT CMAKE_CXX_COMPILER_LAUNCHER AND NOT DEFINED ENV{CMAKE_CXX_COMPILER_LAUNCHER})
  find_program(QUAVCTL_CCACHE_PROGRAM ccache)
  if(QUAVCTL_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
        CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime ${QUAVCTL_CCACHE_PROGRAM})
  endif()
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(QUAVCTL_BUILD_TESTS "Build the C++ tests (GoogleTest)" ${PROJECT_IS_TOP_LEVEL})
option(QUAVCTL_BUILD_BENCHMARKS "Build the C++ benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(QUAVCTL_BUILD_PYTHON "Build the pybind11 extension" OFF)
option(QUAVCTL_PYTHON_MATH_FAST "Build the pybind11 extension in the fast math policy (QUAVCTL_MATH_FAST)" OFF)
option(QUAVCTL_BUILD_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(SKBUILD)
  set(QUAVCTL_BUILD_PYTHON ON)
  set(QUAVCTL_BUILD_TESTS OFF)
  set(QUAVCTL_BUILD_BENCHMARKS OFF)
endif()

# Eigen: Debian's libeigen3-dev first; the cmeel-eigen wheel (a build requirement of
# the Python package) as a fallback for machines without it and without root.
find_package(Eigen3 3.4 CONFIG QUIET)
if(NOT Eigen3_FOUND)
  find_package(Python COMPONENTS Interpreter QUIET)
  if(Python_FOUND)
    execute_process(
      COMMAND "${Python_EXECUTABLE}" -c
        "import os, sys; print(';'.join(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))), end='')"
      OUTPUT_VARIABLE _cmeel_prefixes ERROR_QUIET)
    list(APPEND CMAKE_PREFIX_PATH ${_cmeel_prefixes})
  endif()
  find_package(Eigen3 3.4 CONFIG REQUIRED)
endif()

add_library(quavctl INTERFACE)
add_library(quavctl::quavctl ALIAS quavctl)
target_compile_features(quavctl INTERFACE cxx_std_17)
target_include_directories(quavctl INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(quavctl INTERFACE Eigen3::Eigen)

# ---- install: headers, target, package config and version file ----
if(NOT SKBUILD)
  install(DIRECTORY include/quavctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS quavctl EXPORT quavctlTargets)
  install(EXPORT quavctlTargets NAMESPACE quavctl:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/quavctl)
  configure_package_config_file(cmake/quavctlConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/quavctlConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/quavctl)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quavctlConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quavctlConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/quavctlConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/quavctl)
endif()

if(QUAVCTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(QUAVCTL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(QUAVCTL_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()
if(QUAVCTL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
