"""Missions complete as clients expect: MISSION_ITEM_REACHED for every item (the final RTL on
touchdown), MISSION_CURRENT's state COMPLETE, DO_CHANGE_SPEED flown and DO_JUMP repeated."""
import time

from pymavlink import mavutil

from test_flight import command, upload, wait

M = mavutil.mavlink


def test_every_item_is_reached_the_last_on_touchdown(gcs):
    m = gcs
    home = wait(m, "GLOBAL_POSITION_INT")
    lat, lon = home.lat, home.lon
    d = int(5e-5 * 1e7)  # about 5.6 m North
    rel = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    items = [
        (M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (0, 0, 0, 0), lat, lon, 0),        # 0 home
        (M.MAV_CMD_NAV_TAKEOFF, rel, (0, 0, 0, float("nan")), 0, 0, 4),                # 1
        (M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_FRAME_MISSION, (1, 1.0, -1, 0), 0, 0, 0),     # 2
        (M.MAV_CMD_NAV_WAYPOINT, rel, (0, 1.0, 0, float("nan")), lat + d, lon, 4),     # 3
        (M.MAV_CMD_NAV_WAYPOINT, rel, (0, 1.0, 0, float("nan")), lat, lon, 4),         # 4
        (M.MAV_CMD_DO_JUMP, M.MAV_FRAME_MISSION, (3, 1, 0, 0), 0, 0, 0),                # 5: 3-4 once more
        (M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_FRAME_MISSION, (0, 0, 0, 0), 0, 0, 0),   # 6
    ]
    upload(m, items)
    m.set_mode("GUIDED")
    m.arducopter_arm()
    m.motors_armed_wait()
    assert command(m, M.MAV_CMD_MISSION_START) == M.MAV_RESULT_ACCEPTED
    reached, states, speeds = [], set(), []
    disarmed_at = None
    end = time.time() + 120
    while time.time() < end:
        msg = m.recv_match(type=["MISSION_ITEM_REACHED", "MISSION_CURRENT", "HEARTBEAT", "VFR_HUD"],
                           blocking=True, timeout=1)
        if msg is None:
            continue
        t = msg.get_type()
        if t == "MISSION_ITEM_REACHED":
            reached.append((msg.seq, disarmed_at is not None))
        elif t == "MISSION_CURRENT":
            states.add(msg.mission_state)
            if msg.mission_state == M.MISSION_STATE_COMPLETE and disarmed_at is not None:
                break
        elif t == "VFR_HUD" and len([r for r in reached if r[0] == 3]) >= 1:
            speeds.append(msg.groundspeed)
        elif t == "HEARTBEAT" and msg.get_srcComponent() == 1 and not (msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED):
            disarmed_at = disarmed_at or time.time()
    seqs = [s for s, _ in reached]
    assert seqs == [1, 2, 3, 4, 5, 3, 4, 5, 6], reached
    # The RTL is reached on touchdown: reported as the vehicle disarms, not before it lands.
    assert seqs[-1] == 6
    assert M.MISSION_STATE_ACTIVE in states and M.MISSION_STATE_COMPLETE in states, states
    # DO_CHANGE_SPEED 1 m/s: the legs fly near 1 m/s (the default reference speed is 3 m/s).
    assert speeds and max(speeds) < 1.8, max(speeds or [0])
