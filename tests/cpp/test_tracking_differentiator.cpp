// quavctl/tracking_differentiator.hpp: the third-order TD of eq. (5).
#include <quavctl/tracking_differentiator.hpp>

#include <algorithm>
#include <cmath>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <vector>
#include <random>
#include <string>
#include <type_traits>

#include "test_common.hpp"

using namespace quavctl;

template <class T>
class TdTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(TdTest);

TYPED_TEST(TdTest, StartsAtInputWithZeroDerivatives) {
  using T = TypeParam;
  TrackingDifferentiator<T> td;
  EXPECT_FALSE(td.initialized());
  td.reset(T(1.25));
  EXPECT_TRUE(td.initialized());
  EXPECT_EQ(td.value(), T(1.25));
  EXPECT_EQ(td.rate(), T(0));
  EXPECT_EQ(td.accel(), T(0));
  // at rest on its input the TD is at an equilibrium of eq. (5)
  EXPECT_EQ(td.derivative(td.state(), T(1.25)).norm(), T(0));
  td.step(T(1.25), T(1e-4));
  EXPECT_EQ(td.value(), T(1.25));
  EXPECT_EQ(td.rate(), T(0));
  EXPECT_EQ(td.accel(), T(0));
  // an uninitialized TD starts at its first input
  TrackingDifferentiator<T> td2;
  td2.step(T(-0.7), T(1e-4));
  EXPECT_TRUE(td2.initialized());
  EXPECT_EQ(td2.value(), T(-0.7));
  EXPECT_EQ(td2.rate(), T(0));
  td2.reset();
  EXPECT_FALSE(td2.initialized());
}

TYPED_TEST(TdTest, TracksAConstant) {
  using T = TypeParam;
  TrackingDifferentiator<T> td;
  td.reset(T(0));
  const T dt = T(1e-4);
  for (int k = 0; k < 20000; ++k) td.step(T(1), dt);  // 2 s = 50 eps
  // finite-time TD: it settles in a tiny chattering set around (v, 0, 0)
  EXPECT_NEAR(td.value(), T(1), T(1e-6));
  EXPECT_NEAR(td.rate(), T(0), T(1e-5));
  EXPECT_NEAR(td.accel(), T(0), T(2e-3));
  // derivative of the step response points toward the input first
  TrackingDifferentiator<T> up;
  up.reset(T(0));
  up.step(T(1), dt);
  EXPECT_GT(up.rate(), T(0));
  EXPECT_GT(up.accel(), T(0));
  TrackingDifferentiator<T> down;
  down.reset(T(0));
  down.step(T(-1), dt);
  EXPECT_LT(down.rate(), T(0));
  EXPECT_LT(down.accel(), T(0));
  EXPECT_NEAR(down.rate(), -up.rate(), quavctl_test::tight<T>(T(10)) * std::abs(up.rate()));  // odd
}

TYPED_TEST(TdTest, IsScaleInvariantInEps) {
  using T = TypeParam;
  // z1 = x1 - v, z2 = eps x2, z3 = eps^2 x3, tau = t / eps: the response to a unit step
  // at tau is the same for every eps (the property the printed eps^3 form breaks).
  const T eps_a = T(0.04), eps_b = T(0.02);
  TdParams<T> pa, pb;
  pa.eps = eps_a;
  pb.eps = eps_b;
  TrackingDifferentiator<T> a, b;
  ASSERT_TRUE(a.set_params(pa).ok() && b.set_params(pb).ok());
  a.reset(T(0));
  b.reset(T(0));
  const T dtau = T(2.5e-3);
  for (int k = 0; k < 800; ++k) {  // tau = 2
    a.step(T(1), dtau * eps_a);
    b.step(T(1), dtau * eps_b);
  }
  const T tol = quavctl_test::loose<T>(T(10));
  EXPECT_NEAR(a.value(), b.value(), tol);
  EXPECT_NEAR(eps_a * a.rate(), eps_b * b.rate(), tol);
  EXPECT_NEAR(eps_a * eps_a * a.accel(), eps_b * eps_b * b.accel(), tol);
}

