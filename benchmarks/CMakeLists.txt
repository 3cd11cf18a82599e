# quavctl benchmarks: cost of one CascadeController::step and one Plant::rk4_step,
# float and double, in the exact and the fast math policy. Not a test (not registered with
# ctest); run bench_step / bench_step_fast by hand.
# Google Benchmark when available (Debian: libbenchmark-dev), else a std::chrono harness.
find_package(benchmark CONFIG QUIET)

# bench_step: the exact math policy (the default build); bench_step_fast: the same source in
# the fast policy (QUAVCTL_MATH_FAST, include/quavctl/fast_pow.hpp).
foreach(bench bench_step bench_step_fast)
  add_executable(${bench} bench_step.cpp)
  target_link_libraries(${bench} PRIVATE quavctl::quavctl)
  target_compile_features(${bench} PRIVATE cxx_std_17)
  # Always optimized, whatever CMAKE_BUILD_TYPE is.
  target_compile_options(${bench} PRIVATE -O2 -Wall -Wextra -Wpedantic)
  target_compile_definitions(${bench} PRIVATE NDEBUG)
  if(benchmark_FOUND)
    target_link_libraries(${bench} PRIVATE benchmark::benchmark)
    target_compile_definitions(${bench} PRIVATE QUAVCTL_HAVE_GBENCH=1)
  endif()
endforeach()
target_compile_definitions(bench_step_fast PRIVATE QUAVCTL_MATH_FAST)
if(benchmark_FOUND)
  message(STATUS "quavctl benchmarks: Google Benchmark ${benchmark_VERSION}")
else()
  message(STATUS "quavctl benchmarks: Google Benchmark not found, std::chrono harness")
endif()

# td_schemes: the TD's RK4 against cheaper discretisations (why it keeps 4 stages).
add_executable(td_schemes td_schemes.cpp)
target_link_libraries(td_schemes PRIVATE quavctl::quavctl)
target_compile_features(td_schemes PRIVATE cxx_std_17)
target_compile_options(td_schemes PRIVATE -O2 -Wall -Wextra -Wpedantic)
