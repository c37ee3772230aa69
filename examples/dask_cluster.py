#!/usr/bin/env python3
"""Analyse many recordings on a Dask cluster and gather one summary table.

`siana.analyze` runs on the workers (one task per recording, the GIL
released while the Rust pipeline works); Dask's scheduler spreads the tasks,
retries on lost workers and gathers the rows. A recording that fails
(bad CSV, no stride…) gives a row with its error; the others still finish.

Local machine (a LocalCluster of worker processes, started and stopped here):

    python examples/dask_cluster.py ../shared/data/pyshoe-vicon --preset pyshoe \\
        --workers 2 --out summary.csv

A real cluster: start a scheduler and workers where `siana` is installed
(`pip install ./crates/siana-py` on each) and the recordings are readable
at the same paths (a shared file system):

    dask scheduler                        # on one machine; prints tcp://HOST:8786
    dask worker tcp://HOST:8786           # on each worker machine
    python examples/dask_cluster.py /shared/season/ --scheduler tcp://HOST:8786

Without files, `--simulate N` analyses N simulated runs (a demo that needs
no data). Exit code: 0 when every recording was analysed, 1 otherwise.
See docs/python.md.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any, Dict, Iterable, List, Optional

import siana

#: The summary columns the table keeps (docs/output.md, `summary`).
SUMMARY_COLUMNS = [
    "stride_count",
    "step_count",
    "distance_m",
    "duration_s",
    "mean_stride_time_s",
    "mean_stride_length_m",
    "mean_mean_speed_m_s",
    "mean_stance_time_s",
    "mean_vertical_oscillation_m",
]


def find_recordings(paths: Iterable[str]) -> List[str]:
    """CSV recordings among `paths` (files, or directories searched one level
    deep), sorted; skips the `*.reference.csv` / `*.vicon.csv` companions of
    the shared data."""
    found = []
    for p in paths:
        if os.path.isdir(p):
            for name in sorted(os.listdir(p)):
                if name.endswith(".csv") and name.count(".") == 1:
                    found.append(os.path.join(p, name))
        else:
            found.append(p)
    return sorted(found)


def analyze_one(recording: Any, **options: Any) -> Dict[str, Any]:
    """One row of the table: the recording's summary, or its error.

    `recording` is a CSV path or a (name, array) pair; runs on a worker.
    """
    if isinstance(recording, tuple):
        name, data = recording
        options = dict(options, name=name)
    else:
        name, data = recording, recording
    row: Dict[str, Any] = {"recording": name, "error": None}
    try:
        result = siana.analyze(data, **options)
    except ValueError as e:  # bad input: reported, the batch goes on
        row["error"] = str(e)
        return row
    row.update({k: result["summary"][k] for k in SUMMARY_COLUMNS})
    row["method"] = result["method"]
    return row


def run(client, recordings: List[Any], **options: Any):
    """Maps `analyze_one` over `recordings` on `client`'s cluster and returns
    a pandas DataFrame, one row per recording in input order."""
    import pandas as pd

    futures = client.map(analyze_one, recordings, pure=False, **options)
    rows = client.gather(futures)
    table = pd.DataFrame(rows).set_index("recording")
    for column in ("stride_count", "step_count"):  # whole numbers, empty on failure
        if column in table:
            table[column] = table[column].astype("Int64")
    return table


def simulated(n: int, preset: str) -> List[Any]:
    """`n` simulated runs from 1.5 to 4.5 m/s, as (name, array) pairs."""
    out = []
    for k in range(n):
        speed = 1.5 + 3.0 * k / max(n - 1, 1)
        rec = siana.simulate(speed_m_s=speed, strides=20, seed=k + 1, preset=preset)
        out.append((f"sim-{speed:.2f}ms-seed{k + 1}", rec["data"]))
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="*", help="CSV files or directories of them")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    ap.add_argument("--preset", default="siana", choices=siana.PRESETS)
    ap.add_argument("--method", default="gyro-zupt", choices=siana.METHODS)
    ap.add_argument("--mass-kg", type=float, default=None)
    ap.add_argument("--simulate", type=int, default=0, metavar="N", help="also analyse N simulated runs")
    ap.add_argument("--out", help="write the table as CSV here")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    recordings: List[Any] = find_recordings(args.paths) + simulated(args.simulate, args.preset)
    if not recordings:
        ap.error("no recordings: give CSV files or directories, or --simulate N")
    options = {"preset": args.preset, "method": args.method, "mass_kg": args.mass_kg}

    if args.scheduler:
        with Client(args.scheduler) as client:
            table = run(client, recordings, **options)
    else:
        # One thread per process: the pipeline is single-threaded and CPU-bound.
        with LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster, Client(cluster) as client:
            table = run(client, recordings, **options)

    if args.out:
        table.to_csv(args.out)
    with_pd_options(lambda: print(table.drop(columns=["error"]).to_string()))
    failed = table[table["error"].notna()]
    for name, err in failed["error"].items():
        print(f"FAILED {name}: {err}", file=sys.stderr)
    print(f"{len(table) - len(failed)} analysed, {len(failed)} failed", file=sys.stderr)
    return 1 if len(failed) else 0


def with_pd_options(f):
    import pandas as pd

    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 3):
        f()


if __name__ == "__main__":
    sys.exit(main())
