// quavctl/frames.hpp: NED/FRD <-> ENU/FLU maps, quaternion <-> ZYX Euler angles,
// body <-> Euler rates and the guard of the Euler-rate singularity.
#include <quavctl/frames.hpp>

#include <cmath>
#include <random>

#include "test_common.hpp"

using namespace quavctl;
using namespace quavctl::frames;
using quavctl_test::deg;

namespace {

template <class T>
Mat3<T> rot_zyx(T phi, T theta, T psi) {
  using std::cos;
  using std::sin;
  Mat3<T> rx, ry, rz;
  rx << 1, 0, 0, 0, cos(phi), -sin(phi), 0, sin(phi), cos(phi);
  ry << cos(theta), 0, sin(theta), 0, 1, 0, -sin(theta), 0, cos(theta);
  rz << cos(psi), -sin(psi), 0, sin(psi), cos(psi), 0, 0, 0, 1;
  return rz * ry * rx;
}

}  // namespace

template <class T>
class FramesTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(FramesTest);

// Hand-made cases, axis by axis: a vector 1 m North, 2 m East, 3 m Down is, in ENU,
// 2 m East, 1 m North, 3 m below: (2, 1, -3).
TYPED_TEST(FramesTest, WorldVectorsNedEnuAxisByAxis) {
  using T = TypeParam;
  const Vec3<T> north(1, 0, 0), east(0, 1, 0), down(0, 0, 1);
  EXPECT_EQ(ned_to_enu(north), Vec3<T>(0, 1, 0));  // North is ENU +y
  EXPECT_EQ(ned_to_enu(east), Vec3<T>(1, 0, 0));   // East is ENU +x
  EXPECT_EQ(ned_to_enu(down), Vec3<T>(0, 0, -1));  // Down is ENU -z
  EXPECT_EQ(ned_to_enu(Vec3<T>(1, 2, 3)), Vec3<T>(2, 1, -3));
  // a climb of 1 m/s: NED vz = -1, ENU vz = +1
  EXPECT_EQ(ned_to_enu(Vec3<T>(0, 0, -1))[2], T(1));
  EXPECT_EQ(enu_to_ned(ned_to_enu(Vec3<T>(T(0.3), T(-4), T(7)))), Vec3<T>(T(0.3), T(-4), T(7)));
}

// Body vectors: a roll rate to the right (right wing down) is +p in both; nose-up pitch is
// +q in FRD and -q in FLU; a clockwise yaw seen from above is +r in FRD and -r in FLU.
TYPED_TEST(FramesTest, BodyVectorsFrdFluAxisByAxis) {
  using T = TypeParam;
  EXPECT_EQ(frd_to_flu(Vec3<T>(1, 0, 0)), Vec3<T>(1, 0, 0));
  EXPECT_EQ(frd_to_flu(Vec3<T>(0, 1, 0)), Vec3<T>(0, -1, 0));
  EXPECT_EQ(frd_to_flu(Vec3<T>(0, 0, 1)), Vec3<T>(0, 0, -1));
  EXPECT_EQ(flu_to_frd(frd_to_flu(Vec3<T>(T(0.1), T(0.2), T(-0.3)))), Vec3<T>(T(0.1), T(0.2), T(-0.3)));
  // thrust up in FLU (+z) is -z in FRD
  EXPECT_EQ(flu_to_frd(Vec3<T>(0, 0, 5)), Vec3<T>(0, 0, -5));
}

// The fixed rotations are the matrices A and B of the header.
TYPED_TEST(FramesTest, FixedRotationsAreAAndB) {
  using T = TypeParam;
  Mat3<T> a, b;
  a << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  b << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  EXPECT_TRUE(q_enu_from_ned<T>().toRotationMatrix().isApprox(a, quavctl_test::tight<T>()));
  EXPECT_TRUE(q_frd_from_flu<T>().toRotationMatrix().isApprox(b, quavctl_test::tight<T>()));
}

