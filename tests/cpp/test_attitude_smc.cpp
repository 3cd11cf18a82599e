// quavctl/attitude_smc.hpp: comparison controller 1, a conventional sliding-mode attitude loop.
#include <quavctl/attitude_smc.hpp>
#include <quavctl/plant.hpp>

#include <cmath>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::nan;
using quavctl_test::tight;

template <class T>
class SmcTest : public ::testing::Test {
 protected:
  using State = typename Plant<T>::State;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  VehicleParams<T> vp;
  SmcParams<T> p;
  AttitudeSmc<T> c;
  void SetUp() override { ASSERT_TRUE(c.set_params(p, vp).ok()); }
};
QUAVCTL_TYPED_SUITE(SmcTest);

TYPED_TEST(SmcTest, ZeroErrorGivesZeroTorque) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::phi] = T(0.2);
  x[idx::psi] = T(-1);
  AttitudeReference<T> ref;
  ref.angle << T(0.2), T(0), T(-1);
  const auto out = this->c.step(x, ref, T(1e-3));
  EXPECT_EQ(out.flags, 0u);
  EXPECT_EQ(out.torque.norm(), T(0));
  EXPECT_EQ(out.s.norm(), T(0));
  // moving on the reference: drag cancelled, feed-forward J i_dd_d
  x[idx::p] = T(1);
  x[idx::r] = T(-2);
  ref.rate << T(1), T(0), T(-2);
  ref.accel << T(0.3), T(0), T(0.1);
  const auto o2 = this->c.step(x, ref, T(1e-3));
  const auto kd = this->vp.rot_drag_gain();
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(o2.torque[i], this->vp.inertia[i] * ref.accel[i] - kd[i] * ref.rate[i], tight<T>(T(0.01))) << i;
}

TYPED_TEST(SmcTest, TorqueOpposesError) {
  using T = TypeParam;
  for (int i = 0; i < 3; ++i)
    for (T e : {T(0.3), T(-0.3), T(1e-4)}) {
      typename TestFixture::State x = TestFixture::State::Zero();
      x[idx::att + i] = e;
      const auto out = this->c.step(x, AttitudeReference<T>{}, T(1e-3));
      EXPECT_LT(out.torque[i] * e, T(0)) << i;
      EXPECT_NEAR(out.s[i], this->p.c[i] * e, tight<T>());
      // U = J (-c e_dot - k s - eta sign(s)) at rest
      const T s = this->p.c[i] * e;
      EXPECT_NEAR(out.torque[i], this->vp.inertia[i] * (-this->p.k[i] * s - this->p.eta[i] * sgn(s)), tight<T>(T(0.1)));
      typename TestFixture::State xr = TestFixture::State::Zero();
      xr[idx::rate + i] = e;
      EXPECT_LT(this->c.step(xr, AttitudeReference<T>{}, T(1e-3)).torque[i] * e, T(0)) << "rate error, axis " << i;
    }
}

TYPED_TEST(SmcTest, YawErrorIsWrapped) {
  using T = TypeParam;
  // psi = -pi + 0.05 against psi_d = pi - 0.05: the same as psi = pi + 0.05 (e = +0.1).
  const T pi = pi_v<T>();
  AttitudeReference<T> ref;
  ref.angle[2] = pi - T(0.05);
  typename TestFixture::State a = TestFixture::State::Zero(), b = a;
  a[idx::psi] = -pi + T(0.05);
  b[idx::psi] = pi + T(0.05);
  const auto oa = this->c.step(a, ref, T(1e-3));
  const auto ob = this->c.step(b, ref, T(1e-3));
  EXPECT_NEAR(oa.e[2], T(0.1), quavctl_test::loose<T>());
  EXPECT_LT(ob.torque[2], T(0));
  EXPECT_NEAR(oa.torque[2], ob.torque[2], quavctl_test::loose<T>(T(10)) * std::abs(ob.torque[2]));
}

