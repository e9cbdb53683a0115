#!/usr/bin/env python3
"""Fly a square with coaxsim from pymavlink: connect, arm, GUIDED take-off, four position
targets, land.

    python3 scripts/fly_square.py tcp:127.0.0.1:5760 --side 10 --alt 5

Needs pymavlink (`pip install pymavlink`). Works against `coaxsim run` (or any ArduCopter).
"""
import argparse
import math
import sys
import time

from pymavlink import mavutil


def wait(m, type_, cond=lambda msg: True, timeout=60):
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=type_, blocking=True, timeout=1)
        if msg is not None and cond(msg):
            return msg
    sys.exit(f"timed out waiting for {type_}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("url", nargs="?", default="tcp:127.0.0.1:5760", help="pymavlink connection string")
    ap.add_argument("--side", type=float, default=10.0, help="side of the square, m")
    ap.add_argument("--alt", type=float, default=5.0, help="altitude above home, m")
    a = ap.parse_args()

    m = mavutil.mavlink_connection(a.url, source_system=255, source_component=190)
    m.wait_heartbeat(timeout=10)
    print(f"connected to system {m.target_system}, mode {m.flightmode}")
    m.set_mode("GUIDED")
    wait(m, "HEARTBEAT", lambda h: h.custom_mode == 4 and h.get_srcComponent() == 1)
    m.arducopter_arm()
    m.motors_armed_wait()
    print("armed; taking off")
    m.mav.command_long_send(m.target_system, m.target_component, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF,
                            0, 0, 0, 0, 0, 0, 0, a.alt)
    wait(m, "GLOBAL_POSITION_INT", lambda p: abs(p.relative_alt / 1000 - a.alt) < 0.2)
    start = wait(m, "LOCAL_POSITION_NED")
    corners = [(a.side, 0), (a.side, a.side), (0, a.side), (0, 0)]
    for n, e in corners:
        x, y, z = start.x + n, start.y + e, -a.alt
        m.mav.set_position_target_local_ned_send(
            0, m.target_system, m.target_component, mavutil.mavlink.MAV_FRAME_LOCAL_NED,
            0x0FF8, x, y, z, 0, 0, 0, 0, 0, 0, 0, 0)
        wait(m, "LOCAL_POSITION_NED", lambda p: math.hypot(p.x - x, p.y - y) < 0.3 and abs(p.z - z) < 0.3)
        print(f"corner ({n:.0f} m N, {e:.0f} m E) reached")
    m.set_mode("LAND")
    wait(m, "HEARTBEAT", lambda h: h.get_srcComponent() == 1
         and not (h.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED), timeout=120)
    print("landed and disarmed")


if __name__ == "__main__":
    main()
