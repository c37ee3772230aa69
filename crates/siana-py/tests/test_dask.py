"""examples/dask_cluster.py on a local Dask cluster (2 worker processes):
the gathered table equals siana.analyze run here, one row per recording, and
a bad recording is reported without stopping the others."""

import importlib.util
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import siana
from conftest import EXAMPLE, ROOT

distributed = pytest.importorskip("dask.distributed")


def load_example():
    spec = importlib.util.spec_from_file_location("dask_cluster", ROOT / "examples" / "dask_cluster.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def expected_row(example, recording, **options):
    r = example.analyze_one(recording, **options)
    return {k: r[k] for k in example.SUMMARY_COLUMNS}


def test_local_cluster_matches_sequential(tmp_path):
    example = load_example()
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    recordings = [EXAMPLE, str(bad)] + example.simulated(3, "pyshoe")
    options = {"preset": "pyshoe", "method": "gyro-zupt", "mass_kg": 70.0}
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        table = example.run(client, recordings, **options)
        # Both worker processes took part (5 tasks, 2 workers, 1 thread each).
        assert len(client.scheduler_info()["workers"]) == 2

    names = [EXAMPLE, str(bad)] + [name for name, _ in recordings[2:]]
    assert list(table.index) == names
    assert "the header has no column for acc_x (found 'a', 'b')" in table.loc[str(bad), "error"]
    good = [r for r in recordings if r != str(bad)]
    for rec in good:
        name = rec[0] if isinstance(rec, tuple) else rec
        assert pd.isna(table.loc[name, "error"])
        want = expected_row(example, rec, **options)
        for k, v in want.items():
            assert table.loc[name, k] == v, (name, k)
    # The example's summary really is siana's (not a re-computation).
    direct = siana.analyze(EXAMPLE, preset="pyshoe", mass_kg=70.0)["summary"]
    assert table.loc[EXAMPLE, "distance_m"] == direct["distance_m"]


def test_script_on_a_local_cluster(tmp_path):
    """The documented command line: a directory, --workers 2, --out CSV; exit 1 when one failed."""
    d = tmp_path / "season"
    d.mkdir()
    for k, speed in enumerate((1.2, 3.5)):
        rec = siana.simulate(speed_m_s=speed, strides=12, seed=k + 1)
        header = ",".join(siana.COLUMNS)
        np.savetxt(d / f"run{k}.csv", rec["data"], delimiter=",", header=header, comments="", fmt="%.17g")
    out = tmp_path / "summary.csv"
    run = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "dask_cluster.py"), str(d), "--workers", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0, run.stderr
    table = pd.read_csv(out, index_col="recording")
    assert list(table.index) == [str(d / "run0.csv"), str(d / "run1.csv")]
    assert (table["stride_count"] == 13).all()  # 12 strides: 13 right landings
    assert "2 analysed, 0 failed" in run.stderr
    # A running cluster, reached by its address as a real one would be
    # (--scheduler): here a LocalCluster on the loopback interface.
    (d / "broken.csv").write_text("acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n1,2,oops,4,5,6\n")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
    ) as cluster:
        run = subprocess.run(
            [sys.executable, str(ROOT / "examples" / "dask_cluster.py"), str(d), "--scheduler", cluster.scheduler_address],
            capture_output=True, text=True, timeout=300,
        )
    assert run.returncode == 1, run.stderr
    assert "FAILED" in run.stderr and "line 2, column 'acc_z'" in run.stderr
    assert "2 analysed, 1 failed" in run.stderr


def test_shared_data_on_a_local_cluster(data_dir):
    """Every pyshoe trial through the cluster: the same rows as sequentially."""
    example = load_example()
    recordings = example.find_recordings([str(data_dir / "pyshoe-vicon")])
    assert len(recordings) >= 30
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        table = example.run(client, recordings, preset="pyshoe")
    for rec in recordings:
        want = example.analyze_one(rec, preset="pyshoe")
        assert table.loc[rec, "error"] == want["error"] or (pd.isna(table.loc[rec, "error"]) and want["error"] is None)
        for k in example.SUMMARY_COLUMNS:
            if k in want:
                got = table.loc[rec, k]
                assert got == want[k] or (pd.isna(got) and want[k] is None), (rec, k)
