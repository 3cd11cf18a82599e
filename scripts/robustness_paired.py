#!/usr/bin/env python3
"""The robustness issue's paired criterion from a study's flights.csv (docs/vehicles.md).

    python scripts/robustness_paired.py DIR/robustness/flights.csv

Prints, per sample: how many the ARSMC, SMC, BSMC and PID fly, the ARSMC's divergences, and
the share of the samples that any law flies which the ARSMC flies too.
"""
import csv, sys, collections
rows = list(csv.DictReader(open(sys.argv[1])))
by = collections.defaultdict(dict)
for r in rows: by[r["sample"]][r["controller"]] = r["outcome"]
n = len(by); any_fly = [s for s, d in by.items() if any(o == "flies" for o in d.values())]
ar = [s for s, d in by.items() if d.get("asmc-arsmc") == "flies"]
ar_any = [s for s in any_fly if by[s].get("asmc-arsmc") == "flies"]
cnt = {c: sum(d.get(c) == "flies" for d in by.values()) for c in ("asmc-arsmc", "asmc-smc", "asmc-bsmc", "pid")}
div = sum(d.get("asmc-arsmc") == "diverges" for d in by.values())
print(f"n={n} arsmc flies {cnt['asmc-arsmc']}, smc {cnt['asmc-smc']}, bsmc {cnt['asmc-bsmc']}, pid {cnt['pid']}; arsmc diverges {div}; "
      f"any law flies {len(any_fly)}, arsmc flies {len(ar_any)} of them = {100*len(ar_any)/max(1,len(any_fly)):.1f} %")
