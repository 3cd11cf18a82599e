// quavctl/split_rate.hpp: the cascade as a position task and an attitude task at their own rates.
#include <quavctl/quavctl.hpp>
#include <quavctl/sim/sim.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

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
  EXPECT_EQ(good.command.u1_hover, good.position.m_hat * T(9.8));  // the safe output's thrust, handed on
  typename Plant<T>::State bad = x;
  bad[idx::vx] = quavctl_test::nan<T>();
  const PositionTaskOutput<T> f = pos.step(bad, ref, T(0.01));
  EXPECT_TRUE(f.flags & flag::kNonFiniteState);
  EXPECT_EQ(f.command.phi_d, T(0));
  EXPECT_EQ(f.command.u1, m_hat * T(9.8));
  EXPECT_EQ(pos.m_hat(), m_hat);
  EXPECT_TRUE(pos.step(x, ref, T(0)).flags & flag::kBadDt);
  EXPECT_TRUE(pos.step(x, ref, T(1)).flags & flag::kBadDt);  // > dt_max

  // GIVEN a command whose angle is not finite WHEN the attitude task runs THEN it sends the
  // one safe output: the command's hover thrust m_hat g (not its U1), zero torques
  AttitudeCommand<T> cmd = good.command;
  cmd.u1 = T(20.8);
  cmd.phi_d = quavctl_test::inf<T>();
  const AttitudeTaskOutput<T> a = att.step(x, cmd, T(0.002));
  EXPECT_TRUE(a.flags & flag::kNonFiniteReference);
  EXPECT_EQ(a.u[0], good.command.u1_hover);
  EXPECT_NE(a.u[0], T(20.8));
  EXPECT_TRUE(a.u.template tail<3>().isZero());
  // a command with nothing finite: the last hover thrust received
  cmd.u1 = cmd.u1_hover = quavctl_test::nan<T>();
  EXPECT_EQ(att.step(x, cmd, T(0.002)).u[0], good.command.u1_hover);
  EXPECT_TRUE(att.step(bad, good.command, T(0.002)).flags & flag::kNonFiniteState);
  // a fresh task, never given a hover thrust: m_hat0 g
  AttitudeTask<T> fresh;
  EXPECT_EQ(fresh.step(x, cmd, T(0.002)).u[0], T(2) * T(9.8));

  CascadeParams<T> p;
  p.td_on_position = true;  // the tasks are the cascade's: every option is theirs too
  EXPECT_TRUE(pos.set_params(p).ok());
  EXPECT_TRUE(att.set_params(p).ok());
  p.td_on_position = false;
  p.attitude_law = AttitudeLaw::kBsmc;  // the ARSMC-only task refuses a comparison law, by name
  const ValidationReport r = AttitudeTask<T, ArsmcAttitudeLoop<T>>().set_params(p);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "attitude_law");
  EXPECT_TRUE(att.set_params(p).ok());
}

namespace {

/// A yaw reference that turns at `rate` [rad/s] from psi0, wrapped into (-pi, pi] as an
/// autopilot publishes it; hover at the origin otherwise.
template <class T>
Reference<T> turning_yaw(T t, T psi0, T rate) {
  Reference<T> r;
  r.psi = wrap_pi(psi0 + rate * t);
  r.psi_dot = rate;
  return r;
}

/// Closed loop on eq. (4) with td_on_yaw through a yaw reference crossing +pi, the tasks at
/// (pos_every, att_every) steps of 2e-3 s; returns U4 at every step and writes the max |e_psi|.
template <class T>
std::vector<T> yaw_crossing(int pos_every, int att_every, T& max_e_psi) {
  CascadeParams<T> p;
  p.td_on_yaw = true;
  PositionTask<T> pos;
  AttitudeTask<T> att;
  EXPECT_TRUE(pos.set_params(p).ok());
  EXPECT_TRUE(att.set_params(p).ok());
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  const T dt = T(2e-3), psi0 = T(2.9), rate = T(0.2);
  x[idx::psi] = psi0;
  AttitudeCommand<T> cmd;
  typename Plant<T>::Input u = Plant<T>::Input::Zero();
  std::vector<T> u4;
  max_e_psi = T(0);
  for (int k = 0; k < 3000; ++k) {  // 6 s: the reference crosses +pi at 1.2 s
    const T t = T(k) * dt;
    const Reference<T> ref = turning_yaw(t, psi0, rate);
    if (k % pos_every == 0) cmd = pos.step(x, ref, T(pos_every) * dt).command;
    if (k % att_every == 0) {
      const AttitudeTaskOutput<T>& o = att.step(x, cmd, T(att_every) * dt);
      EXPECT_FALSE(o.fault()) << k;
      u = o.u;
      max_e_psi = std::max(max_e_psi, std::abs(o.attitude.e[2]));
    }
    u4.push_back(u[3]);
    x = plant.rk4_step(x, u, T(2), Plant<T>::Disturbance::Zero(), dt);
  }
  return u4;
}

}  // namespace

