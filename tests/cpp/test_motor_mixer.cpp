// Tests of motor_mixer.hpp: the default X (the paper's, through control_allocator.hpp) and its
// desaturation priorities; other layouts are tested in test_control_allocator.cpp.
#include <quavctl/quavctl.hpp>

#include "test_common.hpp"

namespace {

using namespace quavctl;
using quavctl_test::loose;
using quavctl_test::tight;

template <class T>
class MotorMixerTest : public ::testing::Test {
 protected:
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  using Thrusts = typename MotorMixer<T>::Thrusts;
  MotorMixer<T> mixer() {
    MotorMixer<T> m;
    MixerParams<T> p;
    p.enabled = true;
    p.f_min = T(0);
    p.f_max = T(8);
    EXPECT_TRUE(m.set_params(p, T(0.25)).ok());
    return m;
  }
};
QUAVCTL_TYPED_SUITE(MotorMixerTest);

TYPED_TEST(MotorMixerTest, ThrustsAndInputsAreInverse) {
  using T = TypeParam;
  using Vec4 = typename TestFixture::Vec4;
  const MotorMixer<T> m = this->mixer();
  const Vec4 u(T(19.6), T(0.05), T(-0.03), T(0.01));
  const Vec4 back = m.to_inputs(m.to_thrusts(u));
  EXPECT_TRUE(back.isApprox(u, loose<T>(10))) << back.transpose();
}

TYPED_TEST(MotorMixerTest, SignConventions) {
  using T = TypeParam;
  using Vec4 = typename TestFixture::Vec4;
  using Thrusts = typename TestFixture::Thrusts;
  const MotorMixer<T> m = this->mixer();
  // positive roll torque (about +x): the left motors (y > 0: 2 and 3) push harder
  const Thrusts f = m.to_thrusts(Vec4(T(0), T(0.1), T(0), T(0)));
  EXPECT_GT(f[1], T(0));
  EXPECT_GT(f[2], T(0));
  EXPECT_LT(f[0], T(0));
  EXPECT_LT(f[3], T(0));
  // positive pitch torque (about +y, nose down): the rear motors (x < 0: 2 and 4) push harder
  const Thrusts g = m.to_thrusts(Vec4(T(0), T(0), T(0.1), T(0)));
  EXPECT_GT(g[1], T(0));
  EXPECT_GT(g[3], T(0));
  EXPECT_LT(g[0], T(0));
  EXPECT_LT(g[2], T(0));
  // hover: four equal thrusts
  const Thrusts h = m.to_thrusts(Vec4(T(20), T(0), T(0), T(0)));
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(h[k], T(5), tight<T>(10));
}

TYPED_TEST(MotorMixerTest, WithinLimitsPassesUnchanged) {
  using T = TypeParam;
  using Vec4 = typename TestFixture::Vec4;
  using Thrusts = typename TestFixture::Thrusts;
  const MotorMixer<T> m = this->mixer();
  Vec4 u(T(19.6), T(0.05), T(-0.03), T(0.005));
  const Vec4 before = u;
  Thrusts f;
  EXPECT_EQ(m.mix(u, f), 0u);
  EXPECT_TRUE(u.isApprox(before, loose<T>(10)));
  EXPECT_TRUE((f.array() >= T(0)).all() && (f.array() <= T(8)).all());
}

TYPED_TEST(MotorMixerTest, YawGivesWayFirst) {
  using T = TypeParam;
  using Vec4 = typename TestFixture::Vec4;
  using Thrusts = typename TestFixture::Thrusts;
  const MotorMixer<T> m = this->mixer();
  Vec4 u(T(16), T(0.2), T(0), T(0.5));  // large yaw demand near hover
  Thrusts f;
  const std::uint32_t fl = m.mix(u, f);
  EXPECT_TRUE(fl & flag::kSatU4);
  EXPECT_TRUE(fl & flag::kMotorSat);
  EXPECT_FALSE(fl & (flag::kSatU2 | flag::kSatU3));
  EXPECT_NEAR(u[1], T(0.2), loose<T>(100));  // roll kept
  EXPECT_NEAR(u[0], T(16), loose<T>(1000));  // thrust kept
  EXPECT_LT(std::abs(u[3]), T(0.5));          // yaw reduced
  EXPECT_GT(u[3], T(0));                      // but not reversed
  EXPECT_TRUE((f.array() >= -tight<T>(10)).all() && (f.array() <= T(8) + tight<T>(10)).all());
}

TYPED_TEST(MotorMixerTest, ThrustShiftsToKeepRollPitch) {
  using T = TypeParam;
  using Vec4 = typename TestFixture::Vec4;
  using Thrusts = typename TestFixture::Thrusts;
  const MotorMixer<T> m = this->mixer();
  Vec4 u(T(31), T(0.4), T(0), T(0));  // near full thrust with a roll demand
  Thrusts f;
  const std::uint32_t fl = m.mix(u, f);
  EXPECT_TRUE(fl & flag::kSatU1);
  EXPECT_FALSE(fl & flag::kSatU2);
  EXPECT_NEAR(u[1], T(0.4), loose<T>(100));
  EXPECT_LT(u[0], T(31));
  EXPECT_LE(f.maxCoeff(), T(8) + tight<T>(100));
}

TYPED_TEST(MotorMixerTest, RollPitchScaledWhenTheyCannotFit) {
  using T = TypeParam;
  using Vec4 = typename TestFixture::Vec4;
  using Thrusts = typename TestFixture::Thrusts;
  const MotorMixer<T> m = this->mixer();
  Vec4 u(T(16), T(3), T(3), T(0));  // beyond what the motor range can produce
  Thrusts f;
  const std::uint32_t fl = m.mix(u, f);
  EXPECT_TRUE(fl & flag::kSatU2);
  EXPECT_TRUE(fl & flag::kSatU3);
  EXPECT_NEAR(u[1] / u[2], T(1), loose<T>(100));  // direction kept
  EXPECT_GE(f.minCoeff(), -tight<T>(100));
  EXPECT_LE(f.maxCoeff(), T(8) + tight<T>(100));
}

TYPED_TEST(MotorMixerTest, ValidationNamesTheField) {
  using T = TypeParam;
  MotorMixer<T> m;
  MixerParams<T> p;
  p.f_max = T(-1);
  p.k_f = T(0);
  const ValidationReport r = m.set_params(p, T(0.25));
  ASSERT_EQ(r.size(), 2u);
  EXPECT_STREQ(r[0].field, "mixer.k_f");
  EXPECT_STREQ(r[1].field, "mixer.f_max");
}

}  // namespace
