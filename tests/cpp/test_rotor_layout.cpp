// Tests of rotor_layout.hpp: the effectiveness matrix of each named layout against the
// matrix derived by hand, PX4's CA_ROTORn_* conversion, and the validation of a layout
// (bad fields by name, an axis that cannot be commanded, too little authority).
#include <quavctl/rotor_layout.hpp>

#include <cstring>
#include <string>

#include "test_common.hpp"

namespace {

using namespace quavctl;
using quavctl_test::tight;

template <class T>
class RotorLayoutTest : public ::testing::Test {
 protected:
  using L = RotorLayout<T>;
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  static constexpr double kC = 1.6e-7 / 1e-5;  // k_m / k_f of the default rotor [m]

  /// Column k of B against (thrust, roll, pitch, yaw) derived by hand.
  static void expect_column(const L& l, int k, double t, double x, double y, double z) {
    const Vec4 c = l.column(k);
    const T tol = tight<T>(10);
    EXPECT_NEAR(c[0], T(t), tol) << "motor " << k + 1;
    EXPECT_NEAR(c[1], T(x), tol) << "motor " << k + 1;
    EXPECT_NEAR(c[2], T(y), tol) << "motor " << k + 1;
    EXPECT_NEAR(c[3], T(z), tol) << "motor " << k + 1;
  }
  static bool has(const ValidationReport& r, const char* field) {
    for (std::size_t i = 0; i < r.size(); ++i)
      if (std::strcmp(r[i].field, field) == 0) return true;
    return false;
  }
};
QUAVCTL_TYPED_SUITE(RotorLayoutTest);

TYPED_TEST(RotorLayoutTest, QuadXFollowsPx4NumberingAndSpins) {
  using T = TypeParam;
  // GIVEN PX4's Quad X of arm 0.25 m: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW
  const auto l = TestFixture::L::quad_x(T(0.25));
  const double a = 0.25 / std::sqrt(2.0), c = TestFixture::kC;
  // THEN column k = (1, y_k, -x_k, -spin_k c): a CCW rotor's drag yaws the body clockwise (-z)
  ASSERT_EQ(l.count, 4);
  TestFixture::expect_column(l, 0, 1, -a, -a, -c);
  TestFixture::expect_column(l, 1, 1, a, a, -c);
  TestFixture::expect_column(l, 2, 1, a, -a, c);
  TestFixture::expect_column(l, 3, 1, -a, a, c);
  EXPECT_TRUE(l.validate().ok());
}

TYPED_TEST(RotorLayoutTest, PaperXIsQuadXWithTheSpinsReversed) {
  using T = TypeParam;
  const auto p = TestFixture::L::paper_x(T(0.25)), q = TestFixture::L::quad_x(T(0.25));
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(p.rotors[k].position, q.rotors[k].position);
    EXPECT_EQ(p.rotors[k].spin, -q.rotors[k].spin);
  }
  // motor 1 (front-right) turns clockwise: its drag yaws the body counter-clockwise (+z)
  EXPECT_GT(p.column(0)[3], T(0));
}

TYPED_TEST(RotorLayoutTest, QuadPlusMatchesHandDerivedMatrix) {
  using T = TypeParam;
  const auto l = TestFixture::L::quad_plus(T(0.3));
  const double L = 0.3, c = TestFixture::kC;
  TestFixture::expect_column(l, 0, 1, -L, 0, -c);  // right, CCW
  TestFixture::expect_column(l, 1, 1, L, 0, -c);   // left, CCW
  TestFixture::expect_column(l, 2, 1, 0, -L, c);   // front, CW
  TestFixture::expect_column(l, 3, 1, 0, L, c);    // rear, CW
  EXPECT_TRUE(l.validate().ok());
}

TYPED_TEST(RotorLayoutTest, RectangleAndHMatchHandDerivedMatrix) {
  using T = TypeParam;
  // GIVEN a 0.2 m (front-rear) by 0.4 m (left-right) rectangle
  const auto r = TestFixture::L::quad_rectangle(T(0.2), T(0.4));
  const auto h = TestFixture::L::quad_h(T(0.2), T(0.4));
  const double hx = 0.1, hy = 0.2, c = TestFixture::kC;
  TestFixture::expect_column(r, 0, 1, -hy, -hx, -c);  // front-right CCW
  TestFixture::expect_column(r, 1, 1, hy, hx, -c);    // rear-left CCW
  TestFixture::expect_column(r, 2, 1, hy, -hx, c);    // front-left CW
  TestFixture::expect_column(r, 3, 1, -hy, hx, c);    // rear-right CW
  // THEN the H has the same arms and every yaw entry reversed
  TestFixture::expect_column(h, 0, 1, -hy, -hx, c);
  TestFixture::expect_column(h, 1, 1, hy, hx, c);
  TestFixture::expect_column(h, 2, 1, hy, -hx, -c);
  TestFixture::expect_column(h, 3, 1, -hy, hx, -c);
  EXPECT_TRUE(r.validate().ok());
  EXPECT_TRUE(h.validate().ok());
}

