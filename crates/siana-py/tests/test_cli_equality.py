"""`siana.analyze` gives exactly the CLI's JSON (`siana analyze … --json`).

Exact equality, no tolerance: both run the same Rust pipeline on the same
f64 samples (the CLI's CSV reader, or the same values through numpy) and
the same JSON renderer; serde_json's shortest round-trip floats parse back
to the same doubles in Python.
"""

import numpy as np
import pandas as pd
import pytest

import siana
from conftest import EXAMPLE, ROOT, diff


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        ({}, []),
        ({"mass_kg": 70.0}, ["--mass", "70"]),
        ({"method": "seed", "mass_kg": 62.5}, ["--method", "seed", "--mass", "62.5"]),
        ({"method": "zupt", "rest_s": (0, 2.5)}, ["--method", "zupt", "--rest", "0:2.5"]),
        ({"method": "kalman", "acc_solver": "qhadam", "seed": 3}, ["--method", "kalman", "--acc-solver", "qhadam", "--seed", "3"]),
    ],
    ids=["default", "mass", "seed-method", "zupt-rest", "kalman-qhadam"],
)
def test_csv_path_equals_cli_key_by_key(cli, kwargs, flags):
    expected = cli("analyze", EXAMPLE, "--preset", "pyshoe", *flags)
    got = siana.analyze(EXAMPLE, preset="pyshoe", **kwargs)
    assert diff(got, expected) == []
    assert got["summary"]["stride_count"] > 5  # the comparison is not of two empty results


def test_overrides_equal_cli(cli):
    """Unit/axis/rate overrides reach the same frame as the CLI's flags."""
    flags = ["--preset", "gaitmap", "--rate", "200", "--gyro-unit", "rad/s", "--acc-unit", "m/s2", "--axes", "y,x,-z"]
    expected = cli("analyze", EXAMPLE, *flags)
    got = siana.analyze(EXAMPLE, preset="gaitmap", rate_hz=200, gyro_unit="rad/s", acc_unit="m/s2", axes="y,x,-z")
    assert diff(got, expected) == []


def test_numpy_array_equals_csv():
    """The same samples as an (n, 6) array: the same result (numpy's parser
    and Rust's are both correctly rounded, so the doubles are identical)."""
    table = np.loadtxt(EXAMPLE, delimiter=",", skiprows=1)
    assert table.shape[1] == 7  # time_s + six columns
    got = siana.analyze(table[:, 1:], preset="pyshoe", name=EXAMPLE)
    assert diff(got, siana.analyze(EXAMPLE, preset="pyshoe")) == []


def test_dataframe_equals_csv_any_column_order_and_case():
    df = pd.read_csv(EXAMPLE)
    shuffled = df[["gyr_z", "time_s", "acc_y", "acc_x", "gyr_x", "acc_z", "gyr_y"]]
    shuffled.columns = [c.upper() for c in shuffled.columns]
    got = siana.analyze(shuffled, preset="pyshoe", name=EXAMPLE)
    assert diff(got, siana.analyze(EXAMPLE, preset="pyshoe")) == []


def test_default_names():
    rows = np.loadtxt(EXAMPLE, delimiter=",", skiprows=1)[:, 1:]
    assert siana.analyze(rows, preset="pyshoe")["input"]["path"] == "<array>"
    df = pd.DataFrame(rows, columns=siana.COLUMNS)
    assert siana.analyze(df, preset="pyshoe")["input"]["path"] == "<DataFrame>"


def test_simulate_equals_cli_simulate(siana_bin, tmp_path, cli):
    """`siana.simulate` gives the rows and truth `siana simulate` writes, and
    their analysis equals the CLI's analysis of that file."""
    import json
    import subprocess

    prefix = tmp_path / "run"
    subprocess.run(
        [siana_bin, "simulate", "--out", str(prefix), "--speed", "2.5", "--strides", "12", "--seed", "4", "--preset", "pyshoe"],
        check=True,
        capture_output=True,
    )
    rec = siana.simulate(speed_m_s=2.5, strides=12, seed=4, preset="pyshoe")
    file_rows = np.loadtxt(f"{prefix}.csv", delimiter=",", skiprows=1)[:, 1:]
    assert rec["rate_hz"] == 200.0
    assert np.array_equal(rec["data"], file_rows)
    assert diff(rec["truth"], json.loads(open(f"{prefix}.truth.json").read())) == []
    expected = cli("analyze", f"{prefix}.csv", "--preset", "pyshoe", "--mass", "70")
    got = siana.analyze(rec["data"], preset="pyshoe", mass_kg=70, name=f"{prefix}.csv")
    assert diff(got, expected) == []


