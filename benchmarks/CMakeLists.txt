# quavctl benchmarks: cost of one CascadeController::step and one Plant::rk4_step,
# float and double. Not a test (not registered with ctest); run bench_step by hand.
# Google Benchmark when available (Debian: libbenchmark-dev), else a std::chrono harness.
find_package(benchmark CONFIG QUIET)

add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE quavctl::quavctl)
target_compile_features(bench_step PRIVATE cxx_std_17)
# Always optimized, whatever CMAKE_BUILD_TYPE is.
target_compile_options(bench_step PRIVATE -O2 -Wall -Wextra -Wpedantic)
target_compile_definitions(bench_step PRIVATE NDEBUG)
if(benchmark_FOUND)
  target_link_libraries(bench_step PRIVATE benchmark::benchmark)
  target_compile_definitions(bench_step PRIVATE QUAVCTL_HAVE_GBENCH=1)
  message(STATUS "quavctl benchmarks: Google Benchmark ${benchmark_VERSION}")
else()
  message(STATUS "quavctl benchmarks: Google Benchmark not found, std::chrono harness")
endif()
