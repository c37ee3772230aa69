#!/usr/bin/env python3
"""Where the instructions of one `siana analyze` process go, by stage.

    scripts/callgrind_stages.py CALLGRIND_OUT SAMPLES [CALLGRIND_OUT ...]

reads `callgrind_annotate --inclusive=yes` of each callgrind output file (a
run of `valgrind --tool=callgrind --callgrind-out-file=F siana analyze FILE
-q`) and prints a Markdown table: the inclusive instructions of each stage's
entry function, per sample, one column per file (e.g. before and after).
scripts/bench.py calls `stage_rows` for docs/performance.md.

A stage is the inclusive cost of the function that runs it (the first name
found of its list: functions are renamed and moved; a stage none of whose
names is found shows "—"); "the rest" rows are differences, so the rows add
up to the whole process.
"""

import re
import subprocess
import sys

# (label, entry functions: the first found counts; None = computed below).
STAGES = [
    ("read the input (`input::reader::read_csv` or `input::npy::read_npy`)",
     ["siana_cli::input::reader::read_csv", "siana_cli::input::npy::read_npy"]),
    ("input checks: units, plausibility (`input::check_recording`)",
     # A file's checks (read again for the hint at a fitting preset after
     # a failure) are inlined into `load_recording`: their `checked_ref`,
     # which the Python package's `check_recording` calls too.
     ["siana_cli::input::check_recording", "siana_cli::input::checked_ref"]),
    ("calibration, Phase I (`calibration::series::calibrate_series`)",
     ["siana_core::calibration::series::calibrate_series"]),
    # Since issue 21's memory steps the stances are found on the inertial
    # series read on the fly (`strapdown_stances`); the series itself is
    # made afterwards, in the raw one's place (in "the rest of analyze").
    ("stances on the inertial frame, gyro clipping (`strides::strapdown::strapdown_stances`)",
     ["siana_core::strides::strapdown::strapdown_stances",
      "siana_core::strides::strapdown::strapdown_input"]),
    ("Kalman filter + RTS smoother and the strides' length SD, every pass "
     "(`strapdown::kalman_trajectory_each_with_error`)",
     ["siana_core::strides::strapdown::kalman_trajectory_each_with_error",
      "siana_core::strides::eskf::driver::estimate_each_restoring_with_error",
      "siana_core::strides::eskf::driver::estimate_each_restoring",
      "siana_core::strides::eskf::estimate_each_restoring",
      "siana_core::strides::strapdown::kalman_trajectory_each"]),
]
# Parts of the Kalman row (indented): the smoother's backward pass.
SMOOTHER = ["siana_core::strides::eskf::smoother::transfer",
            "siana_core::strides::eskf::smoother::hand_out"]
LOAD = "siana_cli::input::load_recording"
# The pipeline's entry: `analyze_owned` since the CLI hands its series over
# (`analyze` borrows and copies), `analyze` before.
ANALYZE = ["siana_core::pipeline::analyze_owned", "siana_core::pipeline::analyze"]
FOOT = "siana_cli::input::foot::analyze_foot"


def inclusive(cg):
    """{function name: inclusive instructions} and the total of a callgrind file."""
    out = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", cg],
                         capture_output=True, text=True, check=True).stdout
    total = int(re.search(r"^\s*([\d,]+) .*PROGRAM TOTALS", out, re.M).group(1).replace(",", ""))
    cost = {}
    for line in out.splitlines():
        m = re.match(r"^\s*([\d,]+) \([ \d.%]+\)\s+\S*?:(.+?)(?: \[.*\])?$", line)
        if not m:
            continue
        name = m.group(2).strip()
        v = int(m.group(1).replace(",", ""))
        # A function appears once per file it was inlined from: the largest
        # is the function's own inclusive cost.
        cost[name] = max(cost.get(name, 0), v)
    return cost, total


def first(cost, names):
    for n in names:
        if n in cost:
            return cost[n]
    return None


def stage_rows(cg):
    """[(label, instructions or None)], the whole process last."""
    cost, total = inclusive(cg)
    rows = []
    for label, names in STAGES:
        rows.append((label, first(cost, names)))
        if names is STAGES[-1][1]:
            back = [cost.get(n) for n in SMOOTHER]
            rows.append(("  of which the smoother's backward pass (`smoother::transfer`, "
                         "`smoother::hand_out`)",
                         sum(back) if all(b is not None for b in back) else None))
    analyze = next((cost[n] for n in ANALYZE if n in cost), None)
    load, foot = cost.get(LOAD), cost.get(FOOT)
    read, check = rows[0][1], rows[1][1]
    if None not in (load, read, check):
        rows.insert(2, ("the rest of loading (columns, units, the series)", load - read - check))
    inner = [v for label, v in rows[3:] if not label.startswith("  ")]
    if analyze is not None and all(v is not None for v in inner):
        rows.append(("events, stride read-off, metrics: the rest of `pipeline::analyze`",
                     analyze - sum(inner)))
    if None not in (load, foot):
        rows.append(("output, start-up and exit: the rest of the process", total - load - foot))
    rows.append(("whole process", total))
    return rows


def table(files, samples, labels=None):
    per = [stage_rows(f) for f in files]
    labels = labels or files
    lines = ["| stage | " + " | ".join(f"{l}: instructions | per sample" for l in labels) + " |",
             "|---|" + "---|---|" * len(files)]
    # Rows by label: a file whose profile lacks a stage (or a difference
    # row) shows "—" there, the others stay in their rows.
    labels_all = []
    for rows in per:
        labels_all += [label for label, _ in rows if label not in labels_all]
    by_label = [dict(rows) for rows in per]
    for label in labels_all:
        cells = []
        for rows in by_label:
            v = rows.get(label)
            cells.append("— | —" if v is None else f"{v:,} | {v / samples:,.0f}")
        name = f"&nbsp;&nbsp;{label.strip()}" if label.startswith("  ") else label
        if label == "whole process":
            name = f"**{label}**"
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    n = int(sys.argv[2])
    print(table([sys.argv[1]] + sys.argv[3:], n))
