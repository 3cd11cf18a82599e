#!/usr/bin/env python3
"""Peak stack of entry points from GCC's -fcallgraph-info=su files (.ci, VCG graphs).

    stack_peak.py FILE.ci... --limit NAME=BYTES [--limit NAME=BYTES ...]

For every NAME (a C symbol, e.g. quav_stack_step_f) the deepest path of the call graph
below it is summed from the per-function static frames GCC wrote (the same numbers as
-fstack-usage's .su files; a "dynamic,bounded" frame counts with its bound). Fails (exit 1)
when a peak exceeds its limit, when a function on a path has an unbounded dynamic frame, when the graph has a cycle (recursion), or when
NAME is missing. Calls that leave the translation unit (libm's powf, cbrtf, sinf, ...) have
no frame in the graph; they are listed and counted as 0 bytes: their stack is measured on
the MCU by scripts/embedded.sh (stack painting), not here.
"""
from __future__ import annotations

import argparse
import re
import sys
from collections import defaultdict

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "((?:[^"\\]|\\.)*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
FRAME = re.compile(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)")


def load(files: list[str]) -> tuple[dict[str, tuple[int, str, str]], dict[str, set[str]]]:
    nodes: dict[str, tuple[int, str, str]] = {}
    edges: dict[str, set[str]] = defaultdict(set)
    for f in files:
        text = open(f, encoding="utf-8").read()
        for title, label in NODE.findall(text):
            m = FRAME.search(label)
            name = label.split("\\n", 1)[0]
            nodes[title] = (int(m.group(1)), m.group(2), name) if m else (-1, "external", name)
        for src, dst in EDGE.findall(text):
            edges[src].add(dst)
    return nodes, edges


CTOR_DTOR_C1 = re.compile(r"([CD])1E(v|[^v])")


def alias(n: str, nodes: dict[str, tuple[int, str, str]]) -> str:
    """The node of a complete-object constructor or destructor (Itanium C1 / D1), which GCC
    emits as an alias of the base-object one (C2 / D2) that the graph holds."""
    if n in nodes:
        return n
    alt = CTOR_DTOR_C1.sub(lambda m: m.group(1) + "2E" + m.group(2), n)
    return alt if alt in nodes else n


def peak(root: str, nodes: dict[str, tuple[int, str, str]], edges: dict[str, set[str]],
         problems: list[str], externals: set[str]) -> tuple[int, list[str]]:
    memo: dict[str, tuple[int, list[str]]] = {}
    active: set[str] = set()

    def go(n: str) -> tuple[int, list[str]]:
        n = alias(n, nodes)
        if n in memo:
            return memo[n]
        if n in active:
            problems.append(f"recursion through {nodes.get(n, (0, '', n))[2]}")
            return 0, []
        size, kind, name = nodes.get(n, (-1, "external", n))
        if kind == "external":
            externals.add(name)
            return 0, []
        if kind not in ("static", "dynamic,bounded"):  # GCC: "bounded" = the number is the bound
            problems.append(f"{name}: {kind} frame (unbounded)")
        active.add(n)
        best: tuple[int, list[str]] = (0, [])
        for d in sorted(edges.get(n, ())):
            sub = go(d)
            if sub[0] > best[0]:
                best = sub
        active.discard(n)
        memo[n] = (size + best[0], [f"{name} {size} B"] + best[1])
        return memo[n]

    return go(root)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--limit", action="append", default=[], metavar="NAME=BYTES")
    ap.add_argument("--tag", default="", help="label printed with each line (the compiler)")
    a = ap.parse_args()
    nodes, edges = load(a.files)
    status = 0
    for spec in a.limit:
        name, _, limit_s = spec.partition("=")
        limit = int(limit_s)
        roots = [t for t, (_, _, label) in nodes.items() if t.endswith(":" + name) or t == name]
        if not roots:
            print(f"stack {a.tag} {name}: NOT FOUND in the call graph")
            status = 1
            continue
        problems: list[str] = []
        externals: set[str] = set()
        total, path = peak(roots[0], nodes, edges, problems, externals)
        ok = total <= limit and not problems
        status |= 0 if ok else 1
        print(f"stack {a.tag} {name}: {total} B peak (limit {limit} B) {'ok' if ok else 'FAIL'}")
        print("    deepest path: " + " > ".join(path))
        if externals:
            print("    calls outside the unit, counted 0 B: " + ", ".join(sorted(externals)))
        for p in problems:
            print("    problem: " + p)
    return status


if __name__ == "__main__":
    sys.exit(main())
