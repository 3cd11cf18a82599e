// mission.cpp - the firmware's mission, built unchanged for the emulated MCU and for the
// host (scripts/embedded.sh compares the two traces).
//
// Flight: the paper's case-1 path (eq. 50, as in examples/autopilot_loop) from rest at its
// start point, yaw reference pi/6 from psi = 0, a 2 kg vehicle releasing 0.5 kg of payload
// at t = 1.5 s, for 3 s. Controller at 1 kHz with the actuator limits and the X-motor mixer
// on (what an onboard build runs), stepped lean (step_lean, every 10th step the full step());
// plant (eq. 4, RK4) at 2 kHz, input held between control steps. A second controller in
// the paper's configuration (limits and mixer off) steps on the same states, timed only.
// Output, one record per line:
//   QUAV board=<name> scalar=<float|double>
//   TRACE t U1 U2 U3 U4 x y z phi theta psi m_hat mean(U1..U4)   every 0.25 s
//   RESULT ...                                          issue counts, faults, tracking
//   MEASURE key value                                   MCU only: instructions, stack, sizes
// Exit status 0 when the flight is fault-free, finite and tracks (thresholds below); 1
// otherwise; 2 when a measurement failed (stack paint too shallow, timer miscalibrated).
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "controller_api.hpp"
#include "platform.hpp"

#define QUAV_STR2(x) #x
#define QUAV_STR(x) QUAV_STR2(x)

