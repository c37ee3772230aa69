"""Shared fixtures: the repository root, the `siana` binary, the shared data."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = "examples/pyshoe-jog.csv"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session", autouse=True)
def _cwd_root():
    """Paths in results are as given: run from the root like the CLI tests."""
    old = os.getcwd()
    os.chdir(ROOT)
    yield
    os.chdir(old)


@pytest.fixture(scope="session")
def siana_bin() -> str:
    """The `siana` binary built by cargo ($SIANA_BIN, as scripts/test_python.sh sets it)."""
    path = os.environ.get("SIANA_BIN") or str(ROOT / "target/debug/siana")
    if not os.access(path, os.X_OK):
        pytest.fail(f"the siana binary was not found at {path}: run scripts/test_python.sh (it builds it)")
    return path


@pytest.fixture(scope="session")
def cli(siana_bin, tmp_path_factory):
    """Runs `siana ARGS… --json TMP -q` and returns the parsed JSON."""
    out_dir = tmp_path_factory.mktemp("cli")
    counter = iter(range(10**6))

    def run(*args: str) -> dict:
        out = out_dir / f"{next(counter)}.json"
        subprocess.run([siana_bin, *args, "--json", str(out), "--quiet"], check=True, cwd=ROOT)
        return json.loads(out.read_text())

    return run


@pytest.fixture(scope="session")
def data_dir():
    """The shared recordings (../shared/data or $SIANA_DATA_DIR), else a visible skip."""
    env = os.environ.get("SIANA_DATA_DIR")
    d = Path(env) if env else ROOT.parent / "shared" / "data"
    if not (d / "pyshoe-vicon").is_dir() or not (d / "gaitmap-walk").is_dir():
        pytest.skip(f"the shared recordings were not found at {d} (set SIANA_DATA_DIR)")
    return d


def diff(a, b, path="$"):
    """Differences between two JSON values, key by key (an empty list: equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{path}.{k}: only in {'left' if k in a else 'right'}" for k in a.keys() ^ b.keys()]
        if list(a.keys()) != list(b.keys()) and not out:
            out.append(f"{path}: key order differs")
        for k in a.keys() & b.keys():
            out += diff(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items vs {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in diff(x, y, f"{path}[{i}]")]
    return [] if (type(a) is type(b) and a == b) else [f"{path}: {a!r} != {b!r}"]
