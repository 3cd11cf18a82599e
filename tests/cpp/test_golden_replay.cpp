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

#include "golden_compare.hpp"
#include "test_common.hpp"

namespace {

template <class T>
class GoldenReplay : public ::testing::Test {};
TYPED_TEST_SUITE(GoldenReplay, quavctl_test::Scalars, quavctl_test::ScalarNames);

TYPED_TEST(GoldenReplay, EveryFlightMatchesTheRecording) { golden::expect_every_flight_matches<TypeParam>(QUAVCTL_GOLDEN_DIR); }

}  // namespace
