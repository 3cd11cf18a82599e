# The controllers do not include the simulator (issue: lean flight headers): for every
# controller header, the preprocessor's dependency list (-M) names neither
# quavctl/plant.hpp nor anything under quavctl/sim/.
# cmake -DCXX=... -DINCLUDE_DIR=... -DEIGEN_DIR=... -P check_controller_includes.cmake
set(headers
  attitude_arsmc attitude_bsmc attitude_smc memoryless_attitude_law pid_attitude
  position_asmc pid_position hover_thrust_estimator pid_baseline desired_attitude
  tracking_differentiator actuator_limits motor_mixer cascade split_rate autopilot_interface)
set(failed "")
foreach(h IN LISTS headers)
  execute_process(
    COMMAND ${CXX} -std=c++17 -x c++ -M -I${INCLUDE_DIR} -isystem ${EIGEN_DIR} ${INCLUDE_DIR}/quavctl/${h}.hpp
    OUTPUT_VARIABLE deps ERROR_VARIABLE err RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "quavctl/${h}.hpp does not preprocess on its own: ${err}")
  endif()
  if(deps MATCHES "quavctl/plant\\.hpp" OR deps MATCHES "quavctl/sim/")
    list(APPEND failed ${h})
  endif()
endforeach()
if(failed)
  message(FATAL_ERROR "controller headers that include the simulator's plant: ${failed}")
endif()
list(LENGTH headers n)
message(STATUS "${n} controller headers, none includes quavctl/plant.hpp or quavctl/sim/")
