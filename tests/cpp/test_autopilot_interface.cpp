// quavctl/autopilot_interface.hpp: PX4-style state -> controller state, setpoints ->
// reference, U1..U4 -> body wrench (FLU, FRD) -> PX4 normalised setpoints.
#include <quavctl/autopilot_interface.hpp>
#include <quavctl/cascade.hpp>
#include <quavctl/plant.hpp>
#include <quavctl/split_rate.hpp>

#include <cmath>
#include <algorithm>
#include <random>
#include <string>

#include "test_common.hpp"

using namespace quavctl;
using frames::Quat;
using frames::Vec3;
using quavctl_test::deg;

namespace {
template <class T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
}  // namespace

template <class T>
class AutopilotInterfaceTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(AutopilotInterfaceTest);

// Hand-made: 1 m North, 2 m East, 3 m down, moving 0.5 m/s North and climbing 1 m/s,
// level with the nose North, rolling right at 0.1 rad/s, pitching up at 0.2, yawing
// clockwise at 0.3. In the controller's ENU/FLU state: x = 2 (East), y = 1 (North),
// z = -3; vy = 0.5, vz = +1; psi = +90 deg; phi_dot = +0.1, theta_dot = -0.2 (nose up
// is negative theta in FLU), psi_dot = -0.3 (clockwise is negative about Up).
TYPED_TEST(AutopilotInterfaceTest, StateFromNedHandMade) {
  using T = TypeParam;
  const ControllerState<T> s = state_from_ned<T>(Vec3<T>(1, 2, 3), Vec3<T>(T(0.5), 0, -1), Quat<T>::Identity(),
                                                 Vec3<T>(T(0.1), T(0.2), T(0.3)));
  EXPECT_EQ(s.flags, 0u);
  const T tol = quavctl_test::tight<T>(T(10));
  EXPECT_NEAR(s.x[idx::x], T(2), tol);
  EXPECT_NEAR(s.x[idx::y], T(1), tol);
  EXPECT_NEAR(s.x[idx::z], T(-3), tol);
  EXPECT_NEAR(s.x[idx::vx], T(0), tol);
  EXPECT_NEAR(s.x[idx::vy], T(0.5), tol);
  EXPECT_NEAR(s.x[idx::vz], T(1), tol);
  EXPECT_NEAR(s.x[idx::phi], T(0), tol);
  EXPECT_NEAR(s.x[idx::theta], T(0), tol);
  EXPECT_NEAR(s.x[idx::psi], pi_v<T>() / 2, tol);
  EXPECT_NEAR(s.x[idx::p], T(0.1), tol);
  EXPECT_NEAR(s.x[idx::q], T(-0.2), tol);
  EXPECT_NEAR(s.x[idx::r], T(-0.3), tol);
}

