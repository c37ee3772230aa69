#!/usr/bin/env bash
# The streaming driver on an emulated Cortex-M4F (issue 20): builds the
# firmware (firmware/) for thumbv7em-none-eabihf with a quantised recording
# embedded, runs it under QEMU's mps2-an386 with -icount shift=0 (one
# virtual nanosecond per instruction), checks its strides against the
# host's `siana analyze --stream` on the same samples, checks that no f64
# routine is reachable per sample, and prints
#   mcu: samples N strides K instructions_per_sample X stack_bytes S static_ram_bytes R flash_bytes F
# for the simulated 60 s run (and a line for the bundled jog), and writes
# the "On the MCU" section of docs/performance.md to
# target/mcu/performance-mcu.md (SIANA_MCU_WRITE_DOCS=1 scripts/mcu.sh
# puts it into docs/performance.md).
#
# SIANA_MCU_FEATURES=profile builds the firmware with those features too;
# SIANA_MCU_NO_GAIT=1 without its default `gait` (the stream's calibration
# from the gait when no rest comes: docs/streaming.md), to measure its cost.
#
# Installs qemu-system-arm and binutils-arm-none-eabi with apt-get when
# missing. Outside CI it prints SKIPPED and exits 0 when it cannot; in CI
# (CI=true) that is a failure.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=target/mcu
mkdir -p "$out"

skip() {
  if [ "${CI:-}" = "true" ]; then
    echo "mcu: FAILED (a skip is a failure in CI): $*" >&2
    exit 1
  fi
  echo "mcu: SKIPPED: $*"
  exit 0
}

need_apt=()
command -v qemu-system-arm >/dev/null || need_apt+=(qemu-system-arm)
command -v arm-none-eabi-objdump >/dev/null || need_apt+=(binutils-arm-none-eabi)
if [ ${#need_apt[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" = 0 ] || sudo="sudo -n"
  if command -v apt-get >/dev/null && { [ -z "$sudo" ] || sudo -n true 2>/dev/null; }; then
    echo "mcu: installing ${need_apt[*]} (apt-get)"
    # A failed install is judged below (SKIPPED outside CI, a failure in CI).
    $sudo apt-get update -qq >/dev/null || true
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need_apt[@]}" >/dev/null || true
  fi
fi
command -v qemu-system-arm >/dev/null || skip "qemu-system-arm is not installed and could not be installed"
command -v arm-none-eabi-objdump >/dev/null || skip "arm-none-eabi-objdump (binutils-arm-none-eabi) is missing"
rustup target add thumbv7em-none-eabihf >/dev/null 2>&1 || rustup target list --installed | grep -q thumbv7em-none-eabihf \
  || skip "the thumbv7em-none-eabihf target could not be installed"

echo "mcu: siana-core without alloc for thumbv7em-none-eabihf (the stream needs no allocator)"
cargo build -q -p siana-core --no-default-features --target thumbv7em-none-eabihf --release

echo "mcu: host CLI, recordings"
cargo build -q --release -p siana-cli
siana=$root/target/release/siana
"$siana" simulate --out "$out/sim-src" --strides 90 --speed 3 --seed 1 >/dev/null
python3 scripts/mcu_recording.py "$out/sim-src.csv" "$out/sim" --frame siana --seconds 60
python3 scripts/mcu_recording.py examples/pyshoe-jog.csv "$out/jog" --frame pyshoe
# The jog cut to 1.9-11.5 s, no rest at either end: the firmware calibrates
# from the gait (the default `gait` feature) and must print the host's strides.
python3 - "$out/jog-norest-src.csv" <<'PY'
import sys
lines = open("examples/pyshoe-jog.csv").read().splitlines()
keep = [lines[0]] + [l for l in lines[1:] if 1.9 <= float(l.split(",")[0]) < 11.5]
open(sys.argv[1], "w").write("\n".join(keep) + "\n")
PY
python3 scripts/mcu_recording.py "$out/jog-norest-src.csv" "$out/jog-norest" --frame pyshoe

elf=firmware/target/thumbv7em-none-eabihf/release/siana-firmware
profile="--release"
run() { # name preset (the recording is $name without a -size suffix)
  local name=$1 preset=$2 rec=${1%-size}
  (cd firmware && SIANA_RECORDING="$root/$out/$rec.bin" cargo build -q $profile ${SIANA_MCU_NO_GAIT:+--no-default-features} ${SIANA_MCU_FEATURES:+--features "$SIANA_MCU_FEATURES"})
  cp "$elf" "$out/$name.elf"
  timeout 600 qemu-system-arm -M mps2-an386 -nographic -semihosting-config enable=on,target=native \
    -icount shift=0 -kernel "$out/$name.elf" >"$out/$name.mcu.out" 2>"$out/$name.mcu.err" || {
    echo "mcu: the firmware failed on $name:" >&2; cat "$out/$name.mcu.err" >&2; exit 1; }
  "$siana" analyze --stream "$out/$rec.csv" --preset "$preset" >"$out/$name.host.jsonl"
  python3 scripts/mcu_compare.py "$out/$name.host.jsonl" "$out/$name.mcu.out"
}
run sim siana
run jog pyshoe
if [ -z "${SIANA_MCU_NO_GAIT:-}" ]; then
  run jog-norest pyshoe
  grep -h '"source":"gait"' "$out/jog-norest.mcu.out" >/dev/null \
    || { echo "mcu: the jog without rests was not calibrated from the gait" >&2; exit 1; }
  echo "mcu: jog without rests (1.9-11.5 s, calibrated from the gait): $(tail -1 "$out/jog-norest.mcu.out")"
fi
# The size-optimised build (opt-level "s", firmware/Cargo.toml), on the run.
elf=firmware/target/thumbv7em-none-eabihf/release-size/siana-firmware
profile="--profile release-size"
run sim-size siana

echo "mcu: f64 on the per-sample path (disassembly of the sim firmware)"
arm-none-eabi-objdump -d -C --no-show-raw-insn "$out/sim.elf" >"$out/sim.dis"
# Stops: work done once per stride (emit: the stride's turn and stance
# rotation; pop_ready: its f64 metrics, built when it is returned, and the
# summary's sums; summary: the f64 summary; read_cycle: a cycle's events; close_stance: a stance
# closed at its swing's peak, or once after 0.5 s standing still, or when a
# stride is overdue, and its swing read) or once at calibration (start,
# start_saved, replace_rest, and the rest search's finish_run: its window
# and run sums are f32, the calibration from them f64).
python3 scripts/mcu_f64.py "$out/sim.dis" siana_firmware::push_sample \
  --stop "StreamAnalyzer<_>::emit" --stop "StreamAnalyzer<_>::pop_ready" \
  --stop "StreamAnalyzer<_>::summary" \
  --stop "StreamAnalyzer<_>::start" --stop "StreamAnalyzer<_>::replace_rest" \
  --stop "StreamAnalyzer<_>::start_from_gait" \
  --stop "CycleDetector::read_cycle" --stop "Strapdown::close_stance" \
  --stop "RestCalibrator::finish_run" | tee "$out/f64.txt"

# SIANA_MCU_WRITE_DOCS=1: also write the section into docs/performance.md.
python3 scripts/mcu_report.py "$out" ${SIANA_MCU_WRITE_DOCS:+--write-docs} | tee "$out/report.txt"
