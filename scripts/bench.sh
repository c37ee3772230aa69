#!/usr/bin/env bash
# Regenerates docs/performance.md: every number on it measured in one run.
#
#   scripts/bench.sh            # full run (≈ 10 min on 2 cores)
#   BASELINE=/path/to/old/siana scripts/bench.sh   # adds an older binary's
#                                                  # whole-process times beside
#
# Needs the Rust toolchain, Python 3 with venv, valgrind and util-linux's
# taskset (apt-get install valgrind util-linux, done here when missing).
# Installs gaitmap 2.6.0 into a venv under target/bench/venv (network only
# for that pip install; siana itself never needs it).
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/bench
mkdir -p "$out"

need_apt=()
command -v valgrind >/dev/null || need_apt+=(valgrind)
command -v taskset >/dev/null || need_apt+=(util-linux)
[ -x /usr/bin/time ] || need_apt+=(time)
if [ ${#need_apt[@]} -gt 0 ]; then
    apt-get update -qq && apt-get install -y -qq "${need_apt[@]}"
fi

if ! "$out/venv/bin/python" -c 'import gaitmap' 2>/dev/null; then
    python3 -m venv "$out/venv"
    "$out/venv/bin/pip" install -q 'gaitmap==2.6.0'
fi

cargo build --release -p siana-cli
# Criterion: calibration and in-process batch throughput (one core).
taskset -c 0 cargo bench -p siana-lab --bench throughput 2>&1 | tee "$out/criterion.log" | grep -E '^[a-z].*/|time:|thrpt:'

exec "$out/venv/bin/python" scripts/bench.py
