#!/usr/bin/env python3
"""Quantise a recording to the i16 counts a real sensor delivers, for the
firmware (scripts/mcu.sh, firmware/) and for the host on the same numbers.

    mcu_recording.py IN.csv --frame siana|pyshoe OUT_PREFIX [--seconds S]

Counts are those of an LSM6DS-class IMU at +-16 g and +-2000 deg/s:
0.488 mG and 70 mdeg/s per LSB (its datasheet sensitivities). In the
frame's input units that is 0.488 mG and 70 mdeg/s (siana: mG, mdeg/s) or
0.488e-3 * 9.80665 m/s^2 and 0.07 * pi / 180 rad/s (pyshoe: m/s^2, rad/s),
each rounded to f32 (the firmware's `I16Lsb`).

Writes OUT_PREFIX.bin (the firmware's embedded recording; layout in
firmware/src/main.rs) and OUT_PREFIX.csv: the values the firmware's
`push_i16` computes, count * lsb as one f32 multiplication, printed as the
exact decimal of that f32 (Python's repr of the float), so that the CLI's
f64 parse and `as f32` give back the very same f32: the host's --stream
runs on bit-identical input.
"""
import argparse
import csv
import math
import struct
import sys

COLUMNS = ["acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"]
FRAMES = {
    # id, acc input units per LSB, gyro input units per LSB, rate
    "siana": (0, 0.488, 70.0, 400.0),
    "pyshoe": (1, 0.488e-3 * 9.80665, 0.07 * math.pi / 180.0, 200.0),
}


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("input")
    ap.add_argument("out_prefix")
    ap.add_argument("--frame", choices=sorted(FRAMES), required=True)
    ap.add_argument("--seconds", type=float, default=None, help="keep the first S seconds")
    a = ap.parse_args()
    frame_id, acc_lsb, gyr_lsb, rate = FRAMES[a.frame]
    lsb = [f32(acc_lsb)] * 3 + [f32(gyr_lsb)] * 3
    with open(a.input, newline="") as f:
        rows = list(csv.DictReader(f))
    if a.seconds is not None:
        rows = rows[: int(round(a.seconds * rate))]
    counts = []
    clipped = 0
    for r in rows:
        c = []
        for k, name in enumerate(COLUMNS):
            q = round(float(r[name]) / lsb[k])
            if q > 32767 or q < -32768:
                clipped += 1
                q = max(-32768, min(32767, q))
            c.append(q)
        counts.append(c)
    with open(a.out_prefix + ".bin", "wb") as f:
        f.write(b"SIANAREC")
        f.write(struct.pack("<II", 1, frame_id))
        f.write(struct.pack("<ff", lsb[0], lsb[3]))
        f.write(struct.pack("<I", len(counts)))
        for c in counts:
            f.write(struct.pack("<6h", *c))
    with open(a.out_prefix + ".csv", "w", newline="") as f:
        f.write(",".join(COLUMNS) + "\n")
        for c in counts:
            # count * lsb is exact in f64 (15 + 24 bits); f32() rounds it as
            # the firmware's single f32 multiplication does.
            f.write(",".join(repr(f32(c[k] * lsb[k])) for k in range(6)) + "\n")
    print(
        f"mcu_recording: {a.input} -> {a.out_prefix}.bin/.csv: {len(counts)} samples at {rate:g} Hz "
        f"({len(counts) / rate:.1f} s), frame {a.frame}, LSB {lsb[0]!r} / {lsb[3]!r}, "
        f"{clipped} values clipped to the i16 range",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
