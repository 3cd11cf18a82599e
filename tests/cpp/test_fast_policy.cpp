// The fast math policy (QUAVCTL_MATH_FAST, fast_pow.hpp) against the exact policy's
// recordings: built only into quavctl_tests_fast, which defines QUAVCTL_MATH_FAST.
// Sequence replay: the recorded controller inputs of every golden flight (golden_replay.hpp,
// recorded from the exact policy) replayed open loop through the fast cascade; every U1..U4
// at every step and every diagnostic at the stored steps within 1e-4 of max(|recorded|,
// the field's scale in the flight) (the exact policy: 1e-12 double, 1e-5 float); the fault,
// tilt and U_z-guard bits of the cascade flags exact. The switching bits (torque and thrust
// saturation, e_dot floor, motor saturation, adaptation clamp) may differ where the recorded
// quantity sits at its threshold; such steps are counted and must stay rare (<= 0.2 %).
// Float: the bound is also at least the field's float envelope, the largest |exact float -
// exact double| of the field in the same recording (the envelope of the embedded check):
// in the take-off transients float rounding alone moves the exact policy's torques by up to
// 1e-2 of their scale (and O(1) at a sliding-mode switch), so 1e-4 in float would ask the fast
// float to stay closer to the exact float than float rounding keeps the exact policy to itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "golden_compare.hpp"
#include "test_common.hpp"

static_assert(quavctl::kMathFast, "test_fast_policy.cpp is built with QUAVCTL_MATH_FAST");

namespace {

constexpr std::uint32_t kExactBits = quavctl::flag::kFaultMask | quavctl::flag::kTiltLimit | quavctl::flag::kUzGuard;

template <class T>
class FastPolicyReplay : public ::testing::Test {};
TYPED_TEST_SUITE(FastPolicyReplay, quavctl_test::Scalars, quavctl_test::ScalarNames);

TYPED_TEST(FastPolicyReplay, EveryFlightWithinToleranceOfTheExactRecording) {
  using T = TypeParam;
  const double tol = 1e-4;
  for (const golden::Flight& f : golden::kFlights) {
    SCOPED_TRACE(f.name);
    golden::Recording rec;
    ASSERT_TRUE(golden::read(golden::path(QUAVCTL_GOLDEN_DIR, f), rec)) << golden::path(QUAVCTL_GOLDEN_DIR, f);
    const golden::Outputs& want = std::is_same<T, float>::value ? rec.f : rec.d;
    const golden::Outputs got = golden::replay<T>(f, rec.inputs);
    ASSERT_EQ(got.y.size(), want.y.size());
    double scale[golden::kOut] = {}, envelope[golden::kOut] = {};
    for (std::size_t k = 0; k < want.y.size(); ++k)
      for (int j = 0; j < golden::kOut; ++j) {
        if (std::isfinite(want.y[k][j])) scale[j] = std::max(scale[j], std::abs(want.y[k][j]));
        const double df = rec.f.y[k][j] - rec.d.y[k][j];
        if (std::is_same<T, float>::value && std::isfinite(df) && (rec.d.all[k] || j < golden::kHead))
          envelope[j] = std::max(envelope[j], std::abs(df));
      }
    std::size_t switching = 0, faults = 0;
    double worst = 0;
    int failures = 0;
    for (std::size_t k = 0; k < want.y.size() && failures < 10; ++k) {
      const std::uint32_t fa = std::uint32_t(got.y[k][4]), fb = std::uint32_t(want.y[k][4]);
      faults += (fb & quavctl::flag::kFaultMask) != 0;
      if ((fa ^ fb) & kExactBits) {
        ADD_FAILURE() << "step " << k << ": flags 0x" << std::hex << fa << ", recorded 0x" << fb;
        ++failures;
      }
      switching += (fa ^ fb) != 0;
      const int n = want.all[k] ? golden::kOut : golden::kHead;
      for (int j = 0; j < n; ++j) {
        if (golden::is_flag(j)) continue;
        const double a = got.y[k][j], b = want.y[k][j];
        if (a == b || (std::isnan(a) && std::isnan(b))) continue;
        const double ref = std::max(std::abs(b), scale[j]);
        worst = std::max(worst, std::abs(a - b) / std::max(tol * ref, envelope[j]));
        if (!(std::abs(a - b) <= std::max(tol * ref, envelope[j]))) {
          ADD_FAILURE() << "step " << k << " field " << j << ": got " << a << ", recorded " << b << " (|diff| "
                        << std::abs(a - b) << " > " << std::max(tol * ref, envelope[j]) << ")";
          ++failures;
        }
      }
    }
    ::testing::Test::RecordProperty(f.name, "worst |diff| / bound " + std::to_string(worst) + ", switching " + std::to_string(switching));
    EXPECT_LE(double(switching), 0.002 * double(want.y.size())) << switching << " steps with a switching bit changed";
    if (f.inject_faults) {
      EXPECT_GE(faults, 6u) << "the fault path was not exercised";
    }
  }
}

}  // namespace
