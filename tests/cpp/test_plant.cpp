// quavctl/plant.hpp: the model of eq. (4) and its RK4 step.
#include <quavctl/math.hpp>
#include <quavctl/plant.hpp>

#include <cmath>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::loose;
using quavctl_test::tight;

template <class T>
class PlantTest : public ::testing::Test {
 protected:
  using P = Plant<T>;
  using State = typename P::State;
  using Input = typename P::Input;
  using Dist = typename P::Disturbance;
  P plant;
  const VehicleParams<T>& vp() const { return plant.params(); }
  T hover() const { return vp().mass * vp().gravity; }
};
QUAVCTL_TYPED_SUITE(PlantTest);

TYPED_TEST(PlantTest, HoverEquilibriumStaysStill) {
  using T = TypeParam;
  using State = typename TestFixture::State;
  typename TestFixture::State x = State::Zero();
  x[idx::x] = T(1.5);
  x[idx::y] = T(-0.5);
  x[idx::z] = T(3);
  const State x0 = x;
  const typename TestFixture::Input u(this->hover(), T(0), T(0), T(0));
  const typename TestFixture::Dist d = TestFixture::Dist::Zero();
  EXPECT_LT(this->plant.derivative(x, u, this->vp().mass, d).norm(), tight<T>());
  const T dt = T(1e-3);
  for (int k = 0; k < 10000; ++k) x = this->plant.rk4_step(x, u, this->vp().mass, d, dt);  // 10 s
  EXPECT_LT((x - x0).norm(), quavctl_test::is_float<T>() ? T(1e-4) : T(1e-12)) << x.transpose();
}

TYPED_TEST(PlantTest, HoverEquilibriumAtAnyYaw) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::psi] = T(2.1);
  const typename TestFixture::Input u(this->hover(), T(0), T(0), T(0));
  const auto dx = this->plant.derivative(x, u, this->vp().mass, TestFixture::Dist::Zero());
  EXPECT_LT(dx.norm(), tight<T>(T(10)));
}

TYPED_TEST(PlantTest, PositivePitchAcceleratesPlusX) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::theta] = T(0.1);
  const T u1 = T(1.2) * this->hover();
  const typename TestFixture::Input u(u1, T(0), T(0), T(0));
  const T m = this->vp().mass;
  const auto dx = this->plant.derivative(x, u, m, TestFixture::Dist::Zero());
  EXPECT_GT(dx[idx::vx], T(0));
  EXPECT_NEAR(dx[idx::vx], std::sin(T(0.1)) * u1 / m, tight<T>(T(10)));
  EXPECT_NEAR(dx[idx::vy], T(0), tight<T>());
  EXPECT_NEAR(dx[idx::vz], std::cos(T(0.1)) * u1 / m - this->vp().gravity, tight<T>(T(10)));
  // with psi = pi/2 the same pitch accelerates +y (eq. 4: c_phi s_th s_psi)
  x[idx::psi] = pi_v<T>() / 2;
  const auto dy = this->plant.derivative(x, u, m, TestFixture::Dist::Zero());
  EXPECT_GT(dy[idx::vy], T(0));
  EXPECT_NEAR(dy[idx::vx], T(0), tight<T>(T(10)));
}

TYPED_TEST(PlantTest, PositiveRollAcceleratesMinusY) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::phi] = T(0.1);
  const T u1 = T(1.2) * this->hover();
  const typename TestFixture::Input u(u1, T(0), T(0), T(0));
  const T m = this->vp().mass;
  const auto dx = this->plant.derivative(x, u, m, TestFixture::Dist::Zero());
  EXPECT_LT(dx[idx::vy], T(0));  // eq. (4): -s_phi c_psi U1/m
  EXPECT_NEAR(dx[idx::vy], -std::sin(T(0.1)) * u1 / m, tight<T>(T(10)));
  EXPECT_NEAR(dx[idx::vx], T(0), tight<T>());
  // and over a step the vehicle actually moves that way
  typename TestFixture::State x1 = x;
  for (int k = 0; k < 100; ++k) x1 = this->plant.rk4_step(x1, u, m, TestFixture::Dist::Zero(), T(1e-3));
  EXPECT_LT(x1[idx::y], T(0));
  EXPECT_LT(x1[idx::vy], T(0));
}

TYPED_TEST(PlantTest, TorqueSignAndScale) {
  using T = TypeParam;
  const typename TestFixture::State x = TestFixture::State::Zero();
  for (int i = 0; i < 3; ++i) {
    typename TestFixture::Input u(this->hover(), T(0), T(0), T(0));
    u[1 + i] = T(0.01);
    const auto dx = this->plant.derivative(x, u, this->vp().mass, TestFixture::Dist::Zero());
    EXPECT_NEAR(dx[idx::rate + i], T(0.01) / this->vp().inertia[i], tight<T>(T(100))) << i;
    for (int j = 0; j < 3; ++j)
      if (j != i) {
        EXPECT_EQ(dx[idx::rate + j], T(0));
      }
    u[1 + i] = T(-0.01);
    EXPECT_LT(this->plant.derivative(x, u, this->vp().mass, TestFixture::Dist::Zero())[idx::rate + i], T(0));
  }
}

