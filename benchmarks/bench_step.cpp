// Cost of one control step of the full cascade (ASMC + eq. (3) + TDs + ARSMC) and of
// one RK4 step of the plant of eq. (4), in float and double.
//
// Realistic inputs: a closed-loop flight of paper case 1 (trajectory eq. (50), 2 kg,
// controller and plant at 1 kHz, 10 s) is recorded first; the controller benchmark then
// replays the recorded (state, reference) pairs through a controller, which therefore
// walks through exactly the internal states of that flight (reset at each wrap-around).
// Only CascadeController::step is inside the timed loop. Not a test: run bench_step.
#include <quavctl/quavctl.hpp>

#include <cmath>
#include <cstdio>
#include <type_traits>
#include <vector>

#if QUAVCTL_HAVE_GBENCH
#include <benchmark/benchmark.h>
#else
#include <chrono>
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

/// Replays the recorded flight through a controller, one step per call.
template <class T>
struct ControllerReplay {
  const Recording<T>& rec = recording<T>();
  quavctl::CascadeController<T> ctl;
  int i = 0;
  T step() {
    const quavctl::CascadeOutput<T> out = ctl.step(rec.x[i], rec.ref[i], Recording<T>::kDt);
    if (++i == Recording<T>::kSteps) {
      i = 0;
      ctl.reset();
    }
    return out.u[0];
  }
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

#if QUAVCTL_HAVE_GBENCH

template <class T>
void BM_CascadeStep(benchmark::State& st) {
  ControllerReplay<T> replay;
  for (auto _ : st) {
    T u1 = replay.step();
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

BENCHMARK_TEMPLATE(BM_CascadeStep, float);
BENCHMARK_TEMPLATE(BM_CascadeStep, double);
BENCHMARK_TEMPLATE(BM_PlantRk4Step, float);
BENCHMARK_TEMPLATE(BM_PlantRk4Step, double);

}  // namespace

BENCHMARK_MAIN();

#else  // plain std::chrono harness

template <class T>
const char* scalar_name() {
  return std::is_same<T, float>::value ? "float" : "double";
}

template <class F>
double ns_per_call(long iters, F&& f) {
  for (long i = 0; i < iters / 10; ++i) f();  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < iters; ++i) f();
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / double(iters);
}

template <class T>
void run(long iters) {
  ControllerReplay<T> c;
  PlantReplay<T> p;
  volatile T sink = T(0);
  const double ctl_ns = ns_per_call(iters, [&] { sink = sink + c.step(); });
  const double plant_ns = ns_per_call(iters, [&] { sink = sink + p.step()[2]; });
  std::printf("%-6s CascadeController::step %8.1f ns   Plant::rk4_step %8.1f ns\n", scalar_name<T>(), ctl_ns,
              plant_ns);
  (void)sink;
}

}  // namespace

int main() {
  const long iters = 1000000;
  run<float>(iters);
  run<double>(iters);
  return 0;
}

#endif
