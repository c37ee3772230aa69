#!/usr/bin/env bash
# Short fuzz run of every target in fuzz/ (cargo-fuzz + libFuzzer).
# cargo-fuzz needs nightly compiler flags; with only a stable toolchain,
# RUSTC_BOOTSTRAP=1 unlocks them. When cargo-fuzz cannot be installed or the
# build fails, prints a visible SKIPPED and exits 0 (CI must not depend on
# it being possible); a crash found by a run fails the script.
#   scripts/fuzz.sh [SECONDS_PER_TARGET]   (default 60)
set -uo pipefail
cd "$(dirname "$0")/.."
secs="${1:-60}"
skip() { echo "fuzz SKIPPED: $*"; exit 0; }

if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "installing cargo-fuzz …"
  cargo install cargo-fuzz --locked >/dev/null 2>&1 || skip "cargo-fuzz could not be installed"
fi
export RUSTC_BOOTSTRAP=1
targets=$(cd fuzz && cargo fuzz list 2>/dev/null) || skip "cargo fuzz list failed"
[ -n "$targets" ] || skip "no fuzz targets"
for t in $targets; do
  if ! (cd fuzz && cargo fuzz build -O "$t" >/dev/null 2>"target-$t-build.log"); then
    tail -20 "fuzz/target-$t-build.log" 2>/dev/null
    rm -f "fuzz/target-$t-build.log"
    skip "the fuzz target $t does not build here (nightly flags unavailable?)"
  fi
  rm -f "fuzz/target-$t-build.log"
  echo "fuzzing $t for ${secs} s"
  mkdir -p "fuzz/corpus/$t"
  # -seed: deterministic start; -max_len bounds one input (a few KiB of CSV).
  out=$(cd fuzz && cargo fuzz run -O "$t" "corpus/$t" -- -max_total_time="$secs" -seed=1 -max_len=8192 -print_final_stats=1 2>&1)
  rc=$?
  echo "$out" | grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb|Done )" || true
  if [ $rc -ne 0 ]; then
    echo "$out" | tail -40
    echo "fuzz FAILED: $t crashed (the input is in fuzz/artifacts/$t/)"
    exit 1
  fi
done
echo "fuzz: all targets ran ${secs} s without a crash"
