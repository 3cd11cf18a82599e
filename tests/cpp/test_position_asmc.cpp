// quavctl/position_asmc.hpp: the adaptive sliding-mode position loop, eqs. (35)-(48).
#include <quavctl/position_asmc.hpp>
#include <quavctl/plant.hpp>

#include <cmath>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::nan;
using quavctl_test::tight;

template <class T>
class AsmcTest : public ::testing::Test {
 protected:
  using State = typename Plant<T>::State;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  VehicleParams<T> vp;
  AsmcParams<T> p = AsmcParams<T>{}.for_vehicle(VehicleParams<T>{});  // the defaults in use
  PositionAsmc<T> asmc;
  void SetUp() override { ASSERT_TRUE(asmc.set_params(p, vp).ok()); }
  void configure(const PrintedForms& f) { ASSERT_TRUE(asmc.set_params(p, vp, f).ok()); }
  static State at(const PositionReference<T>& r) {
    State x = State::Zero();
    x.template segment<3>(idx::pos) = r.p;
    x.template segment<3>(idx::vel) = r.v;
    return x;
  }
  static PositionReference<T> hover_ref() {
    PositionReference<T> r;
    r.p << T(1), T(-2), T(3);
    return r;
  }
};
QUAVCTL_TYPED_SUITE(AsmcTest);

TYPED_TEST(AsmcTest, ZeroErrorAtHoverGivesWeight) {
  using T = TypeParam;
  const auto ref = TestFixture::hover_ref();
  const auto out = this->asmc.step(TestFixture::at(ref), ref, T(1e-3));
  EXPECT_EQ(out.flags, 0u);
  EXPECT_NEAR(out.force[0], T(0), tight<T>());
  EXPECT_NEAR(out.force[1], T(0), tight<T>());
  EXPECT_NEAR(out.force[2], this->vp.mass * this->vp.gravity, tight<T>(T(20)));
  EXPECT_EQ(out.s.norm(), T(0));
  EXPECT_EQ(out.m_hat, this->vp.mass);
  // zero adaptation: the estimates do not move
  for (int k = 0; k < 1000; ++k) this->asmc.step(TestFixture::at(ref), ref, T(1e-3));
  EXPECT_EQ(this->asmc.m_hat(), this->vp.mass);
  EXPECT_EQ(this->asmc.delta_hat().norm(), T(0));
}

TYPED_TEST(AsmcTest, ZeroErrorWhileMovingCompensatesDragAndFeedsForward) {
  using T = TypeParam;
  PositionReference<T> ref = TestFixture::hover_ref();
  ref.v << T(1), T(-0.5), T(2);
  ref.a << T(0.3), T(0.2), T(-1);
  const auto out = this->asmc.step(TestFixture::at(ref), ref, T(1e-3));
  const T m = this->vp.mass;
  for (int i = 0; i < 3; ++i) {
    const T expected = m * (ref.a[i] + (i == 2 ? this->vp.gravity : T(0))) + this->vp.trans_drag[i] * ref.v[i];
    EXPECT_NEAR(out.force[i], expected, tight<T>(T(20))) << i;
  }
  EXPECT_EQ(out.s.norm(), T(0));
}

