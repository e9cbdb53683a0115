"""QGroundControl's connection and its Fly-view buttons for ArduCopter, replayed with pymavlink
over TCP and UDP while a second ground station is connected at other stream rates.

Written from QGroundControl's source (mavlink/qgroundcontrol v5 and master, 2025):
- src/Vehicle/InitialConnectStateMachine.cc: AUTOPILOT_VERSION by REQUEST_MESSAGE, then the
  standard modes (src/Vehicle/StandardModes.cc: AVAILABLE_MODES one index at a time), component
  metadata (src/Vehicle/ComponentInformation/ComponentInformationManager.cc: REQUEST_MESSAGE
  COMPONENT_METADATA, UNSUPPORTED falls back at once), parameters, mission, fence, rally;
- src/FactSystem/ParameterManager.cc and src/Vehicle/FTPManager.cc: for ArduPilot, MAVLink FTP
  OpenFileRO `@PARAM/param.pck` first; a NAK FileNotFound (req_opcode 4, seq + 1, size 1,
  data[0] = 10) falls back to PARAM_REQUEST_LIST, then missing indices are re-requested by
  PARAM_REQUEST_READ;
- src/MissionManager/PlanManager.cc: MISSION_REQUEST_LIST per mission type, MISSION_REQUEST_INT
  per item, MISSION_ACK; fence and rally only with the MISSION_FENCE / MISSION_RALLY
  capability bits (src/FirmwarePlugin/APM/APMFirmwarePlugin.cc);
- src/FirmwarePlugin/APM/APMFirmwarePlugin.cc: the stream set-up (REQUEST_DATA_STREAM, and
  SET_MESSAGE_INTERVAL for HOME_POSITION and EXTENDED_SYS_STATE, each ACKed), BATTERY_STATUS and
  HOME_POSITION watched (lost for 10 s: streams re-initialised), mode changes by DO_SET_MODE,
  guidedModeGotoLocation (DO_REPOSITION COMMAND_INT, frame GLOBAL, CHANGE_MODE flag, AMSL
  altitude; fallback a MISSION_ITEM_INT with current = 2), guidedModeChangeAltitude
  (SET_POSITION_TARGET_LOCAL_NED in LOCAL_OFFSET_NED), guidedModeChangeHeading (CONDITION_YAW);
- src/FirmwarePlugin/APM/ArduCopterFirmwarePlugin.cc: NAV_TAKEOFF with param7, the mode names
  (RTL, Smart RTL, Land, Brake), DO_CHANGE_SPEED, MISSION_START.
"""
import json
import os
import struct
import subprocess
import threading
import time

import pytest
from pymavlink import mavutil

from conftest import Daemon, coaxsim_bin, free_port
from test_flight import wait

GUIDED, RTL, LAND, BRAKE, SMART_RTL = 4, 6, 9, 17, 21
COMPONENT_METADATA = 397  # not in pymavlink's dialects yet
M = None  # the MAVLink 2 dialect, set by the `mavlink2` fixture


@pytest.fixture
def mavlink2():
    """pymavlink's MAVLink 2 `all` dialect (AVAILABLE_MODES and friends) for this test only."""
    global M
    before = os.environ.get("MAVLINK20")
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect("all")
    M = mavutil.mavlink
    yield
    if before is None:
        os.environ.pop("MAVLINK20")
    else:
        os.environ["MAVLINK20"] = before
    mavutil.set_dialect("all")


def connect(kind, d, udp_port, sysid):
    url = f"tcp:127.0.0.1:{d.port}" if kind == "tcp" else f"udpout:127.0.0.1:{udp_port}"
    m = mavutil.mavlink_connection(url, source_system=sysid, source_component=190)
    m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert m.wait_heartbeat(timeout=10)
    return m


def beat(m):
    m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def command(m, cmd, *p, int_frame=None, xyz=(0, 0, 0.0)):
    p = list(p) + [0.0] * (7 - len(p))
    if int_frame is None:
        m.mav.command_long_send(1, 1, cmd, 0, *p)
    else:
        m.mav.command_int_send(1, 1, int_frame, cmd, 0, 0, *p[:4], *xyz)
    return wait(m, "COMMAND_ACK", lambda a: a.command == cmd, timeout=5).result


def mode_within(m, mode, secs=1.3):
    """The heartbeat shows `mode` within `secs` (QGC's wait before it reports a failure)."""
    end = time.time() + secs
    while time.time() < end:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=end - time.time())
        if hb is not None and hb.get_srcComponent() == 1 and hb.custom_mode == mode:
            return True
    return False


def ftp_open_param_pck(m):
    payload = struct.pack("<HBBBBBxI", 7, 0, 4, len(b"@PARAM/param.pck"), 0, 0, 0) + b"@PARAM/param.pck"
    m.mav.file_transfer_protocol_send(0, 1, 1, list(payload.ljust(251, b"\0")))
    r = wait(m, "FILE_TRANSFER_PROTOCOL", timeout=3)
    seq, _session, opcode, size, req_opcode = struct.unpack("<HBBBB", bytes(r.payload[:6]))
    return seq, opcode, size, req_opcode, r.payload[12]