TYPED_TEST(SmcTest, NonFiniteInputRejected) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::phi] = T(0.3);
  const AttitudeReference<T> ref;
  for (int i = 0; i < 12; ++i) {
    auto xb = x;
    xb[i] = nan<T>();
    const auto out = this->c.step(xb, ref, T(1e-3));
    EXPECT_TRUE(out.flags & flag::kNonFiniteState);
    EXPECT_EQ(out.torque, TestFixture::Vec3::Zero());
  }
  AttitudeReference<T> rb;
  rb.accel[1] = nan<T>();
  EXPECT_TRUE(this->c.step(x, rb, T(1e-3)).flags & flag::kNonFiniteReference);
  EXPECT_EQ(this->c.step(x, rb, T(1e-3)).torque, TestFixture::Vec3::Zero());
  for (T dt : {T(0), T(-1e-3), nan<T>()}) {
    const auto out = this->c.step(x, ref, dt);
    EXPECT_TRUE(out.flags & flag::kBadDt);
    EXPECT_EQ(out.torque, TestFixture::Vec3::Zero());
  }
  // memoryless: the next valid step is the ordinary one
  AttitudeSmc<T> fresh;
  ASSERT_TRUE(fresh.set_params(this->p, this->vp).ok());
  EXPECT_EQ(this->c.step(x, ref, T(1e-3)).torque, fresh.step(x, ref, T(1e-3)).torque);
}

TYPED_TEST(SmcTest, ClosedLoopConvergesUnderBoundedDisturbance) {
  using T = TypeParam;
  // On eq. (6): s_dot = -k s - eta sign(s) + Delta with |Delta| <= 0.8 eta. Reaching time
  // from s0 = c e0: t_r <= ln(1 + k |s0| / (eta - |Delta|max)) / k; then e = e(t_r) exp(-c t)
  // with |e(t_r)| <= e0. Bound for |e| < 1e-3: t_r + ln(e0 / 1e-3) / c, plus 0.3 s margin.
  const T e0 = T(0.3), dt = T(1e-4);
  for (int axis = 0; axis < 3; ++axis) {
    const T c = this->p.c[axis], k = this->p.k[axis], eta = this->p.eta[axis];
    const T dmax = T(0.8) * eta;
    Plant<T> plant;
    typename TestFixture::State x = TestFixture::State::Zero();
    x[idx::att + axis] = e0;
    const double t_r = std::log(1.0 + double(k * c * e0 / (eta - dmax))) / double(k);
    const double bound = t_r + std::log(double(e0) / 1e-3) / double(c) + 0.3;
    double t_conv = -1, max_late = 0;
    const long n = std::lround((bound + 3.0) / double(dt));
    for (long j = 0; j < n; ++j) {
      const T t = T(j) * dt;
      const auto out = this->c.step(x, AttitudeReference<T>{}, dt);
      ASSERT_EQ(out.flags, 0u);
      typename Plant<T>::Input u(this->vp.mass * this->vp.gravity, out.torque[0], out.torque[1], out.torque[2]);
      x = plant.rk4_step(x, u, t, dt, [&](T tt, T& m, typename Plant<T>::Disturbance& d) {
        m = this->vp.mass;
        d.setZero();
        d[3 + axis] = dmax * std::sin(T(3) * tt + T(0.5));
      });
      ASSERT_TRUE(x.allFinite());
      const double e = std::abs(double(x[idx::att + axis]));
      if (e < 1e-3) {
        if (t_conv < 0) t_conv = double(t + dt);
      } else {
        t_conv = -1;
      }
      if (double(t) > bound) max_late = std::max(max_late, e);
    }
    ASSERT_GT(t_conv, 0.0) << "axis " << axis;
    EXPECT_LT(t_conv, bound) << "axis " << axis;
    EXPECT_LT(max_late, 1e-3) << "axis " << axis;
  }
}