// PX4 at identity (level, nose North) is, in ENU/FLU, level with nose North: psi = +90 deg.
TYPED_TEST(FramesTest, LevelNorthIsYaw90InEnu) {
  using T = TypeParam;
  const EulerAngles<T> e = euler_from_quaternion(attitude_ned_to_enu(Quat<T>::Identity()));
  EXPECT_EQ(e.flags, 0u);
  EXPECT_NEAR(e.eta[0], T(0), quavctl_test::tight<T>());
  EXPECT_NEAR(e.eta[1], T(0), quavctl_test::tight<T>());
  EXPECT_NEAR(e.eta[2], pi_v<T>() / 2, quavctl_test::tight<T>());
  // nose East in PX4 (yaw +90 deg) is psi = 0 in ENU; nose West (-90) is psi = 180 deg
  EXPECT_NEAR(euler_from_quaternion(attitude_ned_to_enu(quaternion_from_euler(Vec3<T>(0, 0, deg<T>(90))))).eta[2], T(0),
              quavctl_test::tight<T>(T(10)));
  EXPECT_NEAR(std::abs(euler_from_quaternion(attitude_ned_to_enu(quaternion_from_euler(Vec3<T>(0, 0, deg<T>(-90))))).eta[2]),
              pi_v<T>(), quavctl_test::tight<T>(T(10)));
}

// Hand-made attitudes: right wing down by 10 deg is phi = +10 deg in both; nose up by 10 deg
// is theta = +10 deg in NED/FRD and -10 deg in ENU/FLU; PX4 yaw 30 deg (NNE) is 60 deg in ENU.
TYPED_TEST(FramesTest, EulerSignsAxisByAxis) {
  using T = TypeParam;
  const T tol = quavctl_test::tight<T>(T(10));
  const Vec3<T> roll = euler_from_quaternion(attitude_ned_to_enu(quaternion_from_euler(Vec3<T>(deg<T>(10), 0, 0)))).eta;
  EXPECT_NEAR(roll[0], deg<T>(10), tol);
  EXPECT_NEAR(roll[1], T(0), tol);
  const Vec3<T> pitch = euler_from_quaternion(attitude_ned_to_enu(quaternion_from_euler(Vec3<T>(0, deg<T>(10), 0)))).eta;
  EXPECT_NEAR(pitch[1], deg<T>(-10), tol);
  EXPECT_NEAR(pitch[0], T(0), tol);
  const Vec3<T> yaw = euler_from_quaternion(attitude_ned_to_enu(quaternion_from_euler(Vec3<T>(0, 0, deg<T>(30))))).eta;
  EXPECT_NEAR(yaw[2], deg<T>(60), tol);
  // nose up means the FRD body x axis has a negative NED z component (it points up)
  const Quat<T> q_up = quaternion_from_euler(Vec3<T>(0, deg<T>(10), 0));
  EXPECT_LT((q_up * Vec3<T>(1, 0, 0))[2], T(0));
  // ... and, in ENU, the FLU x axis a positive z component
  EXPECT_GT((attitude_ned_to_enu(q_up) * Vec3<T>(1, 0, 0))[2], T(0));
}

// quaternion_from_euler is R = Rz Ry Rx; euler_from_quaternion inverts it over the whole
// range away from the guard, in both conventions, and the closed-form relation
// (phi, -theta, pi/2 - psi) holds between them.
TYPED_TEST(FramesTest, QuaternionEulerRoundTripBothConventions) {
  using T = TypeParam;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> full(-3.14159, 3.14159), pitch(-84.9, 84.9);
  // float: atan2 of entries with 1e-7 error, amplified near the guard by 1/cos(85 deg) = 11.5
  const T tol = quavctl_test::is_float<T>() ? T(5e-5) : T(1e-12);
  for (int n = 0; n < 20000; ++n) {
    const Vec3<T> eta(T(full(rng)), deg<T>(pitch(rng)), T(full(rng)));
    const Quat<T> q = quaternion_from_euler(eta);
    ASSERT_TRUE(q.toRotationMatrix().isApprox(rot_zyx(eta[0], eta[1], eta[2]), quavctl_test::tight<T>(T(10))));
    const EulerAngles<T> back = euler_from_quaternion(q);
    ASSERT_EQ(back.flags, 0u) << n;
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(wrap_pi(back.eta[i] - eta[i]), T(0), tol) << n << " axis " << i;
    // -q is the same rotation
    const EulerAngles<T> neg = euler_from_quaternion(Quat<T>(-q.w(), -q.x(), -q.y(), -q.z()));
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(wrap_pi(neg.eta[i] - eta[i]), T(0), tol);
    // the same attitude read in ENU/FLU, and back
    const Quat<T> q_enu = attitude_ned_to_enu(q);
    const EulerAngles<T> enu = euler_from_quaternion(q_enu);
    ASSERT_NEAR(wrap_pi(enu.eta[0] - eta[0]), T(0), tol);
    ASSERT_NEAR(enu.eta[1], -eta[1], tol);
    ASSERT_NEAR(wrap_pi(enu.eta[2] - (pi_v<T>() / 2 - eta[2])), T(0), tol);
    ASSERT_TRUE(attitude_enu_to_ned(q_enu).toRotationMatrix().isApprox(q.toRotationMatrix(), quavctl_test::tight<T>(T(10))));
  }
}