def download_params(m):
    """PARAM_REQUEST_LIST, dropping every 7th value, then the missing ones by index."""
    m.mav.param_request_list_send(1, 0)
    got, count, n = {}, None, 0
    end = time.time() + 15
    while time.time() < end and (count is None or n < count):
        v = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if v is None:
            break
        count, n = v.param_count, n + 1
        if v.param_index % 7 != 3:
            got[v.param_index] = v
    missing = [i for i in range(count) if i not in got]
    assert missing, "some values were dropped on purpose"
    for i in missing:
        for _ in range(5):
            m.mav.param_request_read_send(1, 1, b"", i)
            v = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1,
                             condition=f"PARAM_VALUE.param_index=={i}")
            if v is not None:
                got[i] = v
                break
    assert sorted(got) == list(range(count)), "every index, after re-requests"
    return {v.param_id: v.param_value for v in got.values()}


def download(m, mission_type):
    m.mav.mission_request_list_send(1, 1, mission_type)
    c = wait(m, "MISSION_COUNT", lambda c: c.mission_type == mission_type, timeout=3)
    items = []
    for seq in range(c.count):
        m.mav.mission_request_int_send(1, 1, seq, mission_type)
        items.append(wait(m, "MISSION_ITEM_INT", lambda i: i.seq == seq and i.mission_type == mission_type, timeout=3))
    m.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, mission_type)
    return items


