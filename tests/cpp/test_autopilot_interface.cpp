// quavctl/autopilot_interface.hpp: PX4-style state -> controller state, setpoints ->
// reference, U1..U4 -> body wrench (FLU, FRD) -> PX4 normalised setpoints.
#include <quavctl/autopilot_interface.hpp>
#include <quavctl/cascade.hpp>

#include <cmath>
#include <algorithm>
#include <random>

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
  // NaN: zero setpoints and the fault flag
  w.moment[1] = quavctl_test::nan<T>();
  sp = normalized_setpoint(w, lim);
  EXPECT_EQ(sp.flags, flag::kNonFiniteOutput);
  EXPECT_TRUE(sp.thrust.isZero());
  EXPECT_TRUE(sp.torque.isZero());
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
