// Tests of control_allocator.hpp: the pseudo-inverse of each named layout, the
// desaturation order (roll/pitch kept over thrust over yaw) and its flags, the achieved
// U = B f, the derived limits, and the mixer composing it (the paper's X unchanged).
#include <quavctl/quavctl.hpp>

#include "test_common.hpp"

namespace {

using namespace quavctl;
using quavctl_test::loose;
using quavctl_test::tight;

template <class T>
class ControlAllocatorTest : public ::testing::Test {
 protected:
  using A = ControlAllocator<T>;
  using L = RotorLayout<T>;
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  using Thrusts = typename A::Thrusts;
  static Rotor<T> rotor(T f_max) {
    Rotor<T> r;
    r.f_max = f_max;
    return r;
  }
  static A make(const L& l) {
    A a;
    EXPECT_TRUE(a.set_layout(l).ok());
    return a;
  }
  static L layout(int i) {
    switch (i) {
      case 0: return L::quad_x(T(0.25), rotor(T(8)));
      case 1: return L::quad_plus(T(0.25), rotor(T(8)));
      case 2: return L::quad_rectangle(T(0.2), T(0.4), rotor(T(8)));
      case 3: return L::hexa_x(T(0.3), rotor(T(6)));
      default: return L::octo_x(T(0.35), rotor(T(4)));
    }
  }
  static void expect_within(const A& a, const Thrusts& f) {
    ASSERT_EQ(f.size(), a.count());
    for (int k = 0; k < a.count(); ++k) {
      EXPECT_GE(f[k], a.f_min(k) - tight<T>(100)) << k;
      EXPECT_LE(f[k], a.f_max(k) + tight<T>(100)) << k;
    }
  }
};
QUAVCTL_TYPED_SUITE(ControlAllocatorTest);

TYPED_TEST(ControlAllocatorTest, PseudoInverseTimesBIsIdentityForEveryNamedLayout) {
  using T = TypeParam;
  for (int i = 0; i < 5; ++i) {
    const auto a = TestFixture::make(TestFixture::layout(i));
    const Eigen::Matrix<T, 4, 4> bp = a.effectiveness() * a.pseudo_inverse();
    EXPECT_TRUE(bp.isApprox(Eigen::Matrix<T, 4, 4>::Identity(), tight<T>(100))) << "layout " << i << "\n" << bp;
  }
}

TYPED_TEST(ControlAllocatorTest, RectanglePseudoInverseIsTheHandDerivedOne) {
  using T = TypeParam;
  // GIVEN a 0.2 x 0.4 m rectangle: the rows of B are orthogonal, so P = B^T diag(1/4, 1/(4 hy^2), 1/(4 hx^2), 1/(4 c^2))
  const auto a = TestFixture::make(TestFixture::layout(2));
  const T hx = T(0.1), hy = T(0.2), c = T(1.6e-7) / T(1e-5);
  const T sy[4] = {-1, 1, 1, -1}, sx[4] = {1, -1, 1, -1}, sp[4] = {1, 1, -1, -1};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(a.pseudo_inverse()(k, 0), T(0.25), tight<T>());
    EXPECT_NEAR(a.pseudo_inverse()(k, 1), sy[k] / (4 * hy), tight<T>(10));
    EXPECT_NEAR(a.pseudo_inverse()(k, 2), -sx[k] / (4 * hx), tight<T>(10));
    EXPECT_NEAR(a.pseudo_inverse()(k, 3), -sp[k] / (4 * c), tight<T>(100));
  }
  // a pitch torque costs twice the roll's differential on this frame (half the lever arm)
  const auto f = a.to_thrusts(typename TestFixture::Vec4(T(0), T(0.1), T(0.1), T(0)));
  EXPECT_NEAR(std::abs(f[2] - f[1]), T(0.1) / (2 * hx), tight<T>(10));  // front-left vs rear-left: pitch only
}

TYPED_TEST(ControlAllocatorTest, HexaHoverIsEqualThrustsAndTorquesAreExact) {
  using T = TypeParam;
  const auto a = TestFixture::make(TestFixture::layout(3));
  typename TestFixture::Vec4 u(T(18), T(0), T(0), T(0));
  typename TestFixture::Thrusts f;
  EXPECT_EQ(a.allocate(u, f), 0u);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(f[k], T(3), tight<T>(10));
  // a small command within the limits is produced exactly
  typename TestFixture::Vec4 v(T(18), T(0.2), T(-0.3), T(0.02));
  const typename TestFixture::Vec4 want = v;
  EXPECT_EQ(a.allocate(v, f), 0u);
  EXPECT_TRUE(v.isApprox(want, tight<T>(100)));
  EXPECT_TRUE(a.to_inputs(f).isApprox(want, tight<T>(100)));
}