def test_saved_calibration_errors(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not a calibration written by `siana calibrate`"):
        siana.analyze(EXAMPLE, preset="pyshoe", calibration=bad)
    with pytest.raises(ValueError, match="cannot read the calibration"):
        siana.analyze(EXAMPLE, preset="pyshoe", calibration=tmp_path / "missing.json")
    with pytest.raises(ValueError, match="do not apply"):
        siana.analyze(EXAMPLE, preset="pyshoe", calibration=bad, seed=1)


@pytest.mark.parametrize("as_dict", [False, True], ids=["json-file", "dict"])
def test_evaluate_equals_cli(siana_bin, tmp_path, as_dict):
    """`siana.evaluate` gives `siana evaluate --json`: from the analysis
    file, or from the dict `siana.analyze` returned (then only the
    `analysis_source` naming differs)."""
    import json
    import subprocess

    reference = "examples/pyshoe-jog.reference.csv"
    analysis = tmp_path / "a.json"
    out = tmp_path / "e.json"
    subprocess.run([siana_bin, "analyze", EXAMPLE, "--preset", "pyshoe", "--json", str(analysis), "-q"], check=True)
    subprocess.run(
        [siana_bin, "evaluate", str(analysis), "--reference", reference, "--json", str(out)],
        check=True,
        capture_output=True,
    )
    expected = json.loads(out.read_text())
    if as_dict:
        got = siana.evaluate(siana.analyze(EXAMPLE, preset="pyshoe"), reference)
        assert got.pop("analysis_source") == EXAMPLE
        expected.pop("analysis_source")
    else:
        got = siana.evaluate(analysis, reference)
    assert diff(got, expected) == []
    assert len(got["strides"]["pairs"]) >= 5  # not two empty evaluations


def test_evaluate_errors(tmp_path):
    result = siana.analyze(EXAMPLE, preset="pyshoe")
    with pytest.raises(ValueError, match="cannot read"):
        siana.evaluate(tmp_path / "missing.json", "examples/pyshoe-jog.reference.csv")
    with pytest.raises(ValueError, match="reference_format"):
        siana.evaluate(result, "examples/pyshoe-jog.reference.csv", reference_format="vicon")
    with pytest.raises(ValueError, match="gaitmap"):
        siana.evaluate(result, "examples/pyshoe-jog.reference.csv", left_reference="x.csv")
    odd = tmp_path / "odd.csv"
    odd.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="cannot tell the reference format"):
        siana.evaluate(result, odd)


def test_calibrate_equals_cli_and_its_dict_is_reusable(siana_bin, tmp_path, cli):
    """`siana.calibrate` gives the file `siana calibrate` writes, and the
    dict (or the file it wrote) used as `calibration=` gives `analyze
    --calibration`'s JSON. Calibrated on a simulated rest, applied to the
    example: a calibration that is not the example's own."""
    import json
    import subprocess

    prefix = tmp_path / "device"
    subprocess.run(
        [siana_bin, "simulate", "--out", str(prefix), "--speed", "2", "--strides", "4", "--seed", "9", "--preset", "pyshoe"],
        check=True,
        capture_output=True,
    )
    cli_file = tmp_path / "cli.json"
    subprocess.run(
        [siana_bin, "calibrate", f"{prefix}.csv", "--preset", "pyshoe", "--out", str(cli_file)],
        check=True,
        capture_output=True,
    )
    py_file = tmp_path / "py.json"
    c = siana.calibrate(f"{prefix}.csv", preset="pyshoe", out=py_file)
    assert py_file.read_bytes() == cli_file.read_bytes()
    assert diff(c, json.loads(cli_file.read_text())) == []
    expected = cli("analyze", EXAMPLE, "--preset", "pyshoe", "--calibration", str(cli_file))
    assert diff(siana.analyze(EXAMPLE, preset="pyshoe", calibration=c), expected) == []
    assert diff(siana.analyze(EXAMPLE, preset="pyshoe", calibration=py_file), expected) == []
    assert expected["calibration"] != siana.analyze(EXAMPLE, preset="pyshoe")["calibration"]  # the saved one was used
    # An array gives the same numbers as its CSV (named as given).
    rows = np.loadtxt(f"{prefix}.csv", delimiter=",", skiprows=1)[:, 1:]
    from_array = siana.calibrate(rows, preset="pyshoe", name="device")
    assert from_array["source"] == "device"
    assert diff({**from_array, "source": c["source"]}, c) == []


