// quavctl/sim/rigid_body.hpp: the rigid-body quadrotor with rotor dynamics.
#include <Eigen/Geometry>
#include <quavctl/plant.hpp>
#include <quavctl/sim/disturbance.hpp>
#include <quavctl/sim/rigid_body.hpp>

#include <cmath>
#include <cstring>
#include <string>

#include "test_common.hpp"

using namespace quavctl;
using quavctl::sim::RigidBody;
using quavctl::sim::RigidBodyParams;
namespace rotor_flag = quavctl::sim::rotor_flag;
using quavctl_test::is_float;

template <class T>
class RigidBodyTest : public ::testing::Test {
 protected:
  using RB = RigidBody<T>;
  using State = typename RB::State;
  using Input = typename RB::Input;
  using Dist = typename RB::Disturbance;
  using Vec3 = typename RB::Vec3;
  using Vec4 = typename RB::Vec4;

  /// Environment with a constant mass and no disturbance.
  static auto still(T m) {
    return [m](T, T& mm, Dist& d) {
      mm = m;
      d.setZero();
    };
  }
  /// A body with no drag, rotors stopped and no input: torque-free, under gravity only.
  static RB free_body(const Vec3& inertia) {
    VehicleParams<T> vp;
    vp.inertia = inertia;
    RigidBodyParams<T> rp;
    rp.drag = false;
    rp.motor_tau = T(0);
    RB rb;
    EXPECT_TRUE(rb.set_params(vp, rp).ok());
    return rb;
  }
  static T energy(const RB& rb, T m) {
    const auto& b = rb.body();
    const Vec3 v = b.template segment<3>(RB::kV), om = rb.body_rates();
    return T(0.5) * m * v.squaredNorm() + m * rb.vehicle().gravity * b[RB::kP + 2] +
           T(0.5) * om.dot(rb.vehicle().inertia.cwiseProduct(om));
  }
  static Vec3 momentum(const RB& rb) { return rb.rotation() * rb.vehicle().inertia.cwiseProduct(rb.body_rates()); }
};
QUAVCTL_TYPED_SUITE(RigidBodyTest);

TYPED_TEST(RigidBodyTest, DefaultsArePaperVehicleWithThrustToWeightTwo) {
  using T = TypeParam;
  const RigidBody<T> rb;
  const VehicleParams<T>& v = rb.vehicle();
  EXPECT_EQ(v.mass, T(2));
  EXPECT_EQ(v.inertia, (typename TestFixture::Vec3(T(4e-3), T(4e-3), T(8e-3))));
  EXPECT_NEAR(T(4) * rb.params().max_rotor_thrust(), T(2) * v.mass * v.gravity, quavctl_test::tight<T>(T(40)));
  EXPECT_NEAR(rb.hover_speed(v.mass), T(700), quavctl_test::tight<T>(T(700)));
  EXPECT_TRUE(rb.params().validate().ok());
}

TYPED_TEST(RigidBodyTest, HoverRotorSpeedHoldsPosition) {
  using T = TypeParam;
  using State = typename TestFixture::State;
  RigidBody<T> rb;  // defaults: drag on, motor_tau = 20 ms
  State x = State::Zero();
  x[idx::x] = T(1.5);
  x[idx::y] = T(-0.5);
  x[idx::z] = T(3);
  x[idx::psi] = T(2.1);
  rb.reset(x, T(2));
  const typename TestFixture::Input u(T(2) * rb.vehicle().gravity, T(0), T(0), T(0));
  for (int k = 0; k < 10000; ++k) EXPECT_EQ(rb.step(u, T(k) * T(1e-3), T(1e-3), TestFixture::still(T(2))), 0u);
  EXPECT_LT((rb.euler_state() - x).norm(), is_float<T>() ? T(2e-4) : T(1e-11)) << rb.euler_state().transpose();
  EXPECT_LT((rb.rotor_speeds().array() - T(700)).abs().maxCoeff(), is_float<T>() ? T(1e-3) : T(1e-10));
  EXPECT_EQ(rb.clip_steps(), 0);
}

