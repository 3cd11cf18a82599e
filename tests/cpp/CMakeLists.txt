# quavctl C++ tests (GoogleTest): one executable per area, every test in float and double.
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
# whatever CMAKE_BUILD_TYPE is (QUAVCTL_TEST_OPT: scripts/sanitize.sh builds with -O1).
set(QUAVCTL_TEST_OPT "-O2" CACHE STRING "Optimization flag of the test executables")
add_library(quavctl_test_options INTERFACE)
target_compile_features(quavctl_test_options INTERFACE cxx_std_17)
target_compile_options(quavctl_test_options INTERFACE -Wall -Wextra -Wpedantic -Werror ${QUAVCTL_TEST_OPT})
# The tests exercise the paper's printed forms, so they compile them (printed_forms.hpp);
# test_flight_build checks a build without them.
target_compile_definitions(quavctl_test_options INTERFACE QUAVCTL_PRINTED_FORMS)
set(CMAKE_CXX_EXTENSIONS OFF)

# Eigen and GoogleTest parsed once per executable, not once per translation unit.
option(QUAVCTL_TEST_PCH "Precompiled headers (Eigen, GoogleTest) for the test executables" ON)
function(quavctl_test_pch target)
  if(QUAVCTL_TEST_PCH)
    target_precompile_headers(${target} PRIVATE <Eigen/Core> <Eigen/Geometry> <gtest/gtest.h>)
  endif()
endfunction()

# Every gtest case is its own ctest test, named Suite.Case (Suite/float.Case for the typed
# suites) as before the files were grouped; LABELS name the executable's area, so a stage
# can run one area (scripts/sanitize.sh: ctest -L ...).
function(quavctl_discover target label)
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT 120 LABELS ${label})
endfunction()

# The test files, one executable per area (the files of an area were each their own
# executable before, every one re-instantiating the same Eigen-heavy templates):
#   quavctl_tests_components: the controller components, their validation and the
#     controllers' own closed loops (scripts/sanitize.sh runs these under ASan/UBSan);
#   quavctl_tests_sim: the simulator, the batch thread pool and the golden replays.
# Each area is a unity build (QUAVCTL_TEST_UNITY_BATCH files per translation unit, so the
# shared template instantiations are compiled once per batch and two batches keep both
# cores busy); every file still compiles on its own (QUAVCTL_TEST_UNITY=OFF), and helpers
# in anonymous namespaces must have distinct names across the files of an area (shared
# ones go to test_common.hpp). Any other tests/cpp/test_*.cpp (tests of later components)
# is picked up by the glob into the components area.
option(QUAVCTL_TEST_UNITY "Compile the test files of an area in unity batches" ON)
set(QUAVCTL_TEST_UNITY_BATCH 5 CACHE STRING "Test files per unity translation unit")
set(quavctl_components_tests
    test_math
    test_validation
    test_plant
    test_tracking_differentiator
    test_position_asmc
    test_desired_attitude
    test_attitude_arsmc
    test_attitude_smc
    test_attitude_bsmc
    test_cascade
    test_rotor_layout
    test_control_allocator)
set(quavctl_sim_tests
    test_simulator
    test_sim_rigid_body
    test_sim_rotor_layouts
    test_batch
    test_golden_replay
    test_closed_loop_metrics)
# The fast math policy (QUAVCTL_MATH_FAST, include/quavctl/fast_pow.hpp): its own executable
# (one policy per program), the replay and closed-loop checks against the exact policy's
# recordings and the component tests that guard behaviour in either policy.
set(quavctl_fast_tests
    test_fast_policy
    test_closed_loop_metrics
    test_tracking_differentiator
    test_desired_attitude
    test_attitude_arsmc)
set(quavctl_own_executable test_no_alloc test_compile_noexcept test_flight_build test_fast_policy)
file(GLOB quavctl_other_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS quavctl_other_test_sources)
  get_filename_component(t ${src} NAME_WE)
  if(NOT t IN_LIST quavctl_components_tests AND NOT t IN_LIST quavctl_sim_tests AND NOT t IN_LIST quavctl_own_executable)
    list(APPEND quavctl_components_tests ${t})
  endif()
endforeach()

function(quavctl_add_area name label)
  set(sources ${ARGN})
  list(TRANSFORM sources APPEND .cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE quavctl::quavctl quavctl_test_options GTest::gtest_main)
  set_target_properties(${name} PROPERTIES UNITY_BUILD ${QUAVCTL_TEST_UNITY}
    UNITY_BUILD_MODE BATCH UNITY_BUILD_BATCH_SIZE ${QUAVCTL_TEST_UNITY_BATCH})
  quavctl_test_pch(${name})
  quavctl_discover(${name} ${label})
