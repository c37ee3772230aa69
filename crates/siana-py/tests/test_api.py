"""The Python API: inputs, errors, determinism, DataFrame helpers, docs."""

import math

import numpy as np
import pandas as pd
import pytest

import siana
from conftest import EXAMPLE, diff


@pytest.fixture(scope="module")
def sim():
    return siana.simulate(speed_m_s=3.0, strides=10, seed=1)


@pytest.fixture(scope="module")
def result(sim):
    return siana.analyze(sim["data"], preset=sim["preset"])


def test_result_has_the_documented_keys(result):
    assert list(result) == [
        "format", "method", "stride_boundary", "input", "calibration", "events", "strides", "summary", "mounting",
    ]
    assert result["format"] == "siana-analysis/1"
    assert result["method"] == "gyro-zupt"
    assert set(result["events"]) == {
        "right_initial_contact_s", "right_toe_off_s", "left_initial_contact_s", "left_toe_off_s",
    }
    assert result["input"]["sample_rate_hz"] == 400.0


def test_simulated_run_finds_every_stride(sim, result):
    """The simulator's truth is the oracle: on a clean 3 m/s run gyro-zupt
    detects every stride (docs/accuracy.md: 120 of 120 at each speed)."""
    truth = sim["truth"]
    assert len(result["strides"]) == len(truth["strides"]) == 10
    detected = np.array(result["events"]["right_initial_contact_s"])
    actual = np.array(truth["events"]["right_initial_contact_s"])
    assert len(detected) == len(actual)
    # docs/accuracy.md measures gyro-zupt's D_o at 3 m/s on the simulator:
    # RMSE 2.7 ms, 95 % limits -1.9 ... 5.6 ms. 10 ms (4 samples at 400 Hz)
    # bounds every landing with margin; a landing read at another phase of
    # the gait cycle would be off by 100 ms or more.
    assert np.max(np.abs(detected - actual)) < 0.010


def test_deterministic(sim):
    a = siana.analyze(sim["data"], preset="siana", mass_kg=70)
    b = siana.analyze(sim["data"].copy(), preset="siana", mass_kg=70)
    assert diff(a, b) == []
    again = siana.simulate(speed_m_s=3.0, strides=10, seed=1)
    assert np.array_equal(again["data"], sim["data"])
    other = siana.simulate(speed_m_s=3.0, strides=10, seed=2)
    assert not np.array_equal(other["data"][: len(sim["data"])], sim["data"][: len(other["data"])])


def test_threads_give_the_same_results(sim):
    """Threads may analyse side by side (the GIL is released while the
    pipeline works); each gets exactly the sequential result."""
    from concurrent.futures import ThreadPoolExecutor

    speeds = (1.5, 2.5, 3.5, 4.5)
    recs = [siana.simulate(speed_m_s=v, strides=8, seed=3) for v in speeds]
    sequential = [siana.analyze(r["data"]) for r in recs]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(lambda r: siana.analyze(r["data"]), recs))
    for a, b in zip(threaded, sequential):
        assert diff(a, b) == []


def test_non_contiguous_and_integer_arrays(sim):
    """Fortran order, a strided view and Python lists are the same samples."""
    expected = siana.analyze(sim["data"], preset="siana")
    assert diff(siana.analyze(np.asfortranarray(sim["data"]), preset="siana"), expected) == []
    wide = np.zeros((len(sim["data"]), 12))
    wide[:, ::2] = sim["data"]
    assert diff(siana.analyze(wide[:, ::2], preset="siana"), expected) == []
    assert diff(siana.analyze(sim["data"][:1000].tolist(), preset="siana"),
                siana.analyze(sim["data"][:1000], preset="siana")) == []


