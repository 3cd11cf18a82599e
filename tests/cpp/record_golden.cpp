// Records the golden replay data of golden_replay.hpp into a directory (tests/data):
//   bash scripts/record_golden.sh <commit>   (builds this file against <commit>'s headers)
//   build/tests/cpp/record_golden tests/data  (against the working tree's headers)
// Run by hand, only when a change of results is intended and understood (then say so in
// the commit); test_golden_replay reads what this writes.
#include <cstdio>
#include <limits>

#include "golden_replay.hpp"

namespace {

using namespace quavctl;

struct Window {
  double t0, length;
};
constexpr Window kWindows[] = {{0.0, 0.2}, {9.95, 0.15}, {19.95, 0.05}};

golden::Input quantize(const Plantd::State& x, const Referenced& r, double dt) {
  golden::Input in;
  for (int i = 0; i < 12; ++i) in.v[i] = float(x[i]);
  for (int i = 0; i < 3; ++i) {
    in.v[12 + i] = float(r.p[i]);
    in.v[15 + i] = float(r.v[i]);
    in.v[18 + i] = float(r.a[i]);
  }
  in.v[21] = float(r.psi);
  in.v[22] = float(r.psi_dot);
  in.v[23] = float(r.psi_ddot);
  in.v[24] = float(dt);
  return in;
}

/// Fault inputs at fixed positions of the replay: each is one step long.
void inject(std::vector<golden::Input>& in) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::size_t at = 120;  // inside the take-off window
  in[at].v[0] = nan;                 // position
  in[at + 1].v[11] = inf;            // yaw rate
  in[at + 2].v[23] = nan;            // reference psi_ddot
  in[at + 3].v[24] = 0.0f;           // dt = 0
  in[at + 4].v[24] = -1e-3f;         // dt < 0
  in[at + 5].v[24] = 0.5f;           // dt > dt_max
  in[at + 6].v[3] = 3e38f;           // velocity that overflows the laws in float
  in[at + 7].v[9] = 1e30f;           // roll rate that overflows the attitude law
  in[at + 8].v[0] = 1e30f;           // position far off
}

golden::Recording record(const golden::Flight& f) {
  const CascadeParamsd cp = golden::params<double>(f);
  sim::Trajectory<double> traj = f.paper_case == 1   ? sim::Trajectory<double>::case1()
                                 : f.paper_case == 2 ? sim::Trajectory<double>::case2()
                                                     : sim::Trajectory<double>::case3();
  sim::MassProfile<double> mass = f.paper_case == 1   ? sim::MassProfile<double>::case1()
                                  : f.paper_case == 2 ? sim::MassProfile<double>::case2()
                                                      : sim::MassProfile<double>::case3();
  const sim::Disturbance<double> dist = sim::Disturbance<double>::sines();
  Plantd plant;
  CascadeControllerd ctl;
  ctl.set_params(cp);
  const double dt = 1e-4, dtc = 1e-3;
  const int every = 10;
  Plantd::State x = Plantd::State::Zero();
  x.segment<3>(idx::pos) = traj(0).p;
  Plantd::Input u = Plantd::Input::Zero();
  golden::Recording rec;
  const long n_end = long(std::lround((kWindows[2].t0 + kWindows[2].length) / dt));
  for (long k = 0; k < n_end; ++k) {
    const double t = double(k) * dt;
    if (k % every == 0) {
      const Referenced r = traj(t);
      const golden::Input in = quantize(x, r, dtc);
      Plantd::State xq;
      Referenced rq;
      double dq;
      golden::unpack(in, xq, rq, dq);
      u = ctl.step(xq, rq, dq).u;  // the flight flies on the quantized inputs too
      for (const Window& w : kWindows)
        if (t >= w.t0 - 1e-9 && t < w.t0 + w.length - 1e-9) rec.inputs.push_back(in);
    }
    x = plant.rk4_step(x, u, t, dt, [&](double tt, double& m, Plantd::Disturbance& d) {
      m = mass(tt);
      d = dist(tt);
    });
  }
  if (f.inject_faults) inject(rec.inputs);
  rec.d = golden::replay<double>(f, rec.inputs);
  rec.f = golden::replay<float>(f, rec.inputs);
  return rec;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: record_golden DIR\n");
    return 2;
  }
  for (const golden::Flight& f : golden::kFlights) {
    const golden::Recording rec = record(f);
    std::uint32_t flags_d = 0, flags_f = 0;
    std::size_t faults = 0;
    for (std::size_t k = 0; k < rec.inputs.size(); ++k) {
      flags_d |= std::uint32_t(rec.d.y[k][4]);
      flags_f |= std::uint32_t(rec.f.y[k][4]);
      faults += (std::uint32_t(rec.d.y[k][4]) & flag::kFaultMask) != 0;
    }
    const std::string file = golden::path(argv[1], f);
    if (!golden::write(file, rec)) {
      std::fprintf(stderr, "cannot write %s\n", file.c_str());
      return 1;
    }
    std::printf("%-26s %zu steps, flags seen 0x%05x (double) 0x%05x (float), %zu fault steps -> %s\n", f.name,
                rec.inputs.size(), flags_d, flags_f, faults, file.c_str());
  }
  return 0;
}