TYPED_TEST(PlantTest, DisturbancesAreAccelerations) {
  using T = TypeParam;
  const typename TestFixture::State x = TestFixture::State::Zero();
  const typename TestFixture::Input u(this->hover(), T(0), T(0), T(0));
  typename TestFixture::Dist d;
  d << T(0.1), T(-0.2), T(0.3), T(0.4), T(-0.5), T(0.6);
  const auto dx = this->plant.derivative(x, u, this->vp().mass, d);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(dx[idx::vel + i], d[i], tight<T>(T(10)));
    EXPECT_NEAR(dx[idx::rate + i], d[3 + i], tight<T>(T(10)));
  }
}

TYPED_TEST(PlantTest, TranslationalDragOpposesVelocity) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::vx] = T(2);
  x[idx::vy] = T(-1);
  x[idx::vz] = T(3);
  const T m = this->vp().mass;
  const typename TestFixture::Input u(this->hover(), T(0), T(0), T(0));
  const auto dx = this->plant.derivative(x, u, m, TestFixture::Dist::Zero());
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(dx[idx::vel + i], -this->vp().trans_drag[i] * x[idx::vel + i] / m, tight<T>(T(10)));
}

TYPED_TEST(PlantTest, RotationalDragSign) {
  using T = TypeParam;
  for (T sd : {T(-1), T(1)}) {
    VehicleParams<T> v;
    v.rot_drag_sign = sd;
    Plant<T> plant;
    ASSERT_TRUE(plant.set_params(v).ok());
    typename TestFixture::State x = TestFixture::State::Zero();
    x[idx::p] = T(10);
    x[idx::q] = T(-10);
    x[idx::r] = T(10);
    const typename TestFixture::Input u(v.mass * v.gravity, T(0), T(0), T(0));
    const T dt = T(1e-3);
    for (int k = 0; k < 10000; ++k) x = plant.rk4_step(x, u, v.mass, TestFixture::Dist::Zero(), dt);  // 10 s
    for (int i = 0; i < 3; ++i) {
      const T rate = std::abs(x[idx::rate + i]);
      const T a = v.arm_length * v.rot_drag[i] / v.inertia[i];  // 1/s
      EXPECT_NEAR(rate, T(10) * std::exp(sd * a * T(10)), loose<T>(T(10))) << "sd=" << sd << " axis " << i;
      if (sd < 0) {
        EXPECT_LT(rate, T(10)) << "damping must decay the rate";
      } else {
        EXPECT_GT(rate, T(10)) << "printed sign (+1) grows the rate";
      }
    }
  }
}

namespace {

/// Smooth, fully coupled trajectory: tilt and yaw rates, time-varying mass and disturbances.
template <class T>
typename Plant<T>::State integrate(T dt, T tend) {
  Plant<T> p;
  typename Plant<T>::State x = Plant<T>::State::Zero();
  x[idx::p] = T(2);
  x[idx::q] = T(-1);
  x[idx::r] = T(1.5);
  x[idx::vx] = T(1);
  const typename Plant<T>::Input u(T(25), T(0.004), T(-0.006), T(0.002));
  const int n = int(std::lround(tend / dt));
  for (int k = 0; k < n; ++k)
    x = p.rk4_step(x, u, T(k) * dt, dt, [](T t, T& m, typename Plant<T>::Disturbance& d) {
      m = T(2) + T(0.3) * std::sin(t);
      d.setZero();
      d[0] = T(0.5) * std::cos(T(2) * t);
      d[3] = std::sin(T(3) * t);
    });
  return x;
}

}  // namespace

TYPED_TEST(PlantTest, Rk4IsFourthOrder) {
  using T = TypeParam;
  // reference in double with a step 125x finer than the finest tested one
  const Eigen::Matrix<double, 12, 1> ref = integrate<double>(1e-4, 2.0);
  // float: truncation error must dominate rounding (~1e-6), so use the coarse steps
  const T dts[3] = {quavctl_test::is_float<T>() ? T(0.4) : T(0.05),
                    quavctl_test::is_float<T>() ? T(0.2) : T(0.025),
                    quavctl_test::is_float<T>() ? T(0.1) : T(0.0125)};
  double err[3];
  for (int i = 0; i < 3; ++i) err[i] = (integrate<T>(dts[i], T(2)).template cast<double>() - ref).norm();
  for (int i = 0; i + 1 < 3; ++i) {
    const double ratio = err[i] / err[i + 1];
    if (quavctl_test::is_float<T>()) {
      EXPECT_GT(ratio, 12.0) << "dt " << dts[i] << " err " << err[i] << " -> " << err[i + 1];
      EXPECT_LT(ratio, 24.0) << "dt " << dts[i] << " err " << err[i] << " -> " << err[i + 1];
    } else {
      EXPECT_NEAR(ratio, 16.0, 0.6) << "dt " << dts[i] << " err " << err[i] << " -> " << err[i + 1];
    }
  }
}

TYPED_TEST(PlantTest, ConstantEnvOverloadMatchesLambdaOverload) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::phi] = T(0.2);
  x[idx::r] = T(0.5);
  typename TestFixture::Dist d;
  d << T(0.1), T(0), T(-0.1), T(0.2), T(0), T(0);
  const typename TestFixture::Input u(T(21), T(1e-3), T(0), T(-1e-3));
  const auto a = this->plant.rk4_step(x, u, T(1.7), d, T(0.01));
  const auto b = this->plant.rk4_step(x, u, T(3), T(0.01), [&](T, T& m, typename TestFixture::Dist& dd) {
    m = T(1.7);
    dd = d;
  });
  EXPECT_EQ(a, b);
}
