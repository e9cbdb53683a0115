"""Position targets are bounded (FENCE_RADIUS, FENCE_ALT_MAX): absurd targets are refused and
the vehicle stays where it is."""
import math
import time

from pymavlink import mavutil

from test_flight import command, wait

M = mavutil.mavlink


def test_targets_beyond_the_bounds_are_refused(gcs):
    m = gcs
    m.set_mode("GUIDED")
    m.arducopter_arm()
    m.motors_armed_wait()
    assert command(m, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 4.0) == M.MAV_RESULT_ACCEPTED
    here = wait(m, "LOCAL_POSITION_NED", lambda p: p.z < -3.8, timeout=30)
    # DO_REPOSITION to 3e38 m up, and 1e9 m North in a position target: refused / ignored.
    m.mav.command_int_send(1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_DO_REPOSITION, 0, 0,
                           -1, 0, 0, float("nan"), 0, 0, 3e38)
    ack = wait(m, "COMMAND_ACK", lambda a: a.command == M.MAV_CMD_DO_REPOSITION, timeout=5)
    assert ack.result == M.MAV_RESULT_DENIED, ack
    m.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0x0FF8, 1e9, 0, -4,
                                             0, 0, 0, 0, 0, 0, 0, 0)
    time.sleep(1.0)
    p = wait(m, "LOCAL_POSITION_NED")
    assert math.hypot(p.x - here.x, p.y - here.y) < 1.0, (p, here)
    # Beyond FENCE_RADIUS (1000 m): a 2 km mission waypoint is refused with the upload.
    home = wait(m, "GLOBAL_POSITION_INT")
    far = home.lat + int(2000 / 111_320 * 1e7)
    m.mav.mission_count_send(1, 1, 2, M.MAV_MISSION_TYPE_MISSION)
    for seq in range(2):
        wait(m, ["MISSION_REQUEST_INT", "MISSION_REQUEST"], lambda r: r.seq == seq, timeout=3)
        m.mav.mission_item_int_send(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT,
                                    0, 1, 0, 1, 0, float("nan"), far, home.lon, 5, M.MAV_MISSION_TYPE_MISSION)
    ack = wait(m, "MISSION_ACK", timeout=3)
    assert ack.type == M.MAV_MISSION_INVALID, ack
    # A target inside is still flown.
    m.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0x0FF8, here.x + 3, here.y, -4,
                                             0, 0, 0, 0, 0, 0, 0, 0)
    wait(m, "LOCAL_POSITION_NED", lambda q: abs(q.x - (here.x + 3)) < 0.3, timeout=15)