// Tilted: the Euler rates of the ENU state are those of the NED attitude with the
// closed-form signs (phi_dot, -theta_dot, -psi_dot), and differ from the gyro rates.
TYPED_TEST(AutopilotInterfaceTest, StateFromNedTiltedMatchesNedEulerRates) {
  using T = TypeParam;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ang(-1.2, 1.2), yaw(-3.1, 3.1), rate(-3, 3);
  const T tol = quavctl_test::is_float<T>() ? T(2e-4) : T(1e-10);
  for (int n = 0; n < 2000; ++n) {
    const Vec3<T> eta_ned(T(ang(rng)), T(ang(rng)), T(yaw(rng)));
    const Vec3<T> w_frd(T(rate(rng)), T(rate(rng)), T(rate(rng)));
    const Vec3<T> ed_ned = frames::euler_rates_from_body(eta_ned, w_frd).eta_dot;  // same kinematics in NED/FRD
    const ControllerState<T> s = state_from_ned<T>(Vec3<T>::Zero(), Vec3<T>::Zero(), frames::quaternion_from_euler(eta_ned), w_frd);
    ASSERT_EQ(s.flags, 0u);
    ASSERT_NEAR(s.x[idx::phi], eta_ned[0], tol);
    ASSERT_NEAR(s.x[idx::theta], -eta_ned[1], tol);
    ASSERT_NEAR(wrap_pi(s.x[idx::psi] - (pi_v<T>() / 2 - eta_ned[2])), T(0), tol);
    ASSERT_NEAR(s.x[idx::p], ed_ned[0], tol * 10);
    ASSERT_NEAR(s.x[idx::q], -ed_ned[1], tol * 10);
    ASSERT_NEAR(s.x[idx::r], -ed_ned[2], tol * 10);
  }
  // at 30 deg of roll a body yaw rate is not an Euler yaw rate: the difference the
  // conversion exists for (psi_dot = cos(phi) r / cos(theta), theta_dot = -sin(phi) r)
  const ControllerState<T> s = state_from_enu<T>(Vec3<T>::Zero(), Vec3<T>::Zero(),
                                                 frames::quaternion_from_euler(Vec3<T>(deg<T>(30), 0, 0)), Vec3<T>(0, 0, 1));
  EXPECT_NEAR(s.x[idx::r], std::cos(deg<T>(30)), quavctl_test::tight<T>(T(10)));
  EXPECT_NEAR(s.x[idx::q], -T(0.5), quavctl_test::tight<T>(T(10)));
}

TYPED_TEST(AutopilotInterfaceTest, SingularAndBadQuaternionFlagsReachTheController) {
  using T = TypeParam;
  const ControllerState<T> near = state_from_ned<T>(Vec3<T>::Zero(), Vec3<T>::Zero(),
                                                    frames::quaternion_from_euler(Vec3<T>(0, deg<T>(88), 0)), Vec3<T>(0, 1, 1));
  EXPECT_TRUE(near.flags & flag::kEulerSingular);
  EXPECT_TRUE(near.x.allFinite());
  const ControllerState<T> bad = state_from_ned<T>(Vec3<T>::Zero(), Vec3<T>::Zero(), Quat<T>(0, 0, 0, 0), Vec3<T>::Zero());
  EXPECT_TRUE(bad.flags & flag::kNonFiniteState);
  CascadeController<T> ctl;
  const CascadeOutput<T> out = ctl.step(bad.x, Reference<T>{}, T(0.002));
  EXPECT_TRUE(out.fault());  // the NaN attitude makes the controller return its safe output
  EXPECT_TRUE(out.u.allFinite());
}

// A PX4 setpoint 5 m up, 1 m North, heading East at 0.2 rad/s clockwise.
TYPED_TEST(AutopilotInterfaceTest, ReferenceFromNed) {
  using T = TypeParam;
  const Reference<T> r = reference_from_ned<T>(Vec3<T>(1, 0, -5), Vec3<T>(0, 2, 0), Vec3<T>(0, 0, T(-0.5)), pi_v<T>() / 2, T(0.2),
                                               T(0.1));
  EXPECT_EQ(r.p, Vec3<T>(0, 1, 5));
  EXPECT_EQ(r.v, Vec3<T>(2, 0, 0));
  EXPECT_EQ(r.a, Vec3<T>(0, 0, T(0.5)));
  EXPECT_NEAR(r.psi, T(0), quavctl_test::tight<T>());
  EXPECT_EQ(r.psi_dot, T(-0.2));
  EXPECT_EQ(r.psi_ddot, T(-0.1));
}

