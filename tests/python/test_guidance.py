"""The internal GUIDED mode flown by a pymavlink client in real time: a take-off and a 10 m
move with the jerk-limited trajectory and feed-forward (figures in docs/ground-stations.md)."""
import time

from pymavlink import mavutil

from conftest import Daemon
from test_flight import command, wait

M = mavutil.mavlink


def track(m, secs, until=None):
    """LOCAL_POSITION_NED samples (t, x, y, z, speed) for `secs` s or until `until(sample)`."""
    out, end = [], time.time() + secs
    while time.time() < end:
        p = m.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.5)
        if p is None:
            continue
        s = (time.time(), p.x, p.y, p.z, (p.vx ** 2 + p.vy ** 2) ** 0.5)
        out.append(s)
        if until and until(s):
            break
    return out


def test_guided_take_off_and_10_m_move_in_real_time():
    d = Daemon(speedup=1)
    try:
        m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.port}", source_system=255, source_component=190)
        assert m.wait_heartbeat(timeout=10)
        # Position at 50 Hz.
        assert command(m, M.MAV_CMD_SET_MESSAGE_INTERVAL, 32, 20000) == M.MAV_RESULT_ACCEPTED
        m.set_mode("GUIDED")
        m.arducopter_arm()
        m.motors_armed_wait()
        assert command(m, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5.0) == M.MAV_RESULT_ACCEPTED
        up = track(m, 12)
        top = max(-s[3] for s in up)
        assert 4.9 < -up[-1][3] < 5.1, up[-1]
        assert top - 5.0 <= 0.10, f"take-off overshoot {top - 5.0:.3f} m"
        x0 = up[-1][1]
        m.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0x0FF8, x0 + 10, up[-1][2], -5,
                                                 0, 0, 0, 0, 0, 0, 0, 0)
        t0 = time.time()
        move = track(m, 12)
        goal = x0 + 10
        within = next(s[0] - t0 for s in move if abs(s[1] - goal) < 1.0)
        over = max(s[1] - goal for s in move)
        print(f"take-off overshoot {top - 5.0:.3f} m; 10 m move: within 1 m after {within:.2f} s, "
              f"overshoot {over:.3f} m, final error {abs(move[-1][1] - goal):.3f} m")
        assert within <= 5.0, f"within 1 m after {within:.2f} s"
        assert over <= 0.30, f"overshoot {over:.3f} m"
        assert abs(move[-1][1] - goal) <= 0.3, move[-1]
    finally:
        d.stop()
