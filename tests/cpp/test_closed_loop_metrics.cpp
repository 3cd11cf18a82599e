// Closed-loop metrics of the math policy in this build (fast_pow.hpp): six 30 s flights
// (plant step 1e-4 s) reduced by the study harness's SummaryReducer (sim/flight_summary.hpp)
// and compared with tests/data/closed_loop_metrics.txt at 1e-3 relative, the tolerance of
// tests/python/test_golden_metrics.py (5 % for the torque-reversal counts, which count
// switching events), in C++ and in the default run:
//   case 1, 2, 3 with Table 2's gains on eq. (4) at 1 kHz;
//   case 1 with the shipped tuned preset (paper-vehicle-tuned.toml, values copied below) on
//   the rigid body with 20 ms of rotor lag at 1000, 500 and 250 Hz: there the paper's claims
//   must hold too (docs/rigid-body.md: after 5 s outside the payload-step windows, position
//   <= 0.02 m, attitude <= 0.03 deg, mass <= 0.08 kg; <= 150 torque reversals a second).
// The file is recorded from the exact policy (the default build):
//   QUAVCTL_RECORD_METRICS=tests/data/closed_loop_metrics.txt build/tests/cpp/quavctl_tests_sim
//     --gtest_filter='ClosedLoopMetrics.*'
// quavctl_tests_sim runs this file in the exact policy, quavctl_tests_fast in the fast one.
#include <quavctl/sim/flight_summary.hpp>
#include <quavctl/sim/simulator.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace quavctl;
using namespace quavctl::sim;

namespace {

CascadeParams<double> tuned_lag_preset() {  // python/quav_harness/scenario/presets/paper-vehicle-tuned.toml
  CascadeParams<double> p;
  p.actuator.enabled = true;
  p.actuator.u1_min = 0.0;
  p.actuator.u1_max = 39.2;
  p.actuator.torque_max << 1.0, 1.0, 0.3;
  p.actuator.tilt_max = 1.0;
  p.asmc.scale_rates_by_mass = true;
  p.asmc.c1 = 9.352864772553398;
  p.asmc.r << 1.8455088043428614, 1.8455088043428614, 0.480710546010805;
  p.asmc.beta1 << 2.5999923728679013, 2.5999923728679013, 0.12867696742287113;
  p.asmc.beta2 << 3.2328706404509315, 3.2328706404509315, 3.2328706404509315;
  p.td.eps = 0.06025037338074514;
  p.arsmc.e_dot_floor = 0.000931679327051335;
  p.arsmc.sigma_max = 1.0;
  // positional: lambda, alpha, beta, omega, k1, k2, nu, eta0, eta1, eta2
  const ArsmcAxisParams<double> rp{0.706609876824331,  1.3177038631401905, 0.7348065805653581, 0.4811545452223754,
                                   153.9928813161076,  0.6510581985874684, 0.8425756889849634, 0.5508761116999331,
                                   0.06260547251530074, 0.11030372496966438};
  const ArsmcAxisParams<double> yaw{0.3759695026445023, 1.126123967805187, 0.6856761439499888, 3.558082671435056,
                                    29.46090751973844,  5.665412943609841, 0.8000433837103262, 0.011164112364232537,
                                    0.2562269058869741, 5.516655567242367};
  p.arsmc.axis[0] = rp;
  p.arsmc.axis[1] = rp;
  p.arsmc.axis[2] = yaw;
  return p;
}

struct MetricFlight {
  std::string name;
  SimConfig<double> cfg;
  bool claims;  ///< the paper's case-1 claims must hold
};

std::vector<MetricFlight> metric_flights() {
  std::vector<MetricFlight> f;
  for (int c = 1; c <= 3; ++c) {
    SimConfig<double> cfg;
    cfg.trajectory = c == 1 ? Trajectory<double>::case1() : c == 2 ? Trajectory<double>::case2() : Trajectory<double>::case3();
    cfg.mass = c == 1 ? MassProfile<double>::case1() : c == 2 ? MassProfile<double>::case2() : MassProfile<double>::case3();
    cfg.control_every = 10;
    f.push_back({"case" + std::to_string(c) + "_table2_eq4_1000hz", cfg, false});
  }
  for (int every : {10, 20, 40}) {
    SimConfig<double> cfg;
    cfg.controller = tuned_lag_preset();
    cfg.plant_model = PlantModel::kRigidBody;
    cfg.rigid_body.motor_tau = 0.02;
    cfg.control_every = every;
    f.push_back({"case1_tuned_lag20ms_" + std::to_string(10000 / every) + "hz", cfg, true});
  }
  return f;
}

/// The compared numbers of a summary (angles in degrees).
std::map<std::string, double> summary_metrics(const FlightSummary<double>& s) {
  std::map<std::string, double> m;
  const double deg = 180.0 / M_PI;
  const char* ax[3] = {"x", "y", "z"};
  const char* an[3] = {"phi", "theta", "psi"};
  for (int i = 0; i < 3; ++i) {
    m[std::string("pos_quiet_") + ax[i]] = s.max_abs_pos_err_quiet[i];
    m[std::string("rms_pos_after_settle_") + ax[i]] = s.rms_pos_err_after_settle[i];
    m[std::string("att_quiet_deg_") + an[i]] = s.max_abs_att_err_quiet[i] * deg;
    m[std::string("peak_torque_late_") + an[i]] = s.peak_abs_torque_late[i];
    m[std::string("chatter_reversals_") + an[i]] = double(s.chatter_reversals[i]);
  }
  m["mass_quiet"] = s.max_abs_mass_err_quiet;
  m["err_norm_after_settle"] = s.max_err_norm_after_settle;
  m["final_err_norm"] = s.final_err_norm;
  m["max_u1"] = s.max_u1;
  for (int k = 0; k < s.n_steps; ++k) m["drop_ez_" + std::to_string(k)] = s.step_max_abs_ez[k];
  return m;
}

FlightSummary<double> fly_for_metrics(const SimConfig<double>& cfg) {
  Simulator<double> sim;
  EXPECT_TRUE(sim.configure(cfg).ok());
  SummaryReducer<double> red;
  red.reset();
  SimResult<double> res;
  sim.run_rows(res, red);
  EXPECT_FALSE(res.diverged) << res.divergence_reason;
  EXPECT_EQ(res.fault_steps, 0u);
  return red.summary();
}

}  // namespace

