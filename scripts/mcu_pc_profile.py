#!/usr/bin/env python3
"""Where push's instructions go on the emulated Cortex-M4F, by sampling.

    scripts/mcu_pc_profile.py [TOP] [FUNCTION_SUBSTRING [DEPTH]]

Builds the firmware with its `profile` feature (firmware/src/profile.rs:
a SysTick interrupt every ≈ 930 instructions of virtual time records the
interrupted PC while a push runs) on scripts/mcu.sh's simulated run
(target/mcu/sim.bin: run scripts/mcu.sh once first), runs it under QEMU and
prints the TOP functions (default 25) by their share of the samples. With
FUNCTION_SUBSTRING, also that function's samples by source line (DEPTH:
how many inlining levels, outermost first, default 1; addr2line -i).
Inlined code counts in the function it was inlined into.
SIANA_MCU_PROFILE=release-size profiles the size build (opt-level "s").
Seconds, where
scripts/mcu_profile.py (every executed block, exact) takes minutes.
"""
import bisect
import collections
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "target", "mcu")


def main():
    args = sys.argv[1:]
    top = int(args[0]) if args else 25
    fn = args[1] if len(args) > 1 else None
    depth = int(args[2]) if len(args) > 2 else 1
    rec = os.path.join(OUT, "sim.bin")
    if not os.path.exists(rec):
        sys.exit("mcu_pc_profile: no target/mcu/sim.bin (run scripts/mcu.sh first)")
    env = dict(os.environ, SIANA_RECORDING=rec)
    # SIANA_MCU_PROFILE=release-size: the size build (opt-level "s").
    profile = os.environ.get("SIANA_MCU_PROFILE", "release")
    subprocess.run(["cargo", "build", "-q", "--profile", profile, "--features", "profile"], cwd=os.path.join(ROOT, "firmware"), env=env, check=True)
    elf = os.path.join(OUT, "prof.elf")
    subprocess.run(["cp", os.path.join(ROOT, f"firmware/target/thumbv7em-none-eabihf/{profile}/siana-firmware"), elf], check=True)
    out = subprocess.run(
        ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-semihosting-config", "enable=on,target=native",
         "-icount", "shift=0", "-kernel", elf],
        capture_output=True, text=True, timeout=600, check=True,
    ).stdout
    syms = []
    nm = subprocess.run(["arm-none-eabi-nm", "-C", "-S", "--defined-only", elf], capture_output=True, text=True, check=True).stdout
    for line in nm.splitlines():
        p = line.split(None, 3)
        if len(p) == 4 and p[2].lower() == "t":
            syms.append((int(p[0], 16), int(p[1], 16), p[3]))
    syms.sort()
    starts = [s[0] for s in syms]

    def name(a):
        i = bisect.bisect_right(starts, a) - 1
        return syms[i][2] if i >= 0 and a < syms[i][0] + syms[i][1] + 4 else "?"

    hist = []
    for line in out.splitlines():
        if line.startswith("prof:"):
            _, a, c = line.split()
            hist.append((int(a, 16), int(c)))
    total = sum(c for _, c in hist)
    if total == 0:
        sys.exit("mcu_pc_profile: no samples")
    by = collections.Counter()
    for a, c in hist:
        by[name(a)] += c
    print(f"mcu_pc_profile: {total} samples during push")
    for n, c in by.most_common(top):
        print(f"{100 * c / total:5.1f}%  {n}")
    if fn:
        pcs = [(a, c) for a, c in hist if fn in name(a)]
        r = subprocess.run(["arm-none-eabi-addr2line", "-e", elf, "-i", "-a"], input="\n".join(hex(a) for a, _ in pcs),
                           capture_output=True, text=True, check=True).stdout
        blocks, cur = [], None
        for line in r.splitlines():
            if line.startswith("0x"):
                cur = []
                blocks.append(cur)
            elif cur is not None:
                cur.append(line.split("/src/")[-1] if "/src/" in line else line)
        lines = collections.Counter()
        for (a, c), b in zip(pcs, blocks):
            lines[" <- ".join(reversed(b[-depth:])) if b else "?"] += c
        print(f"mcu_pc_profile: {fn} by line")
        for l, c in lines.most_common(40):
            print(f"  {100 * c / total:5.2f}%  {l}")


if __name__ == "__main__":
    main()