TYPED_TEST(AsmcTest, CorrectionSigns) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  const auto ref = TestFixture::hover_ref();
  const T mg = this->vp.mass * this->vp.gravity;
  {  // vehicle above the reference: less thrust
    auto x = TestFixture::at(ref);
    x[idx::z] += T(0.5);
    const auto out = this->asmc.step(x, ref, T(1e-3));
    EXPECT_GT(out.s[2], T(0));
    EXPECT_LT(out.force[2], mg);
  }
  {  // below: more thrust
    this->asmc.reset();
    auto x = TestFixture::at(ref);
    x[idx::z] -= T(0.5);
    EXPECT_GT(this->asmc.step(x, ref, T(1e-3)).force[2], mg);
  }
  for (int i = 0; i < 2; ++i) {  // ahead in x (or y): push back
    this->asmc.reset();
    auto x = TestFixture::at(ref);
    x[idx::x + i] += T(0.5);
    const auto out = this->asmc.step(x, ref, T(1e-3));
    EXPECT_GT(out.s[i], T(0));
    EXPECT_LT(out.force[i], T(0)) << i;
    EXPECT_NEAR(out.force[1 - i], T(0), tight<T>());
  }
  {  // velocity error alone is damped too
    this->asmc.reset();
    auto x = TestFixture::at(ref);
    x[idx::vx] = T(1);
    const auto out = this->asmc.step(x, ref, T(1e-3));
    EXPECT_LT(out.force[0], T(0));
  }
  {  // formula check against (36), (40), (48)
    this->asmc.reset();
    auto x = TestFixture::at(ref);
    x.template segment<3>(idx::pos) += Vec3(T(0.1), T(-0.2), T(0.3));
    x.template segment<3>(idx::vel) = Vec3(T(-0.4), T(0.5), T(0.6));
    const auto out = this->asmc.step(x, ref, T(1e-3));
    const Vec3 e(T(0.1), T(-0.2), T(0.3)), ed(T(-0.4), T(0.5), T(0.6));
    for (int i = 0; i < 3; ++i) {
      const T s = ed[i] + this->p.r[i] * e[i];
      EXPECT_NEAR(out.s[i], s, tight<T>(T(10)));
      const T ubar = (i == 2 ? this->vp.gravity : T(0)) - this->p.r[i] * ed[i] - this->p.c1 * s;
      EXPECT_NEAR(out.ubar[i], ubar, tight<T>(T(20)));
      EXPECT_NEAR(out.force[i], this->vp.mass * ubar + this->vp.trans_drag[i] * ed[i], tight<T>(T(50)));
    }
  }
}

TYPED_TEST(AsmcTest, AdaptationSigns) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  const auto ref = TestFixture::hover_ref();
  auto x = TestFixture::at(ref);
  x.template segment<3>(idx::vel) = Vec3(T(0.2), T(-0.3), T(0.4));  // s = (0.2, -0.3, 0.4)
  const T dt = T(1e-3);
  const auto out = this->asmc.step(x, ref, dt);
  const Vec3 dh = this->asmc.delta_hat() - this->p.delta_hat0;
  // Delta_hat_dot = beta1 * s (signed, per channel)
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(dh[i], dt * this->p.beta1[i] * out.s[i], tight<T>(T(0.01))) << i;
  EXPECT_GT(dh[0], T(0));
  EXPECT_LT(dh[1], T(0));
  EXPECT_GT(dh[2], T(0));
  // m_hat_dot = -beta_z2 s_z Ubar_z: s_z > 0 (above / climbing) -> mass estimate falls
  const T dm = this->asmc.m_hat() - this->p.m_hat0;
  EXPECT_NEAR(dm, -dt * this->p.beta2[2] * out.s[2] * out.ubar[2], tight<T>(T(0.1)));
  EXPECT_LT(dm, T(0));
  // the output reports the estimates used in the step (before the update)
  EXPECT_EQ(out.m_hat, this->p.m_hat0);
  EXPECT_EQ(out.delta_hat, this->p.delta_hat0);
  // reversing s reverses every update
  PositionAsmc<T> other;
  ASSERT_TRUE(other.set_params(this->p, this->vp).ok());
  auto y = TestFixture::at(ref);
  y.template segment<3>(idx::vel) = -x.template segment<3>(idx::vel);
  other.step(y, ref, dt);
  EXPECT_LT(other.delta_hat()[0], T(0));
  EXPECT_GT(other.delta_hat()[1], T(0));
  EXPECT_GT(other.m_hat(), this->p.m_hat0);
  // reset restores the initial estimates
  this->asmc.reset();
  EXPECT_EQ(this->asmc.m_hat(), this->p.m_hat0);
  EXPECT_EQ(this->asmc.delta_hat(), this->p.delta_hat0);
}