def test_pose_calibration_equals_cli(siana_bin, tmp_path, cli):
    """`siana.calibrate(poses=True)` writes the file of `siana calibrate
    --poses`, and `calibration=` with it gives `analyze --calibration`'s JSON."""
    import json
    import subprocess

    prefix = tmp_path / "poses"
    subprocess.run(
        [siana_bin, "simulate", "--poses", "12", "--seed", "5", "--out", str(prefix), "--preset", "pyshoe"],
        check=True,
        capture_output=True,
    )
    cli_file = tmp_path / "cli.json"
    subprocess.run(
        [siana_bin, "calibrate", f"{prefix}.csv", "--poses", "--preset", "pyshoe", "--out", str(cli_file)],
        check=True,
        capture_output=True,
    )
    py_file = tmp_path / "py.json"
    c = siana.calibrate(f"{prefix}.csv", preset="pyshoe", poses=True, out=py_file)
    assert py_file.read_bytes() == cli_file.read_bytes()
    assert c["kind"] == "poses" and c["fit"]["model"] == "full"
    expected = cli("analyze", EXAMPLE, "--preset", "pyshoe", "--calibration", str(cli_file))
    # The file by its path: the CLI's JSON exactly (the note and
    # input.pose_calibration name the file).
    assert diff(siana.analyze(EXAMPLE, preset="pyshoe", calibration=str(cli_file)), expected) == []
    # The dict: the same but for where the calibration came from, which a
    # dict cannot name.
    from_dict = siana.analyze(EXAMPLE, preset="pyshoe", calibration=c)
    assert from_dict["input"]["pose_calibration"] == "passed to analyze()"
    rest = [d for d in diff(from_dict, expected)
            if not d.startswith(("$.input.pose_calibration:", "$.summary.notes[0]:"))]
    assert rest == []
    assert "passed to analyze()" in from_dict["summary"]["notes"][0]
    # rest_s with a pose calibration: the recording's own rest, as `--rest`.
    expected_rest = cli("analyze", EXAMPLE, "--preset", "pyshoe", "--calibration", str(cli_file),
                        "--rest", "0:1.5")
    got = siana.analyze(EXAMPLE, preset="pyshoe", calibration=str(cli_file), rest_s=(0, 1.5))
    assert diff(got, expected_rest) == []
    # ... and refused with a rest's calibration, as the CLI refuses it.
    rest_cal = siana.calibrate(EXAMPLE, preset="pyshoe")
    with pytest.raises(ValueError, match="rest's calibration"):
        siana.analyze(EXAMPLE, preset="pyshoe", calibration=rest_cal, rest_s=(0, 1.5))
    with pytest.raises(ValueError, match="static poses"):
        siana.calibrate(EXAMPLE, preset="pyshoe", poses=True)


def test_calibrate_errors(tmp_path):
    k = np.arange(1000)
    # Turning throughout (3 rad/s, beyond any gyro offset): no rest, and no
    # gait to calibrate from either.
    moving = np.column_stack([5 * np.sin(0.3 * k), 0 * k, -9.81 + 0 * k, 3 + 0.5 * np.sin(0.2 * k), 0 * k, 0 * k])
    with pytest.raises(ValueError, match="no rest found"):
        siana.calibrate(moving, preset="pyshoe")
    # A 0.5 s rest alone is enough, as for `siana calibrate`.
    still = np.tile([0.0, 0.0, -9.81, 0.0, 0.0, 0.0], (100, 1))
    assert siana.calibrate(still, preset="pyshoe")["rest_s"] == [0.0, 0.5]
    # The output is never written over the input recording.
    rec = tmp_path / "rest.csv"
    rec.write_text("acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n" + "0,0,-9.81,0,0,0\n" * 100)
    with pytest.raises(ValueError, match="is the input recording"):
        siana.calibrate(rec, preset="pyshoe", out=rec)
    assert rec.read_text().startswith("acc_x")
    with pytest.raises(ValueError, match="not a calibration"):
        siana.analyze(EXAMPLE, preset="pyshoe", calibration={"format": 1})


@pytest.mark.parametrize("method", ["gyro-zupt", "zupt"])
def test_trajectory_equals_cli_trajectory_csv(siana_bin, tmp_path, method):
    """`siana.trajectory` is the table `analyze --trajectory` writes, cell
    for cell (the same Rust writer), from a path and from an array."""
    import subprocess

    out = tmp_path / "traj.csv"
    subprocess.run(
        [siana_bin, "analyze", EXAMPLE, "--preset", "pyshoe", "--method", method, "--trajectory", str(out), "-q"],
        check=True,
        cwd=ROOT,
    )
    expected = pd.read_csv(out)
    got = siana.trajectory(EXAMPLE, preset="pyshoe", method=method)
    pd.testing.assert_frame_equal(got, expected)
    rows = pd.read_csv(EXAMPLE)[["acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"]].to_numpy()
    pd.testing.assert_frame_equal(siana.trajectory(rows, preset="pyshoe", method=method), expected)


def test_trajectory_refuses_the_seed_method():
    with pytest.raises(ValueError, match="integrates each stride apart"):
        siana.trajectory(EXAMPLE, preset="pyshoe", method="seed")
