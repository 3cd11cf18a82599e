#!/usr/bin/env python3
"""Checks the emulated runs against the host runs and prints the measured table (stdlib only).

Reads, from the results directory scripts/embedded.sh fills:
  host_float.out, host_double.out           the mission built with the host's g++
  <run>.out, <run>.rc, <run>.static, <run>.size   per firmware run, run in RUNS
Fails (exit 1) when a run exited nonzero (a fault exits 3, a QEMU timeout 124), when its
trace or results differ from the host's beyond the tolerance below, or when its static
check failed (a software double routine reachable from step() in a float build).

Tolerance. Each trace (U1..U4, position, attitude, m_hat, and the mean U1..U4 since the
previous row, every 0.25 s) is compared column by column: |emulated - host| <= tol with
  tol = k * envelope + n * eps * scale
  envelope = max over the trace of |host(T) - host(wider T)|  (float against double for
             the float runs, double against long double for the double runs)
  eps = 2^-23 (float) or 2^-52 (double); scale = the column's largest |value| on the host;
  k = 4, n = 8 for float; k = 10, n = 4096 for double.
Host and MCU run the same operations in the same IEEE arithmetic and differ by rounding
only: GCC contracts a*b+c into fused multiply-adds on the FPU targets (x86-64 has no FMA by
default), and newlib's sin, cos, pow, cbrt are not glibc's. The envelope measures on the
host how far rounding-level changes everywhere move this closed loop in 3 s (the same
source in a wider type). Measured |emulated - host| / envelope, worst column: float 1.9
(M7), 1.3 (M4F); double 5.7 (M7, the mean roll torque: one flipped sample of the switching
torque moves a 250-step mean by 3e-6) and 0.2 (M4F, software double has no FMA). The
double floor covers cancellation: U4 at t = 0 on the M7 differs from the host's by 1,400
ulp of its scale (terms ~10^3 times the result cancel), where the long-double envelope is
near zero. The sampled torques U2, U3 switch sign around zero from sample to sample (a
sliding-mode law), so their sample tolerance covers one switch out of phase (twice the
largest |U2|, |U3| after 1 s; their 250-step means: one flipped step), which the emulated
run hits with the TD's step-mean acceleration (issue 10); the states, U1, U4 and the mean
U1, U4 are the sharp part of the check. A wrong result (a miscompiled law, a
broken FPU set-up) moves the trace by far more than these tolerances.
"""
from __future__ import annotations

import sys
from pathlib import Path

RUNS = [  # name, board, cpu, scalar, FPU note
    ("m7_float", "mps2-an500", "Cortex-M7", "float", "FPv5-D16"),
    ("m7_double", "mps2-an500", "Cortex-M7", "double", "FPv5-D16 (hardware double)"),
    ("m4f_float", "mps2-an386", "Cortex-M4F", "float", "FPv4-SP-D16"),
    ("m4f_double", "mps2-an386", "Cortex-M4F", "double", "FPv4-SP-D16 (software double)"),
]
TARGETS = {  # issue 12: float step instructions, and stack bytes in float
    ("m7_float", "step_instructions_mean"): 2000,
    ("m4f_float", "step_instructions_mean"): 2500,
    ("m7_float", "step_stack_bytes"): 1024,
    ("m4f_float", "step_stack_bytes"): 1024,
    ("m7_float", "set_params_stack_bytes"): 1024,
    ("m4f_float", "set_params_stack_bytes"): 1024,
}
COLUMNS = ["U1", "U2", "U3", "U4", "x", "y", "z", "phi", "theta", "psi", "m_hat",
           "mean U1", "mean U2", "mean U3", "mean U4"]


def parse(path: Path) -> tuple[list[list[float]], list[str], dict[str, str]]:
    trace, results, kv = [], [], {}
    for line in path.read_text(errors="replace").splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "TRACE":
            trace.append([float(v) for v in parts[1:]])
        elif parts[0] == "RESULT":
            results.append(line)
        elif parts[0] in ("MEASURE", "STATIC") and len(parts) >= 3:
            kv[parts[1]] = " ".join(parts[2:])
    return trace, results, kv


def result_fields(results: list[str]) -> dict[str, str]:
    out = {}
    for line in results:
        for tok in line.split()[1:]:
            if "=" in tok:
                k, v = tok.split("=", 1)
                out[k] = v
            else:
                out["status"] = tok
    return out