TYPED_TEST(AsmcTest, EstimatesEnterTheForce) {
  using T = TypeParam;
  this->p.m_hat0 = T(2.5);
  this->p.delta_hat0 << T(0.1), T(-0.2), T(0.3);
  ASSERT_TRUE(this->asmc.set_params(this->p, this->vp).ok());
  const auto ref = TestFixture::hover_ref();
  const auto out = this->asmc.step(TestFixture::at(ref), ref, T(1e-3));
  // U = m_hat Ubar - Delta_hat (+ drag, zero at rest)
  EXPECT_NEAR(out.force[0], T(-0.1), tight<T>(T(10)));
  EXPECT_NEAR(out.force[1], T(0.2), tight<T>(T(10)));
  EXPECT_NEAR(out.force[2], T(2.5) * this->vp.gravity - T(0.3), tight<T>(T(50)));
}

TYPED_TEST(AsmcTest, PrintedAbsSGrowsForever) {
  using T = TypeParam;
  PrintedForms f;
  f.eq38_abs_s = true;
  this->configure(f);
  const auto ref = TestFixture::hover_ref();
  auto x = TestFixture::at(ref);
  x[idx::vx] = T(-0.2);
  x[idx::vy] = T(0.3);
  x[idx::vz] = T(-0.4);  // all-negative s_x, s_z: the signed law would decrease the estimates
  const T dt = T(1e-3);
  const auto out = this->asmc.step(x, ref, dt);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(this->asmc.delta_hat()[i], dt * this->p.beta1[i] * std::abs(out.s[i]), tight<T>(T(0.01))) << i;
    EXPECT_GT(this->asmc.delta_hat()[i], T(0)) << i;
  }
}

TYPED_TEST(AsmcTest, PrintedXySwap) {
  using T = TypeParam;
  PrintedForms f;
  f.eq38_xy_swap = true;
  this->configure(f);
  const auto ref = TestFixture::hover_ref();
  auto x = TestFixture::at(ref);
  x[idx::vx] = T(0.2);  // s_x only
  this->asmc.step(x, ref, T(1e-3));
  EXPECT_EQ(this->asmc.delta_hat()[0], T(0)) << "swapped: Delta_x is driven by s_y = 0";
  EXPECT_NEAR(this->asmc.delta_hat()[1], T(1e-3) * this->p.beta1[1] * T(0.2), tight<T>(T(0.01)));
  EXPECT_EQ(this->asmc.delta_hat()[2], T(0));
}

TYPED_TEST(AsmcTest, PrintedDragGainForSurfaceGain) {
  using T = TypeParam;
  const auto ref = TestFixture::hover_ref();
  auto x = TestFixture::at(ref);
  x[idx::vz] = T(0.5);
  const auto consistent = this->asmc.step(x, ref, T(1e-3));
  PrintedForms f;
  f.asmc_k_for_r = true;
  this->configure(f);
  const auto printed = this->asmc.step(x, ref, T(1e-3));
  const T s = T(0.5);
  EXPECT_NEAR(consistent.ubar[2], this->vp.gravity - this->p.r[2] * T(0.5) - this->p.c1 * s, tight<T>(T(20)));
  EXPECT_NEAR(printed.ubar[2], this->vp.gravity - this->vp.trans_drag[2] * T(0.5) - this->p.c1 * s,
              tight<T>(T(20)));
  EXPECT_GT(printed.ubar[2], consistent.ubar[2]);  // k_z = 6e-4 << r_z = 0.1: less damping
  EXPECT_EQ(printed.s, consistent.s);              // the surface (36) itself is unchanged
}

