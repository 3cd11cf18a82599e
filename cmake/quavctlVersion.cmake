# Sets QUAVCTL_VERSION ("MAJOR.MINOR.PATCH") from include/quavctl/version.hpp, the one place the
# version is written (pyproject.toml reads the same lines with scikit-build-core's regex provider).
# Included before project(); also runs on its own: cmake -P cmake/quavctlVersion.cmake prints it.
set(_quavctl_version_hpp "${CMAKE_CURRENT_LIST_DIR}/../include/quavctl/version.hpp")
foreach(_part MAJOR MINOR PATCH)
  file(STRINGS "${_quavctl_version_hpp}" _line REGEX "^#define QUAVCTL_VERSION_${_part} [0-9]+$")
  if(NOT _line)
    message(FATAL_ERROR "quavctl: no '#define QUAVCTL_VERSION_${_part} <number>' in ${_quavctl_version_hpp}")
  endif()
  string(REGEX REPLACE "^#define QUAVCTL_VERSION_${_part} ([0-9]+)$" "\\1" _quavctl_${_part} "${_line}")
endforeach()
set(QUAVCTL_VERSION "${_quavctl_MAJOR}.${_quavctl_MINOR}.${_quavctl_PATCH}")
if(CMAKE_SCRIPT_MODE_FILE STREQUAL CMAKE_CURRENT_LIST_FILE)
  message("${QUAVCTL_VERSION}")
endif()
