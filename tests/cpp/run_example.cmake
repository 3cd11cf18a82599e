# ctest driver (cmake -P): install quavctl from the main build tree into a temporary
# prefix, configure and build examples/autopilot_loop against it with
# find_package(quavctl CONFIG), then run the float and double executables.
# Inputs: QUAVCTL_BUILD_DIR, QUAVCTL_SOURCE_DIR, WORK_DIR, CXX_COMPILER.
foreach(v QUAVCTL_BUILD_DIR QUAVCTL_SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_example.cmake: ${v} not set")
  endif()
endforeach()

set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}")
  if(NOT rc EQUAL 0)
    message("${err}")
    message(FATAL_ERROR "${what} failed (${rc})")
  endif()
endfunction()

run_step("install" ${CMAKE_COMMAND} --install ${QUAVCTL_BUILD_DIR} --prefix ${prefix})
if(NOT EXISTS ${prefix}/include/quavctl/quavctl.hpp)
  message(FATAL_ERROR "install did not produce include/quavctl/quavctl.hpp")
endif()

set(compiler_arg "")
if(CXX_COMPILER)
  set(compiler_arg -DCMAKE_CXX_COMPILER=${CXX_COMPILER})
endif()
# Only the temporary prefix is searched for quavctl: never the source or build tree.
run_step("configure example"
  ${CMAKE_COMMAND} -S ${QUAVCTL_SOURCE_DIR}/examples/autopilot_loop -B ${build}
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release ${compiler_arg}
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
run_step("build example" ${CMAKE_COMMAND} --build ${build})

foreach(scalar float double)
  run_step("autopilot_loop_${scalar}" ${build}/autopilot_loop_${scalar})
endforeach()
message("example_autopilot_loop_installed: install, find_package, build and both runs OK")
