// Tests of actuator_limits.hpp and of the limits in the cascade: clamps, flags, tilt.
#include <quavctl/quavctl.hpp>

#include "test_common.hpp"

namespace {

using namespace quavctl;
using quavctl_test::loose;
using quavctl_test::tight;

template <class T>
class ActuatorLimitsTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(ActuatorLimitsTest);

TYPED_TEST(ActuatorLimitsTest, DisabledChangesNothing) {
  using T = TypeParam;
  ActuatorLimits<T> lim;  // enabled = false by default
  Eigen::Matrix<T, 4, 1> u(T(500), T(-9), T(9), T(9));
  const auto before = u;
  EXPECT_EQ(lim.apply(u), 0u);
  EXPECT_EQ(u, before);
  std::uint32_t f = 0;
  EXPECT_EQ(lim.limit_tilt(T(1.5), f), T(1.5));
  EXPECT_EQ(f, 0u);
}

TYPED_TEST(ActuatorLimitsTest, ClampsEachChannelAndFlagsIt) {
  using T = TypeParam;
  ActuatorLimits<T> lim;
  lim.enabled = true;
  lim.u1_min = T(1);
  lim.u1_max = T(30);
  lim.torque_max = Eigen::Matrix<T, 3, 1>(T(0.5), T(0.6), T(0.1));
  Eigen::Matrix<T, 4, 1> u(T(40), T(-0.7), T(0.2), T(0.3));
  const std::uint32_t f = lim.apply(u);
  EXPECT_EQ(u[0], T(30));
  EXPECT_EQ(u[1], T(-0.5));
  EXPECT_EQ(u[2], T(0.2));  // within its limit: untouched
  EXPECT_EQ(u[3], T(0.1));
  EXPECT_EQ(f, flag::kSatU1 | flag::kSatU2 | flag::kSatU4);
  Eigen::Matrix<T, 4, 1> low(T(0.5), T(0), T(0), T(0));
  EXPECT_EQ(lim.apply(low), flag::kSatU1);
  EXPECT_EQ(low[0], T(1));
}

TYPED_TEST(ActuatorLimitsTest, TiltLimitKeepsSign) {
  using T = TypeParam;
  ActuatorLimits<T> lim;
  lim.enabled = true;
  lim.tilt_max = T(0.5);
  std::uint32_t f = 0;
  EXPECT_EQ(lim.limit_tilt(T(-0.9), f), T(-0.5));
  EXPECT_EQ(f, flag::kTiltLimit);
  f = 0;
  EXPECT_EQ(lim.limit_tilt(T(0.3), f), T(0.3));
  EXPECT_EQ(f, 0u);
}

TYPED_TEST(ActuatorLimitsTest, ValidationNamesTheField) {
  using T = TypeParam;
  ActuatorLimits<T> lim;
  lim.u1_max = T(-1);
  lim.tilt_max = T(2);
  lim.torque_max[2] = T(0);
  const ValidationReport r = lim.validate();
  ASSERT_EQ(r.size(), 3u);
  EXPECT_STREQ(r[0].field, "actuator.u1_max");
  EXPECT_STREQ(r[1].field, "actuator.torque_max[2]");
  EXPECT_STREQ(r[2].field, "actuator.tilt_max");
  EXPECT_STREQ(r[2].range, "(0, pi/2)");
}

// In the cascade: a demand beyond the thrust limit is clamped, flagged, and the
// ASMC estimates freeze (windup_scale = 0) while it lasts.
TYPED_TEST(ActuatorLimitsTest, CascadeSaturationFreezesAdaptation) {
  using T = TypeParam;
  CascadeParams<T> p;
  p.actuator.enabled = true;
  p.actuator.u1_max = T(15);  // below the 2 kg hover thrust of 19.6 N
  CascadeController<T> c;
  ASSERT_TRUE(c.set_params(p).ok());
  typename CascadeController<T>::State x = CascadeController<T>::State::Zero();
  x[idx::z] = T(-0.5);  // below the reference: wants more thrust, s_z < 0 drives m_hat up
  Reference<T> r;
  const T m0 = c.m_hat();
  for (int k = 0; k < 100; ++k) {
    const auto out = c.step(x, r, T(1e-3));
    ASSERT_TRUE(out.u.allFinite());
    EXPECT_EQ(out.u[0], T(15));
    EXPECT_TRUE(out.flags & flag::kSatU1);
    EXPECT_GT(out.u_unlimited[0], T(15));
  }
  EXPECT_EQ(c.m_hat(), m0);  // frozen
  // without anti-windup (scale 1) the same demand moves m_hat
  p.windup_scale = T(1);
  ASSERT_TRUE(c.set_params(p).ok());
  for (int k = 0; k < 100; ++k) c.step(x, r, T(1e-3));
  EXPECT_GT(c.m_hat(), m0);
}

TYPED_TEST(ActuatorLimitsTest, CascadeTiltLimitBoundsCommand) {
  using T = TypeParam;
  CascadeParams<T> p;
  p.actuator.enabled = true;
  p.actuator.tilt_max = T(0.2);
  CascadeController<T> c;
  ASSERT_TRUE(c.set_params(p).ok());
  typename CascadeController<T>::State x = CascadeController<T>::State::Zero();
  x[idx::vx] = T(-1);  // moving away from the reference: theta_d ~ 0.56 rad unlimited
  Reference<T> r;
  const auto out = c.step(x, r, T(1e-3));
  EXPECT_TRUE(out.flags & flag::kTiltLimit);
  EXPECT_LE(std::abs(out.command.theta_d), T(0.2) + tight<T>());
  EXPECT_LE(std::abs(out.command.phi_d), T(0.2) + tight<T>());
  // U1 still produces the commanded vertical force at the limited tilt
  EXPECT_NEAR(out.command.u1 * std::cos(out.command.theta_d) * std::cos(out.command.phi_d),
              out.position.force[2], loose<T>(100));
}

}  // namespace