@pytest.mark.parametrize(
    "data, kwargs, message",
    [
        (np.zeros((10, 5)), {}, "expected shape (n, 6)"),
        (np.zeros(6), {}, "expected shape (n, 6)"),
        (np.zeros((0, 6)), {}, "no samples"),
        ([["a"] * 6], {}, "must be numbers"),
        (None, {}, "expected shape"),
        (pd.DataFrame({"acc_x": [1.0]}), {}, "no column 'acc_y'"),
        ("no/such/file.csv", {}, "no/such/file.csv: cannot read"),
        (EXAMPLE, {"preset": "apple"}, "invalid value 'apple' for preset: expected one of siana, pyshoe, gaitmap"),
        (EXAMPLE, {"method": "fast"}, "invalid value 'fast' for method"),
        (EXAMPLE, {"acc_unit": "furlongs"}, "invalid value 'furlongs' for acc_unit"),
        (EXAMPLE, {"gyro_unit": "rpm"}, "invalid value 'rpm' for gyro_unit"),
        (EXAMPLE, {"acc_solver": "magic"}, "invalid value 'magic' for acc_solver"),
        (EXAMPLE, {"preset": "pyshoe", "beta": 0.1}, "method='gyro-zupt' uses its own dynamic β"),
        (EXAMPLE, {"preset": "pyshoe", "axes": "x,x,z"}, "each of x, y, z must appear once"),
        (EXAMPLE, {"preset": "pyshoe", "rest_s": "1-2"}, "for rest_s"),
        (EXAMPLE, {"preset": "pyshoe", "rest_s": (5, 1)}, "rest_s (5, 1): invalid setting `rest`"),
        (EXAMPLE, {"preset": "pyshoe", "rate_hz": -5}, "invalid setting `rate`"),
        (EXAMPLE, {"preset": "pyshoe", "rate_hz": 400}, "pass --rate 200"),
        (EXAMPLE, {"preset": "pyshoe", "mass_kg": -70}, "invalid setting `mass`"),
        (EXAMPLE, {"name": "x"}, "name applies to arrays"),
        (EXAMPLE, {"preset": "pyshoe", "sensor_yaw": "backward"}, "invalid value 'backward' for sensor_yaw"),
        (EXAMPLE, {"preset": "pyshoe", "sensor_yaw": True}, "invalid value True for sensor_yaw"),
    ],
)
def test_bad_input_raises_value_error(data, kwargs, message):
    with pytest.raises(ValueError) as e:
        siana.analyze(data, **kwargs)
    assert message in str(e.value)


def test_non_finite_and_impossible_values_name_line_and_column(sim):
    rows = sim["data"].copy()
    rows[7, 4] = np.nan
    with pytest.raises(ValueError, match=r"<array>: line 9, column 'gyr_y': 'NaN' is not finite"):
        siana.analyze(rows)
    rows[7, 4] = 0.0
    rows[3, 1] = 1e12  # mG: far beyond any IMU; the CLI's message and hint
    with pytest.raises(ValueError, match=r"line 5, column 'acc_y'.*--acc-unit"):
        siana.analyze(rows)


def test_dataframe_time_column_is_checked():
    df = pd.read_csv(EXAMPLE)
    df.loc[100, "time_s"] = df.loc[99, "time_s"]  # a repeated timestamp
    with pytest.raises(ValueError, match=r"<DataFrame>: line 102, column 'time_s'"):
        siana.analyze(df, preset="pyshoe")


def test_gaps_are_analysed_around_and_warned_like_the_cli():
    """A dropped Bluetooth burst (0.5 s of the bundled jog missing, seen in
    time_s) is reported as a SianaWarning, as the CLI prints it, and the
    recording is analysed around it: no stride spans the gap."""
    df = pd.read_csv(EXAMPLE)
    gap = df.iloc[1200:1300]
    cut = df.drop(gap.index).reset_index(drop=True)
    with pytest.warns(siana.SianaWarning, match=r"gap"):
        r = siana.analyze(cut, preset="pyshoe")
    lo, hi = gap["time_s"].iloc[0], gap["time_s"].iloc[-1]
    assert r["strides"], "strides on both sides of the gap"
    for s in r["strides"]:
        assert s["end_s"] <= lo or s["start_s"] >= hi, s


