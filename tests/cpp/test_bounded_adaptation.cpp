// Tests of the bounded adaptation beyond the paper: projection, leakage, the
// all-or-nothing commit of the cascade when a step would overflow.
#include <quavctl/quavctl.hpp>

#include "test_common.hpp"

namespace {

using namespace quavctl;
using quavctl_test::loose;
using quavctl_test::tight;

template <class T>
class BoundedAdaptationTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(BoundedAdaptationTest);

TYPED_TEST(BoundedAdaptationTest, MassEstimateProjectedAndFlagged) {
  using T = TypeParam;
  AsmcParams<T> p;
  p.m_hat_min = T(1.5);
  p.m_hat_max = T(2.5);
  p.beta2 = Eigen::Matrix<T, 3, 1>::Constant(T(50));  // fast, to reach the bound
  PositionAsmc<T> a;
  ASSERT_TRUE(a.set_params(p).ok());
  typename PositionAsmc<T>::State x = PositionAsmc<T>::State::Zero();
  x[idx::z] = T(-1);  // low: s_z < 0, Ubar_z > 0 -> m_hat grows
  PositionReference<T> r;
  std::uint32_t seen = 0;
  for (int k = 0; k < 2000; ++k) seen |= a.step(x, r, T(1e-3)).flags;
  EXPECT_EQ(a.m_hat(), T(2.5));
  EXPECT_TRUE(seen & flag::kAdaptClamp);
  x[idx::z] = T(1);  // high: m_hat falls to the lower bound
  for (int k = 0; k < 4000; ++k) a.step(x, r, T(1e-3));
  EXPECT_EQ(a.m_hat(), T(1.5));
}

TYPED_TEST(BoundedAdaptationTest, DisturbanceEstimateProjected) {
  using T = TypeParam;
  AsmcParams<T> p;
  p.delta_hat_max = Eigen::Matrix<T, 3, 1>::Constant(T(0.3));
  p.beta1 = Eigen::Matrix<T, 3, 1>::Constant(T(10));
  PositionAsmc<T> a;
  ASSERT_TRUE(a.set_params(p).ok());
  typename PositionAsmc<T>::State x = PositionAsmc<T>::State::Zero();
  x[idx::vx] = T(1);
  x[idx::vy] = T(-1);
  PositionReference<T> r;
  for (int k = 0; k < 1000; ++k) a.step(x, r, T(1e-3));
  EXPECT_EQ(a.delta_hat()[0], T(0.3));
  EXPECT_EQ(a.delta_hat()[1], T(-0.3));
}

TYPED_TEST(BoundedAdaptationTest, LeakagePullsEstimatesBack) {
  using T = TypeParam;
  AsmcParams<T> p;
  p.leak_m = T(2);
  p.leak_delta = T(2);
  p.m_hat0 = T(2);
  PositionAsmc<T> a;
  ASSERT_TRUE(a.set_params(p).ok());
  typename PositionAsmc<T>::State x = PositionAsmc<T>::State::Zero();
  PositionReference<T> r;
  r.p[2] = T(0);
  x[idx::z] = T(0);
  // push m_hat away with a short error, then release: leakage brings it back to m_hat0
  x[idx::z] = T(-1);
  for (int k = 0; k < 200; ++k) a.step(x, r, T(1e-3));
  const T pushed = a.m_hat();
  EXPECT_GT(pushed, T(2));
  x[idx::z] = T(0);
  x[idx::vz] = T(0);
  for (int k = 0; k < 5000; ++k) a.step(x, r, T(1e-3));
  EXPECT_LT(std::abs(a.m_hat() - T(2)), T(0.01) * (pushed - T(2)) + loose<T>(10));
  EXPECT_LT(a.delta_hat().norm(), T(0.01));
}

TYPED_TEST(BoundedAdaptationTest, MassScaledRatesFollowTheEstimate) {
  // scale_rates_by_mass: Delta_hat' and m_hat' are the fixed-rate laws times m_hat / m_hat0
  using T = TypeParam;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  AsmcParams<T> p;
  p.beta1 = Vec3(T(0.8), T(0.6), T(0.4));
  p.beta2 = Vec3::Constant(T(5));
  p.m_hat0 = T(2);
  PositionAsmc<T> fixed, scaled;
  ASSERT_TRUE(fixed.set_params(p).ok());
  p.scale_rates_by_mass = true;
  ASSERT_TRUE(scaled.set_params(p).ok());
  typename PositionAsmc<T>::State x = PositionAsmc<T>::State::Zero();
  PositionReference<T> r;
  x[idx::z] = T(0.5);  // high: s_z > 0 -> m_hat falls
  typename PositionAsmc<T>::Rates rf, rs;
  fixed.compute(x, r, T(1e-3), rf);
  scaled.compute(x, r, T(1e-3), rs);
  EXPECT_EQ(rs.m_hat_dot, rf.m_hat_dot);  // m_hat = m_hat0: k = 1
  EXPECT_LT(rs.m_hat_dot, T(0));
  for (int k = 0; k < 100; ++k) scaled.step(x, r, T(1e-3));
  const T ratio = scaled.m_hat() / T(2);
  ASSERT_LT(ratio, T(0.9));
  ASSERT_GT(ratio, T(0.3));
  // the same state: the fixed law's rates do not depend on m_hat, the scaled ones by m_hat / m_hat0
  x << T(0.1), T(-0.2), T(0.3), T(0.4), T(-0.1), T(0.2), T(0), T(0), T(0), T(0), T(0), T(0);
  fixed.compute(x, r, T(1e-3), rf);
  scaled.compute(x, r, T(1e-3), rs);
  EXPECT_NEAR(rs.m_hat_dot, ratio * rf.m_hat_dot, tight<T>(10) * std::abs(rf.m_hat_dot));
  for (int i = 0; i < 3; ++i) {
    ASSERT_NE(rf.delta_hat_dot[i], T(0));
    EXPECT_NEAR(rs.delta_hat_dot[i], ratio * rf.delta_hat_dot[i], tight<T>(10) * std::abs(rf.delta_hat_dot[i]));
  }
}

TYPED_TEST(BoundedAdaptationTest, ArsmcGainsProjected) {
  using T = TypeParam;
  ArsmcParams<T> p;
  p.b_hat_max = T(0.05);
  for (auto& ax : p.axis) ax.eta0 = ax.eta1 = ax.eta2 = T(100);
  AttitudeArsmc<T> c;
  ASSERT_TRUE(c.set_params(p).ok());
  typename AttitudeArsmc<T>::State x = AttitudeArsmc<T>::State::Zero();
  AttitudeReference<T> r;
  std::uint32_t seen = 0;
  for (int k = 0; k < 500; ++k) {
    x[idx::phi] = T(0.2) * std::sin(T(0.01) * T(k));  // keeps s away from zero
    x[idx::p] = T(0.5);
    seen |= c.step(x, r, T(1e-3)).flags;
  }
  EXPECT_TRUE(seen & flag::kAdaptClamp);
  EXPECT_LE(c.b_hat().maxCoeff(), T(0.05));
  EXPECT_GE(c.b_hat().minCoeff(), T(0));
}

TYPED_TEST(BoundedAdaptationTest, BoundsValidated) {
  using T = TypeParam;
  AsmcParams<T> p;
  p.m_hat_min = T(3);  // above m_hat0 = model.mass = 2, below m_hat_max = 50 model.mass = 100
  ValidationReport r;
  p.validate_with_model_into(r, VehicleParams<T>{});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "asmc.m_hat0");
  EXPECT_STREQ(r[0].range, "[m_hat_min, m_hat_max] (0: model.mass)");
  p.m_hat0 = T(2);  // all three given: checked without the vehicle too
  p.m_hat_max = T(100);
  r = p.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "asmc.m_hat0");
  EXPECT_STREQ(r[0].range, "[m_hat_min, m_hat_max]");
  ArsmcParams<T> q;
  q.leak_b = T(-1);
  r = q.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "arsmc.leak_b");
}

