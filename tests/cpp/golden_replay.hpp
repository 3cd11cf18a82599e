// Golden replay of the cascade: recorded flights whose controller inputs (state,
// reference, dt) and outputs (U1..U4 and every diagnostic of CascadeOutput) are stored
// in tests/data/golden_*.bin, so any change of the step's arithmetic that changes a
// result beyond rounding fails test_golden_replay.
//
// Recording (scripts/record_golden.sh <commit> [patch]: record_golden.cpp built against that
// commit's headers, run by hand, before an optimisation; the stored files were recorded
// from main 02ec375, the unoptimised step with TdParams::step_mean_accel, with
// tests/data/golden_patches/item6-phi_d-from-clamped-theta_d.patch applied (3a861c6); since
// then the cascade became the composition of split_rate.hpp's two tasks, which replays them
// unchanged):
//  1. a flight closed over the recording controller (paper case 1, 2 or 3; plant RK4 at 1e-4 s with the case's mass
//     profile and the `sines` disturbance; the cascade at 1 kHz with the actuator limits
//     and the motor mixer on) records the controller's inputs, rounded to float so the
//     float and double replays read the very same numbers, in three windows: the take-off
//     transient [0, 0.2 s) (torque and motor saturation), the first drop at 10 s and the
//     second at 20 s; some flights get fault inputs injected (NaN, inf, dt <= 0,
//     dt > dt_max, overflow);
//  2. the stored inputs are replayed OPEN LOOP, in sequence, through a fresh controller
//     in double and in float (closed-loop float runs drift chaotically; an open-loop
//     replay of fixed inputs does not), and every step's outputs are stored.
// The test repeats step 2 and compares. The windows follow each other without a reset,
// so the controller sees the state jump between windows as a disturbance.
//
// File layout (little-endian): "QGR1", u32 n_steps, u32 n_out (kOut), u32 diag_every;
// per step k: float in[kIn]; double y_d[kHead]; float y_f[kHead]; and when
// stores_all(k, flags, previous flags): double y_d[kOut - kHead]; float y_f[kOut - kHead].
// y = flatten(CascadeOutput): its first kHead entries (U1..U4, flags) are stored at every
// step, the rest every diag_every steps and at every step whose flags differ from the
// previous step's in a fault, thrust-saturation, tilt or U_z-guard bit.
#pragma once

#include <quavctl/quavctl.hpp>
#include <quavctl/sim/sim.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace golden {

using namespace quavctl;

constexpr int kIn = 25;    ///< 12 state, p, v, a, psi, psi_dot, psi_ddot, dt
constexpr int kHead = 5;   ///< U1..U4, flags
constexpr int kOut = 78;   ///< the whole of CascadeOutput, flattened
constexpr int kDiagEvery = 20;

enum class Gains { kTable2, kTuned };

struct Flight {
  const char* name;
  int paper_case;           ///< 1, 2, 3
  Gains gains;
  bool td_on_position;
  bool td_on_yaw;
  bool inject_faults;
};

inline const Flight kFlights[] = {
    {"case1_table2", 1, Gains::kTable2, false, false, false},
    {"case2_table2", 2, Gains::kTable2, false, false, false},
    {"case3_table2", 3, Gains::kTable2, false, false, false},
    {"case1_tuned", 1, Gains::kTuned, false, false, false},
    {"case2_tuned", 2, Gains::kTuned, false, false, false},
    {"case3_tuned", 3, Gains::kTuned, false, false, true},
    {"case2_table2_td_faults", 2, Gains::kTable2, true, true, true},
};