TYPED_TEST(RotorLayoutTest, HexaXMatchesHandDerivedMatrix) {
  using T = TypeParam;
  const auto l = TestFixture::L::hexa_x(T(0.4));
  const double L = 0.4, s3 = std::sqrt(3.0) / 2, c = TestFixture::kC;
  ASSERT_EQ(l.count, 6);
  TestFixture::expect_column(l, 0, 1, -L, 0, c);               // 90 deg (right), CW
  TestFixture::expect_column(l, 1, 1, L, 0, -c);               // -90 (left), CCW
  TestFixture::expect_column(l, 2, 1, L / 2, -L * s3, c);      // -30 (front-left), CW
  TestFixture::expect_column(l, 3, 1, -L / 2, L * s3, -c);     // 150 (rear-right), CCW
  TestFixture::expect_column(l, 4, 1, -L / 2, -L * s3, -c);    // 30 (front-right), CCW
  TestFixture::expect_column(l, 5, 1, L / 2, L * s3, c);       // -150 (rear-left), CW
  EXPECT_TRUE(l.validate().ok());
}

TYPED_TEST(RotorLayoutTest, OctoXMatchesHandDerivedMatrix) {
  using T = TypeParam;
  const auto l = TestFixture::L::octo_x(T(0.5));
  const double L = 0.5, co = 0.92387953251128674, si = 0.38268343236508978, c = TestFixture::kC;  // 22.5 deg
  ASSERT_EQ(l.count, 8);
  // (x, y) in FLU: angle from the nose toward the right is -y
  TestFixture::expect_column(l, 0, 1, -L * si, -L * co, c);   // 22.5, CW
  TestFixture::expect_column(l, 1, 1, L * si, L * co, c);     // -157.5, CW
  TestFixture::expect_column(l, 2, 1, -L * co, -L * si, -c);  // 67.5, CCW
  TestFixture::expect_column(l, 3, 1, -L * si, L * co, -c);   // 157.5, CCW
  TestFixture::expect_column(l, 4, 1, L * si, -L * co, -c);   // -22.5, CCW
  TestFixture::expect_column(l, 5, 1, L * co, L * si, -c);    // -112.5, CCW
  TestFixture::expect_column(l, 6, 1, L * co, -L * si, c);    // -67.5, CW
  TestFixture::expect_column(l, 7, 1, -L * co, L * si, c);    // 112.5, CW
  EXPECT_TRUE(l.validate().ok());
}

TYPED_TEST(RotorLayoutTest, Px4ParametersOfTheX500CopyOver) {
  using T = TypeParam;
  // GIVEN PX4's x500 airframe (4001_gz_x500): CA_ROTORn_PX/PY, KM +-0.05, CT 6.5 N, axis up
  Px4Rotor<T> px[4];
  const T pxs[4] = {T(0.13), T(-0.13), T(0.13), T(-0.13)}, pys[4] = {T(0.22), T(-0.20), T(-0.22), T(0.20)};
  const T kms[4] = {T(0.05), T(0.05), T(-0.05), T(-0.05)};
  for (int k = 0; k < 4; ++k) {
    px[k].px = pxs[k];
    px[k].py = pys[k];
    px[k].km = kms[k];
    px[k].ct = T(6.5);
  }
  // WHEN converted
  const auto l = TestFixture::L::from_px4(px, 4, T(2e-5), T(0.03));
  // THEN FRD -> FLU (y and z flip), spin = sign(KM), k_m / k_f = |KM|, f_max = CT
  ASSERT_TRUE(l.validate().ok());
  TestFixture::expect_column(l, 0, 1, -0.22, -0.13, -0.05);  // front-right CCW
  TestFixture::expect_column(l, 1, 1, 0.20, 0.13, -0.05);    // rear-left CCW
  TestFixture::expect_column(l, 2, 1, 0.22, -0.13, 0.05);    // front-left CW
  TestFixture::expect_column(l, 3, 1, -0.20, 0.13, 0.05);    // rear-right CW
  EXPECT_EQ(l.rotors[0].spin, 1);
  EXPECT_EQ(l.rotors[2].spin, -1);
  EXPECT_NEAR(l.rotors[0].k_m, T(0.05 * 2e-5), tight<T>(1e-5));
  EXPECT_EQ(l.rotors[3].f_max, T(6.5));
  EXPECT_EQ(l.rotors[1].motor_tau, T(0.03));
  // a symmetric PX4 quad X converts to quad_x: the same numbering and spins
  for (int k = 0; k < 4; ++k) px[k].py = (k == 0 || k == 3) ? T(0.13) : T(-0.13);
  const auto sym = TestFixture::L::from_px4(px, 4);
  const auto qx = TestFixture::L::quad_x(T(0.13) * std::sqrt(T(2)));
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(sym.column(k).isApprox(qx.column(k).cwiseProduct(
                                  typename TestFixture::Vec4(T(1), T(1), T(1), T(0.05) / T(TestFixture::kC))),
                              tight<T>(100)))
      << k;
}

