#!/usr/bin/env python3
"""Compare the firmware's JSON lines with the host's `siana analyze --stream`
on the same quantised samples (scripts/mcu.sh).

    mcu_compare.py HOST.jsonl MCU.out

Same records in the same order, the same keys, equal strings, booleans
and nulls, and numbers within TOL relative (see below). Prints the largest
difference; exits 1 on any mismatch.

Tolerance: both sides run the same Rust code on bit-identical f32 input
(mcu_recording.py), IEEE-754 f32 on both (SSE on x86-64, the FPU's
single precision on the Cortex-M4F, no fused multiply-add contraction in
Rust) and f64 in software (soft-float, correctly rounded as IEEE asks):
so the strides are expected to agree exactly. What can differ is libm's
and the compiler's freedom in the order of f32 operations across
targets (e.g. a vectorised sum on x86), each within f32 rounding: a
relative 2^-23 ≈ 1.2e-7 per operation; a stride's metric passes through
some hundreds of samples' integration, so we allow 1e-4 relative (or
1e-6 absolute near zero), still far below any metric's resolution
(docs/output.md prints lengths to the mm on 1 m strides: 1e-3).
"""
import json
import math
import sys

REL = 1e-4
ABS = 1e-6


def records(path):
    out = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("{"):
                out.append(json.loads(line))
    return out


worst = [0.0, ""]


def same(a, b, where):
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
        return a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        d = abs(a - b)
        scale = max(abs(a), abs(b))
        rel = d / scale if scale > 0 else 0.0
        if d > ABS and rel > worst[0]:
            worst[0], worst[1] = rel, where
        return d <= ABS or d <= REL * scale
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            print(f"{where}: keys differ: {sorted(set(a) ^ set(b))}")
            return False
        return all(same(a[k], b[k], f"{where}.{k}") for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y, f"{where}[{i}]") for i, (x, y) in enumerate(zip(a, b)))
    return False


def main():
    host, mcu = records(sys.argv[1]), records(sys.argv[2])
    hs = [r for r in host if r.get("record") == "stride"]
    ms = [r for r in mcu if r.get("record") == "stride"]
    ok = True
    if len(hs) != len(ms) or len(host) != len(mcu):
        print(f"mcu_compare: {len(ms)} strides on the MCU, {len(hs)} on the host")
        ok = False
    for i, (h, m) in enumerate(zip(host, mcu)):
        if not same(h, m, f"record {i}"):
            print(f"mcu_compare: record {i} ({h.get('record')}) differs:\n  host {json.dumps(h)}\n  mcu  {json.dumps(m)}")
            ok = False
            break
    print(
        f"mcu_compare: {len(ms)} strides, {len(mcu)} records; largest relative difference "
        f"{worst[0]:.2e}{' at ' + worst[1] if worst[1] else ''} (tolerance {REL:g} relative or {ABS:g} absolute)"
    )
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