// U1..U4 in FRD, axis by axis: thrust is -z; a positive U2 (roll right) is +x; a positive
// U3 (nose down in FLU) is -y in FRD (pitch down); a positive U4 (counter-clockwise) is -z.
TYPED_TEST(AutopilotInterfaceTest, BodyWrenchSignsAxisByAxis) {
  using T = TypeParam;
  const Vec3<T> J(T(4e-3), T(4e-3), T(8e-3)), z = Vec3<T>::Zero();
  for (MomentMap map : {MomentMap::kDirect, MomentMap::kInverseDynamics}) {
    const BodyWrench<T> w = body_wrench_frd<T>(Vec4<T>(10, T(0.1), T(0.2), T(0.03)), z, z, J, map);
    const T tol = quavctl_test::tight<T>();
    EXPECT_NEAR(w.thrust[0], T(0), tol);
    EXPECT_NEAR(w.thrust[1], T(0), tol);
    EXPECT_NEAR(w.thrust[2], T(-10), tol);
    EXPECT_NEAR(w.moment[0], T(0.1), tol);
    EXPECT_NEAR(w.moment[1], T(-0.2), tol);
    EXPECT_NEAR(w.moment[2], T(-0.03), tol);
    const BodyWrench<T> f = body_wrench_flu<T>(Vec4<T>(10, T(0.1), T(0.2), T(0.03)), z, z, J, map);
    EXPECT_NEAR(f.thrust[2], T(10), tol);
    EXPECT_NEAR(f.moment[1], T(0.2), tol);
  }
}

// kInverseDynamics: the rigid body J w_dot + w x J w = tau has exactly the Euler
// accelerations U_i / J_i, at any attitude and rate; kDirect does not, away from hover.
TYPED_TEST(AutopilotInterfaceTest, InverseDynamicsGivesTheModelsEulerAccelerations) {
  using T = TypeParam;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ang(-1.0, 1.0), rate(-3, 3), torque(-0.5, 0.5);
  const Vec3<T> J(T(4e-3), T(5e-3), T(8e-3));
  const T tol = quavctl_test::is_float<T>() ? T(1e-3) : T(1e-9);
  double worst_direct = 0;
  for (int n = 0; n < 2000; ++n) {
    const Vec3<T> eta(T(ang(rng)), T(ang(rng)), T(3 * ang(rng))), ed(T(rate(rng)), T(rate(rng)), T(rate(rng)));
    const Vec4<T> u(T(19.6), T(torque(rng)), T(torque(rng)), T(torque(rng)));
    const Vec3<T> want = u.template tail<3>().cwiseQuotient(J);
    const Vec3<T> w = frames::body_rates_from_euler(eta, ed);
    for (MomentMap map : {MomentMap::kInverseDynamics, MomentMap::kDirect}) {
      const Vec3<T> tau = body_moments(u, eta, ed, J, map);
      const Vec3<T> w_dot = (tau - w.cross(J.cwiseProduct(w))).cwiseQuotient(J);  // Euler's equations
      // eta_ddot = E^-1 (w_dot - E_dot eta_dot)
      const Vec3<T> eta_ddot = frames::body_rates_matrix(eta).inverse() * (w_dot - frames::body_rates_matrix_dot_times(eta, ed));
      if (map == MomentMap::kInverseDynamics) {
        for (int i = 0; i < 3; ++i) ASSERT_NEAR(eta_ddot[i], want[i], tol * (T(1) + std::abs(want[i]))) << n;
      } else {
        worst_direct = std::max(worst_direct, double((eta_ddot - want).cwiseAbs().maxCoeff()));
      }
    }
  }
  EXPECT_GT(worst_direct, 10.0);  // rad/s^2: the coupling the direct reading leaves out
}

