// quavctl/attitude_bsmc.hpp: comparison controller 2, a backstepping sliding-mode attitude loop.
#include <quavctl/attitude_bsmc.hpp>
#include <quavctl/plant.hpp>

#include <cmath>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::nan;
using quavctl_test::tight;

template <class T>
class BsmcTest : public ::testing::Test {
 protected:
  using State = typename Plant<T>::State;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  VehicleParams<T> vp;
  BsmcParams<T> p;
  AttitudeBsmc<T> c;
  void SetUp() override { ASSERT_TRUE(c.set_params(p, vp).ok()); }
};
QUAVCTL_TYPED_SUITE(BsmcTest);

TYPED_TEST(BsmcTest, ZeroErrorGivesZeroTorque) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::theta] = T(-0.3);
  x[idx::psi] = T(2);
  AttitudeReference<T> ref;
  ref.angle << T(0), T(-0.3), T(2);
  const auto out = this->c.step(x, ref, T(1e-3));
  EXPECT_EQ(out.flags, 0u);
  EXPECT_EQ(out.torque.norm(), T(0));
  EXPECT_EQ(out.s.norm(), T(0));
  x[idx::q] = T(0.5);
  ref.rate[1] = T(0.5);
  ref.accel[1] = T(-0.2);
  const auto o2 = this->c.step(x, ref, T(1e-3));
  const auto kd = this->vp.rot_drag_gain();
  EXPECT_NEAR(o2.torque[1], this->vp.inertia[1] * T(-0.2) - kd[1] * T(0.5), tight<T>(T(0.01)));
  EXPECT_EQ(o2.torque[0], T(0));
}

TYPED_TEST(BsmcTest, TorqueOpposesError) {
  using T = TypeParam;
  for (int i = 0; i < 3; ++i)
    for (T e : {T(0.3), T(-0.3), T(1e-4)}) {
      typename TestFixture::State x = TestFixture::State::Zero();
      x[idx::att + i] = e;
      const auto out = this->c.step(x, AttitudeReference<T>{}, T(1e-3));
      EXPECT_LT(out.torque[i] * e, T(0)) << i;
      // z2 = e_dot + c1 e; U = J (-c1 e_dot - z1 - c2 z2 - eta sign(z2)) at rest
      const T z2 = this->p.c1[i] * e;
      EXPECT_NEAR(out.s[i], z2, tight<T>());
      EXPECT_NEAR(out.torque[i], this->vp.inertia[i] * (-e - this->p.c2[i] * z2 - this->p.eta[i] * sgn(z2)),
                  tight<T>(T(0.1)));
      typename TestFixture::State xr = TestFixture::State::Zero();
      xr[idx::rate + i] = e;
      EXPECT_LT(this->c.step(xr, AttitudeReference<T>{}, T(1e-3)).torque[i] * e, T(0)) << "rate error, axis " << i;
    }
}

TYPED_TEST(BsmcTest, YawErrorIsWrapped) {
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

TYPED_TEST(BsmcTest, NonFiniteInputRejected) {
  using T = TypeParam;
  typename TestFixture::State x = TestFixture::State::Zero();
  x[idx::theta] = T(0.3);
  const AttitudeReference<T> ref;
  for (int i = 0; i < 12; ++i) {
    auto xb = x;
    xb[i] = quavctl_test::inf<T>();
    const auto out = this->c.step(xb, ref, T(1e-3));
    EXPECT_TRUE(out.flags & flag::kNonFiniteState);
    EXPECT_EQ(out.torque, TestFixture::Vec3::Zero());
  }
  AttitudeReference<T> rb;
  rb.rate[0] = nan<T>();
  const auto o = this->c.step(x, rb, T(1e-3));
  EXPECT_TRUE(o.flags & flag::kNonFiniteReference);
  EXPECT_EQ(o.torque, TestFixture::Vec3::Zero());
  for (T dt : {T(0), T(-1e-3), quavctl_test::inf<T>()}) {
    const auto out = this->c.step(x, ref, dt);
    EXPECT_TRUE(out.flags & flag::kBadDt);
    EXPECT_EQ(out.torque, TestFixture::Vec3::Zero());
  }
  AttitudeBsmc<T> fresh;
  ASSERT_TRUE(fresh.set_params(this->p, this->vp).ok());
  EXPECT_EQ(this->c.step(x, ref, T(1e-3)).torque, fresh.step(x, ref, T(1e-3)).torque);
}

TYPED_TEST(BsmcTest, ClosedLoopConvergesUnderBoundedDisturbance) {
  using T = TypeParam;
  // V = (z1^2 + z2^2)/2, V_dot <= -c1 z1^2 - c2 z2^2 for |Delta| <= eta, so
  // |e| <= |z(0)| exp(-min(c1, c2) t) with z(0) = (e0, c1 e0) from rest. Bound for
  // |e| < 1e-3: ln(|z(0)| / 1e-3) / min(c1, c2), plus 10%. Disturbance 0.8 eta sin(3t + 0.5).
  const T e0 = T(0.3), dt = T(1e-4);
  for (int axis = 0; axis < 3; ++axis) {
    const T c1 = this->p.c1[axis], c2 = this->p.c2[axis], eta = this->p.eta[axis];
    const T dmax = T(0.8) * eta;
    const double z0 = std::hypot(double(e0), double(c1 * e0));
    const double bound = 1.1 * std::log(z0 / 1e-3) / double(std::min(c1, c2));
    Plant<T> plant;
    typename TestFixture::State x = TestFixture::State::Zero();
    x[idx::att + axis] = e0;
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
      // Lyapunov bound along the way, with 5e-4 slack for the discrete-time chattering of
      // sign(z2) (measured band |z| ~ 1.6e-4 at dt = 1e-4)
      const double z1 = double(x[idx::att + axis]), z2 = double(x[idx::rate + axis]) + double(c1) * z1;
      ASSERT_LT(std::hypot(z1, z2), z0 * std::exp(-double(std::min(c1, c2)) * double(t + dt)) + 5e-4)
          << "axis " << axis << " t " << t;
    }
    ASSERT_GT(t_conv, 0.0) << "axis " << axis;
    EXPECT_LT(t_conv, bound) << "axis " << axis;
    EXPECT_LT(max_late, 1e-3) << "axis " << axis;
  }
}
