// Shared helpers of the quavctl tests: the float/double typed-test list and
// scalar-appropriate tolerances.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <type_traits>

namespace quavctl_test {

using Scalars = ::testing::Types<float, double>;

/// Gives the typed tests readable names: Suite/float.*, Suite/double.*
struct ScalarNames {
  template <class T>
  static std::string GetName(int) {
    return std::is_same<T, float>::value ? "float" : "double";
  }
};

/// Tolerance of a quantity of order one computed in a few operations:
/// 1e-12 (double), 1e-5 (float); `scale` multiplies it.
template <class T>
constexpr T tight(T scale = T(1)) {
  return scale * (std::is_same<T, float>::value ? T(1e-5) : T(1e-12));
}

/// Looser tolerance for results of long computations (iterations, transcendental chains).
template <class T>
constexpr T loose(T scale = T(1)) {
  return scale * (std::is_same<T, float>::value ? T(1e-3) : T(1e-8));
}

template <class T>
constexpr bool is_float() {
  return std::is_same<T, float>::value;
}

template <class T>
T nan() {
  return std::numeric_limits<T>::quiet_NaN();
}

template <class T>
T inf() {
  return std::numeric_limits<T>::infinity();
}

/// Degrees to radians, computed in double and rounded to T once.
template <class T>
T deg(double d) {
  return T(d * 3.14159265358979323846 / 180.0);
}

}  // namespace quavctl_test

#define QUAVCTL_TYPED_SUITE(Suite) TYPED_TEST_SUITE(Suite, ::quavctl_test::Scalars, ::quavctl_test::ScalarNames)
