// quavctl/validation.hpp and every params struct's validate(): defaults are valid,
// each out-of-range field is reported by dotted name, range text and value, all
// violations are reported, and set_params with invalid input keeps the old params.
#include <quavctl/quavctl.hpp>

#include <cmath>
#include <limits>
#include <cstring>
#include <string>

#include "test_common.hpp"

using namespace quavctl;
using quavctl_test::nan;

namespace {

/// Index of the issue with this field name, or -1.
int find(const ValidationReport& r, const char* field) {
  for (std::size_t i = 0; i < r.size(); ++i)
    if (std::strcmp(r[i].field, field) == 0) return int(i);
  return -1;
}

std::string dump(const ValidationReport& r) {
  std::string s;
  for (std::size_t i = 0; i < r.size(); ++i)
    s += std::string(r[i].field) + " " + r[i].range + " " + std::to_string(r[i].value) + "; ";
  return s;
}

/// The report holds exactly one issue: `field` with `range`.
::testing::AssertionResult single_issue(const ValidationReport& r, const char* field, const char* range) {
  if (r.ok()) return ::testing::AssertionFailure() << "report is ok, expected " << field;
  if (r.size() != 1) return ::testing::AssertionFailure() << "expected 1 issue, got " << r.size() << ": " << dump(r);
  if (std::strcmp(r[0].field, field) != 0)
    return ::testing::AssertionFailure() << "field '" << r[0].field << "' != '" << field << "'";
  if (std::strcmp(r[0].range, range) != 0)
    return ::testing::AssertionFailure() << "range '" << r[0].range << "' != '" << range << "'";
  return ::testing::AssertionSuccess();
}

}  // namespace

// ---------------------------------------------------------------- ValidationReport itself

TEST(ValidationReport, EmptyIsOk) {
  ValidationReport r;
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.size(), 0u);
  EXPECT_EQ(r.dropped(), 0u);
}

TEST(ValidationReport, JoinsPrefixAndName) {
  ValidationReport r;
  r.add("asmc", "c1", "(0, inf)", -1.0);
  r.add("", "uz_min", "(0, inf)", 0.0);
  r.add_elem("model", "inertia", 2, "(0, inf)", 0.0);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_STREQ(r[0].field, "asmc.c1");
  EXPECT_EQ(r[0].value, -1.0);
  EXPECT_STREQ(r[1].field, "uz_min");
  EXPECT_STREQ(r[2].field, "model.inertia[2]");
  EXPECT_FALSE(r.ok());
}

TEST(ValidationReport, LongNamesAreTruncatedAndTerminated) {
  ValidationReport r;
  const std::string longname(200, 'a');
  r.add("prefix", longname.c_str(), "x", 0.0);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(std::strlen(r[0].field), ParamIssue::kNameLen - 1);
  EXPECT_EQ(std::string(r[0].field).substr(0, 7), "prefix.");
}

TEST(ValidationReport, OverflowIsCountedAsDropped) {
  ValidationReport r;
  for (std::size_t i = 0; i < ValidationReport::kCapacity + 5; ++i) r.add("p", "f", "r", double(i));
  EXPECT_EQ(r.size(), ValidationReport::kCapacity);
  EXPECT_EQ(r.dropped(), 5u);
  EXPECT_FALSE(r.ok());
  ValidationReport m;
  m.merge(r);
  EXPECT_EQ(m.size(), ValidationReport::kCapacity);
  EXPECT_EQ(m.dropped(), 5u);
}

