// quavctl/math.hpp: sgn, sig, sat, wrap_pi; quavctl/fast_cbrt.hpp; quavctl/fast_pow.hpp.
#include <quavctl/fast_cbrt.hpp>
#include <quavctl/fast_pow.hpp>
#include <quavctl/math.hpp>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <algorithm>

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

// fast_cbrt.hpp: the TD's cube root against a long double reference over the whole range
// (subnormal to huge, both signs): double within 1 ulp (>= 85 % correctly rounded), float
// within 1 ulp and correctly rounded (all sampled inputs with the residual in double, as on
// x86-64; all but < 0.01 % with the fma residual of FPUs that have fma); special values pass
// through; odd.
TEST(FastCbrt, AccurateOverTheWholeRange) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(1.0, 2.0);
  std::uniform_int_distribution<int> exd(-1074, 1023), exf(-149, 127);
  int over1ulp = 0, rounded_d = 0, wrong_f = 0, over1ulp_f = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double x = std::ldexp(mant(rng), exd(rng)) * (k % 2 ? -1.0 : 1.0);
    if (!(std::isfinite(x) && x != 0.0)) continue;
    const long double ref = std::cbrt(static_cast<long double>(x));
    const double y = fast_cbrt(x);
    const double ulp = std::abs(std::nextafter(double(ref), 0.0) - double(ref));
    if (std::abs(static_cast<long double>(y) - ref) > ulp) ++over1ulp;
    if (y == double(ref)) ++rounded_d;
    const float xf = float(std::ldexp(mant(rng), exf(rng))) * (k % 2 ? -1.0f : 1.0f);
    if (!(std::isfinite(xf) && xf != 0.0f)) continue;
    const long double ref_f = std::cbrt(static_cast<long double>(xf));
    const float yf = fast_cbrt(xf);
    if (yf != float(ref_f)) ++wrong_f;
    if (std::abs(static_cast<long double>(yf) - ref_f) > std::abs(std::nextafter(float(ref_f), 0.0f) - float(ref_f)))
      ++over1ulp_f;
  }
  EXPECT_EQ(over1ulp, 0) << "double results more than 1 ulp off";
  EXPECT_GT(rounded_d, n * 85 / 100) << "double: correctly rounded share";
  EXPECT_EQ(over1ulp_f, 0) << "float results more than 1 ulp off";
#if defined(__FP_FAST_FMAF)
  EXPECT_LE(wrong_f, n / 10000) << "float results not correctly rounded";
#else
  EXPECT_EQ(wrong_f, 0) << "float results not correctly rounded";
#endif
}

TEST(FastCbrt, SpecialValuesAndSymmetry) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(fast_cbrt(0.0), 0.0);
  EXPECT_TRUE(std::signbit(fast_cbrt(-0.0)));
  EXPECT_EQ(fast_cbrt(inf), inf);
  EXPECT_EQ(fast_cbrt(-inf), -inf);
  EXPECT_TRUE(std::isnan(fast_cbrt(std::nan(""))));
  EXPECT_TRUE(std::isnan(fast_cbrt(std::nanf(""))));
  EXPECT_EQ(fast_cbrt(std::numeric_limits<float>::infinity()), std::numeric_limits<float>::infinity());
  EXPECT_EQ(fast_cbrt(27.0), 3.0);
  EXPECT_EQ(fast_cbrt(-8.0f), -2.0f);
  EXPECT_EQ(fast_cbrt(std::numeric_limits<double>::max()), std::cbrt(std::numeric_limits<double>::max()));
  EXPECT_EQ(fast_cbrt(std::numeric_limits<float>::denorm_min()),
            float(std::cbrt(static_cast<long double>(std::numeric_limits<float>::denorm_min()))));
  for (double x : {1e-300, 3.7, 1e200, 5e-324})
    EXPECT_EQ(fast_cbrt(-x), -fast_cbrt(x)) << x;
}

