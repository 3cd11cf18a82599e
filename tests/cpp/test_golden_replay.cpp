// Golden replay (golden_replay.hpp): the recorded controller inputs of seven flights
// (paper cases 1-3 with the Table 2 gains and with the tuned preset, limits and mixer on;
// TDs on position and yaw; injected faults) go through CascadeController::step open loop;
// every U1..U4 and flags value at every step, and every diagnostic of CascadeOutput at
// the stored steps, must match the stored values: double within 1e-12, float within 1e-5,
// relative to max(|stored|, the largest |value| of that field in the flight). The floor is
// the field's own scale because a value that crosses zero is a sum of terms of that
// scale (U2 = U_eq + U_sw, s = eps + omega sigma): reordering such a sum changes it by
// an ulp of the terms, 1e-7 of the scale in float, whatever the value. Flags are
// compared exactly. A faulted step returns finite U but may report non-finite diagnostics
// (the overflowing law's values); those must match exactly (inf == inf, NaN with NaN).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "golden_replay.hpp"
#include "test_common.hpp"

namespace {

constexpr int kFlagIdx[] = {4, 27, 32, 69};  // cascade, position, command, attitude flags (golden::flatten)

bool is_flag(int j) { return std::find(std::begin(kFlagIdx), std::end(kFlagIdx), j) != std::end(kFlagIdx); }

template <class T>
class GoldenReplay : public ::testing::Test {};
TYPED_TEST_SUITE(GoldenReplay, quavctl_test::Scalars, quavctl_test::ScalarNames);

TYPED_TEST(GoldenReplay, EveryFlightMatchesTheRecording) {
  using T = TypeParam;
  const double tol = std::is_same<T, float>::value ? 1e-5 : 1e-12;
  for (const golden::Flight& f : golden::kFlights) {
    SCOPED_TRACE(f.name);
    golden::Recording rec;
    ASSERT_TRUE(golden::read(golden::path(QUAVCTL_GOLDEN_DIR, f), rec)) << golden::path(QUAVCTL_GOLDEN_DIR, f);
    const golden::Outputs& want = std::is_same<T, float>::value ? rec.f : rec.d;
    const golden::Outputs got = golden::replay<T>(f, rec.inputs);
    ASSERT_EQ(got.y.size(), want.y.size());
    double scale[golden::kOut] = {};
    for (std::size_t k = 0; k < want.y.size(); ++k)
      for (int j = 0; j < golden::kOut; ++j)
        if (std::isfinite(want.y[k][j])) scale[j] = std::max(scale[j], std::abs(want.y[k][j]));
    std::size_t compared = 0, faults = 0;
    int failures = 0;
    for (std::size_t k = 0; k < want.y.size() && failures < 10; ++k) {
      faults += (std::uint32_t(want.y[k][4]) & quavctl::flag::kFaultMask) != 0;
      const int n = want.all[k] ? golden::kOut : golden::kHead;
      for (int j = 0; j < n; ++j) {
        const double a = got.y[k][j], b = want.y[k][j];
        ++compared;
        if (is_flag(j)) {
          if (a != b) {
            ADD_FAILURE() << "step " << k << " flags field " << j << ": got 0x" << std::hex << std::uint32_t(a)
                          << ", recorded 0x" << std::uint32_t(b);
            ++failures;
          }
          continue;
        }
        if (a == b || (std::isnan(a) && std::isnan(b))) continue;  // also the inf diagnostics of a fault step
        const double bound = tol * std::max(std::abs(b), scale[j]);
        if (!(std::abs(a - b) <= bound)) {
          ADD_FAILURE() << "step " << k << " field " << j << ": got " << a << ", recorded " << b << " (|diff| "
                        << std::abs(a - b) << " > " << bound << ")";
          ++failures;
        }
      }
    }
    EXPECT_GT(compared, want.y.size() * golden::kHead);
    if (f.inject_faults) {
      EXPECT_GE(faults, 6u) << "the fault path was not exercised";
    }
  }
}

}  // namespace