namespace {

// While a torque limit binds, the ARSMC's sigma is re-seated (eq. 13 at the current
// state) instead of integrating (12): the recursive surface does not wind up, so the
// yaw comes out of a long saturated turn without a large overshoot.
TEST(ActuatorLimitsAntiWindup, SaturatedYawTurnDoesNotWindUp) {
  using T = double;
  CascadeParams<T> p;
  p.actuator.enabled = true;
  p.actuator.torque_max << 1, 1, 0.002;  // a weak yaw: the turn below saturates for seconds
  p.arsmc.axis[2].omega = 4;             // a fast yaw surface that demands more than 0.002 N m
  p.arsmc.axis[2].beta = 0.7;
  CascadeController<T> c;
  ASSERT_TRUE(c.set_params(p).ok());
  Plant<T> plant;
  Plant<T>::State x = Plant<T>::State::Zero();
  Reference<T> r;
  r.psi = pi_v<T>() / 4;
  const T dt = 1e-3;
  T max_psi = 0, max_s_saturated = 0;
  int saturated_steps = 0;
  for (int k = 0; k < 20000; ++k) {
    const auto out = c.step(x, r, dt);
    ASSERT_FALSE(out.fault());
    if (out.flags & flag::kSatU4) {
      ++saturated_steps;
      if (k > 0) max_s_saturated = std::max(max_s_saturated, std::abs(out.attitude.s[2]));
    }
    x = plant.rk4_step(x, out.u, T(2), Plant<T>::Disturbance::Zero(), dt);
    max_psi = std::max(max_psi, x[idx::psi]);
  }
  EXPECT_GT(saturated_steps, 500);                     // the limit did bind, for long
  EXPECT_LT(max_s_saturated, 0.01);                    // s held near zero while it did
  // overshoot below 6 deg (measured 4.7 deg; with sigma integrating through the
  // saturation instead, s reaches 31 and the yaw overshoots by 128 deg)
  EXPECT_LT(max_psi - pi_v<T>() / 4, 6 * pi_v<T>() / 180);
  EXPECT_NEAR(x[idx::psi], pi_v<T>() / 4, 1e-3);       // and it gets there
}

}  // namespace
