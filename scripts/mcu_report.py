#!/usr/bin/env python3
"""The `mcu:` lines and the "On the MCU" section of docs/performance.md,
from scripts/mcu.sh's outputs in DIR (DIR/{sim,jog}.mcu.out, .elf,
f64.txt). Writes DIR/performance-mcu.md; prints the lines. With
--write-docs it also puts the section into docs/performance.md (replacing
the old one; scripts/bench.py keeps it when it rewrites the rest).

Numbers:
- instructions_per_sample: the CMSDK timer 0 ticks around push alone
  (less the same two timer reads with nothing between them), times 40
  (25 MHz of QEMU's virtual time at -icount shift=0, one instruction per
  ns), over the samples. Each reading is quantised to 40 instructions;
  summed over N samples that error is well under one instruction per sample.
- stack_bytes: the run's high-water mark (the stack painted after the
  analyser was built, read after finish()); the construction's own peak
  is printed apart (stack_init_bytes).
- static_ram_bytes: .data + .bss + .uninit of the ELF; flash_bytes:
  .vector_table + .text + .rodata + .data (its load image); the recording's
  .recording section apart.
"""
import re
import subprocess
import sys

TICK_INSTRUCTIONS = 40
CORE_HZ = 64e6
RATE_HZ = 400.0
# Assumptions for a real Cortex-M4F (ARM Cortex-M4 TRM, table 3-1 and the
# FPU's 7.2): most instructions 1 cycle, loads 2 (1 when pipelined), taken
# branches 2-4 (pipeline refill), VDIV.F32 / VSQRT.F32 14, other FPU ops 1;
# flash at 64 MHz needs wait states (e.g. 2 on an nRF52840 or STM32F4 class
# part), hidden for straight-line code by the flash cache / prefetch
# buffer, not after a taken branch to uncached code. We bound cycles per
# instruction between 1.25 (cache-resident loop) and 2.0 (branchy, cache
# misses) and take 1.5 as the estimate.
CPI_LOW, CPI_EST, CPI_HIGH = 1.25, 1.5, 2.0
# nRF52840 (Cortex-M4F, 64 MHz) product specification v1.7, CPU running
# from flash with cache enabled, DC/DC at 3 V: 3.3 mA (I_CPU,FLASH,CACHE,DCDC
# ~ 52 uA/MHz). Sleep and the sensor are not counted.
MCU = "nRF52840-class (Cortex-M4F, 64 MHz)"
RUN_MA, SUPPLY_V = 3.3, 3.0

TARGETS = {"instructions_per_sample": 2000, "stack_bytes": 8192, "ram_plus_stack": 48 * 1024, "flash_bytes": 128 * 1024}


def raw(path):
    for line in open(path):
        if line.startswith("mcu-raw:"):
            t = line.split()[1:]
            return {t[i]: int(t[i + 1]) for i in range(0, len(t) - 1, 2)}
    sys.exit(f"mcu_report: no mcu-raw line in {path}")