TYPED_TEST(FramesTest, YawMapIsItsOwnInverse) {
  using T = TypeParam;
  for (T psi : {T(0), T(0.3), T(-1), T(2.9), T(-3.1), pi_v<T>()}) {
    EXPECT_NEAR(wrap_pi(yaw_enu_to_ned(yaw_ned_to_enu(psi)) - psi), T(0), quavctl_test::tight<T>(T(10)));
  }
  EXPECT_NEAR(yaw_ned_to_enu(T(0)), pi_v<T>() / 2, quavctl_test::tight<T>());
  EXPECT_NEAR(yaw_ned_to_enu(pi_v<T>() / 2), T(0), quavctl_test::tight<T>());
}

// Body rates <-> Euler rates: inverse maps away from the lock; at level attitude they
// coincide; and a hand-made case: at 90 deg of roll a body pitch rate q is a yaw rate.
TYPED_TEST(FramesTest, BodyEulerRatesRoundTrip) {
  using T = TypeParam;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> full(-3.14159, 3.14159), pitch(-84.9, 84.9), rate(-5, 5);
  const T tol = quavctl_test::is_float<T>() ? T(1e-4) : T(1e-11);
  for (int n = 0; n < 20000; ++n) {
    const Vec3<T> eta(T(full(rng)), deg<T>(pitch(rng)), T(full(rng)));
    const Vec3<T> w(T(rate(rng)), T(rate(rng)), T(rate(rng)));
    const EulerRates<T> ed = euler_rates_from_body(eta, w);
    ASSERT_EQ(ed.flags, 0u);
    const Vec3<T> w2 = body_rates_from_euler(eta, ed.eta_dot);
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(w2[i], w[i], tol * (T(1) + w.norm())) << n;
  }
  const Vec3<T> w(T(0.1), T(-0.2), T(0.3));
  EXPECT_TRUE(euler_rates_from_body(Vec3<T>(Vec3<T>::Zero()), w).eta_dot.isApprox(w));
  // phi = 90 deg: body y is world z, so q turns the heading: psi_dot = q, theta_dot = -r
  const EulerRates<T> r90 = euler_rates_from_body(Vec3<T>(pi_v<T>() / 2, 0, 0), Vec3<T>(0, 1, 0));
  EXPECT_NEAR(r90.eta_dot[2], T(1), quavctl_test::tight<T>());
  EXPECT_NEAR(r90.eta_dot[1], T(0), quavctl_test::tight<T>());
  EXPECT_NEAR(euler_rates_from_body(Vec3<T>(pi_v<T>() / 2, 0, 0), Vec3<T>(0, 0, 1)).eta_dot[1], T(-1),
              quavctl_test::tight<T>());
}

// The Euler rates agree with a finite difference of the Euler angles of a rotating body.
TYPED_TEST(FramesTest, EulerRatesMatchFiniteDifferenceOfAttitude) {
  const double h = 1e-6;  // in double: this checks the formula, not the scalar
  const Vec3<double> eta(0.4, -0.7, 2.0), w(0.9, -0.5, 1.3);
  const Quat<double> q = quaternion_from_euler(eta);
  const Quat<double> dq(Eigen::AngleAxis<double>(w.norm() * h, w.normalized()));
  const Vec3<double> eta2 = euler_from_quaternion(Quat<double>(q * dq)).eta;  // body rates: right-multiply
  const Vec3<double> fd = (eta2 - eta) / h;
  EXPECT_TRUE(fd.isApprox(euler_rates_from_body(eta, w).eta_dot, 1e-5));
}

