#!/usr/bin/env python3
"""Where the firmware's instructions go, per function (an emulated profile).

    mcu_profile.py FIRMWARE.elf [TOP]

Runs the firmware under QEMU (mps2-an386, -icount shift=0) with
`-d in_asm,exec,nochain` logged into a pipe: every translated block's
instruction count and every block executed, summed by the function the
block starts in (symbols as QEMU names them, mangled). Prints the TOP
functions (default 25) as instructions per pushed sample. Everything the
firmware runs is counted (its output formatting too), and inlined code
counts in the function it was inlined into. Build the firmware first
(scripts/mcu.sh leaves target/mcu/sim.elf and jog.elf; the jog's 3,838
samples take a few minutes, the run's 24,000 some more).
"""
import collections
import os
import re
import subprocess
import sys
import tempfile


def main():
    elf = sys.argv[1]
    top = int(sys.argv[2]) if len(sys.argv) > 2 else 25
    tmp = tempfile.mkdtemp()
    fifo = os.path.join(tmp, "qemu.log")
    os.mkfifo(fifo)
    # The firmware's output to a file, not a pipe: a full pipe would stop
    # QEMU while this reads the log.
    console = open(os.path.join(tmp, "out.txt"), "w+")
    q = subprocess.Popen(
        ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-semihosting-config", "enable=on,target=native",
         "-icount", "shift=0", "-kernel", elf, "-d", "in_asm,exec,nochain", "-D", fifo],
        stdout=console, stderr=subprocess.DEVNULL, text=True)
    trace = re.compile(r"^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/[0-9a-f]+\] (.*)$")
    size, per_fn = {}, collections.Counter()
    pc, n = None, 0
    with open(fifo, errors="replace", buffering=1 << 20) as f:
        try:
            import fcntl
            fcntl.fcntl(f.fileno(), fcntl.F_SETPIPE_SZ, 1 << 20)
        except (ImportError, AttributeError, OSError):
            pass
        for line in f:
            c = line[:1]
            if c == "0":
                if n == 0:
                    pc = int(line[2:10], 16)
                n += 1
            elif c == "T":
                if n:
                    size[pc], n = n, 0
                m = trace.match(line)
                if m:
                    per_fn[m.group(2).strip()] += size.get(int(m.group(1), 16), 0)
            elif c == "I":
                n = 0
    q.wait()
    console.seek(0)
    out = console.read()
    console.close()
    os.unlink(console.name)
    os.unlink(fifo)
    os.rmdir(tmp)
    raw = [l for l in out.splitlines() if l.startswith("mcu-raw:")]
    if not raw:
        sys.exit("mcu_profile: the firmware printed no mcu-raw line")
    samples = int(raw[0].split()[2])
    total = sum(per_fn.values())
    print(f"mcu_profile: {total:,} instructions in all, {total / samples:,.0f} per sample ({samples} samples)")
    for name, v in per_fn.most_common(top):
        print(f"{v / samples:9.1f} {100 * v / total:5.1f}%  {name}")


if __name__ == "__main__":
    main()