TEST(ClosedLoopMetrics, MatchTheExactPolicyWithin1e3AndCase1ClaimsHoldWithLag) {
  const char* record = std::getenv("QUAVCTL_RECORD_METRICS");
  std::map<std::string, double> want;
  if (!record) {
    std::ifstream in(QUAVCTL_GOLDEN_DIR "/closed_loop_metrics.txt");
    ASSERT_TRUE(in.good()) << QUAVCTL_GOLDEN_DIR "/closed_loop_metrics.txt";
    std::string key;
    double v;
    while (in >> key >> v) want[key] = v;
    ASSERT_FALSE(want.empty());
  }
  std::ostringstream out;
  out.precision(17);
  std::size_t compared = 0;
  for (const MetricFlight& f : metric_flights()) {
    SCOPED_TRACE(f.name);
    const FlightSummary<double> s = fly_for_metrics(f.cfg);
    const std::map<std::string, double> got = summary_metrics(s);
    for (const auto& kv : got) {
      const std::string key = f.name + "." + kv.first;
      out << key << " " << kv.second << "\n";
      if (record) continue;
      const auto it = want.find(key);
      if (it == want.end()) {
        ADD_FAILURE() << key << " is not in the recording";
        continue;
      }
      ++compared;
      // chatter counts sign reversals of the switching torques' increments: a count of
      // events at the switching threshold, not a continuous figure (fast policy: up to 3.1 %)
      const double rel = kv.first.rfind("chatter_", 0) == 0 ? 5e-2 : 1e-3;
      EXPECT_LE(std::abs(kv.second - it->second), rel * std::abs(it->second) + 1e-12)
          << key << ": " << kv.second << " against " << it->second;
    }
    if (f.claims) {
      const double pos = std::max({s.max_abs_pos_err_quiet[0], s.max_abs_pos_err_quiet[1], s.max_abs_pos_err_quiet[2]});
      const double att = std::max({s.max_abs_att_err_quiet[0], s.max_abs_att_err_quiet[1], s.max_abs_att_err_quiet[2]}) *
                         180.0 / M_PI;
      ::testing::Test::RecordProperty(f.name, std::to_string(pos) + " m " + std::to_string(att) + " deg " +
                                                  std::to_string(s.max_abs_mass_err_quiet) + " kg");
      EXPECT_LE(pos, 0.02);
      EXPECT_LE(att, 0.03);
      EXPECT_LE(s.max_abs_mass_err_quiet, 0.08);
      // the tuning's constraint (objectives/motor-lag-claims.toml): <= 150 torque reversals a second
      for (int i = 0; i < 3; ++i) EXPECT_LE(double(s.chatter_reversals[i]) / s.torque_span_s, 150.0) << "axis " << i;
    }
  }
  if (record) {
    std::ofstream o(record);
    o << out.str();
    ASSERT_TRUE(o.good()) << record;
  } else {
    EXPECT_EQ(compared, want.size());
  }
}
