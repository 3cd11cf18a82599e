# A separate project that consumes an installed quavctl through its package config:
#   cmake -S examples/autopilot_loop -B build-example -DCMAKE_PREFIX_PATH=<quavctl prefix>
cmake_minimum_required(VERSION 3.18)
project(quavctl_autopilot_loop LANGUAGES CXX)

find_package(quavctl CONFIG REQUIRED)

foreach(scalar IN ITEMS float double)
  add_executable(autopilot_loop_${scalar} autopilot_loop.cpp)
  target_link_libraries(autopilot_loop_${scalar} PRIVATE quavctl::quavctl)
  target_compile_features(autopilot_loop_${scalar} PRIVATE cxx_std_17)
  target_compile_definitions(autopilot_loop_${scalar} PRIVATE AUTOPILOT_SCALAR=${scalar})
  target_compile_options(autopilot_loop_${scalar} PRIVATE
    -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror -O2)
endforeach()