TYPED_TEST(AutopilotInterfaceTest, NormalizedSetpointsAgainstLimits) {
  using T = TypeParam;
  const SetpointLimits<T> lim;  // 39.2 N, (1, 1, 0.3) N m
  ASSERT_TRUE(lim.validate().ok());
  const T tol = quavctl_test::tight<T>();
  BodyWrench<T> w;
  w.thrust << 0, 0, T(-19.6);
  w.moment << T(0.5), T(-0.25), T(0.15);
  NormalizedSetpoint<T> sp = normalized_setpoint(w, lim);
  EXPECT_EQ(sp.flags, 0u);
  EXPECT_NEAR(sp.thrust[2], T(-0.5), tol);
  EXPECT_NEAR(sp.torque[0], T(0.5), tol);
  EXPECT_NEAR(sp.torque[1], T(-0.25), tol);
  EXPECT_NEAR(sp.torque[2], T(0.5), tol);
  const BodyWrench<T> back = wrench_from_normalized(sp, lim);
  EXPECT_TRUE(back.thrust.isApprox(w.thrust, tol));
  EXPECT_TRUE(back.moment.isApprox(w.moment, tol));
  // exactly at the limits: not clamped
  w.thrust << 0, 0, T(-39.2);
  w.moment << T(1), T(-1), T(0.3);
  sp = normalized_setpoint(w, lim);
  EXPECT_EQ(sp.flags, 0u);
  // beyond: clamped to +-1 and flagged, axis by axis
  w.thrust << 0, 0, T(-50);
  w.moment << T(1.5), T(0), T(0);
  sp = normalized_setpoint(w, lim);
  EXPECT_EQ(sp.flags, flag::kSatU1 | flag::kSatU2);
  EXPECT_EQ(sp.thrust[2], T(-1));
  EXPECT_EQ(sp.torque[0], T(1));
  w.thrust << 0, 0, T(-1);
  w.moment << T(0), T(-2), T(0);
  EXPECT_EQ(normalized_setpoint(w, lim).flags, flag::kSatU3);
  EXPECT_EQ(normalized_setpoint(w, lim).torque[1], T(-1));
  w.moment << T(0), T(0), T(-0.31);
  EXPECT_EQ(normalized_setpoint(w, lim).flags, flag::kSatU4);
  EXPECT_EQ(normalized_setpoint(w, lim).torque[2], T(-1));
  // a downward thrust (U1 < 0) cannot be produced: zero and flagged
  w.thrust << 0, 0, T(2);
  w.moment.setZero();
  sp = normalized_setpoint(w, lim);
  EXPECT_EQ(sp.flags, flag::kSatU1);
  EXPECT_EQ(sp.thrust[2], T(0));
  // a NaN moment: zero torque and the fault flag, the thrust kept (they fall back separately)
  w.thrust << 0, 0, T(-19.6);
  w.moment[1] = quavctl_test::nan<T>();
  sp = normalized_setpoint(w, lim);
  EXPECT_EQ(sp.flags, flag::kNonFiniteOutput);
  EXPECT_EQ(sp.thrust[2], T(-19.6) / T(39.2));
  EXPECT_TRUE(sp.torque.isZero());
  // a NaN thrust: zero thrust, a finite torque kept
  w.thrust[2] = quavctl_test::nan<T>();
  w.moment << T(0.5), 0, 0;
  sp = normalized_setpoint(w, lim);
  EXPECT_EQ(sp.flags, flag::kNonFiniteOutput);
  EXPECT_TRUE(sp.thrust.isZero());
  EXPECT_EQ(sp.torque[0], T(0.5));
  // limits are validated by name
  SetpointLimits<T> bad;
  bad.thrust_max = T(0);
  bad.torque_max[2] = -T(1);
  const ValidationReport r = bad.validate();
  EXPECT_EQ(r.size(), 2u);
}

// From U to PX4 setpoints in one chain: hover thrust of 2 kg is half of 39.2 N.
TYPED_TEST(AutopilotInterfaceTest, HoverChain) {
  using T = TypeParam;
  const Vec3<T> z = Vec3<T>::Zero();
  const NormalizedSetpoint<T> sp =
      normalized_setpoint(body_wrench_frd<T>(Vec4<T>(T(19.6), 0, 0, 0), z, z, VehicleParams<T>{}.inertia), SetpointLimits<T>{});
  EXPECT_NEAR(sp.thrust[2], T(-0.5), quavctl_test::tight<T>());
  EXPECT_TRUE(sp.torque.isZero());
}