TYPED_TEST(RigidBodyTest, AxisymmetricTorqueFreePrecessionMatchesAnalytic) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  using State = typename TestFixture::State;
  const Vec3 J(T(4e-3), T(4e-3), T(8e-3));  // Table 1: symmetric about z
  RigidBody<T> rb = TestFixture::free_body(J);
  State x = State::Zero();  // level, so Euler rates = body rates
  const T w1 = T(0.5), w2 = T(0.2), w3 = T(3);
  x[idx::p] = w1;
  x[idx::q] = w2;
  x[idx::r] = w3;
  rb.reset(x, TestFixture::Vec4::Zero());
  const Vec3 L = TestFixture::momentum(rb), z0(T(0), T(0), T(1));
  const T Om = (J[2] - J[0]) / J[0] * w3;  // body-frame precession of (p, q)
  const T Op = L.norm() / J[0];              // the symmetry axis turns about L at |L| / J_perp
  const typename TestFixture::Input u = TestFixture::Input::Zero();
  const T dt = T(1e-3);
  T err_body = 0, err_axis = 0;
  for (int k = 1; k <= 3000; ++k) {
    rb.step(u, T(k - 1) * dt, dt, TestFixture::still(T(2)));
    const T t = T(k) * dt;
    const Vec3 om = rb.body_rates();
    const T c = std::cos(Om * t), s = std::sin(Om * t);
    err_body = std::max(err_body, (om - Vec3(w1 * c - w2 * s, w1 * s + w2 * c, w3)).norm());
    const Vec3 n = L.normalized();  // Rodrigues: z0 turned by Op t about n
    const T a = Op * t;
    const Vec3 z_ref = z0 * std::cos(a) + n.cross(z0) * std::sin(a) + n * n.dot(z0) * (T(1) - std::cos(a));
    err_axis = std::max(err_axis, (rb.rotation().col(2) - z_ref).norm());
  }
  EXPECT_LT(err_body, is_float<T>() ? T(3e-5) : T(1e-9));
  EXPECT_LT(err_axis, is_float<T>() ? T(3e-5) : T(1e-9));
}

TYPED_TEST(RigidBodyTest, AsymmetricNutationAboutMajorAxisMatchesLinearised) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  using State = typename TestFixture::State;
  const Vec3 J(T(4e-3), T(6e-3), T(9e-3));
  RigidBody<T> rb = TestFixture::free_body(J);
  State x = State::Zero();
  const T A = T(1e-3), w3 = T(5);
  x[idx::p] = A;
  x[idx::r] = w3;
  rb.reset(x, TestFixture::Vec4::Zero());
  // small perturbation of a spin about the major axis: omega_1 = A cos(W t),
  // omega_2 = A sqrt(J1 (J3 - J1) / (J2 (J3 - J2))) sin(W t), W^2 = w3^2 (J3-J1)(J3-J2)/(J1 J2)
  const T W = w3 * std::sqrt((J[2] - J[0]) * (J[2] - J[1]) / (J[0] * J[1]));
  const T B = A * std::sqrt(J[0] * (J[2] - J[0]) / (J[1] * (J[2] - J[1])));
  const T dt = T(1e-3);
  T err = 0;
  for (int k = 1; k <= 3000; ++k) {
    rb.step(TestFixture::Input::Zero(), T(k - 1) * dt, dt, TestFixture::still(T(2)));
    const T t = T(k) * dt;
    const Vec3 om = rb.body_rates();
    err = std::max(err, std::hypot(om[0] - A * std::cos(W * t), om[1] - B * std::sin(W * t)));
  }
  // linearisation error ~ A^2 / w3 = 2e-7 rad/s; W t reaches 17 rad
  EXPECT_LT(err, is_float<T>() ? T(2e-6) : T(5e-7)) << err;
  EXPECT_GT(W * T(3), T(10));  // several nutation periods
}