def sections(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", "-d", elf], capture_output=True, text=True, check=True).stdout
    s = {}
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+(\d+)", line)
        if m:
            s[m.group(1)] = int(m.group(2))
    return s


def numbers(d, name):
    r = raw(f"{d}/{name}.mcu.out")
    s = sections(f"{d}/{name}.elf")
    g = lambda k: s.get(k, 0)
    x = (r["push_ticks"] - r["empty_ticks"]) * TICK_INSTRUCTIONS / r["samples"]
    return {
        "samples": r["samples"],
        "strides": r["strides"],
        "x": x,
        "stack": r["stack_bytes"],
        "stack_init": r["stack_init_bytes"],
        "analyzer": r["analyzer_bytes"],
        "finish_instructions": r["finish_ticks"] * TICK_INSTRUCTIONS,
        # One push's reading is quantised to a tick: ± 40 instructions.
        "median": r["median_push_ticks"] * TICK_INSTRUCTIONS,
        "p99": r["p99_push_ticks"] * TICK_INSTRUCTIONS,
        "max": r["max_push_ticks"] * TICK_INSTRUCTIONS,
        "ram": g(".data") + g(".bss") + g(".uninit"),
        "flash": g(".vector_table") + g(".text") + g(".rodata") + g(".data"),
        "recording": g(".recording"),
    }


def main():
    d = sys.argv[1]
    runs = {name: numbers(d, name) for name in ("sim", "jog", "sim-size")}
    notes = {"sim": "", "jog": "   (jog: examples/pyshoe-jog.csv)", "sim-size": "   (sim, opt-level s)"}
    for name, n in runs.items():
        print(
            f"mcu: samples {n['samples']} strides {n['strides']} instructions_per_sample {n['x']:.0f} "
            f"stack_bytes {n['stack']} static_ram_bytes {n['ram']} flash_bytes {n['flash']}" + notes[name]
        )
    n = runs["sim"]
    def misses_of(n):
        m = []
        if n["x"] > TARGETS["instructions_per_sample"]:
            m.append(f"instructions per sample {n['x']:,.0f} > 2,000")
        if n["stack"] > TARGETS["stack_bytes"]:
            m.append(f"stack {n['stack']:,} B > 8 KiB")
        if n["ram"] + n["stack"] > TARGETS["ram_plus_stack"]:
            m.append(f"static RAM + stack {n['ram'] + n['stack']:,} B > 48 KiB")
        if n["flash"] > TARGETS["flash_bytes"]:
            m.append(f"flash {n['flash']:,} B > 128 KiB")
        return "met" if not m else "missed: " + "; ".join(m)

    misses = {"speed build (opt-level 3)": misses_of(n), "size build (opt-level s)": misses_of(runs["sim-size"])}
    for k, v in misses.items():
        print(f"mcu: targets, {k}: {v}")
    f64 = open(f"{d}/f64.txt").read().strip().splitlines()
    cyc = lambda cpi: n["x"] * cpi
    share = lambda cpi: cyc(cpi) * RATE_HZ / CORE_HZ
    ma = share(CPI_EST) * RUN_MA
    joules_h = ma * 1e-3 * SUPPLY_V * 3600
    longest_ms = n["max"] * CPI_EST / CORE_HZ * 1e3
    def row(label, f, target=""):
        return f"| {label} | " + " | ".join(f(runs[k]) for k in ("sim", "jog", "sim-size")) + f" | {target} |"

    rows = "\n".join(
        [
            row("samples / strides", lambda r: f"{r['samples']:,} / {r['strides']}", "strides as the host"),
            row("Thumb-2 instructions per sample (`push` alone), mean", lambda r: f"**{r['x']:,.0f}**", "≤ 2,000"),
            row("the median sample / the 99th percentile / the longest (± 40: one timer tick)", lambda r: f"{r['median']:,} / {r['p99']:,} / {r['max']:,}"),
            row("stack, run (painted, high-water)", lambda r: f"**{r['stack']:,} B**", "≤ 8 KiB"),
            row("stack, building the analyser (`StreamAnalyzer::new_in`, in place)", lambda r: f"{r['stack_init']:,} B"),
            row(f"static RAM (.data + .bss + .uninit; the analyser {n['analyzer']:,} B)", lambda r: f"**{r['ram']:,} B**", "+ stack ≤ 48 KiB"),
            row("flash without the recording", lambda r: f"**{r['flash']:,} B**", "≤ 128 KiB"),
            row("the recording (`.recording`)", lambda r: f"{r['recording']:,} B"),
            row("`finish()` (drains the delay line; with the JSON of the strides it hands over), instructions", lambda r: f"{r['finish_instructions']:,}"),
        ]
    )
    md = f"""## On the MCU

Generated by `scripts/mcu.sh` (this section is its `target/mcu/performance-mcu.md`;
do not edit by hand). The streaming driver built for `thumbv7em-none-eabihf`
(`firmware/`: `#![no_std]`, `#![no_main]`, cortex-m-rt, no allocator, no heap)
runs on QEMU's `mps2-an386` (Cortex-M4F) with `-icount shift=0`, fed an embedded
recording as an LSM6DS-class sensor delivers it: i16 counts at ±16 g (0.488 mG/LSB)
and ±2000 °/s (70 mdeg/s/LSB), through `StreamAnalyzer::push_i16` with
`StreamSettings::i16_lsb`. The host's `siana analyze --stream` on the same quantised
samples (`scripts/mcu_recording.py`) gives the same strides: every key and value
of every JSON line (`scripts/mcu_compare.py`: 1e-4 relative, f32 rounding).

| | simulated run (60 s, 400 Hz, 3 m/s) | bundled jog (`examples/pyshoe-jog.csv`, 200 Hz) | the run, built for size (`opt-level = "s"`) | target |
|---|---|---|---|---|
{rows}

Targets, on the simulated run: {"; ".join(f"{k} {v}" for k, v in misses.items())}.

f64 on the per-sample path (`scripts/mcu_f64.py`, a walk of the call graph of
the disassembly from the per-sample call):

```
{chr(10).join(f64)}
```

On a real Cortex-M4F at 64 MHz the instructions become cycles: most take 1,
loads 2, taken branches 2–4, VDIV.F32 and VSQRT.F32 14; flash needs wait states
at 64 MHz (2 on nRF52840/STM32F4-class parts), hidden by the flash cache or
prefetch for a loop this size but not on every branch. Assumed: {CPI_LOW}–{CPI_HIGH}
cycles per instruction, {CPI_EST} as the estimate, so {cyc(CPI_LOW):,.0f}–{cyc(CPI_HIGH):,.0f}
({cyc(CPI_EST):,.0f}) cycles per sample: at 400 Hz, **{100 * share(CPI_EST):.1f} %** of a
64 MHz core ({100 * share(CPI_LOW):.1f}–{100 * share(CPI_HIGH):.1f} %). For an {MCU}
at {RUN_MA} mA running from flash with cache (DC/DC, {SUPPLY_V:g} V; its product
specification), that is {ma * 1000:.0f} µA on average, **{ma:.3f} mAh per hour**
({joules_h:.2f} J per hour); the core sleeps the rest of the time (not counted,
nor the sensor and the radio).

The mean is above the median sample by {n['x'] - n['median']:,.0f} instructions: the work done once
per stride (its stance and swing read from the history, the cycle's events, the
metrics in soft-float `f64`, the summary's sums in `f32`: siana-core's
`f32-summary`, which the firmware enables), spread over the samples
(`scripts/mcu_profile.py target/mcu/sim.elf` shows it by function; the
firmware's `profile` feature samples the PC on a SysTick interrupt, a map by
source line in seconds, `SIANA_MCU_PROFILE=release-size` of the size build).

Real time: the median sample takes {n['median']:,} instructions, but the push
that reads a stride (its stance, swing and metrics) up to {n['max']:,}: at
{CPI_EST} cycles per instruction {longest_ms:.1f} ms on a 64 MHz core, {longest_ms / (1e3 / RATE_HZ):.1f} sample
periods at 400 Hz. A device must let the sensor's FIFO hold those samples
(LSM6DS-class parts buffer kilobytes) or run `push` outside the sample
interrupt; the memory and the results do not depend on when it runs.
"""
    open(f"{d}/performance-mcu.md", "w").write(md)
    if "--write-docs" in sys.argv[2:]:
        path = "docs/performance.md"
        text = open(path).read()
        i = text.find("\n## On the MCU\n")
        if i >= 0:
            j = text.find("\n## ", i + 1)
            tail = text[j + 1 :] if j >= 0 else ""
            text = text[: i + 1] + md + ("\n" + tail if tail else "")
        else:
            text = text.rstrip("\n") + "\n\n" + md
        open(path, "w").write(text)
        print(f"mcu_report: wrote the 'On the MCU' section of {path}")


if __name__ == "__main__":
    main()
