// quavctl/sensor_offset.hpp: the CoM state from the sensor point's and back, checked
// against finite differences of a rigid-body motion.
#include <quavctl/sensor_offset.hpp>

#include <cmath>

#include "test_common.hpp"

using namespace quavctl;

namespace {

template <class T>
using V3 = Eigen::Matrix<T, 3, 1>;

// A smooth motion of the CoM and the attitude (every angle and rate away from zero).
template <class T>
StateVector<T> motion(double t) {
  StateVector<double> x;
  x << 1.0 + 0.5 * t, -2.0 + std::sin(t), 3.0 - 0.2 * t * t,  // p
      0.5, std::cos(t), -0.4 * t,                              // v = p_dot
      0.3 * std::sin(2 * t), -0.2 + 0.25 * t, 1.0 + 0.8 * t,   // eta
      0.6 * std::cos(2 * t), 0.25, 0.8;                        // eta_dot
  return x.cast<T>();
}

}  // namespace

template <class T>
class SensorOffsetTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(SensorOffsetTest);

// GIVEN a sensor at the CoM WHEN converting THEN the state is unchanged.
TYPED_TEST(SensorOffsetTest, ZeroOffsetIsTheIdentity) {
  using T = TypeParam;
  const StateVector<T> x = motion<T>(0.7);
  EXPECT_EQ(com_state_from_sensor<T>(x, V3<T>::Zero()), x);
  EXPECT_EQ(sensor_state_from_com<T>(x, V3<T>::Zero()), x);
}

// GIVEN a level vehicle at rest, a sensor 2 cm below the CoM WHEN measuring THEN the
// sensor is 2 cm lower; rolling at +3 rad/s it moves at +6 cm/s along +y (w x r).
TYPED_TEST(SensorOffsetTest, SignsAtHover) {
  using T = TypeParam;
  const V3<T> r(0, 0, T(-0.02));
  StateVector<T> x = StateVector<T>::Zero();
  StateVector<T> s = sensor_state_from_com<T>(x, r);
  EXPECT_NEAR(s[idx::z], T(-0.02), quavctl_test::tight<T>());
  EXPECT_NEAR(s.template segment<3>(idx::vel).norm(), T(0), quavctl_test::tight<T>());
  x[idx::p] = T(3);  // phi_dot = p at hover
  s = sensor_state_from_com<T>(x, r);
  // w x r = (3, 0, 0) x (0, 0, -0.02) = (0, 0.06, 0)
  EXPECT_NEAR(s[idx::vy], T(0.06), quavctl_test::tight<T>());
  EXPECT_NEAR(s[idx::vx], T(0), quavctl_test::tight<T>());
  EXPECT_NEAR(s[idx::vz], T(0), quavctl_test::tight<T>());
  // attitude and rates are the body's, whatever the point
  EXPECT_EQ(s.template tail<6>(), x.template tail<6>());
}

// GIVEN a tumbling, translating vehicle WHEN the sensor point's position is
// differentiated numerically THEN it equals the sensor velocity of the conversion.
TYPED_TEST(SensorOffsetTest, SensorVelocityIsTheDerivativeOfItsPosition) {
  using T = TypeParam;
  const V3<T> r(T(0.03), T(-0.01), T(-0.02));
  const double t = 0.9, h = 1e-4;
  // the reference: a central difference of the position, taken in double for both scalars
  const Eigen::Vector3d rd = r.template cast<double>();
  const auto pos = [&](double tt) { return sensor_state_from_com<double>(motion<double>(tt), rd).head<3>().eval(); };
  const V3<T> fd = ((pos(t + h) - pos(t - h)) / (2 * h)).template cast<T>();
  const StateVector<T> s = sensor_state_from_com<T>(motion<T>(t), r);
  // central difference error ~ h^2 |p'''| ~ 1e-8; float rounding of the conversion ~ 1e-6
  const T tol = quavctl_test::is_float<T>() ? T(1e-5) : T(1e-7);
  EXPECT_LT((fd - s.template segment<3>(idx::vel)).norm(), tol);
  // and without the w x r term it would be off by about |w| |r| (0.02 m/s), far above tol
  const V3<T> v_com = motion<T>(t).template segment<3>(idx::vel);
  EXPECT_GT((fd - v_com).norm(), T(1000) * tol);
}

// GIVEN any state WHEN converted to the sensor point and back THEN it is recovered.
TYPED_TEST(SensorOffsetTest, RoundTrip) {
  using T = TypeParam;
  const V3<T> r(T(0.05), T(0.02), T(-0.04));
  const StateVector<T> x = motion<T>(1.3);
  const StateVector<T> back = com_state_from_sensor<T>(sensor_state_from_com<T>(x, r), r);
  EXPECT_LT((back - x).norm(), quavctl_test::tight<T>(T(10)));
}

// GIVEN the vector form WHEN it is used with R and w THEN it agrees with the 12-state form.
TYPED_TEST(SensorOffsetTest, VectorFormAgreesWithStateForm) {
  using T = TypeParam;
  const V3<T> r(T(0.01), T(0.02), T(-0.03));
  const StateVector<T> xs = motion<T>(0.4);
  const V3<T> eta = xs.template segment<3>(idx::att);
  const Eigen::Matrix<T, 3, 3> R = frames::quaternion_from_euler<T>(eta).toRotationMatrix();
  const V3<T> w = frames::body_rates_from_euler<T>(eta, xs.template segment<3>(idx::rate));
  const PointState<T> c = com_from_sensor<T>(xs.template head<3>(), xs.template segment<3>(idx::vel), R, w, r);
  const StateVector<T> xc = com_state_from_sensor<T>(xs, r);
  EXPECT_LT((c.p - xc.template head<3>()).norm(), quavctl_test::tight<T>(T(10)));
  EXPECT_LT((c.v - xc.template segment<3>(idx::vel)).norm(), quavctl_test::tight<T>(T(10)));
  const PointState<T> s = sensor_from_com<T>(c.p, c.v, R, w, r);
  EXPECT_LT((s.p - xs.template head<3>()).norm(), quavctl_test::tight<T>(T(10)));
  EXPECT_LT((s.v - xs.template segment<3>(idx::vel)).norm(), quavctl_test::tight<T>(T(10)));
}