TYPED_TEST(ControlAllocatorTest, YawGivesWayFirstOnEveryLayout) {
  using T = TypeParam;
  for (int i = 0; i < 5; ++i) {
    SCOPED_TRACE(i);
    const auto a = TestFixture::make(TestFixture::layout(i));
    // GIVEN hover at half the max thrust, a small roll and a yaw demand far beyond the rotors' drag
    const T hover = a.max_thrust() / 2;
    typename TestFixture::Vec4 u(hover, T(0.1), T(0), T(5));
    typename TestFixture::Thrusts f;
    const std::uint32_t fl = a.allocate(u, f);
    // THEN yaw is cut (kept positive), roll and thrust kept, and U is what the motors give
    EXPECT_EQ(fl, flag::kSatU4 | flag::kMotorSat);
    EXPECT_NEAR(u[1], T(0.1), loose<T>(10));
    EXPECT_NEAR(u[0], hover, loose<T>(100));
    EXPECT_GT(u[3], T(0));
    EXPECT_LT(u[3], T(5));
    EXPECT_TRUE(a.to_inputs(f).isApprox(u, tight<T>(100)));
    TestFixture::expect_within(a, f);
  }
}

TYPED_TEST(ControlAllocatorTest, ThrustShiftsToKeepRollPitch) {
  using T = TypeParam;
  for (int i = 0; i < 5; ++i) {
    SCOPED_TRACE(i);
    const auto a = TestFixture::make(TestFixture::layout(i));
    // GIVEN full collective thrust and a roll demand the rotors can give at a lower collective
    const T roll = a.authority(a.max_thrust() / 2)[0] / 2;
    typename TestFixture::Vec4 u(a.max_thrust(), roll, T(0), T(0));
    typename TestFixture::Thrusts f;
    const std::uint32_t fl = a.allocate(u, f);
    // THEN the thrust gives way, the roll does not
    EXPECT_EQ(fl, flag::kSatU1 | flag::kMotorSat);
    EXPECT_NEAR(u[1], roll, loose<T>(10));
    EXPECT_LT(u[0], a.max_thrust());
    TestFixture::expect_within(a, f);
  }
}

TYPED_TEST(ControlAllocatorTest, RollPitchScaledTogetherWhenTheyCannotFit) {
  using T = TypeParam;
  for (int i = 0; i < 5; ++i) {
    SCOPED_TRACE(i);
    const auto a = TestFixture::make(TestFixture::layout(i));
    typename TestFixture::Vec4 u(a.max_thrust() / 2, T(30), T(20), T(0));
    typename TestFixture::Thrusts f;
    const std::uint32_t fl = a.allocate(u, f);
    EXPECT_TRUE(fl & flag::kSatU2);
    EXPECT_TRUE(fl & flag::kSatU3);
    EXPECT_TRUE(fl & flag::kMotorSat);
    EXPECT_NEAR(u[1] / u[2], T(1.5), loose<T>(100));  // direction kept
    EXPECT_GT(u[1], T(0));
    TestFixture::expect_within(a, f);
    // at the largest fitting scale some motor sits at each limit
    EXPECT_NEAR(f.maxCoeff() - f.minCoeff(), a.f_max(0) - a.f_min(0), loose<T>(100));
  }
}

TYPED_TEST(ControlAllocatorTest, CoMOffsetLayoutKeepsTheCommandWhenItFits) {
  using T = TypeParam;
  // GIVEN a rectangle whose CoM is 3 cm ahead of its centre: unequal thrust shares
  auto l = TestFixture::layout(2);
  for (int k = 0; k < 4; ++k) l.rotors[k].position[0] -= T(0.03);
  const auto a = TestFixture::make(l);
  EXPECT_GT(a.pseudo_inverse()(0, 0), a.pseudo_inverse()(1, 0));  // the front rotors (closer to the CoM) carry more
  typename TestFixture::Vec4 u(T(16), T(0.2), T(0.1), T(0.01));
  const typename TestFixture::Vec4 want = u;
  typename TestFixture::Thrusts f;
  EXPECT_EQ(a.allocate(u, f), 0u);
  EXPECT_TRUE(u.isApprox(want, tight<T>(1000)));
  // near full thrust (the front rotors at f_max) a nose-up demand on them makes the collective
  // give way and roll/pitch stay; a nose-down one fits on the rear rotors' room
  typename TestFixture::Vec4 v(a.max_thrust(), T(0.5), T(-0.3), T(0));
  EXPECT_EQ(a.allocate(v, f), flag::kSatU1 | flag::kMotorSat);
  EXPECT_NEAR(v[1], T(0.5), loose<T>(10));
  EXPECT_NEAR(v[2], T(-0.3), loose<T>(10));
  TestFixture::expect_within(a, f);
  typename TestFixture::Vec4 w(a.max_thrust(), T(0), T(0.3), T(0));
  EXPECT_EQ(a.allocate(w, f), 0u);
  TestFixture::expect_within(a, f);
}

