// quavctl/pid_baseline.hpp (+ pid_position.hpp, pid_attitude.hpp, hover_thrust_estimator.hpp):
// the PX4-style cascaded PID baseline.
#include <quavctl/pid_baseline.hpp>
#include <quavctl/sim/simulator.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::nan;
using quavctl_test::tight;

template <class T>
class PidTest : public ::testing::Test {
 protected:
  using State = typename Plant<T>::State;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  PidParams<T> p;
  PidController<T> c;
  void SetUp() override { ASSERT_TRUE(c.set_params(p).ok()); }
  T g() const { return p.model.gravity; }
  /// T_h(0) of the defaults: the model's weight.
  T th0() const { return p.hte.resolved(p.model.mass * p.model.gravity).hover_thrust0; }
  /// At rest at the origin, level, yaw psi.
  static State rest(T psi = T(0)) {
    State x = State::Zero();
    x[idx::psi] = psi;
    return x;
  }
};
QUAVCTL_TYPED_SUITE(PidTest);

TYPED_TEST(PidTest, ZeroErrorGivesZeroCorrection) {
  using T = TypeParam;
  Reference<T> ref;
  ref.psi = T(0.4);
  const auto x = TestFixture::rest(T(0.4));
  for (int k = 0; k < 3; ++k) {  // the derivative filters and the estimator start without a kick
    const auto out = this->c.step(x, ref, T(1e-3));
    EXPECT_EQ(out.flags, 0u);
    EXPECT_NEAR(out.u[0], this->th0(), tight<T>(T(100)));
    EXPECT_EQ(out.u.template tail<3>().norm(), T(0));
    EXPECT_EQ(out.position.vel_sp.norm(), T(0));
    EXPECT_NEAR(out.position.phi_d, T(0), tight<T>());
    EXPECT_NEAR(out.position.theta_d, T(0), tight<T>());
    EXPECT_EQ(out.attitude.rate_sp.norm(), T(0));
    EXPECT_NEAR(out.hover_thrust, this->th0(), tight<T>(T(100)));
  }
  EXPECT_EQ(this->c.params().position.kp_pos, this->p.position.kp_pos);
}

TYPED_TEST(PidTest, SignsPerAxis) {
  using T = TypeParam;
  const auto x = TestFixture::rest();
  for (int axis = 0; axis < 3; ++axis)
    for (T e : {T(0.2), T(-0.2)}) {
      this->c.reset();
      Reference<T> ref;
      ref.p[axis] = e;
      const auto out = this->c.step(x, ref, T(1e-3));
      EXPECT_GT(out.position.vel_sp[axis] * e, T(0)) << axis;
      EXPECT_GT(out.position.acc_sp[axis] * e, T(0)) << axis;
      if (axis == 0) {  // +x: pitch nose down (theta_d > 0) and a positive pitch torque
        EXPECT_GT(out.position.theta_d * e, T(0));
        EXPECT_GT(out.u[2] * e, T(0));
        EXPECT_EQ(out.u[1], T(0));
      } else if (axis == 1) {  // +y: roll left (phi_d < 0) and a negative roll torque
        EXPECT_LT(out.position.phi_d * e, T(0));
        EXPECT_LT(out.u[1] * e, T(0));
        EXPECT_NEAR(out.u[2], T(0), tight<T>());
      } else {  // +z: more thrust than the hover thrust
        EXPECT_GT((out.u[0] - this->th0()) * e, T(0));
        EXPECT_EQ(out.u.template tail<3>().norm(), T(0));
      }
    }
  // yaw: psi_d > psi gives a positive yaw torque; a rate opposes itself on every axis
  for (int i = 0; i < 3; ++i) {
    this->c.reset();
    Reference<T> ref;
    auto xr = x;
    if (i == 2) ref.psi = T(0.3);
    else xr[idx::att + i] = T(-0.3);
    EXPECT_GT(this->c.step(xr, ref, T(1e-3)).u[1 + i], T(0)) << "attitude error, axis " << i;
    this->c.reset();
    auto xw = x;
    xw[idx::rate + i] = T(0.5);
    EXPECT_LT(this->c.step(xw, Reference<T>{}, T(1e-3)).u[1 + i], T(0)) << "rate, axis " << i;
  }
  // with the yaw setpoint at 90 deg, an x error tilts about the roll axis instead
  this->c.reset();
  Reference<T> ref;
  ref.p[0] = T(0.2);
  ref.psi = pi_v<T>() / 2;
  const auto o = this->c.step(TestFixture::rest(pi_v<T>() / 2), ref, T(1e-3));
  EXPECT_GT(o.position.phi_d, T(0));
  EXPECT_NEAR(o.position.theta_d, T(0), tight<T>(T(10)));
}

