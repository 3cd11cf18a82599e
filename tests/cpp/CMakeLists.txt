# quavctl C++ tests (GoogleTest). One executable per component, every test in float and double.
find_package(GTest QUIET)
if(NOT GTest_FOUND)
  # Debian's googletest package ships the sources without the prebuilt library.
  if(EXISTS /usr/src/googletest/CMakeLists.txt)
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    add_subdirectory(/usr/src/googletest ${CMAKE_CURRENT_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
    add_library(GTest::gtest ALIAS gtest)
    add_library(GTest::gtest_main ALIAS gtest_main)
  else()
    find_package(GTest REQUIRED)
  endif()
endif()
include(GoogleTest)

# Warnings are errors in every test; -O2 so the 300k-step closed-loop runs stay fast
# whatever CMAKE_BUILD_TYPE is.
add_library(quavctl_test_options INTERFACE)
target_compile_features(quavctl_test_options INTERFACE cxx_std_17)
target_compile_options(quavctl_test_options INTERFACE -Wall -Wextra -Wpedantic -Werror -O2)
# The tests exercise the paper's printed forms, so they compile them (printed_forms.hpp);
# test_flight_build checks a build without them.
target_compile_definitions(quavctl_test_options INTERFACE QUAVCTL_PRINTED_FORMS)
set(CMAKE_CXX_EXTENSIONS OFF)

function(quavctl_add_gtest name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE quavctl::quavctl quavctl_test_options GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 120)
endfunction()

# One executable per component file. Mine are listed; any other tests/cpp/test_*.cpp
# (tests of later components, written by their authors) are picked up by the glob.
set(quavctl_component_tests
    test_math
    test_validation
    test_plant
    test_tracking_differentiator
    test_position_asmc
    test_desired_attitude
    test_attitude_arsmc
    test_attitude_smc
    test_attitude_bsmc
    test_cascade)
file(GLOB quavctl_other_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS quavctl_other_test_sources)
  get_filename_component(t ${src} NAME_WE)
  if(NOT t IN_LIST quavctl_component_tests AND NOT t STREQUAL "test_no_alloc" AND NOT t STREQUAL "test_compile_noexcept"
     AND NOT t STREQUAL "test_flight_build")
    list(APPEND quavctl_component_tests ${t})
  endif()
endforeach()
foreach(t IN LISTS quavctl_component_tests)
  quavctl_add_gtest(${t})
endforeach()
# The batch simulator runs a std::thread pool.
find_package(Threads REQUIRED)
target_link_libraries(test_batch PRIVATE Threads::Threads)

# Heap-free hot loop: global operator new/delete replaced by counting versions, and
# Eigen's own runtime malloc check (EIGEN_RUNTIME_NO_MALLOC) armed around the steps.
quavctl_add_gtest(test_no_alloc)
target_compile_definitions(test_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)

# A flight build: no QUAVCTL_PRINTED_FORMS (selecting a printed form is a validation error;
# the golden replay still matches), so not quavctl_test_options' definition.
add_executable(test_flight_build test_flight_build.cpp)
target_link_libraries(test_flight_build PRIVATE quavctl::quavctl GTest::gtest_main)
target_compile_features(test_flight_build PRIVATE cxx_std_17)
target_compile_options(test_flight_build PRIVATE -Wall -Wextra -Wpedantic -Werror -O2)
target_compile_definitions(test_flight_build PRIVATE QUAVCTL_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data")
gtest_discover_tests(test_flight_build DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 120)

# The umbrella header compiles without exceptions and RTTI (embedded targets), in float and double.
add_executable(test_compile_noexcept test_compile_noexcept.cpp)
target_link_libraries(test_compile_noexcept PRIVATE quavctl::quavctl)
target_compile_features(test_compile_noexcept PRIVATE cxx_std_17)
target_compile_options(test_compile_noexcept PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror -O2)
add_test(NAME compile_noexcept_nortti COMMAND test_compile_noexcept)

# The controller headers do not pull in the simulator's plant (State and idx live in state.hpp).
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
list(GET _eigen_inc 0 _eigen_dir)
add_test(NAME controller_headers_without_plant
  COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include
    -DEIGEN_DIR=${_eigen_dir} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_controller_includes.cmake)

# Install the library into a temporary prefix, then configure, build and run the
# separate examples/autopilot_loop project against it (find_package(quavctl CONFIG)).
add_test(NAME example_autopilot_loop_installed
  COMMAND ${CMAKE_COMMAND}
    -DQUAVCTL_BUILD_DIR=${CMAKE_BINARY_DIR}
    -DQUAVCTL_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/example_install_test
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_example.cmake)
set_tests_properties(example_autopilot_loop_installed PROPERTIES TIMEOUT 600)  # two builds and four 30 s flights on a loaded 2-core machine

# Golden replay (golden_replay.hpp): record_golden writes tests/data/golden_*.bin (by hand,
# not a test); test_golden_replay (picked up by the glob above) reads them from here.
add_executable(record_golden record_golden.cpp)
target_link_libraries(record_golden PRIVATE quavctl::quavctl quavctl_test_options)
if(TARGET test_golden_replay)
  target_compile_definitions(test_golden_replay PRIVATE QUAVCTL_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data")
endif()

# The fault path under -ffast-math, built with g++ and clang++ (scripts/check_fast_math.sh).
add_test(NAME fast_math_faults
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_fast_math.sh ${CMAKE_CURRENT_BINARY_DIR}/fast_math)
set_tests_properties(fast_math_faults PROPERTIES TIMEOUT 600)

# Bounded stack: set_params / validate <= 1 KB, step() / output() / update() in float
# <= 512 B, from -fstack-usage frames and GCC's call graph (scripts/check_stack.sh).
add_test(NAME stack_bounds
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_stack.sh ${CMAKE_CURRENT_BINARY_DIR}/stack)
set_tests_properties(stack_bounds PROPERTIES TIMEOUT 600)
