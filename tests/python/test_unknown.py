"""Frames with a valid CRC but values newer than the dialect: answered as the protocol requires."""
import time

from pymavlink import mavutil

M = mavutil.mavlink


def acks(gcs, command, timeout=2.0):
    """Every COMMAND_ACK for `command` within `timeout` s."""
    got = []
    end = time.time() + timeout
    while time.time() < end:
        m = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
        if m is not None and m.command == command:
            got.append(m)
    return got


def test_unknown_commands_get_exactly_one_unsupported_ack(gcs):
    gcs.mav.command_long_send(1, 1, 65000, 0, 1, 2, 3, 4, 5, 6, 7)
    got = acks(gcs, 65000)
    assert len(got) == 1, got
    a = got[0]
    assert a.result == M.MAV_RESULT_UNSUPPORTED
    assert (a.target_system, a.target_component) == (255, 190)
    gcs.mav.command_int_send(1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 65001, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    got = acks(gcs, 65001)
    assert len(got) == 1 and got[0].result == M.MAV_RESULT_UNSUPPORTED, got
    # Addressed to another system: no answer.
    gcs.mav.command_long_send(9, 1, 65002, 0, 0, 0, 0, 0, 0, 0, 0)
    assert acks(gcs, 65002, timeout=1.0) == []


def test_mission_items_with_unknown_frames_or_types_get_mission_acks(gcs):
    gcs.mav.mission_count_send(1, 1, 2, M.MAV_MISSION_TYPE_MISSION)
    req = gcs.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST"], blocking=True, timeout=3)
    assert req is not None and req.seq == 0
    gcs.mav.mission_item_int_send(1, 1, 0, 200, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                  int(-35.36 * 1e7), int(149.16 * 1e7), 10, M.MAV_MISSION_TYPE_MISSION)
    ack = gcs.recv_match(type="MISSION_ACK", blocking=True, timeout=3)
    assert ack is not None and ack.type == M.MAV_MISSION_UNSUPPORTED_FRAME, ack
    # An unknown mission type in a request: MAV_MISSION_UNSUPPORTED, echoing the type.
    gcs.mav.mission_request_list_send(1, 1, 77)
    ack = gcs.recv_match(type="MISSION_ACK", blocking=True, timeout=3)
    assert ack is not None and ack.type == M.MAV_MISSION_UNSUPPORTED and ack.mission_type == 77, ack


def test_a_thousand_unknown_frames_do_not_disturb_valid_commands(gcs, daemon):
    answered = 0
    for i in range(1000):
        gcs.mav.command_long_send(1, 1, 60000 + (i % 100), 0, 0, 0, 0, 0, 0, 0, 0)
        if i % 50 == 0:
            gcs.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
    valid, unknown = 0, 0
    end = time.time() + 5
    while time.time() < end and (valid < 20 or unknown < 1000):
        m = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if m is None:
            continue
        if m.command == M.MAV_CMD_REQUEST_MESSAGE:
            valid += 1
            assert m.result == M.MAV_RESULT_ACCEPTED
        elif m.command >= 60000:
            unknown += 1
            assert m.result == M.MAV_RESULT_UNSUPPORTED
    answered = valid
    assert answered == 20, f"valid commands answered: {answered} of 20"
    assert unknown == 1000, f"unknown commands answered: {unknown} of 1000"