TYPED_TEST(RigidBodyTest, ConservesEnergyAndAngularMomentumWithoutInputOrDrag) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  using State = typename TestFixture::State;
  RigidBody<T> rb = TestFixture::free_body(Vec3(T(4e-3), T(6e-3), T(9e-3)));
  State x = State::Zero();
  x << T(0.1), T(0.2), T(5), T(1), T(-2), T(3), T(0.3), T(-0.4), T(1), T(2), T(-3), T(4);
  rb.reset(x, TestFixture::Vec4::Zero());
  const T m = T(2), E0 = TestFixture::energy(rb, m);
  const Vec3 L0 = TestFixture::momentum(rb);
  T dE = 0, dL = 0;
  for (int k = 0; k < 5000; ++k) {
    EXPECT_EQ(rb.step(TestFixture::Input::Zero(), T(k) * T(1e-3), T(1e-3), TestFixture::still(m)), 0u);
    dE = std::max(dE, std::abs(TestFixture::energy(rb, m) - E0) / std::abs(E0));
    dL = std::max(dL, (TestFixture::momentum(rb) - L0).norm() / L0.norm());
  }
  EXPECT_LT(dE, is_float<T>() ? T(2e-4) : T(1e-11)) << dE;
  EXPECT_LT(dL, is_float<T>() ? T(5e-6) : T(1e-10)) << dL;
}

// For small angles and rates, motor_tau = 0 and the same drag, the rigid body and
// eq. (4) agree to second order (gyroscopic term, Euler vs body rates, body-frame
// disturbance torques): scaling the attitude motion by 1/10 divides the gap by ~100.
TYPED_TEST(RigidBodyTest, AgreesWithEq4AtSmallAnglesAndInstantRotors) {
  using T = TypeParam;
  using State = typename TestFixture::State;
  using Dist = typename TestFixture::Dist;
  RigidBodyParams<T> rp;
  rp.motor_tau = T(0);
  struct Gap {
    T pos, att, ang;
  };
  auto run = [&](T s) {  // s scales the initial tilt and rates, the moments and Delta_phi,theta,psi
    RigidBody<T> rb;
    EXPECT_TRUE(rb.set_params(VehicleParams<T>{}, rp).ok());
    Plant<T> plant;
    State x;
    x << T(0.2), T(-0.1), T(1), T(0.1), T(0), T(-0.05), s * T(0.01), s * T(-0.008), T(0.3), s * T(0.005),
        s * T(0.004), s * T(-0.01);
    rb.reset(x, T(2));
    sim::Disturbance<T> dist = sim::Disturbance<T>::sines();
    dist.scale = T(0.02);
    auto env = [&](T t, T& m, Dist& d) {
      m = T(2) - T(0.05) * t;
      d = dist(t);
      d.template tail<3>() *= s;
    };
    const T g = rb.vehicle().gravity, dt = T(1e-3);
    State xp = x;
    Gap gap{0, 0, 0};
    for (int k = 0; k < 1000; ++k) {  // 1 s with small, changing moments
      const T t = T(k) * dt;
      const typename TestFixture::Input u(T(2) * g * (T(1) + T(0.02) * std::sin(T(3) * t)),
                                          s * T(4e-5) * std::sin(T(5) * t), s * T(-3e-5) * std::cos(T(4) * t),
                                          s * T(2e-5));
      EXPECT_EQ(rb.step(u, t, dt, env), 0u);
      xp = plant.rk4_step(xp, u, t, dt, env);
      const State e = rb.euler_state() - xp;
      gap.pos = std::max(gap.pos, e.template segment<6>(0).cwiseAbs().maxCoeff());
      gap.att = std::max(gap.att, e.template segment<6>(6).cwiseAbs().maxCoeff() / s);
      gap.ang = std::max(gap.ang, xp.template segment<2>(idx::phi).cwiseAbs().maxCoeff() / s);
    }
    return gap;
  };
  const Gap g1 = run(T(1)), g01 = run(T(0.1));
  EXPECT_GT(g1.ang, T(0.01));  // the attitude moved (0.01-0.02 rad)
  EXPECT_LT(g1.pos, T(1.3e-4)) << g1.pos;
  EXPECT_LT(g1.att, T(2.6e-4)) << g1.att;
  this->RecordProperty("gap_pos", std::to_string(g1.pos) + " " + std::to_string(g01.pos));
  this->RecordProperty("gap_att", std::to_string(g1.att) + " " + std::to_string(g01.att));
  if (is_float<T>()) return;  // at 1/10 the float gap is rounding (1e-5 m), not the model
  // second order: 1/10 of the motion, ~1/100 of the gap (attitude gap relative to s, ~1/10)
  EXPECT_LT(g01.pos, T(0.012) * g1.pos) << g01.pos;
  EXPECT_LT(g01.att, T(0.12) * g1.att) << g01.att;
}

