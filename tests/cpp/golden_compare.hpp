// The golden-replay comparison (golden_replay.hpp), shared by test_golden_replay (a build
// with the printed forms) and test_flight_build (without): see test_golden_replay.cpp.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "golden_replay.hpp"

namespace golden {

constexpr int kFlagIdx[] = {4, 27, 32, 69};  // cascade, position, command, attitude flags (golden::flatten)

inline bool is_flag(int j) { return std::find(std::begin(kFlagIdx), std::end(kFlagIdx), j) != std::end(kFlagIdx); }

/// Replays every recorded flight in T and compares (double 1e-12, float 1e-5 relative).
template <class T>
void expect_every_flight_matches(const char* dir) {
  const double tol = std::is_same<T, float>::value ? 1e-5 : 1e-12;
  for (const golden::Flight& f : golden::kFlights) {
    SCOPED_TRACE(f.name);
    golden::Recording rec;
    ASSERT_TRUE(golden::read(golden::path(dir, f), rec)) << golden::path(dir, f);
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

}  // namespace golden
