// quavctl/version.hpp - library version (kept in step with CMakeLists.txt and pyproject.toml).
#pragma once

#define QUAVCTL_VERSION_MAJOR 0
#define QUAVCTL_VERSION_MINOR 1
#define QUAVCTL_VERSION_PATCH 0
#define QUAVCTL_VERSION_STRING "0.1.0"