TYPED_TEST(PidTest, LawsAsDocumented) {
  using T = TypeParam;
  // one step from rest: a_sp = Kp_vel Kp_pos e + a_d, F = (T_h/g)(a_sp + g e_z)
  Reference<T> ref;
  ref.p << T(0.1), T(0), T(0.05);
  ref.a << T(0), T(0), T(0.2);
  const auto out = this->c.step(TestFixture::rest(), ref, T(1e-3));
  const auto& pp = this->p.position;
  const T az = pp.kp_vel[2] * pp.kp_pos[2] * T(0.05) + T(0.2);
  const T ax = pp.kp_vel[0] * pp.kp_pos[0] * T(0.1);
  const T m = this->th0() / this->g();
  EXPECT_NEAR(out.position.thrust[2], m * (az + this->g()), tight<T>(T(100)));
  EXPECT_NEAR(out.position.thrust[0], m * ax, tight<T>(T(100)));
  EXPECT_NEAR(out.u[0], out.position.thrust.norm(), tight<T>(T(100)));
  EXPECT_NEAR(std::tan(out.position.theta_d), ax / (az + this->g()), tight<T>(T(10)));
  // torque = J (Kp_rate (Kp_att e) + Kff w_sp) on the first step (no integrator yet)
  const auto& pa = this->p.attitude;
  const T wsp = pa.kp_att[1] * out.position.theta_d;
  EXPECT_NEAR(out.u[2], this->p.model.inertia[1] * (pa.kp_rate[1] + pa.kff_rate[1]) * wsp, tight<T>(T(100)));
}

TYPED_TEST(PidTest, TiltAndThrustLimits) {
  using T = TypeParam;
  this->p.actuator.enabled = true;
  this->p.actuator.tilt_max = T(0.3);
  this->p.actuator.u1_max = T(25);
  ASSERT_TRUE(this->c.set_params(this->p).ok());
  Reference<T> ref;
  ref.p << T(10), T(0), T(0);  // large x error: velocity and tilt limited
  auto out = this->c.step(TestFixture::rest(), ref, T(1e-3));
  EXPECT_TRUE(out.flags & flag::kTiltLimit);
  EXPECT_TRUE(out.flags & flag::kVelLimit);
  EXPECT_NEAR(out.position.theta_d, T(0.3), tight<T>(T(100)));
  EXPECT_NEAR(out.position.thrust[2], this->th0(), tight<T>(T(100)));  // vertical kept
  this->c.reset();
  ref.p << T(0), T(0), T(5);  // climb: thrust limited, vertical first
  out = this->c.step(TestFixture::rest(), ref, T(1e-3));
  EXPECT_TRUE(out.flags & flag::kSatU1);
  EXPECT_NEAR(out.u[0], T(25), tight<T>(T(100)));
  // the vertical integrator does not wind up while the thrust is cut in its direction
  for (int k = 0; k < 100; ++k) out = this->c.step(TestFixture::rest(), ref, T(1e-3));
  EXPECT_EQ(out.position.vel_int[2], T(0));
}