def test_short_constant_and_still_input_do_not_crash():
    """No panic on degenerate input: an error or a result with no stride."""
    still = np.tile([0.0, 0.0, -1000.0, 0.0, 0.0, 0.0], (4000, 1))  # siana preset: 1 g in mG, at rest
    with pytest.warns(siana.SianaWarning, match="no strides found"):
        r = siana.analyze(still)
    assert r["strides"] == [] and r["summary"]["notes"]
    for n in (1, 2, 50):
        try:
            r = siana.analyze(still[:n])
        except ValueError as e:
            assert str(e)
        else:
            assert r["strides"] == []


def test_strides_frame(sim):
    r = siana.analyze(sim["data"], mass_kg=70)
    df = siana.strides_frame(r)
    assert list(df.columns) == list(r["strides"][0].keys())
    assert len(df) == len(r["strides"])
    assert df["stride_length_m"].tolist() == [s["stride_length_m"] for s in r["strides"]]
    no_mass = siana.strides_frame(siana.analyze(sim["data"]))
    assert no_mass["landing_force_n"].isna().all()


def test_empty_strides_frame():
    still = np.tile([0.0, 0.0, -1000.0, 0.0, 0.0, 0.0], (4000, 1))
    assert len(siana.strides_frame(siana.analyze(still))) == 0


def test_events_frame(result):
    df = siana.events_frame(result)
    assert df["time_s"].is_monotonic_increasing
    counts = df["event"].value_counts().to_dict()
    for key, times in result["events"].items():
        assert counts.get(key[:-2], 0) == len(times)


def test_summary_frame(result):
    named = siana.summary_frame({"a": result, "b": result})
    assert list(named.index) == ["a", "b"]
    assert named.loc["a", "stride_count"] == result["summary"]["stride_count"]
    assert "notes" not in named.columns
    by_path = siana.summary_frame([result])
    assert list(by_path.index) == ["<array>"]


def test_simulate_presets_and_errors():
    rec = siana.simulate(speed_m_s=1.2, strides=6, preset="gaitmap")
    assert rec["rate_hz"] == 204.8 and rec["data"].shape[1] == 6
    # At rest the gaitmap frame (Z up) reads +1 g on acc_z, in m/s².
    assert math.isclose(rec["data"][:100, 2].mean(), 9.81, rel_tol=0.02)
    with pytest.raises(ValueError, match="preset"):
        siana.simulate(preset="nope")
    with pytest.raises(ValueError):
        siana.simulate(speed_m_s=-1)


def test_docstrings_teach():
    for f in (siana.analyze, siana.simulate, siana.strides_frame, siana.events_frame, siana.summary_frame):
        assert f.__doc__ and len(f.__doc__) > 200, f.__name__
    for word in ("preset", "rate_hz", "mass_kg", "method", "ValueError", "Example"):
        assert word in siana.analyze.__doc__
    assert "docs/output.md" in siana.__doc__
    assert siana.__version__


def test_a_device_turned_in_its_mount_is_turned_back():
    """The bundled jog with its device turned 180° about its own Z: the same
    events (``sensor_yaw="auto"``), other events with the axes kept."""
    frame = pd.read_csv(EXAMPLE)
    turned = frame.copy()
    for c in ["acc_x", "acc_y", "gyr_x", "gyr_y"]:
        turned[c] = -frame[c]
    original = siana.analyze(frame, preset="pyshoe")
    auto = siana.analyze(turned, preset="pyshoe")
    assert auto["mounting"]["sensor_yaw_deg"] == 180.0
    assert auto["mounting"]["sensor_yaw_source"] == "estimated"
    assert auto["events"] == original["events"]
    kept = siana.analyze(turned, preset="pyshoe", sensor_yaw=0)
    assert kept["mounting"]["sensor_yaw_source"] == "given"
    assert kept["events"] != original["events"]
    given = siana.analyze(turned, preset="pyshoe", sensor_yaw=180.0)
    assert given["events"] == original["events"]