namespace {

using fw::Scalar;
using quavctl::idx::att;
using quavctl::idx::pos;

constexpr int kControlHz = 1000, kPlantPerControl = 2, kPlantHz = kControlHz * kPlantPerControl;
constexpr int kFullFlight = 3000;  // 3 s
// The Cortex-M4F double build flies the first second only (QUAV_CONTROL_STEPS=1000):
// software double makes every step ~50 times longer to emulate.
#ifdef QUAV_CONTROL_STEPS
constexpr int kControlSteps = QUAV_CONTROL_STEPS;
#else
constexpr int kControlSteps = kFullFlight;
#endif
constexpr int kTraceEvery = 250;     // control steps between TRACE lines
constexpr int kStackEvery = 10;      // control steps between stack measurements of step()
constexpr std::uint32_t kStepPaint = 8 * 1024;

fw::Reference mission(Scalar t) {
  fw::Reference r;
  r.p << Scalar(0.2) * std::cos(t / 4), Scalar(0.2) * std::sin(t / 8), Scalar(0.5) + Scalar(0.4) * std::sin(t);
  r.v << -Scalar(0.05) * std::sin(t / 4), Scalar(0.025) * std::cos(t / 8), Scalar(0.4) * std::cos(t);
  r.a << -Scalar(0.0125) * std::cos(t / 4), -Scalar(0.003125) * std::sin(t / 8), -Scalar(0.4) * std::sin(t);
  r.psi = quavctl::pi_v<Scalar>() / 6;
  return r;
}

fw::Params onboard_params() {
  fw::Params p;  // the paper's Tables 1 and 2, consistent forms
  p.actuator.enabled = true;
  p.mixer.enabled = true;
  return p;
}

/// Per-call instruction counts from the tick counter (one tick = 40 instructions).
struct Timing {
  std::uint64_t ticks = 0;
  std::uint32_t n = 0, min = 0xFFFFFFFFu, max = 0;
  void add(std::uint32_t d) {
    ticks += d;
    ++n;
    if (d < min) min = d;
    if (d > max) max = d;
  }
  /// Mean instructions per call, less the timing overhead `base` (instructions).
  std::uint32_t mean(std::uint32_t base) const {
    const std::uint64_t v = (ticks * board::kInstructionsPerTick + n / 2) / (n ? n : 1);
    return v > base ? std::uint32_t(v - base) : 0;
  }
};

void measure(const char* key, std::uint32_t v) {
  if (board::measures()) std::printf("MEASURE %s %" PRIu32 "\n", key, v);
}

int measurement_errors = 0;

/// Stack bytes used by f(), painting `depth` bytes; a probe that reaches the bottom of
/// its paint is an error (the figure would be a floor, not the high-water mark).
template <class F>
std::uint32_t stack_of(std::uint32_t depth, F&& f) {
  if (!board::measures()) {
    f();
    return 0;
  }
  const std::uint32_t free = board::stack_free() - 64;
  if (depth > free) depth = free;
  const std::uintptr_t sp = board::stack_paint(depth);
  f();
  const std::uint32_t used = board::stack_depth(sp, depth);
  if (used + 16 >= depth) {
    std::printf("ERROR stack probe of %" PRIu32 " bytes too shallow\n", depth);
    ++measurement_errors;
  }
  return used;
}

/// One TRACE line: the output and state at t, and the mean output since the previous line
/// (`u_sum` over `n` steps; zeros on the first line). The torques of a sliding-mode law
/// switch around zero from sample to sample, so the means are the better-conditioned
/// comparison of U2..U4.
void trace(Scalar t, const fw::Input& u_cmd, const fw::State& x, Scalar m_hat, const fw::Input& u_sum, int n) {
  std::printf("TRACE %.4f", double(t));
  for (int i = 0; i < 4; ++i) std::printf(" %.17g", double(u_cmd[i]));
  for (int i = 0; i < 3; ++i) std::printf(" %.17g", double(x[pos + i]));
  for (int i = 0; i < 3; ++i) std::printf(" %.17g", double(x[att + i]));
  std::printf(" %.17g", double(m_hat));
  for (int i = 0; i < 4; ++i) std::printf(" %.17g", n ? double(u_sum[i] / Scalar(n)) : 0.0);
  std::printf("\n");
}

/// The timer against a loop of known length: ticks(2n) - ticks(n) is n*2 instructions.
bool calibrate() {
  if (!board::measures()) return true;
  constexpr std::uint32_t n = 1000000;
  std::uint32_t t0 = board::ticks();
  board::known_loop(n);
  const std::uint32_t a = board::ticks() - t0;
  t0 = board::ticks();
  board::known_loop(2 * n);
  const std::uint32_t b = board::ticks() - t0;
  // b - a ticks for 2n instructions; in milli-instructions per tick:
  const std::uint32_t milli = std::uint32_t((std::uint64_t(2 * n) * 1000 + (b - a) / 2) / (b - a));
  measure("calib_loop_instructions", 2 * n);
  measure("calib_loop_ticks", b - a);
  measure("calib_milli_instructions_per_tick", milli);
  const bool ok = milli >= board::kInstructionsPerTick * 1000 - 2 && milli <= board::kInstructionsPerTick * 1000 + 2;
  if (!ok) std::printf("ERROR timer calibration: %" PRIu32 " milli-instructions per tick, expected 40000\n", milli);
  return ok;
}

}  // namespace