TYPED_TEST(RigidBodyTest, RotorSpeedIsFirstOrderLag63PercentAtTau) {
  using T = TypeParam;
  RigidBodyParams<T> rp;
  rp.motor_tau = T(0.05);
  RigidBody<T> rb;
  ASSERT_TRUE(rb.set_params(VehicleParams<T>{}, rp).ok());
  rb.reset(TestFixture::State::Zero(), T(2));  // rotors at 700 rad/s
  const T w_c = T(800), f = rp.k_f * w_c * w_c;
  const typename TestFixture::Input u(T(4) * f, T(0), T(0), T(0));
  const T dt = T(1e-4);
  for (int k = 0; k < 500; ++k) rb.step(u, T(k) * dt, dt, TestFixture::still(T(2)));  // t = tau
  const T frac = (rb.rotor_speeds()[0] - T(700)) / (w_c - T(700));
  const T vz_lag = rb.euler_state()[idx::vz];
  EXPECT_NEAR(frac, T(1) - std::exp(T(-1)), is_float<T>() ? T(2e-4) : T(1e-9));
  EXPECT_NEAR(rb.rotor_command()[0], w_c, is_float<T>() ? T(1e-3) : T(1e-9));
  for (int k = 500; k < 2500; ++k) rb.step(u, T(k) * dt, dt, TestFixture::still(T(2)));  // t = 5 tau
  EXPECT_NEAR((rb.rotor_speeds()[0] - T(700)) / T(100), T(1) - std::exp(T(-5)), is_float<T>() ? T(5e-4) : T(1e-9));
  // the thrust lags too: with motor_tau = 0 the same command lifts the vehicle faster
  rp.motor_tau = T(0);
  RigidBody<T> fast;
  ASSERT_TRUE(fast.set_params(VehicleParams<T>{}, rp).ok());
  fast.reset(TestFixture::State::Zero(), T(2));
  for (int k = 0; k < 500; ++k) fast.step(u, T(k) * dt, dt, TestFixture::still(T(2)));
  EXPECT_EQ(fast.rotor_speeds()[0], w_c);
  EXPECT_GT(fast.euler_state()[idx::vz], T(1.5) * vz_lag);
}