namespace {

struct SineErrors {
  double e1 = 0, e2 = 0, e3 = 0, rms3 = 0;
  bool finite = true;
};

/// Track v = sin(w t) from rest at v(0) = 0 for `tend` seconds; errors after `settle`.
template <class T>
SineErrors track_sine(const PrintedForms& f, T w, T dt, double tend, double settle) {
  TdParams<T> p;  // eps = 0.04 s
  TrackingDifferentiator<T> td;
  if (!td.set_params(p, f).ok()) {
    ADD_FAILURE() << "the forms are not valid in this build";
    return {};
  }
  td.reset(T(0));
  SineErrors out;
  double sum3 = 0;
  long n3 = 0;
  const long n = std::lround(tend / double(dt));
  for (long k = 0; k < n; ++k) {
    td.step(std::sin(w * T(double(k) * double(dt))), dt);
    if (!td.state().allFinite()) {
      out.finite = false;
      return out;
    }
    const double t = double(k + 1) * double(dt);
    if (t < settle) continue;
    const double wd = double(w);
    const double d1 = std::abs(double(td.value()) - std::sin(wd * t));
    const double d2 = std::abs(double(td.rate()) - wd * std::cos(wd * t));
    const double d3 = std::abs(double(td.accel()) + wd * wd * std::sin(wd * t));
    out.e1 = std::max(out.e1, d1);
    out.e2 = std::max(out.e2, d2);
    out.e3 = std::max(out.e3, d3);
    sum3 += d3 * d3;
    ++n3;
  }
  out.rms3 = std::sqrt(sum3 / double(std::max(n3, 1L)));
  return out;
}

}  // namespace

TYPED_TEST(TdTest, TracksASinusoid) {
  using T = TypeParam;
  // v = sin t, eps = 0.04 s, dt = 1e-4 s, errors measured over 3..10 s.
  // Measured (double and float alike): max |x1 - v| = 0.016, max |x2 - v'| = 0.015,
  // max |x3 - v''| = 0.66 with RMS well below it: x3 chatters (finite-time TD),
  // which is why the notes call it noisy. Tolerances: ~1.5x the measurement.
  const SineErrors e = track_sine<T>(PrintedForms{}, T(1), T(1e-4), 10.0, 3.0);
  ASSERT_TRUE(e.finite);
  EXPECT_LT(e.e1, 0.025);
  EXPECT_LT(e.e2, 0.025);
  EXPECT_LT(e.e3, 1.0);
  EXPECT_LT(e.rms3, 0.5);
  ::testing::Test::RecordProperty("max_err_x1", std::to_string(e.e1));
  ::testing::Test::RecordProperty("max_err_x2", std::to_string(e.e2));
  ::testing::Test::RecordProperty("max_err_x3", std::to_string(e.e3));
  ::testing::Test::RecordProperty("rms_err_x3", std::to_string(e.rms3));
}

TYPED_TEST(TdTest, SlowSignalDerivativesAtFineStep) {
  using T = TypeParam;
  // x_d = 0.2 cos(t/4) of case 1 (eq. 50). At dt = 1e-4 the mean errors over 1..10 s of
  // x2 and x3 are small against the signal's own derivatives (max 0.05 m/s, 0.0125 m/s^2).
  // Measured (double): mean x2 error 1.4e-5 m/s; mean x3 error 0.019 m/s^2 -- x3 is
  // dominated by the discrete-time chattering of the fractional powers even here, and at
  // dt = 1e-3 its mean error is 0.35 m/s^2 (recorded, not asserted: the notes' advice to
  // use 1e-4).
  auto run = [](T dt, double& mean2, double& mean3) {
    TrackingDifferentiator<T> td;
    td.reset(T(0.2));
    double s2 = 0, s3 = 0;
    long m = 0;
    const long n = std::lround(10.0 / double(dt));
    for (long k = 0; k < n; ++k) {
      const double t = double(k) * double(dt);
      const double yd = double(td.rate()), ydd = double(td.accel());  // use, then advance
      td.step(T(0.2 * std::cos(t / 4)), dt);
      if (t < 1) continue;
      s2 += yd + 0.05 * std::sin(t / 4);
      s3 += ydd + 0.0125 * std::cos(t / 4);
      ++m;
    }
    mean2 = std::abs(s2 / double(m));
    mean3 = std::abs(s3 / double(m));
  };
  double m2 = 0, m3 = 0, c2 = 0, c3 = 0;
  run(T(1e-4), m2, m3);
  run(T(1e-3), c2, c3);
  EXPECT_LT(m2, 1e-4);
  EXPECT_LT(m3, 0.04);
  ::testing::Test::RecordProperty("mean_x3_err_dt1e-4", std::to_string(m3));
  ::testing::Test::RecordProperty("mean_x3_err_dt1e-3", std::to_string(c3));
  std::printf("mean |x3 - a_d|: dt=1e-4 %.4f, dt=1e-3 %.4f m/s^2\n", m3, c3);
}