def connect_as_qgc(m):
    """The initial connection, as QGC's state machine runs it; returns the parameters."""
    assert command(m, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == M.MAV_RESULT_ACCEPTED
    av = wait(m, "AUTOPILOT_VERSION", timeout=3)
    caps = av.capabilities
    for bit in (M.MAV_PROTOCOL_CAPABILITY_MAVLINK2, M.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
                M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT, M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
                M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY):
        assert caps & bit, f"capability {bit}"
    names = {}
    index, total = 1, None
    while total is None or index <= total:
        assert command(m, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AVAILABLE_MODES, index) == M.MAV_RESULT_ACCEPTED
        a = wait(m, "AVAILABLE_MODES", lambda a: a.mode_index == index, timeout=3)
        total, names[a.custom_mode] = a.number_modes, a.mode_name
        index += 1
    assert {GUIDED, RTL, LAND, BRAKE, SMART_RTL} <= set(names), names
    t0 = time.time()
    assert command(m, M.MAV_CMD_REQUEST_MESSAGE, COMPONENT_METADATA) == M.MAV_RESULT_UNSUPPORTED
    assert time.time() - t0 < 1.0, "answered at once"
    seq, opcode, size, req_opcode, err = ftp_open_param_pck(m)
    assert (seq, opcode, size, req_opcode, err) == (8, 129, 1, 4, 10), "the NAK QGC falls back on"
    params = download_params(m)
    for name in ("FRAME_CLASS", "FRAME_TYPE", "RCMAP_ROLL", "FLTMODE1", "FENCE_ENABLE", "ARMING_CHECK"):
        assert name in params, name
    download(m, M.MAV_MISSION_TYPE_MISSION)
    download(m, M.MAV_MISSION_TYPE_FENCE)
    download(m, M.MAV_MISSION_TYPE_RALLY)
    for stream in range(1, 13):
        m.mav.request_data_stream_send(1, 1, stream, 2, 1)
    for msg_id in (M.MAVLINK_MSG_ID_HOME_POSITION, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE):
        assert command(m, M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1_000_000) == M.MAV_RESULT_ACCEPTED
    return params


def rates(m, secs):
    """Messages per second of HOME_POSITION, EXTENDED_SYS_STATE, BATTERY_STATUS over `secs`."""
    n = {"HOME_POSITION": 0, "EXTENDED_SYS_STATE": 0, "BATTERY_STATUS": 0}
    end = time.time() + secs
    last_beat = 0
    while time.time() < end:
        if time.time() - last_beat > 0.9:
            beat(m)
            last_beat = time.time()
        msg = m.recv_match(type=list(n), blocking=True, timeout=0.2)
        if msg is not None:
            n[msg.get_type()] += 1
    return {k: v / secs for k, v in n.items()}


def fly_view(m):
    """Take-off, go to, change altitude, heading, speed, the mode buttons, RTL to disarmed."""
    home = wait(m, "HOME_POSITION", timeout=5)
    assert command(m, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED) == M.MAV_RESULT_ACCEPTED
    assert mode_within(m, GUIDED)
    assert command(m, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert command(m, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 6.0) == M.MAV_RESULT_ACCEPTED
    wait(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > 5500, timeout=30)
    hb = wait(m, "HEARTBEAT", lambda h: h.get_srcComponent() == 1, timeout=3)
    assert hb.system_status == M.MAV_STATE_ACTIVE, "ACTIVE while flying (QGC's 'flying')"
    # Go to location: DO_REPOSITION, frame GLOBAL, CHANGE_MODE, AMSL altitude.
    lat, lon = home.latitude + int(8 / 111320 * 1e7), home.longitude
    amsl = home.altitude / 1000 + 6.0
    assert command(m, M.MAV_CMD_DO_REPOSITION, -1, M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, float("nan"),
                   int_frame=M.MAV_FRAME_GLOBAL, xyz=(lat, lon, amsl)) == M.MAV_RESULT_ACCEPTED
    wait(m, "GLOBAL_POSITION_INT", lambda p: abs(p.lat - lat) < 10, timeout=40)
    # QGC's fallback: a guided MISSION_ITEM_INT (current = 2), back to above home.
    m.mav.mission_item_int_send(1, 1, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT,
                                2, 1, 0, 0, 0, float("nan"), home.latitude, home.longitude, 6.0)
    ack = wait(m, "MISSION_ACK", timeout=3)
    assert ack.type == M.MAV_MISSION_ACCEPTED, ack
    wait(m, "GLOBAL_POSITION_INT", lambda p: abs(p.lat - home.latitude) < 10, timeout=40)
    # Change altitude: +3 m as an offset (QGC sends z = -change).
    m.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_OFFSET_NED, 0xFFF8, 0, 0, -3.0,
                                             0, 0, 0, 0, 0, 0, 0, 0)
    wait(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > 8700, timeout=30)
    assert command(m, M.MAV_CMD_CONDITION_YAW, 90, 30, 1, 0) == M.MAV_RESULT_ACCEPTED
    wait(m, "ATTITUDE", lambda a: abs(a.yaw - 1.5708) < 0.05, timeout=30)
    assert command(m, M.MAV_CMD_DO_CHANGE_SPEED, 1, 2.0, -1) == M.MAV_RESULT_ACCEPTED
    for mode in (BRAKE, SMART_RTL, GUIDED, LAND, GUIDED):
        assert command(m, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode) == M.MAV_RESULT_ACCEPTED
        assert mode_within(m, mode), f"mode {mode} shown within 1.3 s"
    # RTL: home, land, disarm.
    assert command(m, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, RTL) == M.MAV_RESULT_ACCEPTED
    end = time.time() + 90
    while time.time() < end:
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if hb is not None and hb.get_srcComponent() == 1 and not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED:
            break
        beat(m)
    else:
        raise AssertionError("RTL did not end disarmed")


@pytest.mark.parametrize("kind", ["tcp", "udp"])
def test_qgc_connects_and_flies_with_a_second_ground_station_alongside(kind, mavlink2, tmp_path):
    udp = free_port()
    tlog = tmp_path / "qgc.tlog"
    d = Daemon("--endpoint", f"udpin:127.0.0.1:{udp}", "--record", str(tlog), speedup=4)
    try:
        qgc = connect(kind, d, udp, 255)
        other_kind = "udp" if kind == "tcp" else "tcp"
        other = connect(other_kind, d, udp, 254)
        # The other station (MAVProxy-like) asks for everything at 10 Hz and reads on its own.
        other.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_ALL, 10, 1)
        stop = threading.Event()

        def read_other():
            last = 0
            while not stop.is_set():
                if time.time() - last > 0.9:
                    beat(other)
                    last = time.time()
                other.recv_match(blocking=True, timeout=0.1)

        reader = threading.Thread(target=read_other)
        reader.start()
        try:
            params = connect_as_qgc(qgc)
            assert params["FRAME_CLASS"] == 9
            r = rates(qgc, 3.0)
            assert r["HOME_POSITION"] >= 0.6 and r["EXTENDED_SYS_STATE"] >= 0.6, r
            assert r["BATTERY_STATUS"] >= 0.6, f"BATTERY_STATUS steadily (QGC re-requests after 10 s): {r}"
            fly_view(qgc)
        finally:
            stop.set()
            reader.join()
        # Both stations count no loss by sequence (pymavlink's link statistics, as MAVProxy's).
        for name, m in (("qgc", qgc), ("other", other)):
            assert m.mav_count > 100, f"{name} got {m.mav_count}"
            assert m.mav_loss == 0, f"{name}: {m.mav_loss} lost of {m.mav_count} by sequence"
        qgc.close()
        other.close()
    finally:
        d.stop()
    # The session, both stations' at their own rates, replays identical from its record.
    p = subprocess.run([coaxsim_bin(), "replay", str(tlog), "--json", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=300)
    s = json.loads(p.stdout.strip().splitlines()[-1])
    assert p.returncode == 0 and s["identical"], (s["divergence"], s["physics_departures"])
    assert s["frames_compared"] > 1000, s["frames_compared"]
