"""A ground station written with pymavlink flies the daemon: arm, GUIDED, take off to 5 m,
fly a 3-waypoint mission, land. Also runs the shipped example script."""
import subprocess
import sys
import time

from pymavlink import mavutil

from conftest import ROOT

mavlink = mavutil.mavlink


def wait(m, type_, cond=lambda msg: True, timeout=30):
    end = time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=type_, blocking=True, timeout=max(0.1, end - time.time()))
        if msg is not None and cond(msg):
            return msg
    raise AssertionError(f"timed out waiting for {type_}")


def command(m, cmd, *params):
    p = list(params) + [0.0] * (7 - len(params))
    m.mav.command_long_send(m.target_system, m.target_component, cmd, 0, *p)
    ack = wait(m, "COMMAND_ACK", lambda a: a.command == cmd, timeout=5)
    return ack.result


def upload(m, items):
    """items: (command, frame, params[4], lat, lon, alt); seq 0 is home."""
    m.mav.mission_count_send(m.target_system, m.target_component, len(items), mavlink.MAV_MISSION_TYPE_MISSION)
    while True:
        msg = wait(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], timeout=10)
        if msg.get_type() == "MISSION_ACK":
            assert msg.type == mavlink.MAV_MISSION_ACCEPTED, msg
            return
        cmd, frame, p, la, lo, alt = items[msg.seq]
        m.mav.mission_item_int_send(m.target_system, m.target_component, msg.seq, frame, cmd, 0, 1,
                                    *p, la, lo, alt, mavlink.MAV_MISSION_TYPE_MISSION)


def test_identity(gcs):
    hb = wait(gcs, "HEARTBEAT", lambda h: h.get_srcComponent() == 1)
    assert hb.type == mavlink.MAV_TYPE_COAXIAL
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert gcs.flightmode == "STABILIZE"
    assert "GUIDED" in gcs.mode_mapping()


def test_params(gcs):
    gcs.mav.param_request_list_send(gcs.target_system, gcs.target_component)
    seen = {}
    end = time.time() + 10
    count = None
    while time.time() < end and (count is None or len(seen) < count):
        p = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p:
            count = p.param_count
            seen[p.param_index] = p.param_id
    assert count and len(seen) == count
    gcs.mav.param_set_send(gcs.target_system, gcs.target_component, b"VEH_MASS", float("nan"), mavlink.MAV_PARAM_TYPE_REAL32)
    p = wait(gcs, "PARAM_VALUE", lambda p: p.param_id == "VEH_MASS")
    assert abs(p.param_value - 0.9) < 1e-6


def test_guided_takeoff_mission_and_land(gcs):
    m = gcs
    m.set_mode("GUIDED")
    wait(m, "HEARTBEAT", lambda h: h.custom_mode == 4 and h.get_srcComponent() == 1)
    m.arducopter_arm()
    m.motors_armed_wait()
    assert command(m, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5.0) == mavlink.MAV_RESULT_ACCEPTED
    wait(m, "GLOBAL_POSITION_INT", lambda p: abs(p.relative_alt - 5000) < 200, timeout=30)

    pos = wait(m, "GLOBAL_POSITION_INT")
    lat, lon = pos.lat, pos.lon
    d = 4e-5  # about 4.4 m of latitude, 3.6 m of longitude here
    wps = [(lat + int(d * 1e7), lon), (lat + int(d * 1e7), lon + int(d * 1e7)), (lat, lon + int(d * 1e7))]
    rel, p = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, (0, 0.5, 0, float("nan"))
    items = [(mavlink.MAV_CMD_NAV_WAYPOINT, rel, p, lat, lon, 0.0)]
    items += [(mavlink.MAV_CMD_NAV_WAYPOINT, rel, p, la, lo, 5.0) for la, lo in wps]
    upload(m, items)

    m.set_mode("AUTO")
    reached = []
    end = time.time() + 60
    while time.time() < end and len(reached) < 3:
        r = m.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=1)
        if r:
            reached.append(r.seq)
    assert reached == [1, 2, 3]
    # Mission complete: it holds at the last waypoint (within ~0.3 m).
    wait(m, "GLOBAL_POSITION_INT", lambda p: abs(p.lat - wps[2][0]) < 27 and abs(p.lon - wps[2][1]) < 33, timeout=10)

    m.set_mode("LAND")
    wait(m, "HEARTBEAT", lambda h: h.get_srcComponent() == 1 and not (h.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED), timeout=60)
    p = wait(m, "GLOBAL_POSITION_INT")
    assert abs(p.relative_alt) < 100, p


def test_example_script_flies_a_square(daemon):
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "fly_square.py"), f"tcp:127.0.0.1:{daemon}", "--side", "4", "--alt", "4"],
        capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "landed" in out.stdout.lower()