TEST(ValidationReport, ChecksRejectNaNAndInf) {
  ValidationReport r;
  EXPECT_FALSE(r.positive("p", "a", nan<double>()));
  EXPECT_FALSE(r.positive("p", "b", quavctl_test::inf<double>()));
  EXPECT_FALSE(r.nonnegative("p", "c", nan<float>()));
  EXPECT_FALSE(r.open_interval("p", "d", nan<double>(), 0.0, 1.0, "(0, 1)"));
  EXPECT_FALSE(r.finite_value("p", "e", -quavctl_test::inf<double>()));
  EXPECT_TRUE(r.positive("p", "ok", 1e-300));
  EXPECT_TRUE(r.nonnegative("p", "ok", 0.0));
  EXPECT_FALSE(r.open_interval("p", "edge", 1.0, 0.0, 1.0, "(0, 1)"));  // open at both ends
  EXPECT_EQ(r.size(), 6u);
  EXPECT_TRUE(std::isnan(r[0].value));
}

// ---------------------------------------------------------------- params structs, float and double

template <class T>
class ValidationTest : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(ValidationTest);

TYPED_TEST(ValidationTest, DefaultsValidate) {
  using T = TypeParam;
  EXPECT_TRUE(VehicleParams<T>{}.validate().ok()) << dump(VehicleParams<T>{}.validate());
  EXPECT_TRUE(TdParams<T>{}.validate().ok());
  EXPECT_TRUE(AsmcParams<T>{}.validate().ok());
  EXPECT_TRUE(ArsmcParams<T>{}.validate().ok());
  EXPECT_TRUE(SmcParams<T>{}.validate().ok());
  EXPECT_TRUE(BsmcParams<T>{}.validate().ok());
  EXPECT_TRUE(CascadeParams<T>{}.validate().ok()) << dump(CascadeParams<T>{}.validate());
  CascadeParams<T> printed;
  printed.printed = PrintedForms::all_as_printed();
  EXPECT_TRUE(printed.validate().ok()) << "printed forms are not parameter errors";
  for (AttitudeLaw law : {AttitudeLaw::kArsmc, AttitudeLaw::kSmc, AttitudeLaw::kBsmc}) {
    CascadeParams<T> p;
    p.attitude_law = law;
    EXPECT_TRUE(p.validate().ok());
  }
}

TYPED_TEST(ValidationTest, ArsmcExponentRanges) {
  using T = TypeParam;
  const char* axes[3] = {"phi", "theta", "psi"};
  for (int i = 0; i < 3; ++i) {
    const std::string ax = std::string("arsmc.") + axes[i];
    for (T bad : {T(2.5), T(2), T(1), T(0.5), nan<T>()}) {
      CascadeParams<T> p;
      p.arsmc.axis[i].alpha = bad;
      const ValidationReport r = p.validate();
      EXPECT_TRUE(single_issue(r, (ax + ".alpha").c_str(), "(1, 2)")) << "alpha=" << bad;
      if (!std::isnan(bad)) {
        EXPECT_EQ(r[0].value, double(bad));
      } else {
        EXPECT_TRUE(std::isnan(r[0].value));
      }
    }
    for (T bad : {T(0), T(1), T(-0.2), T(1.5), nan<T>()}) {
      CascadeParams<T> p;
      p.arsmc.axis[i].beta = bad;
      EXPECT_TRUE(single_issue(p.validate(), (ax + ".beta").c_str(), "(0, 1)")) << "beta=" << bad;
      CascadeParams<T> q;
      q.arsmc.axis[i].nu = bad;
      EXPECT_TRUE(single_issue(q.validate(), (ax + ".nu").c_str(), "(0, 1)")) << "nu=" << bad;
    }
  }
  // the example of the specification
  CascadeParams<T> p;
  p.arsmc.axis[0].alpha = T(2.5);
  const ValidationReport r = p.validate();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_STREQ(r[0].field, "arsmc.phi.alpha");
  EXPECT_STREQ(r[0].range, "(1, 2)");
  EXPECT_EQ(r[0].value, 2.5);
}

