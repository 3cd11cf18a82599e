// A flight build: compiled WITHOUT QUAVCTL_PRINTED_FORMS (tests/cpp/CMakeLists.txt), as
// firmware is (issue 11, item 5). The paper's printed forms are not compiled: selecting
// one is a validation error naming the field, set_params keeps the old parameters, and
// the consistent laws give the golden replay's recorded outputs.
#include <quavctl/quavctl.hpp>

#include <cstring>

#include "golden_compare.hpp"
#include "test_common.hpp"

using namespace quavctl;

static_assert(!kPrintedFormsCompiled, "test_flight_build must be compiled without QUAVCTL_PRINTED_FORMS");
static_assert(!printed(true), "printed() is the constant false in a flight build");

namespace {

int find(const ValidationReport& r, const char* field) {
  for (std::size_t i = 0; i < r.size(); ++i)
    if (std::strcmp(r[i].field, field) == 0) return int(i);
  return -1;
}

template <class T>
class FlightBuild : public ::testing::Test {};
QUAVCTL_TYPED_SUITE(FlightBuild);

TYPED_TEST(FlightBuild, EachPrintedFormIsAValidationErrorNamingTheField) {
  using T = TypeParam;
  bool PrintedForms::*fields[] = {&PrintedForms::td_eps_cubed,   &PrintedForms::ntsm_e_power,
                                  &PrintedForms::sigma0_stray_omega, &PrintedForms::eq18_drag_plus,
                                  &PrintedForms::eq19_plus_sign,  &PrintedForms::eq19_no_inertia,
                                  &PrintedForms::eq38_abs_s,      &PrintedForms::eq38_xy_swap,
                                  &PrintedForms::asmc_k_for_r,    &PrintedForms::eq3_measured_theta};
  const char* names[] = {"printed.td_eps_cubed", "printed.ntsm_e_power",   "printed.sigma0_stray_omega",
                         "printed.eq18_drag_plus", "printed.eq19_plus_sign", "printed.eq19_no_inertia",
                         "printed.eq38_abs_s",     "printed.eq38_xy_swap",   "printed.asmc_k_for_r",
                         "printed.eq3_measured_theta"};
  CascadeController<T> c;
  CascadeParams<T> good;
  good.td.eps = T(0.05);
  ASSERT_TRUE(c.set_params(good).ok());
  for (int i = 0; i < 10; ++i) {
    CascadeParams<T> p = good;
    p.td.eps = T(0.07);
    p.printed.*fields[i] = true;
    const ValidationReport r = c.set_params(p);
    ASSERT_EQ(r.size(), 1u) << names[i];
    EXPECT_STREQ(r[0].field, names[i]);
    EXPECT_STREQ(r[0].range, "false (build without QUAVCTL_PRINTED_FORMS)");
    EXPECT_EQ(c.params().td.eps, T(0.05)) << "rejected parameters were applied";
  }
  // all at once: ten issues, one per field
  CascadeParams<T> all = good;
  all.printed = PrintedForms::all_as_printed();
  const ValidationReport r = all.validate();
  EXPECT_EQ(r.size(), 10u);
  for (const char* n : names) EXPECT_GE(find(r, n), 0) << n;
}

TYPED_TEST(FlightBuild, ComponentsRejectPrintedFormsToo) {
  using T = TypeParam;
  PrintedForms f;
  f.td_eps_cubed = true;
  TrackingDifferentiator<T> td;
  const ValidationReport rt = td.set_params(TdParams<T>{}, f);
  ASSERT_EQ(rt.size(), 1u);
  EXPECT_STREQ(rt[0].field, "printed.td_eps_cubed");
  PrintedForms g;
  g.ntsm_e_power = true;
  AttitudeArsmc<T> arsmc;
  const ValidationReport ra = arsmc.set_params(ArsmcParams<T>{}, VehicleParams<T>{}, g);
  ASSERT_EQ(ra.size(), 1u);
  EXPECT_STREQ(ra[0].field, "printed.ntsm_e_power");
  PrintedForms h;
  h.eq38_abs_s = true;
  PositionAsmc<T> asmc;
  const ValidationReport rp = asmc.set_params(AsmcParams<T>{}, VehicleParams<T>{}, h);
  ASSERT_EQ(rp.size(), 1u);
  EXPECT_STREQ(rp[0].field, "printed.eq38_abs_s");
  // the free eq. (3) ignores the printed switch: the consistent form, cos(theta_d)
  const DesiredAttitude<T> a = desired_attitude(T(3), T(-2), T(19.6), T(0.2), T(0.7), T(0.1), true);
  const DesiredAttitude<T> b = desired_attitude(T(3), T(-2), T(19.6), T(0.2), T(0.7), T(0.1), false);
  EXPECT_EQ(a.phi_d, b.phi_d);
}

TYPED_TEST(FlightBuild, GoldenReplayMatchesWithoutThePrintedForms) {
  golden::expect_every_flight_matches<TypeParam>(QUAVCTL_GOLDEN_DIR);
}

}  // namespace
