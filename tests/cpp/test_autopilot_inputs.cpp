// The inputs an autopilot has and the controller does not (split_rate.hpp, cascade.hpp):
// the allocator's saturation, the landed / disarmed freeze, re-arming, m_hat seeding, and
// the state conversion's flags.
#include <quavctl/quavctl.hpp>

#include <cmath>

#include "case1_reference.hpp"
#include "test_common.hpp"

using namespace quavctl;

namespace {

/// Fly case 1 for `steps` of dt from its start; the controller keeps its estimates.
template <class T, class C>
typename Plant<T>::State inputs_fly(C& c, int steps, T dt) {
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x.template segment<3>(idx::pos) = quavctl_test::case1_reference(T(0)).p;
  for (int k = 0; k < steps; ++k) {
    const CascadeOutput<T>& o = c.step(x, quavctl_test::case1_reference(T(k) * dt), dt);
    EXPECT_FALSE(o.fault()) << k;
    x = plant.rk4_step(x, o.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  return x;
}

}  // namespace

template <class T>
class AutopilotInputsTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(AutopilotInputsTest);

// GIVEN a controller that has flown (estimates away from their initial values) WHEN the
// vehicle sits on the ground for 10 minutes, landed and disarmed, below a take-off setpoint
// THEN m_hat, Delta_hat, b_hat and sigma are where they were; without the freeze they wind up.
TYPED_TEST(AutopilotInputsTest, TenMinutesLandedAndDisarmedHoldEveryEstimate) {
  using T = TypeParam;
  CascadeController<T> c, unfrozen;
  ASSERT_TRUE(c.set_params(CascadeParams<T>{}).ok());
  ASSERT_TRUE(unfrozen.set_params(CascadeParams<T>{}).ok());
  const T dt = T(0.01);
  inputs_fly<T>(c, 300, dt);
  inputs_fly<T>(unfrozen, 300, dt);
  typename Plant<T>::State ground = Plant<T>::State::Zero();  // on the ground, level, at rest
  ground[idx::psi] = T(0.4);
  Reference<T> takeoff;
  takeoff.p << T(0), T(0), T(1);  // the setpoint one metre above: a large, constant error
  AutopilotStatus landed;
  landed.frozen = true;
  const CascadeOutput<T> first = c.step(ground, takeoff, dt, landed);
  ASSERT_FALSE(first.fault());
  const T m_hat = c.m_hat();
  const Eigen::Matrix<T, 3, 1> delta_hat = c.delta_hat();
  CascadeOutput<T> last = first;
  for (int k = 0; k < 60000; ++k) {  // 10 min at 100 Hz
    last = c.step(ground, takeoff, dt, landed);
    ASSERT_FALSE(last.fault()) << k;
  }
  c.step(ground, takeoff, dt, landed);
  EXPECT_EQ(c.m_hat(), m_hat);
  EXPECT_EQ(c.delta_hat(), delta_hat);
  EXPECT_EQ(c.output(ground, takeoff, dt).attitude.b_hat, first.attitude.b_hat);
  EXPECT_EQ(c.output(ground, takeoff, dt).attitude.sigma, first.attitude.sigma);
  EXPECT_EQ(first.position.m_hat, m_hat);  // held from the first frozen step on
  // the same minutes without the freeze: the estimates run away
  for (int k = 0; k < 6000; ++k) unfrozen.step(ground, takeoff, dt);
  EXPECT_GT(std::abs(unfrozen.m_hat() - m_hat), T(1));
  EXPECT_GT((unfrozen.output(ground, takeoff, dt).attitude.b_hat - first.attitude.b_hat).cwiseAbs().maxCoeff(), T(0));
}

// GIVEN one controller whose own thrust and torque limits bind and one without limits that
// is told the same saturation by the allocator WHEN both see the same states THEN every
// estimate (m_hat, Delta_hat, b_hat, sigma) is the same bit for bit: the input freezes what
// the internal limits freeze.
TYPED_TEST(AutopilotInputsTest, SaturationInputFreezesWhatTheInternalLimitsFreeze) {
  using T = TypeParam;
  CascadeParams<T> limited;
  limited.windup_scale = T(0.25);
  limited.actuator.enabled = true;
  limited.actuator.u1_max = T(20.5);
  limited.actuator.torque_max << T(0.002), T(0.02), T(0.004);
  limited.actuator.tilt_max = T(1.5);  // never binds here (checked): it would change the commands
  CascadeParams<T> open = limited;
  open.actuator.enabled = false;
  CascadeController<T> a, b;
  ASSERT_TRUE(a.set_params(limited).ok());
  ASSERT_TRUE(b.set_params(open).ok());
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x.template segment<3>(idx::pos) = quavctl_test::case1_reference(T(0)).p;
  const T dt = T(2e-3);
  std::uint32_t seen = 0;
  for (int k = 0; k < 3000; ++k) {
    const Reference<T> ref = quavctl_test::case1_reference(T(k) * dt);
    const CascadeOutput<T> oa = a.step(x, ref, dt);
    ASSERT_FALSE(oa.flags & flag::kTiltLimit) << k;
    AutopilotStatus allocator;
    allocator.saturation = oa.flags & flag::kSatMask;
    const CascadeOutput<T> ob = b.step(x, ref, dt, allocator);
    seen |= oa.flags;
    ASSERT_EQ(a.m_hat(), b.m_hat()) << k;
    ASSERT_EQ(a.delta_hat(), b.delta_hat()) << k;
    ASSERT_EQ(oa.attitude.b_hat, ob.attitude.b_hat) << k;
    ASSERT_EQ(oa.attitude.sigma, ob.attitude.sigma) << k;
    x = plant.rk4_step(x, oa.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  EXPECT_TRUE(seen & flag::kSatU1);
  EXPECT_TRUE(seen & flag::kSatU2);
  EXPECT_TRUE(seen & flag::kSatU4);
  // and the saturation input does change the estimates of an unlimited controller
  CascadeController<T> free_run;
  ASSERT_TRUE(free_run.set_params(open).ok());
  typename Plant<T>::State y = Plant<T>::State::Zero();
  y.template segment<3>(idx::pos) = quavctl_test::case1_reference(T(0)).p;
  for (int k = 0; k < 50; ++k) free_run.step(y, quavctl_test::case1_reference(T(k) * dt), dt);
  CascadeController<T> told;
  ASSERT_TRUE(told.set_params(open).ok());
  AutopilotStatus all;
  all.saturation = flag::kSatMask;
  for (int k = 0; k < 50; ++k) told.step(y, quavctl_test::case1_reference(T(k) * dt), dt, all);
  EXPECT_NE(free_run.m_hat(), told.m_hat());
}

// GIVEN PX4's hover-thrust estimate WHEN it seeds the mass THEN m_hat = thrust / g, projected
// into [m_hat_min, m_hat_max] and flagged when it was; a non-finite value changes nothing.
TYPED_TEST(AutopilotInputsTest, MassSeededFromAHoverThrust) {
  using T = TypeParam;
  CascadeController<T> c;
  EXPECT_EQ(c.seed_hover_thrust(T(13.72)), 0u);
  EXPECT_NEAR(c.m_hat(), T(1.4), quavctl_test::tight<T>());
  EXPECT_EQ(c.seed_mass(T(1e4)), flag::kAdaptClamp);
  EXPECT_EQ(c.m_hat(), c.params().asmc.m_hat_max);
  EXPECT_EQ(c.seed_mass(T(1e-3)), flag::kAdaptClamp);
  EXPECT_EQ(c.m_hat(), c.params().asmc.m_hat_min);
  EXPECT_EQ(c.seed_mass(quavctl_test::nan<T>()), flag::kNonFiniteReference);
  EXPECT_EQ(c.m_hat(), c.params().asmc.m_hat_min);
  EXPECT_EQ(c.seed_mass(T(-1)), flag::kNonFiniteReference);
  // the seeded mass is what the next step uses
  c.seed_mass(T(1.5));
  Reference<T> ref;
  EXPECT_EQ(c.step(Plant<T>::State::Zero(), ref, T(0.01)).position.m_hat, T(1.5));
}

// GIVEN a controller that has flown WHEN it is re-armed THEN the references restart at their
// inputs (TDs, sigma by eq. 13) and m_hat, Delta_hat, b_hat are kept; reset() drops them.
TYPED_TEST(AutopilotInputsTest, RearmKeepsTheEstimatesResetDropsThem) {
  using T = TypeParam;
  CascadeParams<T> p;
  p.td_on_position = true;
  CascadeController<T> c, fresh;
  ASSERT_TRUE(c.set_params(p).ok());
  ASSERT_TRUE(fresh.set_params(p).ok());
  const T dt = T(0.01);
  const typename Plant<T>::State x = inputs_fly<T>(c, 300, dt);
  const T m_hat = c.m_hat();
  const Eigen::Matrix<T, 3, 3> b_hat = c.output(x, quavctl_test::case1_reference(T(3)), dt).attitude.b_hat;
  ASSERT_GT(b_hat.maxCoeff(), T(0));
  c.rearm();
  const CascadeOutput<T> o = c.output(x, quavctl_test::case1_reference(T(3)), dt);
  EXPECT_EQ(o.position.m_hat, m_hat);
  EXPECT_EQ(o.attitude.b_hat, b_hat);
  EXPECT_EQ(o.position_ref.p, quavctl_test::case1_reference(T(3)).p);  // the position TDs start at their input
  EXPECT_TRUE(o.position_ref.v.isZero());
  EXPECT_EQ(o.attitude_ref.angle[0], o.command.phi_d);  // the attitude TDs too
  EXPECT_EQ(o.attitude_ref.rate[0], T(0));
  EXPECT_TRUE(o.attitude.s.isZero(quavctl_test::tight<T>()));  // sigma by eq. (13): s = 0
  c.reset();
  EXPECT_EQ(c.m_hat(), c.params().asmc.m_hat0);
  EXPECT_EQ(c.m_hat(), p.model.mass);  // m_hat0 = 0: the model's mass
  EXPECT_TRUE(c.output(x, quavctl_test::case1_reference(T(3)), dt).attitude.b_hat.isZero());
}

// GIVEN a state conversion that flagged the Euler singularity WHEN its flags go to the step
// THEN the output carries kEulerSingular and is no fault; a fault bit rejects the step.
TYPED_TEST(AutopilotInputsTest, StateFlagsReachTheOutput) {
  using T = TypeParam;
  CascadeController<T> c;
  Reference<T> ref;
  const typename Plant<T>::State x = Plant<T>::State::Zero();
  const CascadeOutput<T> o = c.step(x, ref, T(0.01), AutopilotStatus{}, flag::kEulerSingular);
  EXPECT_TRUE(o.flags & flag::kEulerSingular);
  EXPECT_FALSE(o.fault());
  const T m_hat = c.m_hat();
  const CascadeOutput<T> f = c.step(x, ref, T(0.01), AutopilotStatus{}, flag::kNonFiniteState);
  EXPECT_TRUE(f.fault());
  EXPECT_EQ(f.u[0], m_hat * T(9.8));
  EXPECT_EQ(c.m_hat(), m_hat);
}
