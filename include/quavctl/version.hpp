// quavctl/version.hpp - the library version: the one place it is written.
// CMakeLists.txt reads it (cmake/quavctlVersion.cmake -> project(VERSION)), pyproject.toml reads it
// (scikit-build-core's regex metadata provider -> the wheel's version -> importlib.metadata), and the
// extension exposes QUAVCTL_VERSION_STRING as quavctl.__version__ (tests/python/test_version.py).
#pragma once

#define QUAVCTL_VERSION_MAJOR 0
#define QUAVCTL_VERSION_MINOR 1
#define QUAVCTL_VERSION_PATCH 0

#define QUAVCTL_VERSION_STR_(x) #x
#define QUAVCTL_VERSION_XSTR_(x) QUAVCTL_VERSION_STR_(x)
/// "MAJOR.MINOR.PATCH"
#define QUAVCTL_VERSION_STRING                                                  \
  QUAVCTL_VERSION_XSTR_(QUAVCTL_VERSION_MAJOR)                                  \
  "." QUAVCTL_VERSION_XSTR_(QUAVCTL_VERSION_MINOR) "." QUAVCTL_VERSION_XSTR_(QUAVCTL_VERSION_PATCH)