TYPED_TEST(RigidBodyTest, RotorLimitsClipAndFlag) {
  using T = TypeParam;
  RigidBodyParams<T> rp;
  rp.motor_tau = T(0.02);
  rp.w_min = T(100);
  RigidBody<T> rb;
  ASSERT_TRUE(rb.set_params(VehicleParams<T>{}, rp).ok());
  rb.reset(TestFixture::State::Zero(), T(2));
  using In = typename TestFixture::Input;
  const T dt = T(1e-3);
  // 50 N asks for more than the 39.2 N the rotors give
  std::uint32_t fl = rb.step(In(T(50), T(0), T(0), T(0)), T(0), dt, TestFixture::still(T(2)));
  EXPECT_EQ(fl, rotor_flag::kClipMax);
  EXPECT_EQ(rb.rotor_command(), TestFixture::Vec4::Constant(rp.w_max));
  for (int k = 1; k < 300; ++k) rb.step(In(T(50), T(0), T(0), T(0)), T(k) * dt, dt, TestFixture::still(T(2)));
  EXPECT_EQ(rb.clip_steps(), 300);
  EXPECT_NEAR(rb.rotor_inputs()[0], T(4) * rp.max_rotor_thrust(), T(0.01));  // 15 tau: at the limit
  // a roll moment too large for the hover thrust: two rotors below w_min, two above
  fl = rb.step(In(T(19.6), T(5), T(0), T(0)), T(0.3), dt, TestFixture::still(T(2)));
  EXPECT_EQ(fl, rotor_flag::kClipMin | rotor_flag::kClipMax);
  // zero thrust: every rotor to w_min, flagged (w_min = 100 > 0)
  fl = rb.step(In::Zero(), T(0.301), dt, TestFixture::still(T(2)));
  EXPECT_EQ(fl, rotor_flag::kClipMin);
  EXPECT_EQ(rb.rotor_command(), TestFixture::Vec4::Constant(T(100)));
  EXPECT_EQ(rb.clip_steps(), 302);
  // within the limits: no flag, the counter stays
  EXPECT_EQ(rb.step(In(T(19.6), T(0.01), T(-0.01), T(0.001)), T(0.302), dt, TestFixture::still(T(2))), 0u);
  EXPECT_EQ(rb.clip_steps(), 302);
}

TYPED_TEST(RigidBodyTest, NonFiniteInputIsRejectedAndTheCommandHeld) {
  using T = TypeParam;
  using In = typename TestFixture::Input;
  RigidBody<T> a, b;
  a.reset(TestFixture::State::Zero(), T(2));
  b.reset(TestFixture::State::Zero(), T(2));
  const In u(T(21), T(0.01), T(0), T(0));
  const T dt = T(1e-3);
  a.step(u, T(0), dt, TestFixture::still(T(2)));
  b.step(u, T(0), dt, TestFixture::still(T(2)));
  for (T bad : {quavctl_test::nan<T>(), quavctl_test::inf<T>()}) {
    In ub = u;
    ub[2] = bad;
    EXPECT_EQ(a.step(ub, dt, dt, TestFixture::still(T(2))), rotor_flag::kNonFiniteInput);
  }
  b.step(u, dt, dt, TestFixture::still(T(2)));
  b.step(u, dt, dt, TestFixture::still(T(2)));
  EXPECT_TRUE(a.euler_state().allFinite());
  EXPECT_EQ(a.euler_state(), b.euler_state());  // as if the last good command was sent again
  const typename TestFixture::State before = a.euler_state();
  EXPECT_EQ(a.step(u, T(0), quavctl_test::nan<T>(), TestFixture::still(T(2))), rotor_flag::kBadDt);
  EXPECT_EQ(a.step(u, T(0), T(0), TestFixture::still(T(2))), rotor_flag::kBadDt);
  EXPECT_EQ(a.euler_state(), before);
}

TYPED_TEST(RigidBodyTest, QuaternionStaysUnitAndYawIsContinuous) {
  using T = TypeParam;
  using State = typename TestFixture::State;
  RigidBody<T> rb = TestFixture::free_body(typename TestFixture::Vec3(T(4e-3), T(6e-3), T(9e-3)));
  State x = State::Zero();
  x[idx::r] = T(2);  // a yaw spin through +-pi several times
  x[idx::p] = T(1e-3);
  rb.reset(x, TestFixture::Vec4::Zero());
  T worst = 0, max_jump = 0, prev_psi = 0;
  for (int k = 0; k < 10000; ++k) {
    rb.step(TestFixture::Input::Zero(), T(k) * T(1e-3), T(1e-3), TestFixture::still(T(2)));
    worst = std::max(worst, std::abs(rb.body().template segment<4>(6).norm() - T(1)));
    const T psi = rb.euler_state()[idx::psi];
    if (k > 0) max_jump = std::max(max_jump, std::abs(psi - prev_psi));
    prev_psi = psi;
  }
  EXPECT_LT(worst, is_float<T>() ? T(3e-7) : T(1e-15));
  EXPECT_LT(max_jump, T(3e-3));                        // 2 rad/s * 1 ms, no 2 pi jumps
  EXPECT_NEAR(prev_psi, T(20), is_float<T>() ? T(2e-3) : T(2e-6));  // 10 s at 2 rad/s
}