/// The controller of a flight: Table 2 (the defaults) or the tuned preset
/// (python/quav_harness/presets/paper-vehicle-tuned.toml, values copied), with the
/// preset's actuator limits and the default motor mixer on in both.
template <class T>
CascadeParams<T> params(const Flight& f) {
  CascadeParams<T> p;
  p.actuator.enabled = true;
  p.actuator.u1_min = T(0);
  p.actuator.u1_max = T(39.2);
  p.actuator.torque_max << T(1), T(1), T(0.3);
  p.actuator.tilt_max = T(1);
  p.mixer.enabled = true;
  p.td_on_position = f.td_on_position;
  p.td_on_yaw = f.td_on_yaw;
  // Recorded with sigma of (12) unbounded (the default until the default bound of 10, which
  // binds in the state jump between two windows of case 2)
  p.arsmc.sigma_max = T(0);
  if (f.gains == Gains::kTuned) {
    p.asmc.c1 = T(5.36147);
    p.asmc.r << T(2.51901), T(2.51901), T(2.62428);
    p.asmc.beta1 << T(80.4254), T(80.4254), T(0.0455756);
    p.asmc.beta2 << T(6.64592), T(6.64592), T(6.64592);
    p.td.eps = T(0.0260867);
    p.arsmc.e_dot_floor = T(0.000633785);
    // positional: lambda, alpha, beta, omega, k1, k2, nu, eta0, eta1, eta2
    const ArsmcAxisParams<T> rp{T(0.0462383), T(1.24217), T(0.841232), T(8.79593), T(94.1776),
                                T(2.10367),   T(0.666296), T(0.219194), T(9.49537), T(21.8858)};
    const ArsmcAxisParams<T> yaw{T(0.0359871), T(1.36013), T(0.717924), T(11.5615),  T(5.19208),
                                 T(62.2298),   T(0.944052), T(0.00357413), T(7.78003), T(0.0207728)};
    p.arsmc.axis[0] = rp;
    p.arsmc.axis[1] = rp;
    p.arsmc.axis[2] = yaw;
  }
  return p;
}

template <class T>
using StateOf = typename CascadeController<T>::State;

/// One stored controller input.
struct Input {
  float v[kIn];
};

template <class T>
void unpack(const Input& in, StateOf<T>& x, Reference<T>& r, T& dt) {
  for (int i = 0; i < 12; ++i) x[i] = T(in.v[i]);
  for (int i = 0; i < 3; ++i) {
    r.p[i] = T(in.v[12 + i]);
    r.v[i] = T(in.v[15 + i]);
    r.a[i] = T(in.v[18 + i]);
  }
  r.psi = T(in.v[21]);
  r.psi_dot = T(in.v[22]);
  r.psi_ddot = T(in.v[23]);
  dt = T(in.v[24]);
}

/// Every field of CascadeOutput, in a fixed order (U and flags first).
template <class T>
void flatten(const CascadeOutput<T>& o, double (&y)[kOut]) {
  int n = 0;
  auto put = [&](T v) { y[n++] = double(v); };
  auto put3 = [&](const Eigen::Matrix<T, 3, 1>& v) {
    for (int i = 0; i < 3; ++i) put(v[i]);
  };
  for (int i = 0; i < 4; ++i) put(o.u[i]);
  y[n++] = double(o.flags);
  put3(o.position_ref.p);
  put3(o.position_ref.v);
  put3(o.position_ref.a);
  put3(o.position.force);
  put3(o.position.s);
  put3(o.position.ubar);
  put(o.position.m_hat);
  put3(o.position.delta_hat);
  y[n++] = double(o.position.flags);
  put(o.command.phi_d);
  put(o.command.theta_d);
  put(o.command.u1);
  put(o.command.uz);
  y[n++] = double(o.command.flags);
  put3(o.attitude_ref.angle);
  put3(o.attitude_ref.rate);
  put3(o.attitude_ref.accel);
  put3(o.attitude.torque);
  put3(o.attitude.e);
  put3(o.attitude.e_dot);
  put3(o.attitude.eps);
  put3(o.attitude.s);
  put3(o.attitude.sigma);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) put(o.attitude.b_hat(i, j));
  y[n++] = double(o.attitude.flags);
  for (int i = 0; i < 4; ++i) put(o.u_unlimited[i]);
  for (int i = 0; i < 4; ++i) put(o.motor_thrust[i]);
}

/// Steps whose whole output is stored: every kDiagEvery-th, and every step where a fault,
/// thrust-saturation, tilt or U_z-guard flag changes (the torque-saturation and e_dot floor
/// flags chatter and would store nearly every step; U and flags are compared at every step).
inline bool stores_all(std::size_t k, double flags, double prev_flags) {
  constexpr std::uint32_t events = flag::kFaultMask | flag::kSatU1 | flag::kTiltLimit | flag::kUzGuard;
  return k % kDiagEvery == 0 || prev_flags < 0 ||
         ((std::uint32_t(flags) ^ std::uint32_t(prev_flags)) & events) != 0;
}

