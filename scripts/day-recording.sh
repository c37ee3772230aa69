#!/usr/bin/env bash
# A 24-hour device recording (400 Hz, ≈34.6 M samples, ≈2.4 GB) for the
# scale test in docs/errors.md: one simulated 64 s run (70 strides, rests
# at both ends) repeated 1355 times with a continuous time_s, each copy's
# angular rates scaled by one of 41 factors within ±1 % so copies are not
# bit-identical (exact copies tie every peak, which no real recording does).
#   scripts/day-recording.sh OUT.csv   (needs target/release/siana)
set -euo pipefail
out="${1:?usage: scripts/day-recording.sh OUT.csv}"
bin="$(dirname "$0")/../target/release/siana"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" simulate --out "$tmp/min" --strides 70 --seed 5 >/dev/null
tail -n +2 "$tmp/min.csv" | cut -d, -f2- > "$tmp/body"
awk -v reps=1355 'BEGIN { print "time_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z" }
  { l[NR] = $0 }
  END {
    k = 0
    for (r = 0; r < reps; r++) {
      s = 1 + 0.0005 * (((r * 7919) % 41) - 20)
      for (i = 1; i <= NR; i++) {
        split(l[i], f, ",")
        printf "%.4f,%s,%s,%s,%.1f,%.1f,%.1f\n", k / 400.0, f[1], f[2], f[3], f[4] * s, f[5] * s, f[6] * s
        k++
      }
    }
  }' "$tmp/body" > "$out"
