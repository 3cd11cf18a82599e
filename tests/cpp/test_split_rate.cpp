// quavctl/split_rate.hpp: the cascade as a position task and an attitude task at their own rates.
#include <quavctl/quavctl.hpp>
#include <quavctl/sim/sim.hpp>

#include <algorithm>
#include <cmath>

#include "test_common.hpp"

using namespace quavctl;

namespace {

template <class T>
CascadeParams<T> limited_params() {
  CascadeParams<T> p;
  p.actuator.enabled = true;  // the limits and the anti-windup paths are exercised too
  p.actuator.torque_max << T(0.02), T(0.02), T(0.004);
  return p;
}

/// Case 1 on eq. (4) with the position task every `pos_every` and the attitude task every
/// `att_every` plant steps of 2e-4 s; max |p - p_d| after 5 s (30 s flight), -1 if it diverged.
double split_flight(int pos_every, int att_every, const CascadeParams<double>& p) {
  const sim::Trajectory<double> traj = sim::Trajectory<double>::case1();
  const sim::MassProfile<double> mass = sim::MassProfile<double>::case1();
  const sim::Disturbance<double> dist = sim::Disturbance<double>::sines();
  PositionTaskd pos;
  AttitudeTaskd att;
  EXPECT_TRUE(pos.set_params(p).ok());
  EXPECT_TRUE(att.set_params(p).ok());
  Plantd plant;
  Plantd::State x = Plantd::State::Zero();
  x.segment<3>(idx::pos) = traj(0).p;
  Plantd::Input u = Plantd::Input::Zero();
  AttitudeCommandd cmd;
  double worst = 0;
  for (long k = 0; k < 150000; ++k) {
    const double t = k * 2e-4;
    if (k % pos_every == 0) cmd = pos.step(x, traj(t), pos_every * 2e-4).command;
    if (k % att_every == 0) u = att.step(x, cmd, att_every * 2e-4).u;
    x = plant.rk4_step(x, u, t, 2e-4, [&](double tt, double& m, Plantd::Disturbance& d) {
      m = mass(tt);
      d = dist(tt);
    });
    if (!x.allFinite() || std::abs(x[idx::phi]) > 1.5) return -1;
    if (t > 5) worst = std::max(worst, (x.segment<3>(idx::pos) - traj(t + 2e-4).p).norm());
  }
  return worst;
}

}  // namespace

template <class T>
class SplitRateTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(SplitRateTest);

