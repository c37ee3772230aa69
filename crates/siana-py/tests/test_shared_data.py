"""The real recordings of ../shared/data (or $SIANA_DATA_DIR): every trial
gives the CLI's exact result, or the CLI's exact error. Skipped, saying so,
when the data is absent."""

import json
import subprocess

import pytest

import siana
from conftest import diff


def trials(data_dir):
    pyshoe = sorted(p for p in (data_dir / "pyshoe-vicon").glob("*.csv") if p.name.count(".") == 1)
    gaitmap = [data_dir / "gaitmap-walk" / f for f in ("right_foot.csv", "left_foot.csv")]
    return [(p, "pyshoe") for p in pyshoe] + [(p, "gaitmap") for p in gaitmap]


def test_every_shared_trial_equals_cli(data_dir, siana_bin, tmp_path):
    checked = 0
    with_strides = 0
    for path, preset in trials(data_dir):
        out = tmp_path / "out.json"
        cli = subprocess.run(
            [siana_bin, "analyze", str(path), "--preset", preset, "--mass", "70", "--json", str(out), "-q"],
            capture_output=True,
            text=True,
        )
        if cli.returncode != 0:
            # The CLI refused it: Python raises ValueError with the same message.
            message = cli.stderr.strip().splitlines()[-1].removeprefix("siana: error: ")
            with pytest.raises(ValueError) as e:
                siana.analyze(str(path), preset=preset, mass_kg=70)
            assert str(e.value) == message, path
        else:
            got = siana.analyze(str(path), preset=preset, mass_kg=70)
            assert diff(got, json.loads(out.read_text())) == [], path
            with_strides += bool(got["strides"])
        checked += 1
    assert checked >= 30, "the shared data should hold 30+ trials"
    assert with_strides >= 25, "most trials are walking or jogging"
