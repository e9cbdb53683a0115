"""A pymavlink ground station meets a fleet larger than MAVLink's 8-bit system id: the first 250
vehicles on the daemon's port, the next ones on port + 10, each group with system ids from 1."""
import socket
import time

from pymavlink import mavutil

import conftest
from test_flight import command, wait

mavlink = mavutil.mavlink


def free_pair():
    """A free port whose port + 10 is free too."""
    while True:
        p = conftest.free_port()
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", p + 10)) != 0 and p + 10 < 65536:
                return p


def vehicles_heard(m, seconds):
    seen = set()
    end = time.time() + seconds
    while time.time() < end:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.type == mavlink.MAV_TYPE_COAXIAL:
            seen.add(hb.get_srcSystem())
    return seen


def test_second_group_on_port_plus_ten():
    port = free_pair()
    d = conftest.Daemon("--vehicles", "260", port=port)
    try:
        first = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255)
        second = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port + 10}", source_system=255)
        assert vehicles_heard(second, 4) == set(range(1, 11))
        heard = vehicles_heard(first, 4)
        assert heard == set(range(1, 251)), sorted(set(range(1, 251)) - heard)
        # Arm system 10 of the second group (vehicle 260) through its own link.
        second.target_system, second.target_component = 10, 1
        assert command(second, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
        hb = wait(second, "HEARTBEAT", lambda h: h.get_srcSystem() == 10
                  and h.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, timeout=5)
        assert hb is not None
        # The first group's system 10 is another vehicle: still disarmed.
        hb = wait(first, "HEARTBEAT", lambda h: h.get_srcSystem() == 10, timeout=5)
        assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        first.close()
        second.close()
    finally:
        report = d.stop()
    assert report["steps"] > 0