/// Outputs of one replay in one scalar; `all` is false where only the head is stored.
struct Outputs {
  std::vector<std::vector<double>> y;
  std::vector<bool> all;
};

/// Replays the inputs open loop through a fresh controller with the flight's parameters.
template <class T>
Outputs replay(const Flight& f, const std::vector<Input>& inputs) {
  CascadeController<T> ctl;
  Outputs out;
  if (!ctl.set_params(params<T>(f)).ok()) return out;  // no outputs: the comparison fails on the count
  double prev_flags = -1;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    StateOf<T> x;
    Reference<T> r;
    T dt;
    unpack(inputs[k], x, r, dt);
    double y[kOut];
    flatten(ctl.step(x, r, dt), y);
    out.y.emplace_back(y, y + kOut);
    out.all.push_back(stores_all(k, y[4], prev_flags));
    prev_flags = y[4];
  }
  return out;
}

struct Recording {
  std::vector<Input> inputs;
  Outputs d, f;  ///< double and float outputs (float ones held as double)
};

inline std::string path(const std::string& dir, const Flight& f) { return dir + "/golden_" + f.name + ".bin"; }

inline bool write(const std::string& file, const Recording& r) {
  std::FILE* fp = std::fopen(file.c_str(), "wb");
  if (!fp) return false;
  const std::uint32_t hdr[3] = {std::uint32_t(r.inputs.size()), std::uint32_t(kOut), std::uint32_t(kDiagEvery)};
  std::fwrite("QGR1", 1, 4, fp);
  std::fwrite(hdr, sizeof(hdr), 1, fp);
  for (std::size_t k = 0; k < r.inputs.size(); ++k) {
    std::fwrite(r.inputs[k].v, sizeof(float), kIn, fp);
    const int n = r.d.all[k] ? kOut : kHead;
    std::fwrite(r.d.y[k].data(), sizeof(double), kHead, fp);
    for (int j = 0; j < kHead; ++j) {
      const float v = float(r.f.y[k][j]);
      std::fwrite(&v, sizeof(float), 1, fp);
    }
    if (n == kOut) {
      std::fwrite(r.d.y[k].data() + kHead, sizeof(double), kOut - kHead, fp);
      for (int j = kHead; j < kOut; ++j) {
        const float v = float(r.f.y[k][j]);
        std::fwrite(&v, sizeof(float), 1, fp);
      }
    }
  }
  return std::fclose(fp) == 0;
}

/// Reads a recording; the stored-all pattern comes from the double flags in the file.
inline bool read(const std::string& file, Recording& r) {
  std::FILE* fp = std::fopen(file.c_str(), "rb");
  if (!fp) return false;
  char magic[4];
  std::uint32_t hdr[3];
  bool ok = std::fread(magic, 1, 4, fp) == 4 && std::memcmp(magic, "QGR1", 4) == 0 &&
            std::fread(hdr, sizeof(hdr), 1, fp) == 1 && hdr[1] == std::uint32_t(kOut) &&
            hdr[2] == std::uint32_t(kDiagEvery);
  double prev_flags = -1;
  for (std::uint32_t k = 0; ok && k < hdr[0]; ++k) {
    Input in;
    std::vector<double> yd(kOut, 0.0), yf(kOut, 0.0);
    float f[kOut];
    ok = std::fread(in.v, sizeof(float), kIn, fp) == std::size_t(kIn) &&
         std::fread(yd.data(), sizeof(double), kHead, fp) == std::size_t(kHead) &&
         std::fread(f, sizeof(float), kHead, fp) == std::size_t(kHead);
    if (!ok) break;
    const bool all = stores_all(k, yd[4], prev_flags);
    prev_flags = yd[4];
    if (all)
      ok = std::fread(yd.data() + kHead, sizeof(double), kOut - kHead, fp) == std::size_t(kOut - kHead) &&
           std::fread(f + kHead, sizeof(float), kOut - kHead, fp) == std::size_t(kOut - kHead);
    for (int j = 0; j < (all ? kOut : kHead); ++j) yf[j] = double(f[j]);
    r.inputs.push_back(in);
    r.d.y.push_back(yd);
    r.d.all.push_back(all);
    r.f.y.push_back(yf);
    r.f.all.push_back(all);
  }
  std::fclose(fp);
  return ok && !r.inputs.empty();
}

}  // namespace golden