// A step whose estimates would overflow is a fault: safe output, nothing committed.
TYPED_TEST(BoundedAdaptationTest, OverflowingStepCommitsNothing) {
  using T = TypeParam;
  CascadeController<T> a, b;
  typename CascadeController<T>::State x = CascadeController<T>::State::Zero();
  Reference<T> r;
  const T big = std::numeric_limits<T>::max() / T(16);
  typename CascadeController<T>::State wild = x;
  wild[idx::z] = big;
  wild[idx::vz] = big;
  const auto bad = a.step(wild, r, T(1e-3));
  EXPECT_TRUE(bad.fault());
  EXPECT_TRUE(bad.u.allFinite());
  EXPECT_TRUE(std::isfinite(a.m_hat()));
  // a behaves exactly like b, which never saw the wild step
  for (int k = 0; k < 10; ++k) {
    const auto oa = a.step(x, r, T(1e-3));
    const auto ob = b.step(x, r, T(1e-3));
    EXPECT_EQ(oa.u, ob.u);
  }
}

TYPED_TEST(BoundedAdaptationTest, DtAboveDtMaxRejected) {
  using T = TypeParam;
  CascadeController<T> c;
  typename CascadeController<T>::State x = CascadeController<T>::State::Zero();
  Reference<T> r;
  const auto out = c.step(x, r, T(0.5));  // dt_max = 0.1 by default
  EXPECT_TRUE(out.flags & flag::kBadDt);
  EXPECT_TRUE(out.fault());
}