TYPED_TEST(RigidBodyTest, EulerStateRoundTripsThroughQuaternionAndBodyRates) {
  using T = TypeParam;
  using State = typename TestFixture::State;
  RigidBody<T> rb;
  State x;
  x << T(1), T(2), T(3), T(-1), T(0.5), T(0.2), T(0.4), T(-0.7), T(2.5), T(0.3), T(-1.2), T(0.8);
  rb.reset(x, T(2));
  EXPECT_LT((rb.euler_state() - x).cwiseAbs().maxCoeff(), quavctl_test::tight<T>(T(20)));
  // body z axis of eq. (4): (c_phi s_th c_psi + s_phi s_psi, c_phi s_th s_psi - s_phi c_psi, c_phi c_th)
  const T cf = std::cos(x[6]), sf = std::sin(x[6]), ct = std::cos(x[7]), st = std::sin(x[7]);
  const T cp = std::cos(x[8]), sp = std::sin(x[8]);
  const typename TestFixture::Vec3 z(cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct);
  EXPECT_LT((rb.rotation().col(2) - z).norm(), quavctl_test::tight<T>(T(10)));
}

TYPED_TEST(RigidBodyTest, MomentSignsMatchEq4) {
  using T = TypeParam;
  using In = typename TestFixture::Input;
  RigidBodyParams<T> rp;
  rp.motor_tau = T(0);
  rp.drag = false;
  for (int i = 0; i < 3; ++i) {
    RigidBody<T> rb;
    ASSERT_TRUE(rb.set_params(VehicleParams<T>{}, rp).ok());
    rb.reset(TestFixture::State::Zero(), T(2));
    In u(T(19.6), T(0), T(0), T(0));
    u[1 + i] = T(0.01);
    rb.step(u, T(0), T(1e-3), TestFixture::still(T(2)));
    const typename TestFixture::Vec4 got = rb.rotor_inputs();
    EXPECT_NEAR(got[1 + i], T(0.01), quavctl_test::loose<T>(T(0.1)));  // the mixer inverts exactly
    EXPECT_GT(rb.body_rates()[i], T(0));
    EXPECT_NEAR(rb.body_rates()[i], T(0.01) * T(1e-3) / rb.vehicle().inertia[i], quavctl_test::tight<T>(T(0.01)));
  }
}

TYPED_TEST(RigidBodyTest, ValidationNamesTheFieldAndKeepsTheOldParams) {
  using T = TypeParam;
  RigidBodyParams<T> rp;
  rp.k_f = T(-1);
  rp.motor_tau = quavctl_test::nan<T>();
  rp.w_min = T(50);
  rp.w_max = T(10);
  const ValidationReport r = rp.validate();
  ASSERT_EQ(r.size(), 3u);
  EXPECT_STREQ(r[0].field, "rigid_body.k_f");
  EXPECT_STREQ(r[1].field, "rigid_body.motor_tau");
  EXPECT_STREQ(r[1].range, "[0, 1]");
  EXPECT_STREQ(r[2].field, "rigid_body.w_max");
  RigidBody<T> rb;
  VehicleParams<T> vp;
  vp.inertia[1] = T(0);
  const ValidationReport r2 = rb.set_params(vp, rp);
  EXPECT_FALSE(r2.ok());
  EXPECT_STREQ(r2[0].field, "vehicle.inertia[1]");
  EXPECT_EQ(rb.params().k_f, RigidBodyParams<T>{}.k_f);
  EXPECT_EQ(rb.vehicle().inertia[1], T(4e-3));
}