TYPED_TEST(RotorLayoutTest, Px4AxisIsFlippedAndNormalised) {
  using T = TypeParam;
  Px4Rotor<T> p;
  p.ax = T(0);
  p.ay = T(1);
  p.az = T(-1);  // tilted toward the right (FRD +y), up
  const Rotor<T> r = p.to_rotor();
  EXPECT_NEAR(r.axis[0], T(0), tight<T>());
  EXPECT_NEAR(r.axis[1], -T(1) / std::sqrt(T(2)), tight<T>());  // right is -y in FLU
  EXPECT_NEAR(r.axis[2], T(1) / std::sqrt(T(2)), tight<T>());
}

TYPED_TEST(RotorLayoutTest, ValidationNamesEveryBadRotorField) {
  using T = TypeParam;
  auto l = TestFixture::L::quad_x(T(0.25));
  l.rotors[1].k_f = T(0);
  l.rotors[2].axis = typename Rotor<T>::Vec3(T(0), T(0), T(2));
  l.rotors[3].spin = 0;
  l.rotors[3].f_max = quavctl_test::nan<T>();
  const ValidationReport r = l.validate();
  ASSERT_EQ(r.size(), 4u);
  EXPECT_STREQ(r[0].field, "layout.rotors[1].k_f");
  EXPECT_STREQ(r[1].field, "layout.rotors[2].axis");
  EXPECT_STREQ(r[2].field, "layout.rotors[3].spin");
  EXPECT_STREQ(r[3].field, "layout.rotors[3].f_max");
  l.count = 3;
  const ValidationReport rc = l.validate();
  ASSERT_EQ(rc.size(), 1u);
  EXPECT_STREQ(rc[0].field, "layout.count");
}

TYPED_TEST(RotorLayoutTest, YawLockedToRollIsRankThreeAndNamed) {
  using T = TypeParam;
  // GIVEN a square X whose spins follow the side (right rotors CCW, left CW): yaw row = c/a x roll row
  auto l = TestFixture::L::quad_x(T(0.25));
  const int s[4] = {1, -1, -1, 1};
  for (int k = 0; k < 4; ++k) l.rotors[k].spin = s[k];
  // WHEN validated THEN the yaw axis is named, nothing else
  const ValidationReport r = l.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "layout.yaw");
  EXPECT_EQ(l.dependent_axes(), 1u << 3);
}

TYPED_TEST(RotorLayoutTest, RotorsOnOneLineCannotRoll) {
  using T = TypeParam;
  // GIVEN four rotors on the body x axis: no roll lever arm
  const T x[4] = {T(0.2), T(-0.2), T(0.4), T(-0.4)}, y[4] = {T(0), T(0), T(0), T(0)};
  const int s[4] = {1, 1, -1, -1};
  const auto l = TestFixture::L::planar(4, x, y, s, Rotor<T>{});
  const ValidationReport r = l.validate("mixer");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "mixer.layout.roll");
}

TYPED_TEST(RotorLayoutTest, AuthorityOfTheXIsDerivedAndBelowAMinimumIsNamed) {
  using T = TypeParam;
  // GIVEN the default rotors (f in [0, 9.8] N) on an X of arm 0.25 m, hover at 19.6 N
  auto l = TestFixture::L::quad_x(T(0.25));
  const typename TestFixture::Vec4 a = l.authority(T(19.6));
  // THEN max collective 4 f_max; roll/pitch 4.9 N of room per motor times the lever 4 d/sqrt2;
  // yaw 4.9 N times 4 c
  const T lever = T(4) * T(0.25) / std::sqrt(T(2));
  EXPECT_NEAR(a[0], T(39.2), tight<T>(100));
  EXPECT_NEAR(a[1], T(4.9) * lever, tight<T>(100));
  EXPECT_NEAR(a[2], T(4.9) * lever, tight<T>(100));
  EXPECT_NEAR(a[3], T(4.9) * T(4) * T(TestFixture::kC), tight<T>(100));
  // WHEN a yaw authority of 0.5 N m is required at that hover THEN yaw is named
  l.hover_thrust = T(19.6);
  l.min_authority = typename TestFixture::Vec4(T(30), T(1), T(1), T(0.5));
  const ValidationReport r = l.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "layout.authority.yaw");
  EXPECT_NEAR(r[0].value, 4.9 * 4 * TestFixture::kC, 1e-5);
  // a torque minimum without a hover thrust is named too
  l.hover_thrust = T(0);
  l.min_authority[3] = T(0.1);
  EXPECT_TRUE(TestFixture::has(l.validate(), "layout.hover_thrust"));
  // and more collective than the rotors give
  l.hover_thrust = T(19.6);
  l.min_authority[0] = T(40);
  const ValidationReport rt = l.validate();
  ASSERT_EQ(rt.size(), 1u);
  EXPECT_STREQ(rt[0].field, "layout.authority.thrust");
}

}  // namespace