TYPED_TEST(ValidationTest, ArsmcGainsAndFloor) {
  using T = TypeParam;
  struct Case {
    T ArsmcAxisParams<T>::*field;
    const char* name;
    const char* range;
    T bad;
  };
  const Case cases[] = {
      {&ArsmcAxisParams<T>::lam, "lam", "(0, inf)", T(0)},      {&ArsmcAxisParams<T>::omega, "omega", "(0, inf)", T(-1)},
      {&ArsmcAxisParams<T>::k1, "k1", "(0, inf)", T(-0.5)},     {&ArsmcAxisParams<T>::k2, "k2", "(0, inf)", nan<T>()},
      {&ArsmcAxisParams<T>::eta0, "eta0", "[0, inf)", T(-1)},   {&ArsmcAxisParams<T>::eta1, "eta1", "[0, inf)", T(-1e-9)},
      {&ArsmcAxisParams<T>::eta2, "eta2", "[0, inf)", nan<T>()},
  };
  for (const Case& c : cases) {
    CascadeParams<T> p;
    p.arsmc.axis[2].*(c.field) = c.bad;
    EXPECT_TRUE(single_issue(p.validate(), (std::string("arsmc.psi.") + c.name).c_str(), c.range)) << c.name;
  }
  {  // zero adaptation rates are allowed
    CascadeParams<T> p;
    p.arsmc.axis[1].eta0 = p.arsmc.axis[1].eta1 = p.arsmc.axis[1].eta2 = T(0);
    EXPECT_TRUE(p.validate().ok());
  }
  CascadeParams<T> p;
  p.arsmc.e_dot_floor = T(0);
  EXPECT_TRUE(single_issue(p.validate(), "arsmc.e_dot_floor", "(0, inf)"));
  // standalone prefix
  ArsmcParams<T> a;
  a.axis[1].alpha = T(3);
  EXPECT_TRUE(single_issue(a.validate(), "arsmc.theta.alpha", "(1, 2)"));
}