// GIVEN a bad quaternion (NaN) from the estimator WHEN the cascade and the setpoint chain run
// THEN the vehicle keeps the hover thrust m_hat g and gets zero torque, flagged.
TYPED_TEST(AutopilotInterfaceTest, BadQuaternionKeepsHoverThrust) {
  using T = TypeParam;
  CascadeController<T> c;
  const Quat<T> bad(quavctl_test::nan<T>(), T(0), T(0), T(0));
  const ControllerState<T> cs = state_from_ned<T>(Vec3<T>::Zero(), Vec3<T>::Zero(), bad, Vec3<T>::Zero());
  ASSERT_TRUE(cs.flags & flag::kNonFiniteState);
  const CascadeOutput<T> o = c.step(cs.x, Reference<T>{}, T(0.01), AutopilotStatus{}, cs.flags);
  ASSERT_TRUE(o.fault());
  const Vec3<T> eta = cs.x.template segment<3>(idx::att), eta_dot = cs.x.template segment<3>(idx::rate);
  const NormalizedSetpoint<T> sp = normalized_setpoint(body_wrench_frd<T>(o.u, eta, eta_dot, VehicleParams<T>{}.inertia),
                                                       SetpointLimits<T>{});
  EXPECT_TRUE(sp.flags & flag::kNonFiniteOutput);
  EXPECT_NEAR(sp.thrust[2], -T(2) * T(9.8) / T(39.2), quavctl_test::tight<T>());
  EXPECT_TRUE(sp.torque.isZero());
}

// GIVEN q and -q (the same attitude) WHEN converted THEN the same controller state; PX4's
// q[4] = [w, x, y, z] gives what the Eigen quaternion gives, and round-trips.
TYPED_TEST(AutopilotInterfaceTest, AntipodalQuaternionsAndPx4Order) {
  using T = TypeParam;
  const Quat<T> q = frames::quaternion_from_euler<T>(Vec3<T>(T(0.3), T(-0.2), T(2.5)));
  const Vec3<T> p(T(1), T(2), T(-3)), v(T(0.1), T(-0.2), T(0.3)), w(T(0.2), T(-0.1), T(0.4));
  const ControllerState<T> a = state_from_ned<T>(p, v, q, w);
  const ControllerState<T> b = state_from_ned<T>(p, v, Quat<T>(-q.coeffs()), w);
  EXPECT_TRUE(a.x.isApprox(b.x, quavctl_test::tight<T>(T(10))));
  T wxyz[4];
  frames::wxyz_from_quaternion(q, wxyz);
  EXPECT_EQ(wxyz[0], q.w());
  EXPECT_EQ(wxyz[3], q.z());
  const ControllerState<T> c = state_from_ned<T>(p, v, wxyz, w);
  EXPECT_EQ(c.x, a.x);
  EXPECT_EQ(frames::quaternion_from_wxyz(wxyz).coeffs(), q.coeffs());
}