// GIVEN td_on_yaw and a yaw reference crossing +pi WHEN the tasks run at one rate and at split
// rates THEN the yaw TD never sees the wrap as a 2 pi step: the tasks equal the cascade at one
// rate, and with the position task at a fifth of the rate (its held yaw extrapolated by the
// attitude task) U4 stays within 1 % of it (before issue 24 the split tasks fed the wrapped
// psi_d to the yaw TD: |e_psi| 3.1 rad, U4 = 94.9 N m where the cascade gave 0.49).
TYPED_TEST(SplitRateTest, YawReferenceCrossingPiThroughTheYawTd) {
  using T = TypeParam;
  T e_single = T(0), e_split = T(0);
  const std::vector<T> u4_single = yaw_crossing<T>(1, 1, e_single);
  const std::vector<T> u4_split = yaw_crossing<T>(5, 1, e_split);
  CascadeParams<T> p;
  p.td_on_yaw = true;
  CascadeController<T> cascade;
  ASSERT_TRUE(cascade.set_params(p).ok());
  Plant<T> plant;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x[idx::psi] = T(2.9);
  std::vector<T> u4_cascade;
  for (int k = 0; k < 3000; ++k) {
    const CascadeOutput<T>& o = cascade.step(x, turning_yaw(T(k) * T(2e-3), T(2.9), T(0.2)), T(2e-3));
    u4_cascade.push_back(o.u[3]);
    x = plant.rk4_step(x, o.u, T(2), Plant<T>::Disturbance::Zero(), T(2e-3));
  }
  EXPECT_EQ(u4_single, u4_cascade);  // the cascade is the two tasks at one rate
  // across the crossing (1.2 s): the split rates' U4 within 1 % of the cascade's peak |U4|
  // (measured: 2.5e-13 N m in double, 2.7e-4 N m in float, of 0.159 N m)
  T peak = T(0), diff = T(0), peak_all = T(0);
  for (int k = 0; k < 3000; ++k) {
    peak_all = std::max(peak_all, std::abs(u4_cascade[k]));
    if (k < 500 || k > 700) continue;
    peak = std::max(peak, std::abs(u4_cascade[k]));
    diff = std::max(diff, std::abs(u4_split[k] - u4_cascade[k]));
  }
  EXPECT_LE(diff, T(0.01) * peak_all);
  EXPECT_LE(peak, peak_all);
  EXPECT_LT(e_single, T(0.01));
  EXPECT_LT(peak_all, T(0.2));
  ::testing::Test::RecordProperty("u4_peak_crossing", std::to_string(double(peak)));
  ::testing::Test::RecordProperty("u4_split_diff", std::to_string(double(diff)));
}

// GIVEN a yaw reference that keeps turning WHEN the yaw TD has followed it for many turns THEN
// its input is re-based by whole turns (bounded, so float keeps its precision) and the yaw
// error stays small.
TYPED_TEST(SplitRateTest, YawTdInputStaysBoundedOverManyTurns) {
  using T = TypeParam;
  CascadeParams<T> p;
  p.td_on_yaw = true;
  AttitudeTask<T> att;
  ASSERT_TRUE(att.set_params(p).ok());
  typename Plant<T>::State x = Plant<T>::State::Zero();
  AttitudeCommand<T> cmd;
  cmd.u1 = cmd.u1_hover = T(19.6);
  const T dt = T(2e-3), rate = T(3);
  T max_in = T(0), max_e = T(0);
  for (int k = 0; k < 20000; ++k) {  // 40 s at 3 rad/s: 19 turns
    const T t = T(k) * dt;
    cmd.psi = wrap_pi(rate * t);
    cmd.psi_dot = rate;
    x[idx::psi] = wrap_pi(rate * t);  // the vehicle turns with its reference
    x[idx::r] = rate;  // psi_dot (Euler rate)
    const AttitudeTaskOutput<T>& o = att.step(x, cmd, dt);
    ASSERT_FALSE(o.fault()) << k;
    max_in = std::max(max_in, std::abs(att.yaw_input()));
    if (k > 2000) max_e = std::max(max_e, std::abs(o.attitude.e[2]));
  }
  EXPECT_LE(max_in, AttitudeTask<T>::kYawRebase + T(2) * pi_v<T>());
  EXPECT_LT(max_e, T(0.075));  // measured 0.068 (the TD's lag at 3 rad/s)
  ::testing::Test::RecordProperty("max_e_psi", std::to_string(double(max_e)));
}
