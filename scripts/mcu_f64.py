#!/usr/bin/env python3
"""Which soft-float f64 routines (`__aeabi_d*`, and the f32<->f64
conversions `__aeabi_f2d` / `__aeabi_d2f`) the firmware's per-sample call
reaches (scripts/mcu.sh).

    mcu_f64.py DISASSEMBLY.txt ROOT_SUBSTRING [--stop SUBSTRING ...]

Reads `objdump -d -C` output (demangled), builds the static call graph from
direct calls and tail calls (`bl`, `b`/`b.w` to another function's symbol)
and walks it from the function whose name contains ROOT_SUBSTRING. Walks
stop at functions whose names contain a --stop substring: the work done
once per stride or once at calibration, never per sample (they are kept
out of line with #[inline(never)] so the disassembly can tell them apart);
what lies behind them is listed apart. Indirect calls (function pointers,
`blx rN`) cannot be followed; the Cortex-M4F firmware's only ones are in
core::fmt (output formatting, outside the timed push).

--known SUBSTRING: per-sample code with f64 that another change owns
(reported, not failed; each named in scripts/mcu.sh with its owner).

Exit 1 if an f64 routine is reachable on the per-sample path outside them.
"""
import re
import sys
from collections import deque

F64 = re.compile(r"^__aeabi_(d[a-z0-9]*|f2d|[li]2d|ul2d|ui2d)$")


def parse(path):
    graph, cur = {}, None
    head = re.compile(r"^[0-9a-f]+ <(.+)>:$")
    call = re.compile(r"\s(?:bl|blx|b|b\.w|b\.n)\s+[0-9a-f]+ <(.+?)(?:\+0x[0-9a-f]+)?>\s*$")
    for line in open(path, errors="replace"):
        m = head.match(line.strip())
        if m:
            cur = m.group(1)
            graph.setdefault(cur, set())
            continue
        if cur is None:
            continue
        c = call.search(line)
        if c and c.group(1) != cur:
            graph[cur].add(c.group(1))
    return graph


def walk(graph, roots, stops):
    seen, parent = set(roots), {r: None for r in roots}
    q = deque(roots)
    stopped = set()
    while q:
        f = q.popleft()
        for g in sorted(graph.get(f, ())):
            if g in seen:
                continue
            if any(s in g for s in stops):
                stopped.add(g)
                continue
            seen.add(g)
            parent[g] = f
            q.append(g)
    return seen, parent, stopped


def chain(parent, f):
    out = []
    while f is not None:
        out.append(f)
        f = parent[f]
    return " <- ".join(out)


def main():
    args = sys.argv[1:]
    path, root = args[0], args[1]
    stops = [args[i + 1] for i, a in enumerate(args) if a == "--stop"]
    known = [args[i + 1] for i, a in enumerate(args) if a == "--known"]
    graph = parse(path)
    roots = [f for f in graph if root in f]
    if not roots:
        print(f"mcu_f64: no function named like {root!r} in the disassembly")
        sys.exit(1)
    seen, parent, stopped = walk(graph, roots, stops + known)
    known_hit = sorted(f for f in stopped if any(k in f for k in known))
    stopped = {f for f in stopped if f not in known_hit}
    bad = sorted(f for f in seen if F64.match(f))
    print(f"mcu_f64: {len(seen)} functions reachable per sample from {roots[0]}")
    for f in bad:
        print(f"  per-sample f64: {f}: {chain(parent, f)}")
    # What the once-per-stride / once-per-calibration work reaches.
    later, _, _ = walk(graph, sorted(stopped), [])
    d_later = sorted(f for f in later if F64.match(f))
    print(
        f"mcu_f64: behind the per-stride/calibration entries ({', '.join(sorted(stopped)) or 'none reached'}): "
        f"{len(d_later)} f64 routines ({', '.join(d_later) or 'none'})"
    )
    for k in known_hit:
        behind, _, _ = walk(graph, [k], stops)
        d = sorted(f for f in behind if F64.match(f))
        print(f"mcu_f64: KNOWN per-sample f64 in {k} (reported, not failed): {', '.join(d) or 'none'}")
    if not bad:
        print("mcu_f64: no f64 routine on the per-sample path" + (" outside the known ones above" if known_hit else ""))
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