endfunction()
quavctl_add_area(quavctl_tests_components components ${quavctl_components_tests})
quavctl_add_area(quavctl_tests_sim sim ${quavctl_sim_tests})
target_compile_definitions(quavctl_tests_components PRIVATE QUAVCTL_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data")  # the TD's one-step recording
# The batch simulator runs a std::thread pool; the golden replay reads tests/data.
find_package(Threads REQUIRED)
target_link_libraries(quavctl_tests_sim PRIVATE Threads::Threads)
target_compile_definitions(quavctl_tests_sim PRIVATE QUAVCTL_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data")
quavctl_add_area(quavctl_tests_fast fast ${quavctl_fast_tests})
target_compile_definitions(quavctl_tests_fast PRIVATE QUAVCTL_MATH_FAST QUAVCTL_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data")

# Heap-free hot loop: global operator new/delete replaced by counting versions, and
# Eigen's own runtime malloc check (EIGEN_RUNTIME_NO_MALLOC) armed around the steps:
# its own executable (the replaced operators and the macro must not reach other tests).
add_executable(test_no_alloc test_no_alloc.cpp)
target_link_libraries(test_no_alloc PRIVATE quavctl::quavctl quavctl_test_options GTest::gtest_main)
target_compile_definitions(test_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
quavctl_discover(test_no_alloc no_alloc)

# What scripts/sanitize.sh builds: one goal, so make builds both executables in parallel
# (two goals on make's command line are built one after the other).
add_custom_target(quavctl_sanitized_tests)
add_dependencies(quavctl_sanitized_tests quavctl_tests_components test_no_alloc)

# A flight build: no QUAVCTL_PRINTED_FORMS (selecting a printed form is a validation error;
# the golden replay still matches), so not quavctl_test_options' definition.
add_executable(test_flight_build test_flight_build.cpp)
target_link_libraries(test_flight_build PRIVATE quavctl::quavctl GTest::gtest_main)
target_compile_features(test_flight_build PRIVATE cxx_std_17)
target_compile_options(test_flight_build PRIVATE -Wall -Wextra -Wpedantic -Werror -O2)
target_compile_definitions(test_flight_build PRIVATE QUAVCTL_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/data")
quavctl_test_pch(test_flight_build)
quavctl_discover(test_flight_build flight_build)

# The umbrella header compiles without exceptions and RTTI (embedded targets), in float and double.
add_executable(test_compile_noexcept test_compile_noexcept.cpp)
target_link_libraries(test_compile_noexcept PRIVATE quavctl::quavctl)
target_compile_features(test_compile_noexcept PRIVATE cxx_std_17)
target_compile_options(test_compile_noexcept PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror -O2)
add_test(NAME compile_noexcept_nortti COMMAND test_compile_noexcept)
set_tests_properties(compile_noexcept_nortti PROPERTIES LABELS compile)

# The controller headers do not pull in the simulator's plant (State and idx live in state.hpp).
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
list(GET _eigen_inc 0 _eigen_dir)
add_test(NAME controller_headers_without_plant
  COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include
    -DEIGEN_DIR=${_eigen_dir} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_controller_includes.cmake)
set_tests_properties(controller_headers_without_plant PROPERTIES LABELS compile)

# Install the library into a temporary prefix, then configure, build and run the
# separate examples/autopilot_loop project against it (find_package(quavctl CONFIG)).
add_test(NAME example_autopilot_loop_installed
  COMMAND ${CMAKE_COMMAND}
    -DQUAVCTL_BUILD_DIR=${CMAKE_BINARY_DIR}
    -DQUAVCTL_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/example_install_test
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_example.cmake)
set_tests_properties(example_autopilot_loop_installed PROPERTIES TIMEOUT 600 LABELS example)  # two builds and four 30 s flights on a loaded 2-core machine

# Golden replay (golden_replay.hpp): record_golden writes tests/data/golden_*.bin (by hand,
# not a test: built so that it keeps compiling); test_golden_replay.cpp (quavctl_tests_sim)
# reads them from here.
add_executable(record_golden record_golden.cpp)
target_link_libraries(record_golden PRIVATE quavctl::quavctl quavctl_test_options)

# The fault path under -ffast-math, built with g++ and clang++ (scripts/check_fast_math.sh).
add_test(NAME fast_math_faults
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_fast_math.sh ${CMAKE_CURRENT_BINARY_DIR}/fast_math)
set_tests_properties(fast_math_faults PROPERTIES TIMEOUT 600 LABELS script)

# Bounded stack: set_params / validate <= 1 KB, step() / output() / update() in float
# <= 512 B, from -fstack-usage frames and GCC's call graph (scripts/check_stack.sh).
add_test(NAME stack_bounds
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_stack.sh ${CMAKE_CURRENT_BINARY_DIR}/stack)
set_tests_properties(stack_bounds PROPERTIES TIMEOUT 600 LABELS script)