TYPED_TEST(PidTest, RateIntegratorDoesNotWindUpUnderTorqueLimit) {
  using T = TypeParam;
  // a roll error held for 1 s: free, the integrator grows; with the torque limited in
  // the direction of the error it stays at zero, and it integrates again once the
  // torque is back inside the limit
  Reference<T> ref;
  auto x = TestFixture::rest();
  x[idx::phi] = T(-0.2);
  PidOutput<T> out;
  for (int k = 0; k < 1000; ++k) out = this->c.step(x, ref, T(1e-3));
  const T free_int = this->c.step(x, ref, T(1e-3)).attitude.rate_int[0];
  EXPECT_GT(free_int, T(0.5));
  this->p.actuator.enabled = true;
  this->p.actuator.torque_max << T(0.005), T(0.005), T(0.005);
  ASSERT_TRUE(this->c.set_params(this->p).ok());
  for (int k = 0; k < 1000; ++k) {
    out = this->c.step(x, ref, T(1e-3));
    ASSERT_TRUE(out.flags & flag::kSatU2);
    EXPECT_NEAR(out.u[1], T(0.005), tight<T>());
  }
  EXPECT_EQ(out.attitude.rate_int[0], T(0));
  x[idx::phi] = T(-0.0002);  // now the torque fits: integration resumes
  for (int k = 0; k < 100; ++k) out = this->c.step(x, ref, T(1e-3));
  EXPECT_FALSE(out.flags & flag::kSatU2);
  EXPECT_GT(out.attitude.rate_int[0], T(0));
  // the limit stops only the limited axis: roll limited, pitch integrates
  this->c.reset();
  x[idx::phi] = T(-0.2);
  x[idx::theta] = T(-0.0002);
  for (int k = 0; k < 100; ++k) out = this->c.step(x, ref, T(1e-3));
  EXPECT_TRUE(out.flags & flag::kSatU2);
  EXPECT_FALSE(out.flags & flag::kSatU3);
  EXPECT_EQ(out.attitude.rate_int[0], T(0));
  EXPECT_GT(out.attitude.rate_int[1], T(0));
}

TYPED_TEST(PidTest, HoverThrustEstimatorConvergesOnSyntheticData) {
  using T = TypeParam;
  HoverThrustEstimator<T> e;
  HoverThrustParams<T> hp;
  hp.std0 = T(0.2);  // confident in the wrong 19.6 N: convergence is paced by the filter
  ASSERT_TRUE(e.set_params(hp, T(2) * T(9.8)).ok());
  const T g = T(9.8), th = T(15);
  T t_conv = T(-1);
  for (int k = 0; k < 5000; ++k) {
    const T t = T(k) * T(1e-3);
    const T tz = T(15) + T(3) * std::sin(T(2) * t);
    EXPECT_EQ(e.update(g * tz / th - g, tz, g, T(1e-3)), 0u);
    if (t_conv < T(0) && std::abs(e.hover_thrust() - th) < T(0.01) * th) t_conv = t;
  }
  EXPECT_NEAR(e.hover_thrust(), th, T(1e-3) * th);
  // measured (float and double): 0.081 s from 19.6 N to within 1 % of 15 N
  EXPECT_GT(t_conv, T(0.07)) << t_conv;
  EXPECT_LT(t_conv, T(0.095)) << t_conv;
  EXPECT_EQ(e.update(nan<T>(), T(15), g, T(1e-3)), HoverThrustEstimator<T>::kSkipped);
  EXPECT_EQ(e.update(T(0), T(15), g, T(0)), HoverThrustEstimator<T>::kSkipped);
  EXPECT_NEAR(e.hover_thrust(), th, T(1e-3) * th);
}

