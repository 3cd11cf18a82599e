# bindings/CMakeLists.txt - the quavctl._core extension (pybind11), built by scikit-build-core.
find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 3.0 CONFIG REQUIRED)
message(STATUS "quavctl: Eigen ${Eigen3_VERSION} from ${Eigen3_DIR}")

# One translation unit per bound area; -O2 and no LTO keep the build short (Eigen +
# pybind11): LTO re-optimizes everything at link time on one core for no measurable gain
# here (the simulator's hot loop lives in one translation unit).
if(NOT DEFINED CMAKE_INTERPROCEDURAL_OPTIMIZATION)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
endif()
pybind11_add_module(_core MODULE
  module.cpp
  bind_params.cpp
  bind_controllers.cpp
  bind_pid.cpp
  bind_sim.cpp
  bind_axis_run.cpp
  bind_io.cpp
  bind_autopilot.cpp)
target_link_libraries(_core PRIVATE quavctl::quavctl)
# The harness reproduces the paper's printed forms: compile them (printed_forms.hpp).
target_compile_definitions(_core PRIVATE QUAVCTL_PRINTED_FORMS)
# The fast math policy (fast_pow.hpp), to fly the studies with the firmware's math:
# pip install -C cmake.define.QUAVCTL_PYTHON_MATH_FAST=ON ... (scripts/fast_policy_studies.py)
if(QUAVCTL_PYTHON_MATH_FAST)
  target_compile_definitions(_core PRIVATE QUAVCTL_MATH_FAST)
endif()
target_compile_features(_core PRIVATE cxx_std_17)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(_core PRIVATE $<$<CONFIG:Release>:-O2>)
endif()

install(TARGETS _core LIBRARY DESTINATION quavctl)
