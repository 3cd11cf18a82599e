#!/usr/bin/env python3
"""Flights per second of quavctl.simulate_batch on 1 and 2 threads, and the scaling (not a test).

    .venv/bin/python benchmarks/bench_batch.py [--flights 1000] [--duration 15] [--dt 1e-3]
                                               [--threads 1,2] [--repeat 1] [--mode summary|full]

The flights are the robustness study's Monte Carlo draws (quav_harness.studies.robustness:
realistic 2 kg quad with its limits, disturbance, mass profile, initial offset, noise,
delay; the three controllers in turn), re-timed to ``--duration`` s at plant step
``--dt`` with the controller every step, in summary mode (no recording kept). The
configurations are built once (their cost is printed) and every thread count flies
the same batch. Printed per thread count: wall time, process CPU time, flights per
second (wall), plant steps per second, CPU seconds per flight; then the wall-time
speed-up and the efficiency (speed-up / threads) against 1 thread. On a machine that
other jobs share, wall time understates the scaling: the load average is printed
before and after each run, and CPU seconds per flight show whether the work per flight
stayed the same.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import time
from typing import Any

import numpy as np


def build_configs(n: int, duration: float, dt: float, seed: int) -> list[Any]:
    from quav_harness.studies import robustness

    st = robustness.StudySettings(samples=n, seed=seed, duration=duration, dt=dt, control_every=1,
                                  record_interval=dt)
    ctl = robustness.CONTROLLERS
    return [robustness.sample_config(robustness.draw_sample(seed, k), ctl[k % len(ctl)], st) for k in range(n)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeat", type=int, default=1, help="runs per thread count (the best wall time is kept)")
    ap.add_argument("--mode", choices=["summary", "full"], default="summary")
    ap.add_argument("--seed", type=int, default=2024)
    args = ap.parse_args()

    import quavctl

    threads = [int(t) for t in args.threads.split(",")]
    t0 = time.perf_counter()
    configs = build_configs(args.flights, args.duration, args.dt, args.seed)
    t_build = time.perf_counter() - t0
    steps = args.flights * (round(args.duration / args.dt) + 1)
    affinity = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    print(f"machine: {platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores, "
          f"affinity {affinity}, Python {platform.python_version()}, quavctl {quavctl.__version__}")
    print(f"date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print(f"batch: {args.flights} flights of {args.duration:g} s at dt = {args.dt:g} s "
          f"({steps / 1e6:.2f} M plant+controller steps), mode {args.mode}; configs built in {t_build:.2f} s")
    c0, w0 = time.process_time(), time.perf_counter()
    quavctl.simulate(quavctl.SimConfig())
    print(f"reference flight quavctl.simulate(SimConfig()) (30 s at dt = 1e-4): cpu {time.process_time() - c0:.2f} s, "
          f"wall {time.perf_counter() - w0:.2f} s (README, Performance: BM_Flight30s)")
    kw: dict[str, Any] = {"summary": True} if args.mode == "summary" else {}
    rows = []
    for th in threads:
        best = None
        for _ in range(args.repeat):
            la0 = os.getloadavg()[0]
            c0, w0 = time.process_time(), time.perf_counter()
            out = quavctl.simulate_batch(configs, threads=th, **kw)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            la1 = os.getloadavg()[0]
            del out
            if best is None or wall < best[0]:
                best = (wall, cpu, la0, la1)
        assert best is not None
        wall, cpu, la0, la1 = best
        rows.append((th, wall, cpu))
        print(f"threads {th}: wall {wall:7.2f} s, cpu {cpu:7.2f} s, {args.flights / wall:8.1f} flights/s, "
              f"{steps / wall / 1e6:6.2f} M steps/s, {cpu / args.flights * 1e3:6.2f} ms cpu/flight, "
              f"load average {la0:.1f} -> {la1:.1f}")
    base = next((r for r in rows if r[0] == 1), None)
    if base is not None:
        for th, wall, cpu in rows:
            if th == 1:
                continue
            sp = base[1] / wall
            print(f"scaling 1 -> {th} threads: speed-up {sp:.2f} (efficiency {100 * sp / th:.0f} % of linear); "
                  f"cpu per flight {cpu / base[2]:.2f} x the 1-thread figure")
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