TYPED_TEST(TdTest, PrintedEpsCubedFormDiverges) {
  using T = TypeParam;
  // eq. (5) as printed, 4 sig^(3/5)(eps^3 x3): with eps = 0.04 the damping of x3 is
  // eps^(3/5) ~ 0.15 times too weak and the TD is unstable. Measured: on a unit step
  // it oscillates with growing amplitude (|x1 - v| > 100 within 2 s), while the
  // consistent form settles; on sin t its x1 error reaches ~6e5 within 10 s.
  PrintedForms printed;
  printed.td_eps_cubed = true;
  TrackingDifferentiator<T> bad, good;
  ASSERT_TRUE(bad.set_params(TdParams<T>{}, printed).ok());
  bad.reset(T(0));
  good.reset(T(0));
  const T dt = T(1e-4);
  double max_bad = 0, late_good = 0;
  for (int k = 0; k < 20000; ++k) {
    bad.step(T(1), dt);
    good.step(T(1), dt);
    if (bad.state().allFinite()) max_bad = std::max(max_bad, std::abs(double(bad.value()) - 1.0));
    if (k >= 10000) late_good = std::max(late_good, std::abs(double(good.value()) - 1.0));
  }
  EXPECT_GT(max_bad, 100.0);
  EXPECT_LT(late_good, 1e-5);

  const SineErrors e = track_sine<T>(printed, T(1), dt, 10.0, 3.0);
  const SineErrors g = track_sine<T>(PrintedForms{}, T(1), dt, 10.0, 3.0);
  EXPECT_TRUE(!e.finite || e.e1 > 1000.0 * g.e1) << "printed x1 error " << e.e1 << " vs " << g.e1;
}

TYPED_TEST(TdTest, InvalidEpsRejected) {
  using T = TypeParam;
  TrackingDifferentiator<T> td;
  for (T bad : {T(0), T(-0.01), quavctl_test::nan<T>(), quavctl_test::inf<T>()}) {
    TdParams<T> p;
    p.eps = bad;
    const ValidationReport r = td.set_params(p);
    EXPECT_FALSE(r.ok()) << bad;
    EXPECT_EQ(td.params().eps, T(0.04));
  }
  TdParams<T> ok;
  ok.eps = T(0.02);
  EXPECT_TRUE(td.set_params(ok).ok());
  EXPECT_EQ(td.params().eps, T(0.02));
}

namespace {
/// The largest |x1 - v|, eps |x2|, eps^2 |x3| and eps^2 |mean_accel()| over the last third of
/// 300 eps of a TD at rest at v0 whose input steps to v (the cycle it settles on, scaled).
struct TdCycle {
  double z1 = 0, z2 = 0, z3 = 0, mean = 0;
  bool finite = true;
};
template <class T>
TdCycle settled_cycle(T eps, T dt, T v0, T v) {
  TrackingDifferentiator<T> td;
  TdParams<T> p;
  p.eps = eps;
  EXPECT_TRUE(td.set_params(p).ok());
  td.reset(v0);
  const int n = int(300.0 * double(eps) / double(dt));
  const double e = double(eps);
  TdCycle c;
  for (int k = 0; k < n; ++k) {
    td.step(v, dt);
    c.finite = c.finite && all_finite(td.state());
    if (3 * k < 2 * n) continue;
    c.z1 = std::max(c.z1, std::abs(double(td.value()) - double(v)));
    c.z2 = std::max(c.z2, std::abs(e * double(td.rate())));
    c.z3 = std::max(c.z3, std::abs(e * e * double(td.accel())));
    c.mean = std::max(c.mean, std::abs(e * e * double(td.mean_accel())));
  }
  return c;
}
}  // namespace

