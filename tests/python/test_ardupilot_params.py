"""ArduPilot's parameter names: listed once each with stable indices, ArduPilot's units and
ranges, and they act (failsafe, guidance speed)."""
import time

from pymavlink import mavutil

from test_flight import wait

M = mavutil.mavlink


def read(m, name):
    m.mav.param_request_read_send(m.target_system, m.target_component, name.encode(), -1)
    return wait(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5)


def set_param(m, name, value):
    m.mav.param_set_send(m.target_system, m.target_component, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
    return wait(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5)


def test_names_are_listed_once_with_stable_indices(gcs):
    gcs.mav.param_request_list_send(gcs.target_system, gcs.target_component)
    by_name, count = {}, None
    end = time.time() + 10
    while time.time() < end and (count is None or len(by_name) < count):
        p = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p:
            count = p.param_count
            assert p.param_id not in by_name or by_name[p.param_id] == p.param_index
            by_name[p.param_id] = p.param_index
    assert count == len(by_name), (count, len(by_name))
    for name in ["SYSID_THISMAV", "FRAME_CLASS", "FS_GCS_ENABLE", "FS_GCS_TIMEOUT", "WPNAV_SPEED",
                 "LAND_SPEED", "RTL_ALT", "BATT_CAPACITY"]:
        assert name in by_name, name
        # Read by index gives the same name.
        gcs.mav.param_request_read_send(gcs.target_system, gcs.target_component, b"", by_name[name])
        p = wait(gcs, "PARAM_VALUE", lambda p: p.param_index == by_name[name], timeout=5)
        assert p.param_id == name
    assert read(gcs, "SYSID_THISMAV").param_value == 1
    assert read(gcs, "FRAME_CLASS").param_value == 9
    assert read(gcs, "FS_GCS_TIMEOUT").param_value == 5
    assert read(gcs, "WPNAV_SPEED").param_value == 300
    assert abs(read(gcs, "BATT_CAPACITY").param_value - 1300) < 1e-3


def test_sets_are_checked_and_act(gcs):
    m = gcs
    assert set_param(m, "FRAME_CLASS", 2).param_value == 9, "read-only"
    assert set_param(m, "FS_GCS_TIMEOUT", 1).param_value == 5, "below ArduPilot's 2 s"
    assert set_param(m, "FS_GCS_TIMEOUT", 3).param_value == 3
    assert set_param(m, "WPNAV_SPEED", 100).param_value == 100
    m.set_mode("GUIDED")
    m.arducopter_arm()
    m.motors_armed_wait()
    m.mav.command_long_send(1, 1, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 4)
    wait(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > 3800, timeout=30)
    m.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0x0FF8, 8, 0, -4,
                                             0, 0, 0, 0, 0, 0, 0, 0)
    top = 0.0
    end = time.time() + 15
    while time.time() < end:
        p = m.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=1)
        if p is None:
            continue
        top = max(top, (p.vx ** 2 + p.vy ** 2) ** 0.5)
        if abs(p.x - 8) < 0.3:
            break
    assert 0.7 < top < 1.6, f"top speed {top} m/s with WPNAV_SPEED 100 cm/s"


def test_refusals_are_written_in_ascii(gcs):
    # A refused set explains itself in a STATUSTEXT; ground stations show it as ASCII.
    gcs.mav.param_set_send(gcs.target_system, gcs.target_component, b"VEH_IXX", 20.0, M.MAV_PARAM_TYPE_REAL32)
    t = wait(gcs, "STATUSTEXT", lambda t: "VEH_IXX" in t.text, timeout=5)
    chunks = [t.text]
    end = time.time() + 1.0
    while t.id and time.time() < end:  # a long text comes in chunks with one id
        c = gcs.recv_match(type="STATUSTEXT", blocking=True, timeout=0.2)
        if c is not None and c.id == t.id:
            chunks.append(c.text)
    text = "".join(chunks)
    assert text.isascii() and "\ufffd" not in text, repr(text)
    assert "kg*m^2" in text, text