// GIVEN PX4's trajectory_setpoint with NaN fields WHEN it becomes the reference THEN each NaN
// field is "not controlled" (held position, no feed-forward, held yaw), not a fault, and the
// cascade flies it: NaN yaw keeps the heading, NaN z position with a z velocity climbs.
TYPED_TEST(AutopilotInterfaceTest, EachNanSetpointFieldFlies) {
  using T = TypeParam;
  const T nan = quavctl_test::nan<T>();
  for (int field = 0; field < 11; ++field) {
    TrajectorySetpoint<T> sp;
    sp.position << T(0), T(0), T(-1);  // 1 m up
    sp.yaw = T(0.5);
    if (field < 3) sp.position[field] = nan;
    else if (field < 6) sp.velocity[field - 3] = nan;
    else if (field < 9) sp.acceleration[field - 6] = nan;
    else if (field == 9) sp.yaw = nan;
    else sp.yawspeed = nan;
    if (field == 2) sp.velocity[2] = T(-0.2);  // climb at 0.2 m/s without a z position
    CascadeController<T> c;
    Plant<T> plant;
    typename Plant<T>::State x = Plant<T>::State::Zero();
    x[idx::z] = T(1);
    x[idx::psi] = field == 9 ? T(0.3) : frames::yaw_ned_to_enu(T(0.5));  // at the yaw setpoint but with NaN yaw
    for (int k = 0; k < 500; ++k) {  // 5 s at 100 Hz
      const SetpointReference<T> r = reference_from_setpoint(sp, x);
      ASSERT_NE(r.not_controlled, 0u) << field;
      const CascadeOutput<T>& o = c.step(x, r.ref, T(0.01));
      ASSERT_FALSE(o.fault()) << "field " << field << " step " << k;
      x = plant.rk4_step(x, o.u, T(2), Plant<T>::Disturbance::Zero(), T(0.01));
      ASSERT_TRUE(all_finite(x)) << field;
    }
    if (field == 9) {
      EXPECT_NEAR(x[idx::psi], T(0.3), T(1e-3)) << "NaN yaw holds the heading";
    } else {
      EXPECT_NEAR(x[idx::psi], frames::yaw_ned_to_enu(T(0.5)), T(1e-3)) << field;
    }
    if (field == 2) {
      EXPECT_NEAR(x[idx::vz], T(0.2), T(0.02)) << "climbs at the velocity setpoint";
    } else {
      EXPECT_NEAR(x[idx::z], T(1), T(0.05)) << field;
    }
  }
  // inf is no "not controlled": it stays a fault
  TrajectorySetpoint<T> sp;
  sp.velocity[0] = quavctl_test::inf<T>();
  const SetpointReference<T> r = reference_from_setpoint(sp, Plant<T>::State::Zero().eval());
  EXPECT_EQ(r.not_controlled, 0u);
  CascadeController<T> c;
  EXPECT_TRUE(c.step(Plant<T>::State::Zero(), r.ref, T(0.01)).flags & flag::kNonFiniteReference);
}

// GIVEN PX4's vehicle_attitude_setpoint WHEN it becomes the attitude task's command THEN the
// ENU/FLU angles of q_d, U1 = -thrust_body.z thrust_max and the yaw rate negated.
TYPED_TEST(AutopilotInterfaceTest, AttitudeSetpointToCommand) {
  using T = TypeParam;
  // NED yaw 30 deg (clockwise from North), level: ENU yaw 60 deg
  const Quat<T> q_ned = frames::attitude_enu_to_ned(frames::quaternion_from_euler<T>(Vec3<T>(T(0.1), T(-0.2), deg<T>(60))));
  T q[4];
  frames::wxyz_from_quaternion(q_ned, q);
  const AttitudeCommand<T> c = attitude_command_from_setpoint<T>(q, Vec3<T>(T(0), T(0), T(-0.5)), T(0.2), T(39.2), T(19.6));
  EXPECT_NEAR(c.phi_d, T(0.1), quavctl_test::tight<T>(T(10)));
  EXPECT_NEAR(c.theta_d, T(-0.2), quavctl_test::tight<T>(T(10)));
  EXPECT_NEAR(c.psi, deg<T>(60), quavctl_test::tight<T>(T(10)));
  EXPECT_EQ(c.psi_dot, T(-0.2));
  EXPECT_EQ(c.u1, T(0.5) * T(39.2));
  EXPECT_EQ(c.u1_hover, T(19.6));
  EXPECT_EQ(c.flags, 0u);
  AttitudeTask<T> att;  // the attitude task alone flies it
  EXPECT_FALSE(att.step(Plant<T>::State::Zero(), c, T(0.002)).fault());
  q[0] = quavctl_test::nan<T>();
  const AttitudeCommand<T> bad = attitude_command_from_setpoint<T>(q, Vec3<T>(T(0), T(0), T(-0.5)), T(0), T(39.2));
  EXPECT_TRUE(bad.flags & flag::kNonFiniteReference);
  EXPECT_TRUE(att.step(Plant<T>::State::Zero(), bad, T(0.002)).fault());
}