/// Hover on the plant of eq. (4) with a mass step 2 -> 1.5 kg at t = 1 s: the hover
/// thrust estimate settles at the true 1.5 g and the altitude recovers.
TYPED_TEST(PidTest, HoverThrustConvergesAfterMassStep) {
  using T = TypeParam;
  Plant<T> plant(this->p.model);
  typename Plant<T>::Disturbance d = Plant<T>::Disturbance::Zero();
  auto x = TestFixture::rest();
  Reference<T> ref;
  const T dt = T(1e-3);
  T t_conv = T(-1), z_peak = T(0), th_end = T(0);
  for (int k = 0; k < 8000; ++k) {
    const T t = T(k) * dt;
    const T m = t < T(1) ? T(2) : T(1.5);
    const auto out = this->c.step(x, ref, dt);
    ASSERT_FALSE(out.fault());
    const T err = std::abs(out.hover_thrust - m * this->g()) / (m * this->g());
    if (t > T(1) && err < T(0.02)) {
      if (t_conv < T(0)) t_conv = t - T(1);
    } else if (t > T(1)) {
      t_conv = T(-1);  // must stay within 2 %
    }
    if (t > T(1)) z_peak = std::max(z_peak, x[idx::z]);
    th_end = out.hover_thrust;
    x = plant.rk4_step(x, out.u, m, d, dt);
  }
  EXPECT_NEAR(th_end, T(1.5) * this->g(), T(0.005) * T(1.5) * this->g());
  std::printf("measured: hover thrust within 2 %% %.3f s after the step, peak climb %.4f m\n", double(t_conv),
              double(z_peak));
  // measured (double and float, designed gains): within 2 % for good 0.073 s after the step,
  // peak climb 26.3 mm
  EXPECT_GT(t_conv, T(0.06)) << t_conv;
  EXPECT_LT(t_conv, T(0.09)) << t_conv;
  EXPECT_LT(z_peak, T(0.030)) << z_peak;
  EXPECT_GT(z_peak, T(0.023)) << z_peak;
  EXPECT_LT(std::abs(x[idx::z]), T(0.01));
  EXPECT_NEAR(this->c.m_hat(), T(1.5), T(0.01));
}

TYPED_TEST(PidTest, NonFiniteInputFaults) {
  using T = TypeParam;
  Reference<T> ref;
  ref.p[2] = T(0.3);
  auto x = TestFixture::rest();
  for (int k = 0; k < 50; ++k) this->c.step(x, ref, T(1e-3));
  const auto before = this->c.step(x, ref, T(1e-3));  // integrators as they are now
  auto check_fault = [&](const PidOutput<T>& out, std::uint32_t want) {
    EXPECT_TRUE(out.fault());
    EXPECT_TRUE(out.flags & want);
    EXPECT_NEAR(out.u[0], this->c.hover_thrust(), tight<T>(T(100)));
    EXPECT_EQ(out.u.template tail<3>().norm(), T(0));
  };
  auto xn = x;
  xn[idx::q] = nan<T>();
  check_fault(this->c.step(xn, ref, T(1e-3)), flag::kNonFiniteState);
  Reference<T> rn = ref;
  rn.psi_dot = quavctl_test::inf<T>();
  check_fault(this->c.step(x, rn, T(1e-3)), flag::kNonFiniteReference);
  check_fault(this->c.step(x, ref, T(0)), flag::kBadDt);
  check_fault(this->c.step(x, ref, nan<T>()), flag::kBadDt);
  check_fault(this->c.step(x, ref, T(0.5)), flag::kBadDt);  // > dt_max
  // nothing moved: the next good step continues exactly where the faults interrupted
  PidController<T> twin;
  ASSERT_TRUE(twin.set_params(this->p).ok());
  for (int k = 0; k < 51; ++k) twin.step(x, ref, T(1e-3));
  const auto a = this->c.step(x, ref, T(1e-3)), b = twin.step(x, ref, T(1e-3));
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.position.vel_int, b.position.vel_int);
  EXPECT_GT(before.position.vel_int[2], T(0));
  // the safe output goes through the limits too
  this->p.actuator.enabled = true;
  this->p.actuator.u1_max = T(10);
  ASSERT_TRUE(this->c.set_params(this->p).ok());
  const auto s = this->c.step(xn, ref, T(1e-3));
  EXPECT_EQ(s.u[0], T(10));
}

