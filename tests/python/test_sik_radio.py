"""The default telemetry through a SiK-like radio at 57,600 baud (5,760 bytes/s; the relay of
tests/python/radio.py with a 4 KiB buffer that drops what overflows it), over UDP and over TCP:
what the ground station receives is every default stream at its full rate, the radio never
overflows with telemetry alone, and the daemon drops nothing; a full parameter download on top
completes (the burst that overflows the radio is re-requested)."""
import json
import subprocess
import time

import pytest
from pymavlink import mavutil

from conftest import coaxsim_bin, free_port
from radio import SIK_57600, RelayTcp, RelayUdp, report
from test_lossy_links import Gcs as Client, download_params

pytestmark = pytest.mark.radio  # wall-clock bound: run in parallel (scripts/test.sh)

M = mavutil.mavlink
# The default streams (Hz) a ground station gets without asking (docs/ground-stations.md).
DEFAULT_HZ = {"ATTITUDE": 10, "GLOBAL_POSITION_INT": 5, "VFR_HUD": 4, "SYS_STATUS": 1, "HEARTBEAT": 1,
              "GPS_RAW_INT": 2, "BATTERY_STATUS": 1}


def measure(c, seconds):
    """Message rates (Hz) and bytes/s the ground station receives over `seconds`."""
    counts, nbytes, t0 = {}, 0, time.time()
    while time.time() - t0 < seconds:
        c.beat()
        msg = c.m.recv_match(blocking=True, timeout=0.05)
        if msg is None or msg.get_srcSystem() != 1:
            continue
        counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
        nbytes += len(msg.get_msgbuf())
    return {k: v / seconds for k, v in counts.items()}, nbytes / seconds


@pytest.mark.parametrize("transport", ["udp", "tcp"])
def test_the_default_telemetry_fits_a_57600_baud_radio(transport):
    port = free_port()
    endpoint = f"{'udpin' if transport == 'udp' else 'tcpin'}:127.0.0.1:{port}"
    proc = subprocess.Popen([coaxsim_bin(), "run", "--no-default-endpoints", "--endpoint", endpoint],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(0.5)
    if transport == "udp":
        relay = RelayUdp(port, SIK_57600, seed=7)
        c = Client(f"udpout:127.0.0.1:{relay.port}")
    else:
        relay = RelayTcp(port, SIK_57600, seed=7)
        c = Client(f"tcp:127.0.0.1:{relay.port}")
    try:
        assert c.recv(["HEARTBEAT"], timeout=15) is not None, "no heartbeat through the radio"
        measure(c, 2.0)  # the streams settle
        overflow0 = relay.stats["down_overflow"]
        rates, bps = measure(c, 15.0)
        overflowed = relay.stats["down_overflow"] - overflow0
        figures = {"bytes_per_s": round(bps), "telemetry_overflows": overflowed,
                   "rates_hz": {k: round(v, 2) for k, v in sorted(rates.items())}}
        assert bps < 5760 * 0.6, f"the default telemetry fills {bps / 5760:.0%} of the radio"
        assert overflowed == 0, "telemetry alone overflowed the radio's buffer"
        for name, hz in DEFAULT_HZ.items():
            assert rates.get(name, 0) >= 0.9 * hz, f"{name}: {rates.get(name, 0):.2f} Hz of {hz}"
        # A full parameter download on top of the telemetry.
        t0 = time.time()
        names, rounds = download_params(c)
        figures.update(params=len(names), params_s=round(time.time() - t0, 1), param_rounds=rounds,
                       param_overflows=relay.stats["down_overflow"] - overflow0)
        report(f"sik_{transport}", figures)
        assert len(names) > 100
    finally:
        c.m.close()
        relay.close()
        proc.terminate()
        out, _ = proc.communicate(timeout=10)
    counts = json.loads(out.decode().strip().splitlines()[-1])
    assert counts["lagged_out"] == 0 and counts["link_queue_drops"] == 0, counts
