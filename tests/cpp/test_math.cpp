// quavctl/math.hpp: sgn, sig, sat, wrap_pi.
#include <quavctl/math.hpp>

#include <Eigen/Core>

#include <cmath>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::tight;

template <class T>
class MathTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(MathTest);

TYPED_TEST(MathTest, SgnValues) {
  using T = TypeParam;
  EXPECT_EQ(sgn(T(0)), T(0));
  EXPECT_EQ(sgn(T(-0.0)), T(0));
  EXPECT_EQ(sgn(T(3.5)), T(1));
  EXPECT_EQ(sgn(T(-1e-30)), T(-1));
  EXPECT_EQ(sgn(std::numeric_limits<T>::denorm_min()), T(1));
  EXPECT_EQ(sgn(quavctl_test::inf<T>()), T(1));
  EXPECT_EQ(sgn(-quavctl_test::inf<T>()), T(-1));
}

TYPED_TEST(MathTest, SigIsOddAndZeroAtZero) {
  using T = TypeParam;
  const T exps[] = {T(1) / T(3), T(0.5), T(0.6), T(0.8), T(9) / T(7), T(1.4), T(2)};
  for (T a : exps) {
    EXPECT_EQ(sig(T(0), a), T(0)) << "a=" << a;
    for (T x : {T(1e-6), T(0.01), T(0.3), T(1), T(2.5), T(100)}) {
      EXPECT_EQ(sig(-x, a), -sig(x, a)) << "x=" << x << " a=" << a;
      EXPECT_GT(sig(x, a), T(0));
      EXPECT_NEAR(sig(x, a), std::pow(x, a), tight<T>() * std::pow(x, a));
    }
  }
}

TYPED_TEST(MathTest, SigWithUnitExponentIsIdentity) {
  using T = TypeParam;
  for (T x : {T(-7.25), T(-1), T(-1e-3), T(0), T(1e-3), T(0.3), T(42)}) EXPECT_EQ(sig(x, T(1)), x);
}

TYPED_TEST(MathTest, SigIsMonotoneAndKeepsCubeRootOfNegatives) {
  using T = TypeParam;
  // the odd root of eq. (5): sig^(1/3)(-8) = -2 (std::pow(-8, 1/3) alone is NaN)
  EXPECT_NEAR(sig(T(-8), T(1) / T(3)), T(-2), tight<T>(T(4)));
  T prev = sig(T(-3), T(0.6));
  for (int i = -29; i <= 30; ++i) {
    const T cur = sig(T(i) / T(10), T(0.6));
    EXPECT_GT(cur, prev);
    prev = cur;
  }
}

TYPED_TEST(MathTest, SatClamps) {
  using T = TypeParam;
  EXPECT_EQ(sat(T(0.5), T(-1), T(2)), T(0.5));
  EXPECT_EQ(sat(T(-3), T(-1), T(2)), T(-1));
  EXPECT_EQ(sat(T(3), T(-1), T(2)), T(2));
  EXPECT_EQ(sat(T(2), T(-1), T(2)), T(2));
  EXPECT_EQ(sat(T(1.5), T(1)), T(1));
  EXPECT_EQ(sat(T(-1.5), T(1)), T(-1));
  EXPECT_EQ(sat(T(0.25), T(1)), T(0.25));
  EXPECT_EQ(sat(quavctl_test::inf<T>(), T(1)), T(1));
  EXPECT_EQ(sat(-quavctl_test::inf<T>(), T(1)), T(-1));
}

TYPED_TEST(MathTest, WrapPiRange) {
  using T = TypeParam;
  const T pi = pi_v<T>();
  EXPECT_EQ(wrap_pi(T(0)), T(0));
  EXPECT_NEAR(wrap_pi(pi), pi, tight<T>(T(4)));    // pi stays (interval closed at +pi)
  EXPECT_NEAR(wrap_pi(-pi), pi, tight<T>(T(4)));   // -pi maps to +pi
  EXPECT_NEAR(wrap_pi(T(3) * pi / T(2)), -pi / T(2), tight<T>(T(8)));
  EXPECT_NEAR(wrap_pi(-T(3) * pi / T(2)), pi / T(2), tight<T>(T(8)));
  EXPECT_NEAR(wrap_pi(T(2) * pi + T(0.1)), T(0.1), tight<T>(T(8)));
  EXPECT_NEAR(wrap_pi(T(-0.1)), T(-0.1), tight<T>());
  for (int k = -400; k <= 400; ++k) {
    const T a = T(k) * T(0.05);
    const T w = wrap_pi(a);
    EXPECT_GT(w, -pi) << a;
    EXPECT_LE(w, pi) << a;
    // same angle: a - w is a multiple of 2 pi
    const T turns = (a - w) / (T(2) * pi);
    EXPECT_NEAR(turns, std::round(turns), quavctl_test::loose<T>()) << a;
  }
}

TYPED_TEST(MathTest, WrapPiPassesNonFiniteThrough) {
  using T = TypeParam;
  EXPECT_TRUE(std::isnan(wrap_pi(quavctl_test::nan<T>())));
  EXPECT_TRUE(std::isinf(wrap_pi(quavctl_test::inf<T>())));
}

TYPED_TEST(MathTest, FiniteHelpers) {
  using T = TypeParam;
  EXPECT_TRUE(finite(T(1)));
  EXPECT_FALSE(finite(quavctl_test::nan<T>()));
  Eigen::Matrix<T, 3, 1> v(T(1), T(2), T(3));
  EXPECT_TRUE(all_finite(v));
  v[1] = quavctl_test::inf<T>();
  EXPECT_FALSE(all_finite(v));
}

// long double is the host reference scalar of scripts/embedded.sh: is_finite must resolve
// for it (not be ambiguous between the float and double overloads) and read its format.
TEST(MathLongDouble, IsFiniteOnTheFormatsBits) {
  using L = long double;
  EXPECT_TRUE(is_finite(L(0)));
  EXPECT_TRUE(is_finite(L(-3.5)));
  EXPECT_TRUE(is_finite(std::numeric_limits<L>::max()));
  EXPECT_TRUE(is_finite(std::numeric_limits<L>::denorm_min()));
  EXPECT_FALSE(is_finite(std::numeric_limits<L>::infinity()));
  EXPECT_FALSE(is_finite(-std::numeric_limits<L>::infinity()));
  EXPECT_FALSE(is_finite(std::numeric_limits<L>::quiet_NaN()));
  EXPECT_FALSE(all_finite(Eigen::Matrix<L, 2, 1>(L(1), std::numeric_limits<L>::quiet_NaN())));
}