// GIVEN the velocity low-pass on x and y (vel_filter_tau = 50 ms) WHEN the measured velocity steps
// from 0 to 1 m/s on every axis THEN s_x, s_y (= the filtered velocity at p = p_d) follow
// 1 - exp(-t / tau) exactly while s_z takes the step; the anti-windup scale 0 (frozen estimates)
// does not stop the filter; reset() restarts it at the next measurement; tau < 0 is named.
TYPED_TEST(BoundedAdaptationTest, VelocityLowPassFiltersTheLawsVelocity) {
  using T = TypeParam;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  AsmcParams<T> p;
  p.vel_filter_tau = Vec3(T(0.05), T(0.05), T(0));
  PositionAsmc<T> a;
  ASSERT_TRUE(a.set_params(p).ok());
  typename PositionAsmc<T>::State x = PositionAsmc<T>::State::Zero();
  PositionReference<T> r;
  const T dt = T(1e-3);
  typename PositionAsmc<T>::Rates rates;
  a.compute(x, r, dt, rates);  // the first measurement (0) starts the filter
  a.integrate(rates, dt, T(1));
  x[idx::vx] = x[idx::vy] = x[idx::vz] = T(1);
  for (int k = 1; k <= 100; ++k) {
    const AsmcOutput<T> out = a.compute(x, r, dt, rates);
    const T want = T(1) - std::exp(-T(k) * dt / T(0.05));
    ASSERT_NEAR(out.s[0], want, loose<T>()) << k;
    ASSERT_NEAR(out.s[1], want, loose<T>()) << k;
    ASSERT_EQ(out.s[2], T(1));
    a.integrate(rates, dt, k > 50 ? T(0) : T(1));
  }
  a.reset();
  EXPECT_EQ(a.compute(x, r, dt, rates).s[0], T(1));  // restarts at the measurement
  p.vel_filter_tau[1] = T(-0.01);
  const ValidationReport bad = a.set_params(p);
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_STREQ(bad[0].field, "asmc.vel_filter_tau[1]");
}

// GIVEN the default (vel_filter_tau = 0, the paper's law) and a law filtering z alone THEN x and y
// of the two are bit for bit the same: each axis is filtered on its own, and 0 is no filter.
TYPED_TEST(BoundedAdaptationTest, VelocityLowPassOffIsThePapersLaw) {
  using T = TypeParam;
  AsmcParams<T> p;
  EXPECT_TRUE((p.vel_filter_tau.array() == T(0)).all());
  PositionAsmc<T> plain, z_only;
  ASSERT_TRUE(plain.set_params(p).ok());
  p.vel_filter_tau[2] = T(0.05);
  ASSERT_TRUE(z_only.set_params(p).ok());
  typename PositionAsmc<T>::State x = PositionAsmc<T>::State::Zero();
  PositionReference<T> r;
  for (int k = 0; k < 200; ++k) {
    x[idx::vx] = T(0.3) * std::sin(T(0.1) * T(k));
    x[idx::vy] = T(-0.2) * std::cos(T(0.07) * T(k));
    x[idx::vz] = T(0.1) * std::sin(T(0.2) * T(k));
    const AsmcOutput<T> a = plain.step(x, r, T(2e-3));
    const AsmcOutput<T> b = z_only.step(x, r, T(2e-3));
    ASSERT_EQ(a.s[0], b.s[0]);
    ASSERT_EQ(a.s[1], b.s[1]);
    if (k > 0) {
      ASSERT_NE(a.s[2], b.s[2]);
    }
  }
}

}  // namespace