TYPED_TEST(PidTest, InvalidParamsNamedAndRejected) {
  using T = TypeParam;
  PidParams<T> bad = this->p;
  bad.position.kp_vel[1] = T(-1);
  bad.attitude.ki_rate[2] = nan<T>();
  bad.hte.th_max = T(0.5);
  bad.accel_lpf_hz = T(0);
  const ValidationReport r = this->c.set_params(bad);
  ASSERT_FALSE(r.ok());
  auto has = [&](const char* f) {
    for (std::size_t i = 0; i < r.size(); ++i)
      if (std::strcmp(r[i].field, f) == 0) return true;
    return false;
  };
  EXPECT_TRUE(has("position.kp_vel[1]"));
  EXPECT_TRUE(has("attitude.ki_rate[2]"));
  EXPECT_TRUE(has("hte.th_max"));
  EXPECT_TRUE(has("hte.hover_thrust0"));
  EXPECT_TRUE(has("accel_lpf_hz"));
  EXPECT_EQ(this->c.params().position.kp_vel, this->p.position.kp_vel);  // old parameters kept
}

/// A 1 m step in x and z: the baseline settles without faults and with no steady error.
TYPED_TEST(PidTest, ClosedLoopStepSettles) {
  using T = TypeParam;
  Plant<T> plant(this->p.model);
  const typename Plant<T>::Disturbance d(T(0.3), T(-0.2), T(0.5), T(0.5), T(-0.5), T(0.2));  // constant biases
  auto x = TestFixture::rest();
  Reference<T> ref;
  ref.p << T(1), T(0), T(1);
  ref.psi = T(0.5);
  const T dt = T(1e-3);
  for (int k = 0; k < 30000; ++k) {
    const auto out = this->c.step(x, ref, dt);
    ASSERT_FALSE(out.fault());
    x = plant.rk4_step(x, out.u, T(2), d, dt);
  }
  EXPECT_LT((x.template segment<3>(idx::pos) - ref.p).norm(), T(1e-3));
  EXPECT_NEAR(x[idx::psi], T(0.5), T(1e-3));
}

TYPED_TEST(PidTest, DefaultConstructedIsSetParamsOfTheDefaults) {
  using T = TypeParam;
  PidController<T> fresh;  // the fixture's c went through set_params(PidParams<T>{})
  Plant<T> plant(this->p.model);
  auto x = TestFixture::rest(T(0.2));
  Reference<T> ref;
  ref.p << T(0.5), T(-0.3), T(1);
  ref.psi = T(0.5);
  const T dt = T(1e-3);
  for (int k = 0; k < 3000; ++k) {
    const auto a = fresh.step(x, ref, dt);
    const auto b = this->c.step(x, ref, dt);
    ASSERT_EQ(a.u, b.u) << k;
    ASSERT_EQ(a.flags, b.flags) << k;
    ASSERT_EQ(a.hover_thrust, b.hover_thrust) << k;
    x = plant.rk4_step(x, a.u, T(2.2), Plant<T>::Disturbance::Zero(), dt);  // heavier than assumed
  }
}

