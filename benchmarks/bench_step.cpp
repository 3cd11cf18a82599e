// Cost of the flight code, in float and double:
//  - one full control step of the cascade (CascadeController::step: output() + update()),
//    and the same step for a flight loop (step_lean(): no copy of the diagnostics),
//  - the command-ready latency (CascadeController::output(): U1..U4 before the internal
//    states advance, what an autopilot waits for before it writes the motors),
//  - one RK4 step of the plant of eq. (4) (Plant::rk4_step),
//  - one 30 s flight of the simulator at dt = 1e-4 (300,000 plant and controller steps).
//
// Realistic inputs: a closed-loop flight of paper case 1 (trajectory eq. (50), 2 kg,
// controller and plant at 1 kHz, 10 s) is recorded first; the controller benchmarks
// replay the recorded (state, reference) pairs through a controller, which therefore
// walks through exactly the internal states of that flight (reset at each wrap-around).
// The output() benchmark first flies 2,000 steps of the recording, then calls only output()
// on the following pairs: output() leaves every internal state as it was, so this times
// exactly the command-ready latency on a mid-flight controller.
//
// `bench_step --count` runs a fixed number of calls through non-inlined wrappers, for
//   valgrind --tool=callgrind --toggle-collect='count_*' build/benchmarks/bench_step --count
// (instructions per call = Ir of count_X / the calls it prints): deterministic, unlike
// wall time on a shared machine. Not a test: run bench_step by hand.
#include <quavctl/quavctl.hpp>
#include <quavctl/sim/sim.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <type_traits>
#include <vector>

#if QUAVCTL_HAVE_GBENCH
#include <benchmark/benchmark.h>
#endif

namespace {

template <class T>
quavctl::Reference<T> case1_reference(T t) {
  quavctl::Reference<T> r;
  r.p << T(0.2) * std::cos(t / 4), T(0.2) * std::sin(t / 8), T(0.5) + T(0.4) * std::sin(t);
  r.v << -T(0.05) * std::sin(t / 4), T(0.025) * std::cos(t / 8), T(0.4) * std::cos(t);
  r.a << -T(0.0125) * std::cos(t / 4), -T(0.003125) * std::sin(t / 8), -T(0.4) * std::sin(t);
  r.psi = quavctl::pi_v<T>() / 6;
  return r;
}

template <class T>
struct Recording {
  using State = typename quavctl::Plant<T>::State;
  static constexpr int kSteps = 10000;
  static constexpr T kDt = T(1e-3);
  std::vector<State, Eigen::aligned_allocator<State>> x;
  std::vector<quavctl::Reference<T>, Eigen::aligned_allocator<quavctl::Reference<T>>> ref;
  std::vector<typename quavctl::Plant<T>::Input, Eigen::aligned_allocator<typename quavctl::Plant<T>::Input>> u;

  Recording() {
    quavctl::Plant<T> plant;
    quavctl::CascadeController<T> ctl;
    State s = State::Zero();
    s.template segment<3>(quavctl::idx::pos) = case1_reference<T>(T(0)).p;
    x.reserve(kSteps);
    ref.reserve(kSteps);
    u.reserve(kSteps);
    for (int k = 0; k < kSteps; ++k) {
      const quavctl::Reference<T> r = case1_reference(T(k) * kDt);
      const auto out = ctl.step(s, r, kDt);
      x.push_back(s);
      ref.push_back(r);
      u.push_back(out.u);
      s = plant.rk4_step(s, out.u, T(2), quavctl::Plant<T>::Disturbance::Zero(), kDt);
    }
  }
};

template <class T>
const Recording<T>& recording() {
  static const Recording<T> rec;
  return rec;
}

/// Replays the recorded flight through a controller, one call per invocation.
template <class T>
struct ControllerReplay {
  const Recording<T>& rec = recording<T>();
  quavctl::CascadeController<T> ctl;
  int i = 0;
  void next() {
    if (++i == Recording<T>::kSteps) {
      i = 0;
      ctl.reset();
    }
  }
  /// step(), or with `Lean` step_lean(): the same step without copying the diagnostics.
  template <bool Lean = false>
  T step() {
    const T u1 = Lean ? ctl.step_lean(rec.x[i], rec.ref[i], Recording<T>::kDt).u[0]
                      : ctl.step(rec.x[i], rec.ref[i], Recording<T>::kDt).u[0];
    next();
    return u1;
  }
  /// output() alone, after a warm-up of 2,000 full steps; the inputs advance, the states do not.
  T output() {
    if (!warm) {
      for (int k = 0; k < 2000; ++k) step();
      warm = true;
    }
    const T u1 = ctl.output(rec.x[i], rec.ref[i], Recording<T>::kDt).u[0];
    if (++i == Recording<T>::kSteps) i = 2000;
    return u1;
  }
  bool warm = false;
};

/// Steps the plant from the recorded states with the recorded inputs.
template <class T>
struct PlantReplay {
  const Recording<T>& rec = recording<T>();
  quavctl::Plant<T> plant;
  int i = 0;
  typename quavctl::Plant<T>::State step() {
    const auto next = plant.rk4_step(rec.x[i], rec.u[i], T(2), quavctl::Plant<T>::Disturbance::Zero(), T(1e-4));
    if (++i == Recording<T>::kSteps) i = 0;
    return next;
  }
};

/// One default 30 s flight (paper case 1, dt = 1e-4, 1 ms recording), seconds of wall time.
[[maybe_unused]] double flight_seconds() {
  quavctl::sim::Simulator<double> sim;
  sim.configure(quavctl::sim::SimConfig<double>{});
  const auto t0 = std::chrono::steady_clock::now();
  const auto res = sim.run();
  const auto t1 = std::chrono::steady_clock::now();
  if (res.rows() == 0) std::printf("flight failed\n");
  return std::chrono::duration<double>(t1 - t0).count();
}

template <class T>
const char* scalar_name() {
  return std::is_same<T, float>::value ? "float" : "double";
}

// ---- fixed-count mode for callgrind ----
/// count_step<T, false>: step(); count_step<T, true>: step_lean().
template <class T, bool Lean>
__attribute__((noinline)) T count_step(ControllerReplay<T>& c, long n) {
  T s = T(0);
  for (long k = 0; k < n; ++k) s += c.template step<Lean>();
  return s;
}
template <class T>
__attribute__((noinline)) T count_output(ControllerReplay<T>& c, long n) {
  T s = T(0);
  for (long k = 0; k < n; ++k) s += c.output();
  return s;
}
template <class T>
__attribute__((noinline)) T count_rk4(PlantReplay<T>& p, long n) {
  T s = T(0);
  for (long k = 0; k < n; ++k) s += p.step()[2];
  return s;
}

template <class T>
void count(long n) {
  ControllerReplay<T> c;
  ControllerReplay<T> l;
  ControllerReplay<T> o;
  PlantReplay<T> p;
  o.output();  // warm-up outside the counted region
  volatile T sink = count_step<T, false>(c, n) + count_step<T, true>(l, n) + count_rk4(p, n) + count_output(o, n - 1);
  (void)sink;
  std::printf("%s: %ld calls of count_step (step, step_lean) and count_rk4, %ld of count_output\n", scalar_name<T>(),
              n, n - 1);
}

// ---- plain std::chrono harness ----
template <class F>
double ns_per_call(long iters, F&& f) {
  for (long i = 0; i < iters / 10; ++i) f();  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < iters; ++i) f();
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / double(iters);
}