TYPED_TEST(ValidationTest, AsmcFields) {
  using T = TypeParam;
  {
    CascadeParams<T> p;
    p.asmc.c1 = T(-6);
    EXPECT_TRUE(single_issue(p.validate(), "asmc.c1", "(0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.asmc.r[2] = T(0);
    EXPECT_TRUE(single_issue(p.validate(), "asmc.r[2]", "(0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.asmc.beta1[0] = T(-0.5);
    EXPECT_TRUE(single_issue(p.validate(), "asmc.beta1[0]", "[0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.asmc.beta2[1] = nan<T>();
    EXPECT_TRUE(single_issue(p.validate(), "asmc.beta2[1]", "[0, inf)"));
  }
  {  // m_hat0 < 0 is no mass (0 is "the model's mass", the default)
    CascadeParams<T> p;
    p.asmc.m_hat0 = T(-1);
    const ValidationReport r = p.validate();
    ASSERT_GE(r.size(), 1u) << dump(r);
    for (std::size_t i = 0; i < r.size(); ++i) EXPECT_STREQ(r[i].field, "asmc.m_hat0") << dump(r);
    EXPECT_STREQ(r[0].range, "[0, inf) (0: model.mass)");
  }
  {  // an m_hat0 outside the bounds relative to the vehicle (0.05 m .. 50 m) names m_hat0
    CascadeParams<T> p;
    p.asmc.m_hat0 = T(150);
    EXPECT_TRUE(single_issue(p.validate(), "asmc.m_hat0", "[m_hat_min, m_hat_max] (0: model.mass)"));
  }
  {
    CascadeParams<T> p;
    p.asmc.delta_hat0[1] = quavctl_test::inf<T>();
    EXPECT_TRUE(single_issue(p.validate(), "asmc.delta_hat0[1]", "finite"));
  }
  {  // negative initial disturbance estimates are fine
    CascadeParams<T> p;
    p.asmc.delta_hat0 << T(-1), T(0.5), T(-3);
    EXPECT_TRUE(p.validate().ok());
  }
}

TYPED_TEST(ValidationTest, VehicleFields) {
  using T = TypeParam;
  {
    VehicleParams<T> v;
    v.mass = T(0);
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.mass", "(0, inf)"));
    v.mass = T(-2);
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.mass", "(0, inf)"));
    CascadeParams<T> p;
    p.model.mass = T(0);
    EXPECT_TRUE(single_issue(p.validate(), "model.mass", "(0, inf)"));
  }
  {
    VehicleParams<T> v;
    v.inertia[1] = T(-4e-3);
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.inertia[1]", "(0, inf)"));
  }
  {
    VehicleParams<T> v;
    v.arm_length = nan<T>();
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.arm_length", "(0, inf)"));
  }
  {
    VehicleParams<T> v;
    v.trans_drag[2] = T(-1e-4);
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.trans_drag[2]", "[0, inf)"));
  }
  {
    VehicleParams<T> v;
    v.rot_drag[0] = T(-1e-4);
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.rot_drag[0]", "[0, inf)"));
  }
  {
    VehicleParams<T> v;
    v.gravity = T(0);
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.gravity", "(0, inf)"));
  }
  for (T bad : {T(0), T(0.5), T(-2), nan<T>()}) {
    VehicleParams<T> v;
    v.rot_drag_sign = bad;
    EXPECT_TRUE(single_issue(v.validate(), "vehicle.rot_drag_sign", "{-1, +1}")) << bad;
  }
  VehicleParams<T> v;
  v.rot_drag_sign = T(1);  // the printed sign is a valid choice
  EXPECT_TRUE(v.validate().ok());
  v.trans_drag.setZero();
  v.rot_drag.setZero();
  EXPECT_TRUE(v.validate().ok()) << "zero drag is allowed";
}

TYPED_TEST(ValidationTest, OtherStructs) {
  using T = TypeParam;
  {
    CascadeParams<T> p;
    p.td.eps = T(0);
    EXPECT_TRUE(single_issue(p.validate(), "td.eps", "(0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.uz_min = T(-0.1);
    EXPECT_TRUE(single_issue(p.validate(), "uz_min", "[0, inf) (0: 0.05 model.mass)"));
  }
  {
    CascadeParams<T> p;
    p.dt_max = T(0);
    EXPECT_TRUE(single_issue(p.validate(), "dt_max", "(0, inf)"));
  }
  for (T bad : {T(-0.1), T(1.5), nan<T>()}) {
    CascadeParams<T> p;
    p.windup_scale = bad;
    EXPECT_TRUE(single_issue(p.validate(), "windup_scale", "[0, 1]")) << bad;
  }
  {
    CascadeParams<T> p;
    p.attitude_law = static_cast<AttitudeLaw>(3);
    EXPECT_TRUE(single_issue(p.validate(), "attitude_law", "{0 arsmc, 1 smc, 2 bsmc}"));
  }
  {
    CascadeParams<T> p;
    p.smc.c[0] = T(0);
    EXPECT_TRUE(single_issue(p.validate(), "smc.c[0]", "(0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.smc.k[2] = T(-1);
    EXPECT_TRUE(single_issue(p.validate(), "smc.k[2]", "(0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.smc.eta[1] = T(-1);
    EXPECT_TRUE(single_issue(p.validate(), "smc.eta[1]", "[0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.bsmc.c1[1] = nan<T>();
    EXPECT_TRUE(single_issue(p.validate(), "bsmc.c1[1]", "(0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.bsmc.c2[0] = T(0);
    EXPECT_TRUE(single_issue(p.validate(), "bsmc.c2[0]", "(0, inf)"));
  }
  {
    CascadeParams<T> p;
    p.bsmc.eta[2] = T(-0.5);
    EXPECT_TRUE(single_issue(p.validate(), "bsmc.eta[2]", "[0, inf)"));
  }
}

TYPED_TEST(ValidationTest, AllViolationsReported) {
  using T = TypeParam;
  CascadeParams<T> p;
  p.model.mass = T(-1);
  p.model.rot_drag_sign = T(0);
  p.asmc.c1 = T(0);
  p.asmc.r[0] = T(-1);
  p.arsmc.axis[0].alpha = T(2.5);
  p.arsmc.axis[1].beta = T(1.5);
  p.arsmc.axis[2].nu = nan<T>();
  p.arsmc.axis[2].k1 = T(-1);
  p.td.eps = T(0);
  p.uz_min = T(-1);
  p.smc.eta[0] = T(-1);
  p.bsmc.c1[2] = T(0);
  const ValidationReport r = p.validate();
  // twelve violations, in the order validate_into visits them; a report stores kCapacity (10)
  // and counts the rest, so the last two are counted, not named
  static_assert(ValidationReport::kCapacity == 10, "the expectations below assume 10 stored issues");
  EXPECT_EQ(r.size(), 10u) << dump(r);
  EXPECT_EQ(r.dropped(), 2u);
  EXPECT_FALSE(r.ok());
  const char* expected[] = {"model.mass",      "model.rot_drag_sign", "asmc.c1",      "asmc.r[0]",
                            "arsmc.phi.alpha", "arsmc.theta.beta",    "arsmc.psi.k1", "arsmc.psi.nu",
                            "smc.eta[0]",      "bsmc.c1[2]"};
  for (std::size_t i = 0; i < 10; ++i) EXPECT_STREQ(r[i].field, expected[i]) << dump(r);
  EXPECT_LT(find(r, "td.eps"), 0);  // the 11th and 12th: dropped
  EXPECT_LT(find(r, "uz_min"), 0);
  EXPECT_STREQ(r[find(r, "arsmc.theta.beta")].range, "(0, 1)");
  EXPECT_EQ(r[find(r, "asmc.r[0]")].value, -1.0);
}

TYPED_TEST(ValidationTest, SetParamsRejectsAndKeepsOld) {
  using T = TypeParam;
  {  // cascade
    CascadeController<T> c;
    CascadeParams<T> good;
    good.asmc.c1 = T(3);
    ASSERT_TRUE(c.set_params(good).ok());
    CascadeParams<T> bad = good;
    bad.asmc.c1 = T(7);
    bad.arsmc.axis[0].alpha = T(2.5);
    const ValidationReport r = c.set_params(bad);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(find(r, "arsmc.phi.alpha"), 0);
    EXPECT_EQ(c.params().asmc.c1, T(3));
    EXPECT_EQ(c.params().arsmc.axis[0].alpha, T(1.4));
  }
  {  // plant
    Plant<T> plant;
    VehicleParams<T> v;
    v.mass = T(1.5);
    ASSERT_TRUE(plant.set_params(v).ok());
    v.mass = T(0);
    v.inertia[0] = T(0.01);
    EXPECT_FALSE(plant.set_params(v).ok());
    EXPECT_EQ(plant.params().mass, T(1.5));
    EXPECT_EQ(plant.params().inertia[0], T(4e-3));
  }
  {  // TD
    TrackingDifferentiator<T> td;
    TdParams<T> p;
    p.eps = T(-0.04);
    EXPECT_TRUE(single_issue(td.set_params(p), "td.eps", "(0, inf)"));
    EXPECT_EQ(td.params().eps, T(0.04));
  }
  {  // ASMC: a bad model rejects the gains too
    PositionAsmc<T> a;
    AsmcParams<T> p;
    p.c1 = T(9);
    VehicleParams<T> v;
    v.gravity = T(-9.8);
    EXPECT_TRUE(single_issue(a.set_params(p, v), "vehicle.gravity", "(0, inf)"));
    EXPECT_EQ(a.params().c1, T(6));
  }
  {  // ARSMC
    AttitudeArsmc<T> a;
    ArsmcParams<T> p;
    p.axis[2].lam = T(0);
    p.axis[0].k1 = T(2);
    EXPECT_TRUE(single_issue(a.set_params(p), "arsmc.psi.lam", "(0, inf)"));
    EXPECT_EQ(a.params().axis[0].k1, T(0.5));
    EXPECT_EQ(a.params().axis[2].lam, T(0.9));
  }
  {  // SMC, BSMC
    AttitudeSmc<T> s;
    SmcParams<T> sp;
    sp.c[1] = T(-4);
    EXPECT_FALSE(s.set_params(sp).ok());
    EXPECT_EQ(s.params().c[1], T(4));
    AttitudeBsmc<T> b;
    BsmcParams<T> bp;
    bp.c2[1] = T(-3);
    EXPECT_FALSE(b.set_params(bp).ok());
    EXPECT_EQ(b.params().c2[1], T(3));
  }
}

// The hover thrust m_hat g of the safe output must stay finite for every m_hat the projection
// allows: an m_hat_max with m_hat_max g = inf is an issue naming asmc.m_hat_max (the fuzzer
// found U1 = inf with m_hat0 = m_hat_max = 1e308 and a zero state).
TYPED_TEST(ValidationTest, MassBoundKeepsTheHoverThrustFinite) {
  using T = TypeParam;
  CascadeParams<T> p;
  p.asmc.m_hat_max = std::numeric_limits<T>::max() / T(2);
  EXPECT_TRUE(single_issue(p.validate(), "asmc.m_hat_max", "(m_hat_min, inf) with m_hat_max * model.gravity finite"));
  PositionAsmc<T> asmc;
  EXPECT_FALSE(asmc.set_params(p.asmc, p.model).ok());
  CascadeController<T> c;
  EXPECT_FALSE(c.set_params(p).ok());
  p.asmc.m_hat_max = std::numeric_limits<T>::max() / T(20);  // m_hat_max g is finite: valid
  EXPECT_TRUE(p.validate().ok()) << dump(p.validate());
}

// GIVEN the default parameters WHEN the vehicle is a 30 g or a 30 kg quad THEN they validate:
// m_hat0 and the estimate bounds and the U_z floor follow the vehicle's mass; with the paper's
// 2 kg vehicle they are exactly the old absolute defaults.
TYPED_TEST(ValidationTest, DefaultsFollowTheVehicleMass) {
  using T = TypeParam;
  for (T mass : {T(0.03), T(2), T(30)}) {
    CascadeParams<T> p;
    p.model.mass = mass;
    EXPECT_TRUE(p.validate().ok()) << double(mass);
    const CascadeParams<T> v = p.resolved();
    EXPECT_EQ(v.asmc.m_hat0, mass);
    EXPECT_EQ(v.asmc.m_hat_min, T(0.05) * mass);
    EXPECT_EQ(v.asmc.m_hat_max, T(50) * mass);
    EXPECT_TRUE(v.asmc.delta_hat_max == (Eigen::Matrix<T, 3, 1>::Constant(T(500) * mass)));
    EXPECT_EQ(v.uz_min, T(0.05) * mass);
    CascadeController<T> c;
    ASSERT_TRUE(c.set_params(p).ok());
    EXPECT_EQ(c.m_hat(), mass);
    EXPECT_EQ(c.params().asmc.m_hat0, mass);  // params() reports what is in use
  }
  const CascadeParams<T> paper = CascadeParams<T>{}.resolved();
  EXPECT_EQ(paper.asmc.m_hat0, T(2));
  EXPECT_EQ(paper.asmc.m_hat_min, T(0.1));
  EXPECT_EQ(paper.asmc.m_hat_max, T(100));
  EXPECT_EQ(paper.asmc.delta_hat_max[0], T(1000));
  EXPECT_EQ(paper.uz_min, T(0.1));
  // an explicit value is kept
  CascadeParams<T> p;
  p.asmc.m_hat0 = T(1.7);
  p.uz_min = T(0.3);
  EXPECT_EQ(p.resolved().asmc.m_hat0, T(1.7));
  EXPECT_EQ(p.resolved().uz_min, T(0.3));
}
