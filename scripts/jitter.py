#!/usr/bin/env python3
"""ATTITUDE jitter as a ground station sees it, with pymavlink in a process of its own.

Asks system SYS for ATTITUDE at 50 Hz (MAV_CMD_SET_MESSAGE_INTERVAL) and records, for SECONDS
after a 1 s warm-up, |inter-arrival - 20 ms| of its ATTITUDE messages; prints one JSON line with
p50, p99, p99.9 and the largest deviation in ms. Works against coaxsim or any MAVLink vehicle,
e.g. ArduPilot SITL, so the two can be measured the same way:

    scripts/jitter.py tcp:127.0.0.1:5760 --seconds 10
    scripts/jitter.py udpout:127.0.0.1:14550 --seconds 10
"""
import argparse
import json
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

PERIOD_S = 0.020


def quantile(sorted_v, q):
    if not sorted_v:
        return None
    return sorted_v[round((len(sorted_v) - 1) * q)]


def ask(m, sysid):
    m.mav.command_long_send(sysid, 1, mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                            30, int(PERIOD_S * 1e6), 0, 0, 0, 0, 0)


def measure(url, seconds, sysid):
    m = mavutil.mavlink_connection(url, source_system=255, source_component=190)
    ask(m, sysid)
    start = time.perf_counter()
    asked = start
    last = None
    dev_ms = []
    while time.perf_counter() - start < seconds + 1.0:
        if last is None and time.perf_counter() - asked > 0.5:
            ask(m, sysid)  # a lost request (UDP) or a vehicle still starting
            asked = time.perf_counter()
        msg = m.recv_match(type="ATTITUDE", blocking=True, timeout=0.5)
        if msg is None or msg.get_srcSystem() != sysid:
            continue
        t = time.perf_counter()
        if last is not None and t - start > 1.0:
            dev_ms.append(abs((t - last) - PERIOD_S) * 1e3)
        last = t
    m.close()
    dev_ms.sort()
    return {
        "url": url,
        "samples": len(dev_ms),
        "p50_ms": quantile(dev_ms, 0.5),
        "p99_ms": quantile(dev_ms, 0.99),
        "p999_ms": quantile(dev_ms, 0.999),
        "max_ms": dev_ms[-1] if dev_ms else None,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("url", help="pymavlink connection string, e.g. tcp:127.0.0.1:5760")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--sysid", type=int, default=1)
    a = ap.parse_args()
    r = measure(a.url, a.seconds, a.sysid)
    print(json.dumps(r))
    return 0 if r["samples"] else 1


if __name__ == "__main__":
    sys.exit(main())