// GIVEN limits that do not make sense or a battery scale WHEN normalising THEN invalid input
// gives zero setpoints and kInvalidLimits (nothing divided by zero); the scale multiplies.
TYPED_TEST(AutopilotInterfaceTest, NormalizedSetpointValidatesLimitsAndScalesForTheBattery) {
  using T = TypeParam;
  BodyWrench<T> w;
  w.thrust << T(0), T(0), T(-19.6);
  w.moment << T(0.1), T(-0.2), T(0.03);
  SetpointLimits<T> lim;
  const NormalizedSetpoint<T> base = normalized_setpoint(w, lim);
  const NormalizedSetpoint<T> scaled = normalized_setpoint(w, lim, T(1.2));
  EXPECT_NEAR(scaled.thrust[2], T(1.2) * base.thrust[2], quavctl_test::tight<T>());
  EXPECT_TRUE(scaled.torque.isApprox(T(1.2) * base.torque, quavctl_test::tight<T>()));
  EXPECT_EQ(normalized_setpoint(w, lim, T(3)).flags, flag::kSatU1);  // 1.5 of thrust_max: clamped
  for (T bad_scale : {T(0), T(-1), quavctl_test::nan<T>()}) {
    const NormalizedSetpoint<T> sp = normalized_setpoint(w, lim, bad_scale);
    EXPECT_EQ(sp.flags, flag::kInvalidLimits);
    EXPECT_TRUE(sp.thrust.isZero() && sp.torque.isZero());
  }
  SetpointLimits<T> bad = lim;
  bad.torque_max[2] = T(0);
  EXPECT_EQ(normalized_setpoint(w, bad).flags, flag::kInvalidLimits);
  EXPECT_STREQ(bad.validate()[0].field, "setpoint_limits.torque_max[2]");
  bad = lim;
  bad.thrust_max = T(0);
  EXPECT_EQ(normalized_setpoint(w, bad).flags, flag::kInvalidLimits);
}

// GIVEN a quad X (arm L at 45 deg, rotor thrust F, yaw moment k_m per newton) WHEN PX4's
// normalisation is derived THEN the hand-derived values: thrust 4 F, roll and pitch 2 F L,
// yaw 4 F k_m; a layout whose yaw is locked to its roll is an error naming both.
TYPED_TEST(AutopilotInterfaceTest, SetpointLimitsFromEffectivenessQuadX) {
  using T = TypeParam;
  const T L = T(0.25), F = T(9.8), km = T(0.016), a = L / std::sqrt(T(2));
  Effectiveness<T> E(4, 4);
  // rotors at (+a, -a), (-a, +a), (+a, +a), (-a, -a) (x forward, y left), spins -, -, +, +
  const T px[4] = {a, -a, a, -a}, py[4] = {-a, a, a, -a}, spin[4] = {-1, -1, 1, 1};
  for (int i = 0; i < 4; ++i) E.col(i) << T(1), py[i], -px[i], spin[i] * km;
  const RotorVector<T> f_max = RotorVector<T>::Constant(4, F);
  SetpointLimits<T> lim;
  const ValidationReport r = setpoint_limits_from_effectiveness(E, f_max, lim);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(lim.thrust_max, T(4) * F, quavctl_test::tight<T>(T(40)));
  EXPECT_NEAR(lim.torque_max[0], T(2) * F * L, quavctl_test::tight<T>(T(10)));
  EXPECT_NEAR(lim.torque_max[1], T(2) * F * L, quavctl_test::tight<T>(T(10)));
  EXPECT_NEAR(lim.torque_max[2], T(4) * F * km, quavctl_test::tight<T>(T(10)));
  // a hexa: six rotors at 60 deg, alternating spins: still rank 4
  Effectiveness<T> H(4, 6);
  for (int i = 0; i < 6; ++i) {
    const T ang = T(i) * pi_v<T>() / T(3);
    H.col(i) << T(1), L * std::sin(ang), -L * std::cos(ang), (i % 2 ? T(1) : T(-1)) * km;
  }
  EXPECT_TRUE(setpoint_limits_from_effectiveness<T>(H, RotorVector<T>::Constant(6, F), lim).ok());
  // yaw torque locked to roll torque: rank 3
  Effectiveness<T> locked = E;
  locked.row(3) = locked.row(1);
  SetpointLimits<T> untouched;
  const ValidationReport rl = setpoint_limits_from_effectiveness(locked, f_max, untouched);
  ASSERT_FALSE(rl.ok());
  bool roll = false, yaw = false;
  for (std::size_t i = 0; i < rl.size(); ++i) {
    roll = roll || std::string(rl[i].field) == "effectiveness.roll";
    yaw = yaw || std::string(rl[i].field) == "effectiveness.yaw";
  }
  EXPECT_TRUE(roll && yaw);
  EXPECT_EQ(untouched.thrust_max, SetpointLimits<T>{}.thrust_max);
  RotorVector<T> neg = f_max;
  neg[2] = T(-1);
  EXPECT_STREQ(setpoint_limits_from_effectiveness(E, neg, lim)[0].field, "f_max[2]");
  EXPECT_FALSE(setpoint_limits_from_effectiveness<T>(Effectiveness<T>(4, 3), RotorVector<T>::Constant(3, F), lim).ok());
}

