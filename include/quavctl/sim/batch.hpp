// quavctl/sim/batch.hpp - many flights on a pool of std::threads: full recordings,
// selected columns, or summaries (flight_summary.hpp) that never hold a recording.
//
// Not flight code (threads, heap). Flights are independent (each Simulator owns its
// configuration, the sensor noise is seeded per configuration), so the results do not
// depend on the number of threads or on which thread flies which flight: flight i of a
// batch is bit for bit Simulator::run() of configuration i. Work is handed out one
// flight at a time from an atomic counter (flights of different lengths balance).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "quavctl/sim/flight_summary.hpp"
#include "quavctl/sim/simulator.hpp"

namespace quavctl {
namespace sim {

/// Threads to use for n items when `threads` is asked for (0: the hardware's).
inline unsigned batch_threads(std::size_t n, unsigned threads) noexcept {
  unsigned t = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  if (n < t) t = unsigned(std::max<std::size_t>(n, 1));
  return t;
}

/// f(i) for every i in [0, n) on `threads` threads (0: the hardware's); the first
/// exception thrown by f stops the hand-out of new items and is rethrown here.
template <class F>
void parallel_for(std::size_t n, unsigned threads, F&& f) {
  const unsigned nt = batch_threads(n, threads);
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&]() {
    for (;;) {
      const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= n) return;
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(n, std::memory_order_relaxed);
        return;
      }
    }
  };
  if (nt <= 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(nt - 1);
    for (unsigned k = 1; k < nt; ++k) pool.emplace_back(work);
    work();  // the calling thread is one of the workers
    for (std::thread& th : pool) th.join();
  }
  if (error) std::rethrow_exception(error);
}

/// Full recordings of every configured simulator, in order.
template <class T>
std::vector<SimResult<T>> run_batch(const std::vector<Simulator<T>>& sims, unsigned threads = 0) {
  std::vector<SimResult<T>> out(sims.size());
  parallel_for(sims.size(), threads, [&](std::size_t i) { out[i] = sims[i].run(); });
  return out;
}

/// Summaries of every configured simulator, in order; meta[i] gets flight i's
/// divergence, fault steps and flags (its data stay empty).
template <class T>
std::vector<FlightSummary<T>> summarize_batch(const std::vector<Simulator<T>>& sims, const SummaryParams<T>& params,
                                              std::vector<SimResult<T>>& meta, unsigned threads = 0) {
  std::vector<FlightSummary<T>> out(sims.size());
  meta.assign(sims.size(), SimResult<T>());
  parallel_for(sims.size(), threads, [&](std::size_t i) {
    SummaryReducer<T> red(params);
    red.reset();
    sims[i].run_rows(meta[i], red);
    out[i] = red.summary();
  });
  return out;
}

/// Selected columns (indices into column_names()) of every flight: rows[i] rows of
/// cols.size() values each, row-major, in data[i].
template <class T>
void columns_batch(const std::vector<Simulator<T>>& sims, const std::vector<int>& cols,
                   std::vector<std::vector<T>>& data, std::vector<SimResult<T>>& meta, unsigned threads = 0) {
  data.assign(sims.size(), std::vector<T>());
  meta.assign(sims.size(), SimResult<T>());
  parallel_for(sims.size(), threads, [&](std::size_t i) {
    const SimConfig<T>& c = sims[i].config();
    std::vector<T>& d = data[i];
    d.reserve(std::size_t(std::lround(c.duration / c.dt) / std::max(1, c.record_every()) + 2) * cols.size());
    sims[i].run_rows(meta[i], [&](const T* row) {
      for (int j : cols) d.push_back(row[j]);
    });
  });
}

}  // namespace sim
}  // namespace quavctl
