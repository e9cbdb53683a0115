"""A mission upload in progress cannot be taken over by another peer (MAV_MISSION_DENIED, as
ArduPilot answers); the first upload completes."""
from pymavlink import mavutil

from test_flight import wait

M = mavutil.mavlink


def test_a_second_mission_count_mid_upload_is_denied(gcs, daemon):
    other = mavutil.mavlink_connection(f"tcp:127.0.0.1:{daemon}", source_system=254, source_component=190)
    assert other.wait_heartbeat(timeout=10)
    home = wait(gcs, "GLOBAL_POSITION_INT")
    gcs.mav.mission_count_send(1, 1, 2, M.MAV_MISSION_TYPE_MISSION)
    req = wait(gcs, ["MISSION_REQUEST_INT", "MISSION_REQUEST"], timeout=3)
    assert req.seq == 0
    other.mav.mission_count_send(1, 1, 5, M.MAV_MISSION_TYPE_MISSION)
    ack = wait(other, "MISSION_ACK", timeout=3)
    assert ack.type == M.MAV_MISSION_DENIED, ack
    for seq in range(2):
        if seq:
            req = wait(gcs, ["MISSION_REQUEST_INT", "MISSION_REQUEST"], lambda r: r.seq == seq, timeout=3)
        gcs.mav.mission_item_int_send(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT,
                                      0, 1, 0, 1, 0, float("nan"), home.lat, home.lon, 5, M.MAV_MISSION_TYPE_MISSION)
    ack = wait(gcs, "MISSION_ACK", timeout=3)
    assert ack.type == M.MAV_MISSION_ACCEPTED, ack
    other.close()
