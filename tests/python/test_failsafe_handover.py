"""The link-loss failsafe watches the ground station in control: a script that takes over
after a ground station has left is not overridden (the failsafe itself is tested in
tests/mavlink_e2e.rs)."""
import subprocess
import sys
import threading
import time
from pathlib import Path

from pymavlink import mavutil

ROOT = Path(__file__).resolve().parents[2]


def test_a_script_flies_its_square_after_the_ground_station_has_gone(daemon):
    # A ground station: heartbeats (MAV_TYPE_GCS), arms, takes off, then disconnects.
    g = mavutil.mavlink_connection(f"tcp:127.0.0.1:{daemon}", source_system=255, source_component=190)
    assert g.wait_heartbeat(timeout=10)
    stop = threading.Event()

    def beat():
        while not stop.is_set():
            g.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(0.5)

    t = threading.Thread(target=beat, daemon=True)
    t.start()
    g.set_mode("GUIDED")
    g.arducopter_arm()
    g.motors_armed_wait()
    g.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 5)
    end = time.time() + 20
    while time.time() < end:
        p = g.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1)
        if p is not None and p.relative_alt > 4500:
            break
    else:
        raise AssertionError("no take-off")
    stop.set()
    t.join()
    g.close()
    # A plain pymavlink script (no heartbeats) now flies a square; the failsafe (5 s) must not
    # take it over. At 5x real time the square takes several wall-clock timeouts.
    started = time.time()
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "fly_square.py"), f"tcp:127.0.0.1:{daemon}",
                        "--side", "6", "--alt", "5"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "landed and disarmed" in r.stdout, r.stdout
    assert time.time() - started > 6, "the flight outlasted the failsafe timeout"