/// The simulator flies the baseline when asked (controller_kind), records its hover-thrust
/// estimate as m_hat, and checks the baseline's dt_max.
TEST(PidSimulator, FliesCase2WithMassDrops) {
  using namespace quavctl::sim;
  SimConfig<double> cfg;
  cfg.controller_kind = ControllerKind::kPid;
  cfg.trajectory = Trajectory<double>::case2();
  cfg.mass = MassProfile<double>::case2();
  cfg.dt = 1e-3;
  cfg.duration = 30.0;
  cfg.record_interval = 1e-2;
  Simulator<double> sim;
  ASSERT_TRUE(sim.configure(cfg).ok());
  const SimResult<double> res = sim.run();
  ASSERT_FALSE(res.diverged) << res.divergence_reason;
  EXPECT_EQ(res.fault_steps, 0u);
  std::size_t n = 0;
  const char* const* names = column_names(n);
  std::size_t c_m = 0, c_mhat = 0, c_z = 0, c_zd = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (std::strcmp(names[j], "m") == 0) c_m = j;
    if (std::strcmp(names[j], "m_hat") == 0) c_mhat = j;
    if (std::strcmp(names[j], "z") == 0) c_z = j;
    if (std::strcmp(names[j], "z_d") == 0) c_zd = j;
  }
  const std::size_t last = res.rows() - 1;
  // after the two 0.5 kg drops the estimate is the 1 kg vehicle (within the disturbance's share)
  EXPECT_NEAR(res.data[last * n + c_m], 1.0, 1e-12);
  EXPECT_NEAR(res.data[last * n + c_mhat], 1.0, 0.05);
  double z_err_max = 0;
  for (std::size_t i = 0; i < res.rows(); ++i)
    z_err_max = std::max(z_err_max, std::abs(res.data[i * n + c_z] - res.data[i * n + c_zd]));
  std::printf("measured: case 2 (dt 1 ms) max |z - z_d| %.4f m, final m_hat %.4f kg\n", z_err_max,
              res.data[last * n + c_mhat]);
  // measured: 0.454 m (the disturbance's z channel and the drops together; larger than the 26 mm
  // of the undisturbed hover test above: an open finding, see docs/controllers.md)
  EXPECT_LT(z_err_max, 0.50);
  EXPECT_GT(z_err_max, 0.40);
  cfg.dt = 0.01;
  cfg.record_interval = 0.01;
  cfg.control_every = 11;  // 0.11 s > pid.dt_max
  const auto r = sim.configure(cfg);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].range, "control_every * dt <= pid.dt_max");
}

// GIVEN the estimator's defaults WHEN resolved for the paper's 2 kg vehicle THEN they are the
// numbers tuned on it exactly; for a 30 g and a 30 kg vehicle THEN they scale with the weight and
// the whole baseline validates with nothing but the model's mass set.
TYPED_TEST(PidTest, HoverThrustDefaultsFollowTheVehicleWeight) {
  using T = TypeParam;
  const HoverThrustParams<T> paper = HoverThrustParams<T>{}.resolved(T(2) * T(9.8));
  EXPECT_EQ(paper.hover_thrust0, T(2) * T(9.8));
  EXPECT_EQ(paper.std0, T(2));
  EXPECT_EQ(paper.process_std, T(1));
  EXPECT_EQ(paper.th_min, T(1));
  EXPECT_EQ(paper.th_max, T(100));
  for (const T mass : {T(0.03), T(30)}) {
    PidParams<T> p;
    p.model.mass = mass;
    PidController<T> c;
    ASSERT_TRUE(c.set_params(p).ok()) << "mass " << mass;
    const T w = mass * p.model.gravity;
    const HoverThrustParams<T> h = p.hte.resolved(w);
    EXPECT_EQ(h.hover_thrust0, w);
    EXPECT_NEAR(h.th_min, w / T(19.6), tight<T>(w));
    EXPECT_NEAR(h.th_max, T(100) * w / T(19.6), tight<T>(T(100) * w));
    // at rest the baseline commands the vehicle's own hover thrust
    const auto out = c.step(TestFixture::rest(), Reference<T>{}, T(1e-3));
    EXPECT_EQ(out.flags, 0u);
    EXPECT_NEAR(out.u[0], w, tight<T>(T(10) * w));
  }
  // an explicit value is kept as it is
  HoverThrustParams<T> set;
  set.th_min = T(3);
  EXPECT_EQ(set.resolved(T(19.6)).th_min, T(3));
}