// E_dot eta_dot matches the time derivative of E(eta(t)) eta_dot.
TYPED_TEST(FramesTest, EDotTermMatchesFiniteDifference) {
  const Vec3<double> eta(0.3, 0.5, -1.0), eta_dot(0.7, -1.1, 0.4);
  const double h = 1e-6;
  const Mat3<double> de = (body_rates_matrix<double>(eta + h * eta_dot) - body_rates_matrix<double>(eta - h * eta_dot)) / (2 * h);
  EXPECT_TRUE((de * eta_dot).isApprox(body_rates_matrix_dot_times(eta, eta_dot), 1e-7));
}

// Singularity: flagged beyond theta_max in both conversions, bounded rates there, not
// flagged just inside; the guard validates its range.
TYPED_TEST(FramesTest, SingularityGuardedAndFlagged) {
  using T = TypeParam;
  const EulerGuard<T> g;  // 85 deg
  const Vec3<T> w(T(0.1), T(1), T(1));
  for (double th : {85.5, 89.0, 89.99, 90.0, -85.5, -89.999, -90.0}) {
    const Vec3<T> eta(T(0.2), deg<T>(th), T(0.4));
    const EulerRates<T> r = euler_rates_from_body(eta, w, g);
    EXPECT_TRUE(r.flags & flag::kEulerSingular) << th;
    EXPECT_TRUE(r.eta_dot.allFinite()) << th;
    // bounded by the rates at the guard: |psi_dot| <= |w| / cos(85 deg)
    EXPECT_LE(std::abs(r.eta_dot[2]), T(w.norm() / std::cos(85 * 3.14159265358979 / 180) * 1.001)) << th;
    const EulerAngles<T> a = euler_from_quaternion(quaternion_from_euler(eta), g);
    EXPECT_TRUE(a.flags & flag::kEulerSingular) << th;
    EXPECT_NEAR(a.eta[1], deg<T>(th), T(2e-3)) << th;  // theta itself stays accurate (atan2)
  }
  for (double th : {84.9, -84.9, 0.0, 45.0}) {
    const Vec3<T> eta(T(0.2), deg<T>(th), T(0.4));
    EXPECT_EQ(euler_rates_from_body(eta, w, g).flags, 0u) << th;
    EXPECT_EQ(euler_from_quaternion(quaternion_from_euler(eta), g).flags, 0u) << th;
  }
  EulerGuard<T> bad;
  bad.theta_max = T(1.6);
  EXPECT_FALSE(bad.validate().ok());
  bad.theta_max = T(0);
  EXPECT_FALSE(bad.validate().ok());
  EXPECT_TRUE(g.validate().ok());
}

TYPED_TEST(FramesTest, BadQuaternionIsNaNAndFlagged) {
  using T = TypeParam;
  for (const Quat<T>& q : {Quat<T>(0, 0, 0, 0), Quat<T>(quavctl_test::nan<T>(), 0, 0, 0), Quat<T>(1, quavctl_test::inf<T>(), 0, 0)}) {
    const EulerAngles<T> e = euler_from_quaternion(q);
    EXPECT_TRUE(e.flags & flag::kNonFiniteState);
    EXPECT_FALSE(e.eta.allFinite());
  }
  // a non-unit quaternion is normalised
  const Vec3<T> eta(T(0.1), T(0.2), T(0.3));
  const Quat<T> q = quaternion_from_euler(eta);
  const EulerAngles<T> e = euler_from_quaternion(Quat<T>(3 * q.w(), 3 * q.x(), 3 * q.y(), 3 * q.z()));
  EXPECT_EQ(e.flags, 0u);
  EXPECT_TRUE(e.eta.isApprox(eta, quavctl_test::tight<T>(T(10))));
}