// GIVEN any eps and any step dt <= td_dt_max(eps) = eps / 4 (the bound the cascade's
// validation checks), any start and any input step
// WHEN the TD has settled (300 eps)
// THEN it sits on the cycle of the header comment, of a size set by h = dt / eps alone:
// |x1 - v| <= 0.25 h^4.5, eps |x2| <= 0.16 h^3.5, eps^2 |x3| <= h^2.5, the step mean
// <= 0.12 h^2.5 (measured 0.238, 0.155, 0.990, 0.113 in double), plus the rounding of v
// (8 ulp of |v| in x1, 16 / h in x2, and in x3 and the mean the cycle an x1 held one ulp
// off v drives, which dominates in float for large |v|). 60 draws: eps log-uniform in
// [1e-3, 1] s, h log-uniform in [1e-2, 1/4] and h = 1/4 itself, v0 and v signed log-uniform
// in [1e-3, 1e3].
TYPED_TEST(TdTest, NoAcceptedStepDestabilisesIt) {
  using T = TypeParam;
  const bool is_float = std::is_same<T, float>::value;
  std::mt19937 rng(2512);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto signed_log = [&](double lo, double hi) {
    const double m = std::exp(std::log(lo) + u(rng) * (std::log(hi) - std::log(lo)));
    return u(rng) < 0.5 ? -m : m;
  };
  double worst_z3 = 0;
  for (int d = 0; d < 60; ++d) {
    const T eps = T(std::abs(signed_log(1e-3, 1.0)));
    const double h = d % 6 == 0 ? kTdStepRatioMax : std::abs(signed_log(1e-2, kTdStepRatioMax));
    const T dt = std::min(T(h) * eps, td_dt_max(eps));
    const T v0 = T(signed_log(1e-3, 1e3)), v = T(signed_log(1e-3, 1e3));
    const double hh = double(dt) / double(eps);
    const TdCycle c = settled_cycle(eps, dt, v0, v);
    const double ulp = std::abs(double(v)) * (is_float ? 0x1p-23 : 0x1p-52);
    // the rounding floor: x1 cannot come closer to v than an ulp of v, and an offset d of
    // x1 - v holds z3 near (2^(3/5) sig^(1/3)(d))^(5/3) (eq. 5 at rest); 1.6 > 2^(3/5) covers it
    const double q = std::pow(1.6 * std::cbrt(ulp), 5.0 / 3.0);
    SCOPED_TRACE(::testing::Message() << "eps " << eps << " dt " << dt << " (h " << hh << ") v0 " << v0 << " v " << v);
    ASSERT_TRUE(c.finite);
    EXPECT_LE(c.z1, 0.25 * std::pow(hh, 4.5) + 8 * ulp);
    EXPECT_LE(c.z2, 0.16 * std::pow(hh, 3.5) + 16 * ulp / hh);
    EXPECT_LE(c.z3, std::pow(hh, 2.5) + q);
    EXPECT_LE(c.mean, 0.12 * std::pow(hh, 2.5) + q);
    worst_z3 = std::max(worst_z3, c.z3 / std::pow(hh, 2.5));
  }
  ::testing::Test::RecordProperty("worst_z3_over_h2.5", std::to_string(worst_z3));
}

// GIVEN the steps the issue found unstable at eps = 40 ms (30 ms and 50 ms, h = 0.75, 1.25)
// WHEN the TD settles
// THEN the cycle is what the bound eps / 4 keeps out: x3 near +-300 rad/s^2 at 30 ms, x1
// off by 0.65 (units of v) at 50 ms.
TYPED_TEST(TdTest, StepsBeyondTheBoundCycleWithLargeAmplitude) {
  using T = TypeParam;
  const T eps = T(0.04);
  const TdCycle at30 = settled_cycle(eps, T(0.03), T(0), T(1));
  const TdCycle at50 = settled_cycle(eps, T(0.05), T(0), T(1));
  EXPECT_GT(at30.z3 / (0.04 * 0.04), 290.0);
  EXPECT_LT(at30.z3 / (0.04 * 0.04), 310.0);
  EXPECT_GT(at50.z1, 0.6);
  EXPECT_EQ(td_dt_max(eps), eps / T(4));
  EXPECT_LT(td_dt_max(eps), T(0.03));
}