// Both tasks every step, position first: the cascade's U1..U4 exactly (no mixer).
TYPED_TEST(SplitRateTest, SameOutputAsTheCascadeAtOneRate) {
  using T = TypeParam;
  const CascadeParams<T> p = limited_params<T>();
  CascadeController<T> cascade;
  PositionTask<T> pos;
  AttitudeTask<T> att;
  AttitudeTask<T, ArsmcAttitudeLoop<T>> att_arsmc;  // the ARSMC alone (attitude_loop.hpp)
  ASSERT_TRUE(cascade.set_params(p).ok());
  ASSERT_TRUE(pos.set_params(p).ok());
  ASSERT_TRUE(att.set_params(p).ok());
  ASSERT_TRUE(att_arsmc.set_params(p).ok());
  const sim::Trajectory<T> traj = sim::Trajectory<T>::case1();
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x.template segment<3>(idx::pos) = traj(T(0)).p;
  const T dt = T(2e-3);
  std::uint32_t seen = 0;
  for (int k = 0; k < 3000; ++k) {
    const Reference<T> ref = traj(T(k) * dt);
    const CascadeOutput<T> c = cascade.step(x, ref, dt);
    const AttitudeCommand<T> cmd = pos.step(x, ref, dt).command;
    const AttitudeTaskOutput<T> a = att.step(x, cmd, dt);
    for (int i = 0; i < 4; ++i) ASSERT_EQ(a.u[i], c.u[i]) << "step " << k << " channel " << i;
    ASSERT_EQ(att_arsmc.step(x, cmd, dt).u, a.u) << "step " << k;
    seen |= c.flags;
    x = plant.rk4_step(x, c.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  EXPECT_TRUE(seen & (flag::kSatU2 | flag::kSatU4));  // the limits were active at some point
}

// Default-constructed tasks are the ones set_params(CascadeParams<T>{}) makes.
TYPED_TEST(SplitRateTest, DefaultConstructedTasksAreSetParamsOfTheDefaults) {
  using T = TypeParam;
  PositionTask<T> pos_fresh, pos_set;
  AttitudeTask<T> att_fresh, att_set;
  ASSERT_TRUE(pos_set.set_params(CascadeParams<T>{}).ok());
  ASSERT_TRUE(att_set.set_params(CascadeParams<T>{}).ok());
  const sim::Trajectory<T> traj = sim::Trajectory<T>::case1();
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x.template segment<3>(idx::pos) = traj(T(0)).p;
  x[idx::phi] = T(0.1);
  const T dt = T(2e-3);
  for (int k = 0; k < 1000; ++k) {
    const Reference<T> ref = traj(T(k) * dt);
    const PositionTaskOutput<T> pa = pos_fresh.step(x, ref, dt), pb = pos_set.step(x, ref, dt);
    ASSERT_EQ(pa.command.u1, pb.command.u1) << k;
    ASSERT_EQ(pa.command.phi_d, pb.command.phi_d) << k;
    const AttitudeTaskOutput<T> a = att_fresh.step(x, pa.command, dt), b = att_set.step(x, pb.command, dt);
    ASSERT_EQ(a.u, b.u) << k;
    ASSERT_EQ(a.attitude.b_hat, b.attitude.b_hat) << k;
    x = plant.rk4_step(x, a.u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
}

// Position at 100 Hz, attitude at 500 Hz: within 20 % of the single-rate run at 500 Hz,
// which itself stays at Table 2's 0.196 m.
TEST(SplitRate, Case1PositionAt100HzAttitudeAt500Hz) {
  const CascadeParams<double> p;
  const double single = split_flight(10, 10, p), split = split_flight(50, 10, p);
  ASSERT_GT(single, 0);
  ASSERT_GT(split, 0);
  EXPECT_LT(split, 1.2 * single);
  EXPECT_LT(single, 0.205);
  ::testing::Test::RecordProperty("single_500", std::to_string(single));
  ::testing::Test::RecordProperty("split_100_500", std::to_string(split));
}

TYPED_TEST(SplitRateTest, FaultsGiveTheSafeOutputAndKeepTheState) {
  using T = TypeParam;
  PositionTask<T> pos;
  AttitudeTask<T> att;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  Reference<T> ref;
  ref.p << T(0), T(0), T(1);
  const PositionTaskOutput<T> good = pos.step(x, ref, T(0.01));
  ASSERT_FALSE(good.fault());
  const T m_hat = pos.m_hat();
  typename Plant<T>::State bad = x;
  bad[idx::vx] = quavctl_test::nan<T>();
  const PositionTaskOutput<T> f = pos.step(bad, ref, T(0.01));
  EXPECT_TRUE(f.flags & flag::kNonFiniteState);
  EXPECT_EQ(f.command.phi_d, T(0));
  EXPECT_NEAR(f.command.u1, m_hat * T(9.8), quavctl_test::tight<T>(T(10)));
  EXPECT_EQ(pos.m_hat(), m_hat);
  EXPECT_TRUE(pos.step(x, ref, T(0)).flags & flag::kBadDt);
  EXPECT_TRUE(pos.step(x, ref, T(1)).flags & flag::kBadDt);  // > dt_max

  AttitudeCommand<T> cmd = good.command;
  cmd.phi_d = quavctl_test::inf<T>();
  const AttitudeTaskOutput<T> a = att.step(x, cmd, T(0.002));
  EXPECT_TRUE(a.flags & flag::kNonFiniteReference);
  EXPECT_EQ(a.u[0], cmd.u1);
  EXPECT_TRUE(a.u.template tail<3>().isZero());
  cmd.u1 = quavctl_test::nan<T>();
  EXPECT_NEAR(att.step(x, cmd, T(0.002)).u[0], T(19.6), quavctl_test::tight<T>(T(20)));
  EXPECT_TRUE(att.step(bad, good.command, T(0.002)).flags & flag::kNonFiniteState);

  CascadeParams<T> p;
  p.td_on_position = true;
  EXPECT_FALSE(pos.set_params(p).ok());
  EXPECT_FALSE(att.set_params(p).ok());
  p.td_on_position = false;
  p.attitude_law = AttitudeLaw::kBsmc;  // the ARSMC-only task refuses a comparison law, by name
  const ValidationReport r = AttitudeTask<T, ArsmcAttitudeLoop<T>>().set_params(p);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "attitude_law");
  EXPECT_TRUE(att.set_params(p).ok());
}
