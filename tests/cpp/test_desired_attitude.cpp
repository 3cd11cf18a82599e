// quavctl/desired_attitude.hpp: eq. (3) as the exact inverse of eq. (2).
#include <quavctl/desired_attitude.hpp>
#include <quavctl/math.hpp>

#include <cmath>
#include <random>

#include "test_common.hpp"

using namespace quavctl;

namespace {

/// Eq. (2): the force of thrust U1 at attitude (phi, theta, psi).
template <class T>
void eq2(T phi, T theta, T psi, T u1, T& ux, T& uy, T& uz) {
  using std::cos;
  using std::sin;
  ux = (cos(phi) * sin(theta) * cos(psi) + sin(phi) * sin(psi)) * u1;
  uy = (cos(phi) * sin(theta) * sin(psi) - sin(phi) * cos(psi)) * u1;
  uz = cos(phi) * cos(theta) * u1;
}

}  // namespace

template <class T>
class DesiredAttitudeTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(DesiredAttitudeTest);

TYPED_TEST(DesiredAttitudeTest, InvertsEq2Exactly) {
  using T = TypeParam;
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> tilt(-1.2, 1.2), yaw(-10.0, 10.0), thrust(0.5, 60.0);
  // the residual grows with 1/cos of the tilt; float: ~1e-5 relative at |angle| < 1.2
  const T tol = quavctl_test::is_float<T>() ? T(2e-4) : T(1e-11);
  double worst = 0;
  for (int n = 0; n < 5000; ++n) {
    const T phi = T(tilt(rng)), theta = T(tilt(rng)), psi = T(yaw(rng)), u1 = T(thrust(rng));
    T ux, uy, uz;
    eq2(phi, theta, psi, u1, ux, uy, uz);
    const DesiredAttitude<T> d = desired_attitude(ux, uy, uz, psi, T(0.77) /* unused */, T(1e-6));
    ASSERT_EQ(d.flags, 0u);
    EXPECT_NEAR(d.phi_d, phi, tol) << n;
    EXPECT_NEAR(d.theta_d, theta, tol) << n;
    EXPECT_NEAR(d.u1 / u1, T(1), tol) << n;
    worst = std::max({worst, std::abs(double(d.phi_d - phi)), std::abs(double(d.theta_d - theta))});
  }
  ::testing::Test::RecordProperty("worst_angle_error", std::to_string(worst));
}

TYPED_TEST(DesiredAttitudeTest, LevelForPureVerticalForce) {
  using T = TypeParam;
  for (T psi : {T(0), T(0.5), T(-2), T(3)}) {
    const DesiredAttitude<T> d = desired_attitude(T(0), T(0), T(19.6), psi, T(0), T(0.1));
    EXPECT_EQ(d.flags, 0u);
    EXPECT_NEAR(d.phi_d, T(0), quavctl_test::tight<T>());
    EXPECT_NEAR(d.theta_d, T(0), quavctl_test::tight<T>());
    EXPECT_NEAR(d.u1, T(19.6), quavctl_test::tight<T>(T(20)));
  }
}

TYPED_TEST(DesiredAttitudeTest, SignConventionsAtZeroYaw) {
  using T = TypeParam;
  // +x force needs positive pitch, +y force needs negative roll (eq. 4 at psi = 0)
  const DesiredAttitude<T> fx = desired_attitude(T(2), T(0), T(19.6), T(0), T(0), T(0.1));
  EXPECT_GT(fx.theta_d, T(0));
  EXPECT_NEAR(fx.phi_d, T(0), quavctl_test::tight<T>());
  const DesiredAttitude<T> fy = desired_attitude(T(0), T(2), T(19.6), T(0), T(0), T(0.1));
  EXPECT_LT(fy.phi_d, T(0));
  EXPECT_NEAR(fy.theta_d, T(0), quavctl_test::tight<T>());
  EXPECT_GT(fx.u1, T(19.6));  // tilting costs thrust
}

TYPED_TEST(DesiredAttitudeTest, PrintedMeasuredThetaDoesNotInvert) {
  using T = TypeParam;
  const T phi = T(0.4), theta = T(0.6), psi = T(0.3), u1 = T(25);
  T ux, uy, uz;
  eq2(phi, theta, psi, u1, ux, uy, uz);
  // measured pitch equal to the commanded one: same result (the two forms agree)
  const auto same = desired_attitude(ux, uy, uz, psi, theta, T(0.1), true);
  EXPECT_NEAR(same.phi_d, phi, quavctl_test::loose<T>(T(0.1)));
  EXPECT_NEAR(same.u1, u1, quavctl_test::loose<T>(T(1)));
  // measured pitch != theta_d: phi_d and U1 are wrong
  const auto printed = desired_attitude(ux, uy, uz, psi, T(0), T(0.1), true);
  EXPECT_NEAR(printed.theta_d, theta, quavctl_test::loose<T>(T(0.1)));  // theta_d does not use it
  EXPECT_GT(std::abs(printed.phi_d - phi), T(0.05));
  EXPECT_GT(std::abs(printed.u1 - u1), T(0.1));
  // and the force it would produce is not the commanded one
  T px, py, pz;
  eq2(printed.phi_d, printed.theta_d, psi, printed.u1, px, py, pz);
  EXPECT_GT(std::hypot(px - ux, py - uy), T(0.5));
}