// One-step replay of the TD from recorded states (tests/data/td_one_step_{float,double}.txt,
// recorded from the exact math policy): 1,200 states of three TDs (eps 40 ms at dt 0.1, 1 and
// 4 ms) tracking 0.3 sin(1.3 t) + 0.2 sin(7 t) with a 0.5 step every second; each line is
// (eps, dt, v, x1, x2, x3) before and (x1, x2, x3, step mean) after one step. Every policy
// steps from the recorded state and must land within 1e-5 of each field's scale (its largest
// |value| in the file); the exact policy lands on the same bits in this build. Recording:
//   QUAVCTL_RECORD_TD=tests/data build/tests/cpp/quavctl_tests_components --gtest_filter='TdTest*OneStep*'
TYPED_TEST(TdTest, OneStepReplayFromRecordedStates) {
  using T = TypeParam;
  using Vec3 = typename TrackingDifferentiator<T>::Vec3;
  const bool is_float = std::is_same<T, float>::value;
  const std::string file =
      std::string(std::getenv("QUAVCTL_RECORD_TD") ? std::getenv("QUAVCTL_RECORD_TD") : QUAVCTL_GOLDEN_DIR) +
      (is_float ? "/td_one_step_float.txt" : "/td_one_step_double.txt");
  if (std::getenv("QUAVCTL_RECORD_TD")) {
    ASSERT_FALSE(kMathFast) << "record from the exact policy";
    std::FILE* fp = std::fopen(file.c_str(), "w");
    ASSERT_NE(fp, nullptr) << file;
    for (double dt : {1e-4, 1e-3, 4e-3}) {
      TrackingDifferentiator<T> td;
      td.reset(T(0));
      const int n = int(std::lround(4.0 / dt)), every = n / 400;
      for (int k = 0, rows = 0; k < n && rows < 400; ++k) {
        const double t = k * dt;
        const T v = T(0.3 * std::sin(1.3 * t) + 0.2 * std::sin(7 * t) + 0.5 * std::floor(t));
        const Vec3 x = td.state();
        td.step(v, T(dt));
        if (k % every == 0 && ++rows)
          std::fprintf(fp, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", double(td.params().eps), dt,
                       double(v), double(x[0]), double(x[1]), double(x[2]), double(td.value()), double(td.rate()),
                       double(td.accel()), double(td.mean_accel()));
      }
    }
    ASSERT_EQ(std::fclose(fp), 0);
    return;
  }
  std::ifstream in(file);
  ASSERT_TRUE(in.good()) << file;
  std::vector<std::array<double, 10>> rows;
  std::array<double, 10> r{};
  while (in >> r[0] >> r[1] >> r[2] >> r[3] >> r[4] >> r[5] >> r[6] >> r[7] >> r[8] >> r[9]) rows.push_back(r);
  ASSERT_EQ(rows.size(), 1200u);
  double scale[4] = {};
  for (const auto& row : rows)
    for (int j = 0; j < 4; ++j) scale[j] = std::max(scale[j], std::abs(row[6 + j]));
  double worst = 0;
  bool same_bits = true;
  for (const auto& row : rows) {
    TrackingDifferentiator<T> td;
    TdParams<T> p;
    p.eps = T(row[0]);
    ASSERT_TRUE(td.set_params(p).ok());
    td.reset_to(Vec3(T(row[3]), T(row[4]), T(row[5])));
    td.step(T(row[2]), T(row[1]));
    const double got[4] = {double(td.value()), double(td.rate()), double(td.accel()), double(td.mean_accel())};
    for (int j = 0; j < 4; ++j) {
      worst = std::max(worst, std::abs(got[j] - row[6 + j]) / scale[j]);
      same_bits = same_bits && got[j] == row[6 + j];
    }
  }
  ::testing::Test::RecordProperty("worst_over_scale", std::to_string(worst));
  EXPECT_LE(worst, 1e-5);
  if (!kMathFast) {
    EXPECT_TRUE(same_bits) << "the exact policy replays its own recording bit for bit";
  }
}