int main() {
  board::timer_start();
  std::printf("QUAV board=%s scalar=%s steps=%d\n", board::name(), QUAV_STR(QUAV_SCALAR), kControlSteps);
  if (board::fault_test_requested()) {
    std::printf("provoking a fault\n");
    std::fflush(stdout);
    board::provoke_fault();
    std::printf("ERROR no fault raised\n");
    return 1;
  }
  if (!calibrate()) return 2;

  // timing overhead: an empty cross-unit call between two timer reads
  Timing nop;
  for (int i = 0; i < 1000; ++i) {
    const std::uint32_t t0 = board::ticks();
    quav_nop();
    nop.add(board::ticks() - t0);
  }
  const std::uint32_t base = nop.mean(0);
  measure("timing_overhead_instructions", base);

  fw::Controller& ctl = quav_controller(0);
  const fw::Params params = onboard_params();
  // A second controller with the paper's configuration (no limits, no mixer) steps on the
  // same states beside the flight every kStackEvery steps, for its instruction count only.
  fw::Controller& ctl_paper = quav_controller(1);
  if (quav_ctl_set_params(ctl_paper, fw::Params{}) != 0) return 1;

  // set_params: a valid set (applied) and an invalid one (rejected, reported)
  fw::Params bad = params;
  bad.td.eps = Scalar(-1);
  bad.dt_max = Scalar(-1);
  unsigned issues_bad = 0, issues_ok = 0;
  const std::uint32_t stack_set_bad = stack_of(48 * 1024, [&] { issues_bad = quav_ctl_set_params(ctl, bad); });
  const std::uint32_t stack_set_ok = stack_of(48 * 1024, [&] { issues_ok = quav_ctl_set_params(ctl, params); });
  Timing set_ok, set_bad;
  for (int i = 0; i < 20; ++i) {
    std::uint32_t t0 = board::ticks();
    quav_ctl_set_params(ctl, bad);
    set_bad.add(board::ticks() - t0);
    t0 = board::ticks();
    quav_ctl_set_params(ctl, params);
    set_ok.add(board::ticks() - t0);
  }
  std::printf("RESULT set_params issues_valid=%u issues_invalid=%u\n", issues_ok, issues_bad);

  // flight
  const fw::Plant plant;
  fw::State x = fw::State::Zero();
  x.segment<3>(pos) = mission(Scalar(0)).p;
  fw::Input u = fw::Input::Zero(), u_sum = fw::Input::Zero();
  int u_n = 0;
  const Scalar dt_ctl = Scalar(1) / Scalar(kControlHz), dt_plant = Scalar(1) / Scalar(kPlantHz);
  Timing step_t, full_t, rk4_t, paper_t;
  std::uint32_t stack_step = 0, faults = 0, flags_or = 0;
  Scalar max_err = 0, max_tilt = 0;
  bool finite = true;
  for (int k = 0; k < kControlSteps && finite; ++k) {
    const Scalar t = Scalar(k) / Scalar(kControlHz);
    const fw::Reference ref = mission(t);
    // the flight loop's step (step_lean); every kStackEvery-th step measures its stack, and
    // the one after it is the full step (step: the same command with the diagnostics), timed
    // on its own. The output is read where the library holds it: no copy is timed.
    fw::Input u_cmd;
    std::uint32_t out_flags = 0;
    if (k % kStackEvery == 0) {
      const fw::Output* o = nullptr;
      const std::uint32_t s = stack_of(kStepPaint, [&] { o = &quav_ctl_step(ctl, x, ref, dt_ctl); });
      if (s > stack_step) stack_step = s;
      u_cmd = o->u;
      out_flags = o->flags;
    } else if (k % kStackEvery == 1) {
      const std::uint32_t t0 = board::ticks();
      const fw::FullOutput& o = quav_ctl_step_full(ctl, x, ref, dt_ctl);
      full_t.add(board::ticks() - t0);
      u_cmd = o.u;
      out_flags = o.flags;
    } else {
      const std::uint32_t t0 = board::ticks();
      const fw::Output& o = quav_ctl_step(ctl, x, ref, dt_ctl);
      step_t.add(board::ticks() - t0);
      u_cmd = o.u;
      out_flags = o.flags;
    }
    if (k % kTraceEvery == 0) {
      trace(t, u_cmd, x, ctl.m_hat(), u_sum, u_n);
      u_sum.setZero();
      u_n = 0;
    }
    u_sum += u_cmd;
    ++u_n;
    if (k % kStackEvery == kStackEvery / 2) {
      const std::uint32_t t0 = board::ticks();
      const fw::Output& po = quav_ctl_step(ctl_paper, x, ref, dt_ctl);
      paper_t.add(board::ticks() - t0);
      if (po.fault()) ++faults;
    }
    if (out_flags & quavctl::flag::kFaultMask) ++faults;
    flags_or |= out_flags;
    u = u_cmd;
    for (int j = 0; j < kPlantPerControl; ++j) {
      const Scalar tp = Scalar(k * kPlantPerControl + j) / Scalar(kPlantHz);
      const std::uint32_t t0 = board::ticks();
      x = quav_plant_rk4(plant, x, u, tp, dt_plant);
      rk4_t.add(board::ticks() - t0);
    }
    finite = x.allFinite();
    const Scalar tn = Scalar(k + 1) / Scalar(kControlHz);
    const Scalar err = (x.segment<3>(pos) - mission(tn).p).norm();
    if (tn > Scalar(1) && err > max_err) max_err = err;
    max_tilt = std::fmax(max_tilt, std::fmax(std::fabs(x[att]), std::fabs(x[att + 1])));
  }
  const Scalar t_end = Scalar(kControlSteps) / Scalar(kControlHz);
  const Scalar final_err = (x.segment<3>(pos) - mission(t_end).p).norm();
  const Scalar psi_err = std::fabs(quavctl::wrap_pi(x[att + 2] - mission(t_end).psi));
  std::printf("RESULT flight finite=%d faults=%" PRIu32 " flags=0x%" PRIx32 " max_err_after_1s=%.6g final_err=%.6g "
              "psi_err=%.6g max_tilt=%.6g m_hat=%.6g\n",
              finite ? 1 : 0, faults, flags_or, double(max_err), double(final_err), double(psi_err), double(max_tilt),
              double(ctl.m_hat()));

  measure("step_instructions_mean", step_t.mean(base));
  measure("step_instructions_min", step_t.min * board::kInstructionsPerTick > base ? step_t.min * board::kInstructionsPerTick - base : 0);
  measure("step_instructions_max", step_t.max * board::kInstructionsPerTick - base);
  measure("step_calls_timed", step_t.n);
  measure("step_full_instructions_mean", full_t.mean(base));
  measure("step_paper_config_instructions_mean", paper_t.mean(base));
  measure("rk4_instructions_mean", rk4_t.mean(base));
  measure("set_params_instructions_valid", set_ok.mean(base));
  measure("set_params_instructions_invalid", set_bad.mean(base));
  measure("step_stack_bytes", stack_step);
  measure("set_params_stack_bytes_valid", stack_set_ok);
  measure("set_params_stack_bytes_invalid", stack_set_bad);
  measure("controller_bytes", std::uint32_t(sizeof(fw::Controller)));
  measure("output_bytes", std::uint32_t(sizeof(fw::Output)));
  measure("full_output_bytes", std::uint32_t(sizeof(fw::FullOutput)));
  measure("params_bytes", std::uint32_t(sizeof(fw::Params)));
  measure("report_bytes", std::uint32_t(sizeof(quavctl::ValidationReport)));

  // The flight must be a flight: thresholds near what it measures (see docs/embedded.md).
  // Measured on the host and both boards: max |e| after 1 s 0.231 m, final 0.231 m (the
  // paper's gains take longer than 3 s to settle the case-1 start), max tilt 0.0063 rad,
  // m_hat 1.512 kg after the drop to 1.5 kg.
  // libm: instructions per call over arguments in the laws' ranges (0.01 .. 1), less the
  // cost of the same call returning its argument
  if (board::measures()) {
    static const char* const names[6] = {"sin", "cos", "pow", "cbrt", "atan", "fmod"};
    Timing none;
    for (int i = 0; i < 100; ++i) {
      const std::uint32_t t0 = board::ticks();
      quav_libm(-1, Scalar(0.01) * Scalar(i + 1));
      none.add(board::ticks() - t0);
    }
    const std::uint32_t call = none.mean(0);
    for (int f = 0; f < 6; ++f) {
      Timing lt;
      for (int i = 0; i < 100; ++i) {
        const std::uint32_t t0 = board::ticks();
        quav_libm(f, Scalar(0.01) * Scalar(i + 1));
        lt.add(board::ticks() - t0);
      }
      char key[32];
      std::snprintf(key, sizeof(key), "libm_%s_instructions", names[f]);
      measure(key, lt.mean(call));
    }
  }

  // A shortened flight (QUAV_CONTROL_STEPS) is checked by its trace only.
  const bool tracks = kControlSteps < kFullFlight ||
                      (max_err < Scalar(0.25) && final_err < Scalar(0.25) && max_tilt < Scalar(0.01) &&
                       std::fabs(ctl.m_hat() - Scalar(1.5)) < Scalar(0.03));
  const bool flew = finite && faults == 0 && issues_ok == 0 && issues_bad == 2 && tracks;
  std::printf("RESULT %s\n", flew ? "PASS" : "FAIL");
  if (measurement_errors) return 2;
  return flew ? 0 : 1;
}