TYPED_TEST(DesiredAttitudeTest, UzGuard) {
  using T = TypeParam;
  const T uz_min = T(0.1);
  for (T uz : {T(0.05), T(0), T(-5)}) {
    const auto d = desired_attitude(T(1), T(-1), uz, T(0.2), T(0), uz_min);
    EXPECT_TRUE(d.flags & flag::kUzGuard) << uz;
    EXPECT_EQ(d.flags & flag::kFaultMask, 0u) << "the guard is a diagnostic, not a fault";
    EXPECT_TRUE(std::isfinite(d.phi_d) && std::isfinite(d.theta_d) && std::isfinite(d.u1)) << uz;
    const auto ref = desired_attitude(T(1), T(-1), uz_min, T(0.2), T(0), uz_min);
    EXPECT_EQ(d.phi_d, ref.phi_d);
    EXPECT_EQ(d.theta_d, ref.theta_d);
    EXPECT_EQ(d.u1, ref.u1);
    EXPECT_GT(d.u1, T(0));
    EXPECT_LT(std::abs(d.phi_d), pi_v<T>() / 2);
    EXPECT_LT(std::abs(d.theta_d), pi_v<T>() / 2);
  }
  EXPECT_EQ(desired_attitude(T(1), T(-1), uz_min, T(0.2), T(0), uz_min).flags, 0u) << "U_z = uz_min is allowed";
}

TYPED_TEST(DesiredAttitudeTest, NonFiniteInputIsFlaggedNotGuarded) {
  using T = TypeParam;
  const T nan = quavctl_test::nan<T>(), inf = quavctl_test::inf<T>();
  const T cases[][5] = {{nan, T(0), T(20), T(0), T(0)}, {T(0), inf, T(20), T(0), T(0)}, {T(0), T(0), nan, T(0), T(0)},
                        {T(0), T(0), -inf, T(0), T(0)}, {T(0), T(0), T(20), nan, T(0)}};
  for (const auto& c : cases) {
    const auto d = desired_attitude(c[0], c[1], c[2], c[3], c[4], T(0.1));
    EXPECT_EQ(d.flags, flag::kNonFiniteReference);
    EXPECT_EQ(d.phi_d, T(0));
    EXPECT_EQ(d.theta_d, T(0));
    EXPECT_EQ(d.u1, T(0));
  }
  EXPECT_EQ(desired_attitude(T(1), T(-1), T(0.11), T(0.2), T(0), T(0.1)).flags, 0u);
}

// Issue 11, item 6: with the tilt limit, phi_d is computed from the CLAMPED theta_d
// (cos(theta_d) enters phi_d), and U1 from both clamped angles keeps U1 cos cos = U_z.
TYPED_TEST(DesiredAttitudeTest, TiltLimitComputesPhiFromTheClampedTheta) {
  using T = TypeParam;
  const T tilt_max = T(0.5), psi = T(0.3), uz = T(19.6);
  // a pitch demand far beyond the limit and a roll demand inside it
  const T a = T(2.0) * uz, b = T(-0.35) * uz;  // ux cos psi + uy sin psi, ux sin psi - uy cos psi
  const T ux = a * std::cos(psi) + b * std::sin(psi), uy = a * std::sin(psi) - b * std::cos(psi);
  const DesiredAttitude<T> free = desired_attitude(ux, uy, uz, psi, T(0), T(0.1));
  const DesiredAttitude<T> d = desired_attitude(ux, uy, uz, psi, T(0), T(0.1), false, tilt_max);
  ASSERT_GT(free.theta_d, tilt_max);
  EXPECT_EQ(d.flags, flag::kTiltLimit);
  EXPECT_EQ(d.theta_d, tilt_max);
  const T tol = quavctl_test::is_float<T>() ? T(2e-6) : T(1e-14);
  const T phi_expected = std::atan(std::cos(tilt_max) * b / uz);  // from the clamped theta_d
  EXPECT_NEAR(d.phi_d, phi_expected, tol);
  EXPECT_GT(std::abs(d.phi_d - free.phi_d), T(0.1)) << "phi_d of the unclamped theta_d: " << free.phi_d;
  ASSERT_LT(std::abs(d.phi_d), tilt_max);
  EXPECT_NEAR(d.u1 * std::cos(d.theta_d) * std::cos(d.phi_d), uz, tol * uz);
  // inside the limit nothing changes, bit for bit
  const DesiredAttitude<T> in = desired_attitude(T(1), T(-2), uz, psi, T(0), T(0.1), false, tilt_max);
  const DesiredAttitude<T> off = desired_attitude(T(1), T(-2), uz, psi, T(0), T(0.1));
  EXPECT_EQ(in.flags, 0u);
  EXPECT_EQ(in.phi_d, off.phi_d);
  EXPECT_EQ(in.theta_d, off.theta_d);
  EXPECT_EQ(in.u1, off.u1);
  // a roll demand beyond the limit is clamped too
  const DesiredAttitude<T> r = desired_attitude(T(0), T(-3) * uz, uz, T(0), T(0), T(0.1), false, tilt_max);
  EXPECT_EQ(r.flags, flag::kTiltLimit);
  EXPECT_EQ(r.phi_d, tilt_max);
}
