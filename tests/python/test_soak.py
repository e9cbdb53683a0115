"""The soak of scripts/soak.py, short: three minutes (SOAK_MINUTES) of a QGroundControl-like
client, a MAVSDK mission loop, a 500 frames/s flood of valid and garbage traffic and two pages
of the view, all at once against one daemon; it must end with the daemon alive and clean, its
resident memory within 2 MB of its value after the first minute, no telemetry stall over
200 ms and every client making progress each minute (docs/soak.md has the hour)."""
import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT, coaxsim_bin

pytestmark = pytest.mark.radio


def test_a_three_minute_soak_holds():
    minutes = os.environ.get("SOAK_MINUTES", "3")
    (ROOT / "out" / "radio").mkdir(parents=True, exist_ok=True)
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "soak.py"), "--minutes", minutes,
                        "--bin", coaxsim_bin(), "--out", str(ROOT / "out" / "radio" / "soak.jsonl")], capture_output=True, text=True, timeout=60 * float(minutes) + 120)
    rows = [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]
    print("\n" + "\n".join(json.dumps(x) for x in rows))
    assert rows and rows[-1].get("summary"), r.stdout[-2000:] + r.stderr[-2000:]
    assert rows[-1]["problems"] == [], rows[-1]
    assert r.returncode == 0