template <class T>
void run_chrono(long iters) {
  ControllerReplay<T> c, o;
  PlantReplay<T> p;
  volatile T sink = T(0);
  ControllerReplay<T> l;
  const double step_ns = ns_per_call(iters, [&] { sink = sink + c.step(); });
  const double lean_ns = ns_per_call(iters, [&] { sink = sink + l.template step<true>(); });
  const double out_ns = ns_per_call(iters, [&] { sink = sink + o.output(); });
  const double plant_ns = ns_per_call(iters, [&] { sink = sink + p.step()[2]; });
  std::printf("%-6s step %7.1f ns   step_lean %7.1f ns   output() %7.1f ns   rk4_step %7.1f ns\n", scalar_name<T>(),
              step_ns, lean_ns, out_ns, plant_ns);
  (void)sink;
}

}  // namespace

#if QUAVCTL_HAVE_GBENCH

namespace {

/// step() (`Lean` false) or step_lean().
template <class T, bool Lean>
void BM_CascadeStep(benchmark::State& st) {
  ControllerReplay<T> replay;
  for (auto _ : st) {
    T u1 = replay.template step<Lean>();
    benchmark::DoNotOptimize(u1);
  }
  st.SetItemsProcessed(st.iterations());
}
template <class T>
void BM_CascadeStepFull(benchmark::State& st) { BM_CascadeStep<T, false>(st); }
template <class T>
void BM_CascadeStepLean(benchmark::State& st) { BM_CascadeStep<T, true>(st); }

/// Command-ready latency: output() alone on a mid-flight controller.
template <class T>
void BM_CascadeOutput(benchmark::State& st) {
  ControllerReplay<T> replay;
  replay.output();
  for (auto _ : st) {
    T u1 = replay.output();
    benchmark::DoNotOptimize(u1);
  }
  st.SetItemsProcessed(st.iterations());
}

template <class T>
void BM_PlantRk4Step(benchmark::State& st) {
  PlantReplay<T> replay;
  for (auto _ : st) {
    auto x = replay.step();
    benchmark::DoNotOptimize(x);
  }
  st.SetItemsProcessed(st.iterations());
}

void BM_Flight30s(benchmark::State& st) {
  for (auto _ : st) {
    quavctl::sim::Simulator<double> sim;
    sim.configure(quavctl::sim::SimConfig<double>{});
    auto res = sim.run();
    benchmark::DoNotOptimize(res.data.data());
  }
}

BENCHMARK_TEMPLATE(BM_CascadeStepFull, float);
BENCHMARK_TEMPLATE(BM_CascadeStepFull, double);
BENCHMARK_TEMPLATE(BM_CascadeStepLean, float);
BENCHMARK_TEMPLATE(BM_CascadeStepLean, double);
BENCHMARK_TEMPLATE(BM_CascadeOutput, float);
BENCHMARK_TEMPLATE(BM_CascadeOutput, double);
BENCHMARK_TEMPLATE(BM_PlantRk4Step, float);
BENCHMARK_TEMPLATE(BM_PlantRk4Step, double);
BENCHMARK(BM_Flight30s)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--count") == 0) {
    count<float>(20000);
    count<double>(20000);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

#else

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--count") == 0) {
    count<float>(20000);
    count<double>(20000);
    return 0;
  }
  run_chrono<float>(1000000);
  run_chrono<double>(1000000);
  std::printf("flight 30 s at dt = 1e-4 (double): %.3f s\n", flight_seconds());
  return 0;
}

#endif
