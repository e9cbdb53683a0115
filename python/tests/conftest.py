"""Shared paths: the repository, its shipped scenarios and data, and the coaxsim binary the
Rust tests built (COAXSIM_BIN, as scripts/test.sh sets it)."""
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scripts" / "scenarios"
FIT_DATA = ROOT / "scripts" / "fit_data"


@pytest.fixture
def coaxsim_bin():
    b = os.environ.get("COAXSIM_BIN") or str(ROOT / "target" / "debug" / "coaxsim")
    if not Path(b).exists():
        pytest.fail(f"coaxsim binary not found at {b}: run `cargo build` or set COAXSIM_BIN")
    return b


def read_csv(path):
    """A recording's columns by name ('#' lines skipped), as float64 arrays."""
    import numpy as np
    lines = [l for l in Path(path).read_text().splitlines() if l.strip() and not l.startswith("#")]
    names = lines[0].split(",")
    data = np.array([[float(x) for x in l.split(",")] for l in lines[1:]])
    return {n: np.ascontiguousarray(data[:, j]) for j, n in enumerate(names)}