TYPED_TEST(AsmcTest, NonFiniteInputOrBadDtIsRejected) {
  using T = TypeParam;
  using Vec3 = typename TestFixture::Vec3;
  this->p.delta_hat0 << T(0.1), T(0.2), T(0.3);
  this->p.m_hat0 = T(1.8);
  ASSERT_TRUE(this->asmc.set_params(this->p, this->vp).ok());
  const auto ref = TestFixture::hover_ref();
  auto x = TestFixture::at(ref);
  x[idx::vz] = T(0.4);
  this->asmc.step(x, ref, T(1e-3));  // move the estimates off their initial values
  const T m0 = this->asmc.m_hat();
  const Vec3 d0 = this->asmc.delta_hat();
  const Vec3 hover(T(0), T(0), m0 * this->vp.gravity);

  auto check = [&](const typename TestFixture::State& xs, const PositionReference<T>& r, T dt, std::uint32_t flag) {
    const auto out = this->asmc.step(xs, r, dt);
    EXPECT_TRUE(out.flags & flag) << std::hex << out.flags;
    EXPECT_EQ(out.force, hover);
    EXPECT_EQ(out.s.norm(), T(0));
    EXPECT_EQ(this->asmc.m_hat(), m0);
    EXPECT_EQ(this->asmc.delta_hat(), d0);
  };
  for (int i = 0; i < 12; ++i) {
    auto xb = x;
    xb[i] = nan<T>();
    check(xb, ref, T(1e-3), flag::kNonFiniteState);
  }
  auto xi = x;
  xi[idx::vx] = quavctl_test::inf<T>();
  check(xi, ref, T(1e-3), flag::kNonFiniteState);
  for (int part = 0; part < 3; ++part) {
    auto rb = ref;
    (part == 0 ? rb.p : part == 1 ? rb.v : rb.a)[1] = nan<T>();
    check(x, rb, T(1e-3), flag::kNonFiniteReference);
  }
  for (T dt : {T(0), T(-1e-3), nan<T>(), quavctl_test::inf<T>()}) check(x, ref, dt, flag::kBadDt);
  // and a valid step afterwards works normally
  const auto ok = this->asmc.step(x, ref, T(1e-3));
  EXPECT_EQ(ok.flags, 0u);
  EXPECT_NE(this->asmc.m_hat(), m0);
}

TYPED_TEST(AsmcTest, ClosedLoopLearnsMassAndDisturbance) {
  using T = TypeParam;
  // double-integrator z channel: m z_dd = U_z - k_z z_d - m g + m Delta_z, true m = 2.4,
  // Delta_z = -0.5 m/s^2 (constant), estimator started at m_hat = 2, Delta_hat = 0.
  // Constant parameters: the proof (47) gives s -> 0 and bounded estimates; the
  // z error must vanish and the force balance m_hat g - Delta_hat must reach m (g - Delta).
  this->p.r << T(1), T(1), T(1);
  this->p.c1 = T(2);
  this->p.beta1 << T(2), T(2), T(2);
  this->p.beta2 << T(0.1), T(0.1), T(0.1);
  ASSERT_TRUE(this->asmc.set_params(this->p, this->vp).ok());
  Plant<T> plant;
  const T m = T(2.4), dz = T(-0.5), dt = T(1e-3);
  typename Plant<T>::Disturbance d = Plant<T>::Disturbance::Zero();
  d[2] = dz;
  PositionReference<T> ref;
  ref.p << T(0), T(0), T(1);
  typename TestFixture::State x = TestFixture::State::Zero();
  for (int k = 0; k < 60000; ++k) {  // 60 s
    const auto out = this->asmc.step(x, ref, dt);
    ASSERT_EQ(out.flags, 0u);
    typename Plant<T>::Input u(out.force[2], T(0), T(0), T(0));  // level: U1 = U_z
    x = plant.rk4_step(x, u, m, d, dt);
  }
  EXPECT_NEAR(x[idx::z], T(1), T(2e-3));
  EXPECT_NEAR(x[idx::vz], T(0), T(2e-3));
  const T balance = this->asmc.m_hat() * this->vp.gravity - this->asmc.delta_hat()[2];
  EXPECT_NEAR(balance, m * (this->vp.gravity - dz), T(0.02));
  EXPECT_TRUE(std::isfinite(this->asmc.m_hat()));
}
