#!/usr/bin/env python3
"""Static checks of a mission firmware image (stdlib only; run by scripts/embedded.sh).

From the disassembly (arm-none-eabi-objdump -d) it builds the call graph (bl, b/b.w tail
calls between functions) and, for each root (the library entry points of
src/controller_api.hpp), lists what is reachable:
  * software floating-point double routines (__aeabi_d*, __aeabi_*2d, libgcc's *df*):
    on a Cortex-M4F each is an emulated double operation, tens of times slower;
  * hardware double instructions (.f64) per function, for the Cortex-M7 record;
  * heap (malloc, free, _sbrk), C++ runtime (__cxa_*, operator new) and I/O (printf,
    puts, _write) routines, which the library never calls;
  * indirect calls (blx rN), which the graph cannot follow (reported, and fatal if any
    is reachable, since the check would then be incomplete);
  * a static worst-case stack depth: the sum of frame sizes (push, vpush, sub sp in each
    prologue) along the deepest path.
From the linker map it takes the library's share of the image: the input sections of
controller_api.cpp (the library code, instantiated and inlined there) after
--gc-sections, and the size of the libm/libgcc functions reachable from the roots.

Usage: analyze_elf.py ELF MAP --root NAME[=forbid-soft-double] ... [--objdump TOOL]
Prints "STATIC key value" lines and "ERROR ..." lines; exit 1 on any error.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections import defaultdict

FUNC_RE = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
INSN_RE = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
TARGET_RE = re.compile(r"<([^>+]+)(\+0x[0-9a-f]+)?>")

# libgcc's double-precision soft-float routines: the ARM EABI names and the generic ones
# (__adddf3, __muldf3, __extendsfdf2, __truncdfsf2, __fixdfsi, __floatsidf, __eqdf2, ...).
SOFT_DOUBLE_RE = re.compile(
    r"^__aeabi_(d\w+|\w+2d|cdcmp\w+|cdrcmple)$|^__\w+df\d$|^__(fix|fixuns)df\w+$|^__truncdf\w+$")
FORBIDDEN_RE = re.compile(
    r"^(_?malloc|_malloc_r|_?free|_free_r|_?calloc|_?realloc|_sbrk|_sbrk_r|__cxa_\w+|_Znwj|_Znaj|_ZdlPv\w*|"
    r"_ZdaPv\w*|printf|_printf_r|iprintf|puts|_puts_r|_write|_write_r|fwrite|_fwrite_r|abort|__assert_func)$"
)


def disassemble(objdump: str, elf: str) -> dict[str, list[tuple[str, str]]]:
    out = subprocess.run([objdump, "-d", "--no-show-raw-insn", elf], check=True, capture_output=True, text=True).stdout
    funcs: dict[str, list[tuple[str, str]]] = {}
    cur: list[tuple[str, str]] | None = None
    for line in out.splitlines():
        m = FUNC_RE.match(line)
        if m:
            cur = funcs.setdefault(m.group(2), [])
            continue
        if cur is None:
            continue
        m = INSN_RE.match(line)
        if m:
            cur.append((m.group(2), m.group(3)))
    return funcs


def call_graph(funcs: dict[str, list[tuple[str, str]]]) -> tuple[dict[str, set[str]], dict[str, int]]:
    edges: dict[str, set[str]] = defaultdict(set)
    indirect: dict[str, int] = defaultdict(int)
    for name, insns in funcs.items():
        for op, args in insns:
            base = op.split(".")[0]
            if base in ("bl", "blx", "b") or re.match(r"^b(eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)$", base):
                m = TARGET_RE.search(args)
                if m and m.group(1) != name and m.group(1) in funcs:
                    edges[name].add(m.group(1))
                elif base == "blx" and not m:
                    indirect[name] += 1
            elif base == "bx" and not args.startswith("lr"):
                indirect[name] += 1
    return edges, indirect


BRANCH_COND_RE = re.compile(r"^b(eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)$")


def frame_bytes(insns: list[tuple[str, str]]) -> int:
    """Stack bytes a function's prologue reserves (push/stmdb, vpush/vstmdb, sub sp), read up
    to its first branch (the compiler may schedule other work into the prologue)."""
    total = 0
    for op, args in insns:
        base = op.split(".")[0]
        if base in ("b", "bl", "blx", "bx", "cbz", "cbnz", "pop", "ldmia") or BRANCH_COND_RE.match(base):
            break
        if base == "push" or (base == "stmdb" and args.startswith("sp!")):
            regs = re.search(r"\{([^}]*)\}", args)
            total += 4 * count_regs(regs.group(1) if regs else "")
        elif base == "vpush" or (base == "vstmdb" and args.startswith("sp!")):
            regs = re.search(r"\{([^}]*)\}", args)
            body = regs.group(1) if regs else ""
            total += (8 if "d" in body else 4) * count_regs(body)
        elif base in ("sub", "subw") and re.match(r"^sp,\s*(sp,\s*)?#", args):
            total += int(args.split("#")[1].split()[0], 0)
    return total


def count_regs(body: str) -> int:
    n = 0
    for part in body.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(re.sub(r"\D", "", b)) - int(re.sub(r"\D", "", a)) + 1
        elif part:
            n += 1
    return n


def reachable(edges: dict[str, set[str]], root: str) -> set[str]:
    seen, todo = {root}, [root]
    while todo:
        f = todo.pop()
        for g in edges.get(f, ()):
            if g not in seen:
                seen.add(g)
                todo.append(g)
    return seen


def worst_stack(edges: dict[str, set[str]], frames: dict[str, int], root: str) -> tuple[int, list[str]]:
    memo: dict[str, tuple[int, list[str]]] = {}

    def go(f: str, path: frozenset[str]) -> tuple[int, list[str]]:
        if f in memo:
            return memo[f]
        best: tuple[int, list[str]] = (0, [])
        for g in edges.get(f, ()):
            if g in path:  # recursion: not expected on these paths; cut it
                continue
            d, p = go(g, path | {g})
            if d > best[0]:
                best = (d, p)
        memo[f] = (frames.get(f, 0) + best[0], [f] + best[1])
        return memo[f]

    return go(root, frozenset([root]))


def symbol_sizes(nm: str, elf: str) -> dict[str, int]:
    out = subprocess.run([nm, "-S", elf], check=True, capture_output=True, text=True).stdout
    sizes: dict[str, int] = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2].lower() in ("t", "w"):
            sizes[parts[3]] = int(parts[1], 16)
    return sizes


def map_share(map_path: str, needle: str) -> dict[str, dict[str, int]]:
    """Bytes of the input sections kept from objects whose path contains `needle`, by
    output kind (text, rodata, data, bss), split into the controller's and the plant's
    (sections of quav_plant_rk4 and of quavctl::Plant, the simulation model)."""
    share = {k: {"text": 0, "rodata": 0, "data": 0, "bss": 0} for k in ("controller", "plant")}
    kept = False
    pending: str | None = None
    with open(map_path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.startswith("Linker script and memory map"):
                kept = True
                continue
            if not kept:
                continue
            m = re.match(r"^ (\.\S+|COMMON)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)\s*$", line)
            if m:
                add_share(share, m.group(1), int(m.group(3), 16), m.group(4), needle)
                pending = None
                continue
            m = re.match(r"^\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)\s*$", line)
            if m and pending:
                add_share(share, pending, int(m.group(2), 16), m.group(3), needle)
                pending = None
                continue
            m = re.match(r"^ (\.\S+)\s*$", line)
            pending = m.group(1) if m else None
    return share


def add_share(share: dict[str, dict[str, int]], sec: str, size: int, obj: str, needle: str) -> None:
    if needle not in obj or size == 0:
        return
    who = share["plant"] if ("quav_plant" in sec or "5PlantI" in sec) else share["controller"]
    for kind, prefix in (("text", ".text"), ("rodata", ".rodata"), ("data", ".data"), ("bss", ".bss"), ("bss", "COMMON")):
        if sec.startswith(prefix):
            who[kind] += size
            return


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("elf")
    ap.add_argument("map")
    ap.add_argument("--root", action="append", required=True,
                    help="entry point; NAME=forbid-soft-double makes a reachable soft-double routine an error")
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    ap.add_argument("--library-object", default="controller_api.cpp")
    args = ap.parse_args()

    funcs = disassemble(args.objdump, args.elf)
    edges, indirect = call_graph(funcs)
    frames = {f: frame_bytes(insns) for f, insns in funcs.items()}
    sizes = symbol_sizes(args.nm, args.elf)
    errors: list[str] = []
    all_reached: set[str] = set()

    for spec in args.root:
        root, _, policy = spec.partition("=")
        if root not in funcs:
            errors.append(f"root {root} not in the image")
            continue
        reach = reachable(edges, root)
        all_reached |= reach
        soft = sorted(f for f in reach if SOFT_DOUBLE_RE.match(f))
        forbidden = sorted(f for f in reach if FORBIDDEN_RE.match(f))
        ind = sorted(f for f in reach if indirect.get(f))
        f64 = {f: sum(1 for op, _ in funcs[f] if ".f64" in op or "f64" in op.split(".")[-1]) for f in reach}
        f64_own = sum(n for f, n in f64.items() if f.startswith("_Z") or f.startswith("quav_"))
        f64_lib = sum(n for f, n in f64.items() if not (f.startswith("_Z") or f.startswith("quav_")))
        depth, path = worst_stack(edges, frames, root)
        print(f"STATIC {root}.functions_reachable {len(reach)}")
        ext = sorted(f for f in reach if not (f.startswith("_Z") or f.startswith("quav_")))
        print(f"STATIC {root}.libm_libgcc {','.join(ext) if ext else 'none'}")
        print(f"STATIC {root}.soft_double {','.join(soft) if soft else 'none'}")
        print(f"STATIC {root}.f64_insns_library_code {f64_own}")
        print(f"STATIC {root}.f64_insns_libm {f64_lib}")
        print(f"STATIC {root}.forbidden {','.join(forbidden) if forbidden else 'none'}")
        print(f"STATIC {root}.indirect_calls {','.join(ind) if ind else 'none'}")
        print(f"STATIC {root}.stack_static_bytes {depth}")
        print(f"STATIC {root}.stack_static_path {' > '.join(f'{p}({frames.get(p, 0)})' for p in path)}")
        if policy == "forbid-soft-double" and soft:
            errors.append(f"{root} reaches software double routines: {', '.join(soft)}")
        if forbidden:
            errors.append(f"{root} reaches heap/runtime/I-O routines: {', '.join(forbidden)}")
        if ind:
            errors.append(f"{root} makes indirect calls the check cannot follow: {', '.join(ind)}")

    share = map_share(args.map, args.library_object)
    libm = sum(sizes.get(f, 0) for f in all_reached if not (f.startswith("_Z") or f.startswith("quav_")))
    for who in ("controller", "plant"):
        for kind in ("text", "rodata", "data", "bss"):
            print(f"STATIC {who}_{kind}_bytes {share[who][kind]}")
    print(f"STATIC libm_libgcc_reachable_text_bytes {libm}")
    for e in errors:
        print(f"ERROR {e}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