TYPED_TEST(ControlAllocatorTest, DerivedLimitsOfTheHexa) {
  using T = TypeParam;
  // GIVEN the hexa of arm 0.3 m, f in [0, 6] N, hovering at 18 N (3 N per rotor, 3 N of room)
  const auto a = TestFixture::make(TestFixture::layout(3));
  EXPECT_NEAR(a.max_thrust(), T(36), tight<T>(100));
  const Eigen::Matrix<T, 3, 1> au = a.authority(T(18));
  // roll: P(k,1) = y_k / sum y^2 = y_k / (4 (0.3)^2 (1 + 2 (1/2)^2)... by hand: sum y^2 = 2 L^2 + 4 (L/2)^2 = 3 L^2;
  // the largest |P(k,1)| is L / (3 L^2) = 1 / (3 L): authority 3 N * 3 L
  EXPECT_NEAR(au[0], T(3) * T(3) * T(0.3), tight<T>(100));
  // pitch: sum x^2 = 4 (L sqrt3/2)^2 = 3 L^2, largest |x| = L sqrt3/2: 3 N * 3 L^2 / (L sqrt3/2)
  EXPECT_NEAR(au[1], T(3) * T(3) * T(0.3) * T(2) / std::sqrt(T(3)), tight<T>(100));
  // yaw: every |P(k,3)| = 1 / (6 c): 3 N * 6 c
  EXPECT_NEAR(au[2], T(3) * T(6) * T(1.6e-7) / T(1e-5), tight<T>(100));
  const ActuatorLimits<T> lim = a.actuator_limits(T(18), T(0.6));
  EXPECT_TRUE(lim.enabled);
  EXPECT_EQ(lim.u1_max, a.max_thrust());
  EXPECT_EQ(lim.torque_max, au);
  EXPECT_TRUE(lim.validate().ok());
  // the layout's own authority() agrees
  const auto la = TestFixture::layout(3).authority(T(18));
  EXPECT_NEAR(la[0], a.max_thrust(), tight<T>(100));
  EXPECT_TRUE(la.template tail<3>().isApprox(au, tight<T>(100)));
}

TYPED_TEST(ControlAllocatorTest, BadLayoutIsNamedAndTheOldOneKept) {
  auto a = TestFixture::make(TestFixture::layout(3));
  auto bad = TestFixture::layout(0);
  const int s[4] = {1, -1, -1, 1};  // yaw locked to roll
  for (int k = 0; k < 4; ++k) bad.rotors[k].spin = s[k];
  const ValidationReport r = a.set_layout(bad);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "layout.yaw");
  EXPECT_EQ(a.count(), 6);
}

TYPED_TEST(ControlAllocatorTest, MixerDefaultIsThePaperXAndTakesAnyLayout) {
  using T = TypeParam;
  // GIVEN the default mixer (the paper's X of arm 0.25 m) and the same X as a layout
  MotorMixer<T> m;
  MixerParams<T> p;
  p.enabled = true;
  ASSERT_TRUE(m.set_params(p, T(0.25)).ok());
  const auto a = TestFixture::make(RotorLayout<T>::paper_x(T(0.25)));
  EXPECT_TRUE(m.allocator().effectiveness().isApprox(a.effectiveness(), tight<T>(10)));
  EXPECT_TRUE(m.allocator().pseudo_inverse().isApprox(a.pseudo_inverse(), tight<T>(10)));
  // WHEN given a hexa layout THEN it mixes six motors
  p.layout = RotorLayout<T>::hexa_x(T(0.3));
  ASSERT_TRUE(m.set_params(p, T(0.25)).ok());
  EXPECT_EQ(m.count(), 6);
  typename MotorMixer<T>::Vec4 u(T(20), T(0.1), T(0), T(0));
  typename MotorMixer<T>::Thrusts f;
  EXPECT_EQ(m.mix(u, f), 0u);
  EXPECT_EQ(f.size(), 6);
  // AND a bad layout is named under mixer.layout, the hexa kept
  p.layout.rotors[4].k_m = T(-1);
  const ValidationReport r = m.set_params(p, T(0.25));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "mixer.layout.rotors[4].k_m");
  EXPECT_EQ(m.count(), 6);
}

TYPED_TEST(ControlAllocatorTest, CascadeFliesItsMixerLayout) {
  using T = TypeParam;
  // GIVEN the cascade with an octo mixer enabled
  CascadeParams<T> cp;
  cp.mixer.enabled = true;
  cp.mixer.layout = RotorLayout<T>::octo_x(T(0.35), TestFixture::rotor(T(5)));
  CascadeController<T> c;
  ASSERT_TRUE(c.set_params(cp).ok());
  typename CascadeController<T>::State x = CascadeController<T>::State::Zero();
  Reference<T> ref;
  ref.p << T(0.1), T(0), T(0);
  const CascadeOutput<T>& o = c.step(x, ref, T(0.002));
  // THEN the output carries eight motor thrusts that give its U
  ASSERT_FALSE(o.fault());
  ASSERT_EQ(o.motor_thrust.size(), 8);
  MotorMixer<T> m;
  ASSERT_TRUE(m.set_params(cp.mixer, cp.model.arm_length).ok());
  EXPECT_TRUE(m.to_inputs(o.motor_thrust).isApprox(o.u, tight<T>(1000)));
  // a bad layout is named from the cascade's root
  cp.mixer.layout.count = 9;
  const ValidationReport r = c.set_params(cp);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "mixer.layout.count");
}

}  // namespace