def compare(name: str, trace: list[list[float]], host: list[list[float]], tol: list[float],
            short: bool) -> tuple[list[str], float]:
    errors = []
    worst = 0.0
    if short:
        host = host[: len(trace)]
    if len(trace) != len(host) or not trace:
        return [f"{name}: {len(trace)} TRACE rows, host has {len(host)}"], float("inf")
    for row, hrow in zip(trace, host):
        if len(row) != len(hrow) or row[0] != hrow[0]:
            errors.append(f"{name}: TRACE row at t={row[0]} does not match the host's layout")
            continue
        for j, (a, b) in enumerate(zip(row[1:], hrow[1:])):
            d = abs(a - b)
            worst = max(worst, d / tol[j])
            if not d <= tol[j]:
                errors.append(f"{name}: t={row[0]:.4f} {COLUMNS[j]} = {a:.9g}, host {b:.9g} (|diff| {d:.3g} > tol {tol[j]:.3g})")
    return errors, worst


def main() -> int:
    d = Path(sys.argv[1])
    policy = sys.argv[2] if len(sys.argv) > 2 else "exact"  # the math policy of the runs (fast_pow.hpp)
    hf, hf_res, _ = parse(d / "host_float.out")
    hd, hd_res, _ = parse(d / "host_double.out")
    hl, _, _ = parse(d / "host_long_double.out")
    errors: list[str] = []
    ncol = len(COLUMNS)
    if not hf or not hd or not hl:
        print("ERROR host runs printed no trace")
        return 1
    eps = {"float": 2.0**-23, "double": 2.0**-52}
    factor = {"float": 4.0, "double": 10.0}
    floor_ulps = {"float": 8.0, "double": 4096.0}
    tol = {}
    for scalar, host, wider in (("float", hf, hd), ("double", hd, hl)):
        scale = [max(abs(r[1 + j]) for r in host) for j in range(ncol)]
        envelope = [max(abs(a[1 + j] - b[1 + j]) for a, b in zip(host, wider)) for j in range(ncol)]
        tol[scalar] = [factor[scalar] * envelope[j] + floor_ulps[scalar] * eps[scalar] * scale[j] for j in range(ncol)]
        # The roll and pitch torques switch sign from step to step once settled (the
        # sliding-mode law): a sample taken one switch out of phase differs by twice the
        # switching amplitude, and a 250-step mean by that over 250 per flipped step. Their
        # tolerance covers one flip (amplitude: the largest |U| on the host after 1 s).
        for k in ("U2", "U3"):
            j, jm = COLUMNS.index(k), COLUMNS.index(f"mean {k}")
            amp = max(abs(r[1 + j]) for r in host if r[0] >= 1.0)
            tol[scalar][j] = max(tol[scalar][j], 2.0 * amp)
            tol[scalar][jm] = max(tol[scalar][jm], 2.0 * 2.0 * amp / 250.0)
        print(f"host {scalar} vs wider, max |diff| per column: " +
              ", ".join(f"{c} {e:.2g}" for c, e in zip(COLUMNS, envelope)))
    host_res = {"float": result_fields(hf_res), "double": result_fields(hd_res)}
    for s in ("float", "double"):
        if host_res[s].get("status") != "PASS":
            errors.append(f"host {s} run did not PASS: {host_res[s]}")

    data = {}
    for name, board, cpu, scalar, _ in RUNS:
        out = d / f"{name}.out"
        if not out.exists():
            errors.append(f"{name}: no output")
            continue
        trace, results, kv = parse(out)
        _, _, st = parse(d / f"{name}.static") if (d / f"{name}.static").exists() else ([], [], {})
        kv.update(st)
        rc = (d / f"{name}.rc").read_text().strip() if (d / f"{name}.rc").exists() else "?"
        size = (d / f"{name}.size").read_text().split() if (d / f"{name}.size").exists() else []
        if len(size) >= 3:
            kv["text"], kv["data"], kv["bss"] = size[:3]
        kv["set_params_stack_bytes"] = str(max(int(kv.get("set_params_stack_bytes_valid", 0)),
                                               int(kv.get("set_params_stack_bytes_invalid", 0))))
        data[name] = kv
        if rc != "0":
            why = {"3": "the MCU faulted", "124": "QEMU timed out", "2": "a measurement failed"}.get(rc, "nonzero exit")
            errors.append(f"{name}: exit status {rc} ({why})")
        head = next((line for line in out.read_text(errors="replace").splitlines() if line.startswith("QUAV ")), "")
        short = "steps=3000" not in head
        errs, worst = compare(name, trace, {"float": hf, "double": hd}[scalar], tol[scalar], short)
        errors += errs
        kv["worst_tol_fraction"] = f"{worst:.3f}"
        kv["flight"] = head.split("steps=")[-1] + " steps" if short else "3000 steps"
        res = result_fields(results)
        keys = ["issues_valid", "issues_invalid", "finite", "faults", "status"]
        if not short:
            keys += ["flags"]
        for key in keys:
            if res.get(key) != host_res[scalar].get(key):
                errors.append(f"{name}: RESULT {key}={res.get(key)}, host {host_res[scalar].get(key)}")
        print(f"{name}: {len(trace)} trace rows ({kv['flight']}) "
              + (f"within tolerance, worst |diff|/tol = {worst:.3f}" if not errs else "differ from the host's"))
        if any(k not in kv for k in ("quav_ctl_step.soft_double", "quav_ctl_step_full.soft_double",
                                     "quav_ctl_set_params.forbidden")):
            errors.append(f"{name}: the static check (analyze_elf.py) printed no result")
        for line in (d / f"{name}.static").read_text().splitlines() if (d / f"{name}.static").exists() else []:
            if line.startswith("ERROR"):
                errors.append(f"{name}: static check: {line[6:]}")

    print()
    print("| | " + " | ".join(f"{cpu} {scalar}" for _, _, cpu, scalar, _ in RUNS) + " |")
    print("|---|" + "---:|" * len(RUNS))
    rows = [
        ("instructions / `CascadeController::step_lean` (mean)", "step_instructions_mean"),
        ("instructions / step_lean (min .. max)", None),
        ("instructions / `CascadeController::step` with the diagnostics (mean)", "step_full_instructions_mean"),
        ("instructions / step, paper configuration (limits, mixer off)", "step_paper_config_instructions_mean"),
        ("instructions / `Plant::rk4_step` (mean)", "rk4_instructions_mean"),
        ("instructions / `set_params` (valid)", "set_params_instructions_valid"),
        ("instructions / `set_params` (rejected)", "set_params_instructions_invalid"),
        ("stack of `step()` [B], painted", "step_stack_bytes"),
        ("stack of `step()` [B], static call graph", "quav_ctl_step.stack_static_bytes"),
        ("stack of `set_params` [B], painted", "set_params_stack_bytes"),
        ("stack of `set_params` [B], static call graph", "quav_ctl_set_params.stack_static_bytes"),
        ("`sizeof(CascadeController)` [B]", "controller_bytes"),
        ("image text / data / bss [B]", None),
        ("library code + rodata [B] (controller_api.cpp, after gc)", None),
        ("library bss [B] (two controllers)", "controller_bss_bytes"),
        ("libm/libgcc reachable from the library [B]", "libm_libgcc_reachable_text_bytes"),
        ("instructions / libm `sin`, `cos`", None),
        ("instructions / libm `pow(x, 0.6)`, `cbrt`", None),
        ("instructions / libm `atan`, `fmod`", None),
        ("soft-double routines reachable from `step()`", "quav_ctl_step.soft_double"),
        ("flight compared with the host", "flight"),
        ("worst trace \\|diff\\| / tolerance", "worst_tol_fraction"),
    ]
    for label, key in rows:
        cells = []
        for name, *_ in RUNS:
            kv = data.get(name, {})
            if key:
                v = kv.get(key, "?")
                cells.append(f"{int(v):,}" if v.isdigit() else v.replace(",", ", "))
            elif label.startswith("instructions / step_lean (min"):
                cells.append(f"{int(kv.get('step_instructions_min', 0)):,} .. {int(kv.get('step_instructions_max', 0)):,}")
            elif label.startswith("instructions / libm"):
                a, b = [w.strip("`(,") for w in label.split()[3:] if w.startswith("`")][:2]
                a, b = a.split("(")[0], b.split("(")[0]
                cells.append(f"{int(kv.get(f'libm_{a}_instructions', 0)):,}, {int(kv.get(f'libm_{b}_instructions', 0)):,}")
            elif label.startswith("image"):
                cells.append(f"{kv.get('text', '?')} / {kv.get('data', '?')} / {kv.get('bss', '?')}")
            else:
                cells.append(f"{int(kv.get('controller_text_bytes', 0)):,} + {int(kv.get('controller_rodata_bytes', 0)):,}")
        print(f"| {label} | " + " | ".join(cells) + " |")

    print()
    print(f"math policy: {policy}" + ("" if policy == "fast" else " (the targets are the fast policy's; printed for comparison)"))
    for (name, key), limit in TARGETS.items():
        v = data.get(name, {}).get(key)
        if v is None or not v.isdigit():
            print(f"target {name} {key} <= {limit}: not measured")
            continue
        n = int(v)
        verdict = f"met ({limit - n:,} under)" if n <= limit else f"NOT met ({n / limit:.2f}x the target)"
        print(f"target {name} {key} <= {limit:,}: {n:,} {verdict}")

    for e in errors:
        print(f"ERROR {e}")
    print(f"embedded ({policy} policy): " + ("FAIL" if errors else "PASS"))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
