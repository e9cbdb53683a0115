"""scripts/jitter.py, the client-side ATTITUDE jitter measurement, against a real daemon."""
import json
import subprocess
import sys

from conftest import ROOT, Daemon


def test_jitter_script_measures_a_50_hz_stream_over_tcp():
    d = Daemon(speedup=1)
    try:
        out = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "jitter.py"), f"tcp:127.0.0.1:{d.port}", "--seconds", "2"],
            capture_output=True, timeout=60, check=True,
        )
    finally:
        d.stop()
    r = json.loads(out.stdout.decode().strip().splitlines()[-1])
    # 2 s at 50 Hz is 100 intervals; a stream at any other rate would give far more or fewer.
    assert 90 <= r["samples"] <= 110, r
    # A 10 Hz or 100 Hz stream would deviate by 80 or 10 ms at the median.
    assert r["p50_ms"] < 5.0, r
    assert r["p50_ms"] <= r["p99_ms"] <= r["p999_ms"] <= r["max_ms"], r