namespace {
/// |y - ref| in ulps of T at ref (ref normal in T).
template <class T>
double pow_ulps(T y, long double ref) {
  int e = 0;
  std::frexp(static_cast<long double>(ref), &e);
  const long double ulp = std::ldexp(1.0L, e - std::numeric_limits<T>::digits);
  return double(std::abs(static_cast<long double>(y) - ref) / ulp);
}

/// The largest ulp error of fast_pow over the exponents validation accepts (the ARSMC's
/// alpha - 1, beta, nu in (0, 1): drawn uniformly and at both ends; the TD's 9/7 and 3/5)
/// and x log-uniform over the whole normal range, against long double powl. Float: the float
/// steps of single-precision FPUs instead of fast_pow() (in double on this host).
template <class T, bool Float = false>
double worst_fast_pow_ulps(int n) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int lo = std::numeric_limits<T>::min_exponent - 1, hi = std::numeric_limits<T>::max_exponent;
  const T fixed[] = {T(9) / T(7), T(0.6), std::numeric_limits<T>::epsilon(), T(1) - std::numeric_limits<T>::epsilon(),
                     T(0.5), T(1e-3)};
  double worst = 0;
  for (int k = 0; k < n; ++k) {
    const T a = k % 4 == 0 ? fixed[(k / 4) % 6] : T(u(rng));
    const T x = T(std::exp2(lo + u(rng) * (hi - lo)));
    if (!(x >= std::numeric_limits<T>::min() && x <= std::numeric_limits<T>::max()) || !(a > T(0))) continue;
    const long double ref = std::pow(static_cast<long double>(x), static_cast<long double>(a));
    if (!(ref >= std::numeric_limits<T>::min() && ref <= std::numeric_limits<T>::max())) continue;
    worst = std::max(worst, pow_ulps(Float ? detail::fast_pow_impl(x, a) : fast_pow(x, a), ref));
  }
  return worst;
}
}  // namespace

// fast_pow.hpp (the fast policy's power), in either policy's build: over the exponents the
// parameters accept and every normal x, within 2 ulp in float (both its paths) and 1 ulp in
// double of a long double reference (measured: 0.52 in double arithmetic, 0.59 in float
// steps, 0.58 double); near 1, exact at 1; the branch outside the
// fast range (0, subnormal, inf, NaN) returns std::pow's value.
TEST(FastPow, WithinTwoUlpFloatOneUlpDoubleOverTheAcceptedRanges) {
  const double wf = worst_fast_pow_ulps<float>(400000), wd = worst_fast_pow_ulps<double>(400000);
  const double wf_steps = worst_fast_pow_ulps<float, true>(400000);
  ::testing::Test::RecordProperty("worst_ulp", std::to_string(wf) + " " + std::to_string(wf_steps) + " " + std::to_string(wd));
  EXPECT_LE(wf, 2.0);
  EXPECT_LE(wf_steps, 2.0);
  EXPECT_LE(wd, 1.0);
  EXPECT_GT(wf, 0.0);  // the test measures something
  for (float a : {0.6f, 9.0f / 7.0f, 0.25f}) {
    EXPECT_EQ(fast_pow(1.0f, a), 1.0f);
    EXPECT_LE(pow_ulps(fast_pow(1.0f + 0x1p-23f, a), std::pow(1.0L + 0x1p-23L, static_cast<long double>(a))), 1.0);
    EXPECT_LE(pow_ulps(fast_pow(1.0f - 0x1p-24f, a), std::pow(1.0L - 0x1p-24L, static_cast<long double>(a))), 1.0);
  }
  EXPECT_EQ(fast_pow(1.0, 0.6), 1.0);
}

TEST(FastPow, OutsideTheFastRangeItIsStdPow) {
  const float inf = std::numeric_limits<float>::infinity(), tiny = std::numeric_limits<float>::denorm_min();
  EXPECT_EQ(fast_pow(0.0f, 0.6f), 0.0f);
  EXPECT_EQ(fast_pow(inf, 0.6f), inf);
  EXPECT_TRUE(std::isnan(fast_pow(std::nanf(""), 0.6f)));
  EXPECT_EQ(fast_pow(tiny, 0.6f), std::pow(tiny, 0.6f));
  EXPECT_EQ(fast_pow(0x1p-120f, 1.25f), std::pow(0x1p-120f, 1.25f));  // 2^-150: below the normal range
  EXPECT_EQ(fast_pow(0.0, 0.6), 0.0);
  EXPECT_EQ(fast_pow(5e-324, 0.6), std::pow(5e-324, 0.6));
  // sig() on the fast power: odd, zero at zero, whatever the policy
  EXPECT_EQ(sig(0.0f, 0.6f), 0.0f);
  EXPECT_EQ(sig(-2.0f, 0.6f), -sig(2.0f, 0.6f));
}