// GIVEN a rigid body moving and turning, estimated at a sensor point r off the CoM WHEN the
// sensor state is converted THEN the CoM's position and velocity, against finite differences
// of the CoM path (p_cm = p_s - R r, v_cm = v_s - R (w x r)).
TYPED_TEST(AutopilotInterfaceTest, SensorPointToCentreOfMassAgainstFiniteDifferences) {
  using T = TypeParam;
  using Vec3d = Eigen::Vector3d;
  const Vec3d r(0.01, -0.02, 0.03), w(0.8, -0.5, 1.2);  // body FLU offset [m], constant body rates
  auto p_cm = [](double t) { return Vec3d(t, 0.5 * t * t, std::sin(t)); };
  auto R_of = [&](double t) {
    return Eigen::Matrix3d(Eigen::AngleAxisd(t * w.norm(), w.normalized()) * Eigen::AngleAxisd(0.3, Vec3d::UnitZ()));
  };
  const double t = 0.7, h = 1e-5;
  auto p_s = [&](double tt) { return Vec3d(p_cm(tt) + R_of(tt) * r); };
  const Vec3d v_s = (p_s(t + h) - p_s(t - h)) / (2 * h);  // what the estimator reports at the sensor
  const Vec3d v_cm = (p_cm(t + h) - p_cm(t - h)) / (2 * h);
  // body rates of R(t) = exp(t [w_world]) R0: w_world = w, so w_body = R^T w
  const Eigen::Quaterniond q(R_of(t));
  const Vec3d w_body = R_of(t).transpose() * w;
  const Vec3d ps = p_s(t), pc = p_cm(t);
  const Vec3<T> ps_t = ps.cast<T>(), vs_t = v_s.cast<T>(), w_t = w_body.cast<T>(), r_t = r.cast<T>();
  const Quat<T> q_t = q.cast<T>();
  const ControllerState<T> s = state_from_enu_at_sensor<T>(ps_t, vs_t, q_t, w_t, r_t);
  ASSERT_EQ(s.flags & flag::kFaultMask, 0u);
  const T tol = quavctl_test::is_float<T>() ? T(2e-5) : T(1e-8);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.x[idx::pos + i], T(pc[i]), tol) << i;
    EXPECT_NEAR(s.x[idx::vel + i], T(v_cm[i]), tol) << i;
  }
  // the NED / FRD twin gives the same CoM state
  const ControllerState<T> n = state_from_ned_at_sensor<T>(frames::enu_to_ned(ps_t), frames::enu_to_ned(vs_t),
                                                           frames::attitude_enu_to_ned(q_t), frames::flu_to_frd(w_t), r_t);
  EXPECT_TRUE(n.x.isApprox(s.x, quavctl_test::tight<T>(T(100))));
  // r = 0 is the plain conversion
  const ControllerState<T> z = state_from_enu_at_sensor<T>(ps_t, vs_t, q_t, w_t, Vec3<T>::Zero());
  EXPECT_EQ(z.x, state_from_enu<T>(ps_t, vs_t, q_t, w_t).x);
}
