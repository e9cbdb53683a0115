"""Sensors, the estimate and failure injection from pymavlink, over a real socket: a lost GPS
lands a GUIDED hover with ArduCopter's EKF failsafe, arming a position mode needs a fix,
MAV_CMD_INJECT_FAILURE is gated and never ACCEPTED and ignored, one weak rotor yaws the coax,
and the sensors' noise is what was set."""
import math
import statistics
import time

from pymavlink import mavutil

from test_flight import command, wait

M = mavutil.mavlink
LAND, GUIDED = 9, 4


def set_param(m, name, value, ptype=M.MAV_PARAM_TYPE_REAL32):
    m.mav.param_set_send(m.target_system, m.target_component, name.encode(), value, ptype)
    return wait(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5).param_value


def take_off(m, alt=5.0):
    m.set_mode("GUIDED")
    m.arducopter_arm()
    m.motors_armed_wait()
    assert command(m, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt) == M.MAV_RESULT_ACCEPTED
    wait(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > (alt - 0.3) * 1000, timeout=30)


def texts_until(m, pred, timeout):
    """STATUSTEXTs seen and the first message for which `pred` holds (or None)."""
    texts, end = [], time.time() + timeout
    while time.time() < end:
        msg = m.recv_match(type=["STATUSTEXT", "HEARTBEAT"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg.get_srcSystem() == 1 and pred(msg):
            return texts, msg
    return texts, None


def test_a_lost_gps_lands_a_guided_hover_with_the_ekf_failsafe(gcs):
    m = gcs
    take_off(m)
    assert wait(m, "GPS_RAW_INT").fix_type == M.GPS_FIX_TYPE_3D_FIX
    assert wait(m, "EKF_STATUS_REPORT").flags & M.EKF_POS_HORIZ_ABS
    assert set_param(m, "SIM_GPS_DISABLE", 1, M.MAV_PARAM_TYPE_INT8) == 1
    # ArduCopter: the variances pass FS_EKF_THRESH within seconds, ten checks at 10 Hz later
    # "EKF variance" and LAND (at 5x real time: a few seconds of wall time).
    texts, hb = texts_until(m, lambda h: h.custom_mode == LAND, timeout=15)
    assert hb is not None, f"no LAND; texts {texts}"
    assert "EKF variance" in texts, texts
    assert wait(m, "GPS_RAW_INT").fix_type == M.GPS_FIX_TYPE_NO_FIX
    ekf = wait(m, "EKF_STATUS_REPORT")
    assert not ekf.flags & M.EKF_POS_HORIZ_ABS and ekf.pos_horiz_variance >= 0.8, ekf
    status = wait(m, "SYS_STATUS")
    assert not status.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_GPS
    # It lands where it is and disarms, as LAND does.
    wait(m, "HEARTBEAT", lambda h: not h.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, timeout=40)


def test_arming_a_position_mode_needs_a_3d_fix(gcs):
    m = gcs
    set_param(m, "SIM_GPS_NUMSATS", 4, M.MAV_PARAM_TYPE_INT8)
    m.set_mode("GUIDED")
    wait(m, "HEARTBEAT", lambda h: h.custom_mode == GUIDED, timeout=5)
    time.sleep(0.5)
    m.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack = wait(m, "COMMAND_ACK", lambda a: a.command == M.MAV_CMD_COMPONENT_ARM_DISARM, timeout=5)
    assert ack.result != M.MAV_RESULT_ACCEPTED
    wait(m, "STATUSTEXT", lambda t: t.text == "PreArm: Need 3D Fix", timeout=5)
    set_param(m, "SIM_GPS_NUMSATS", 10, M.MAV_PARAM_TYPE_INT8)
    wait(m, "GPS_RAW_INT", lambda g: g.fix_type == M.GPS_FIX_TYPE_3D_FIX, timeout=5)
    time.sleep(0.5)
    assert command(m, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED


def inject(m, unit, kind, instance=0):
    return command(m, M.MAV_CMD_INJECT_FAILURE, unit, kind, instance)


def test_inject_failure_is_gated_and_never_accepted_and_ignored(gcs):
    m = gcs
    assert inject(m, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_DENIED
    set_param(m, "SYS_FAILURE_EN", 1, M.MAV_PARAM_TYPE_INT8)
    for unit, kind in [(M.FAILURE_UNIT_SENSOR_OPTICAL_FLOW, M.FAILURE_TYPE_OFF),
                       (M.FAILURE_UNIT_SENSOR_AIRSPEED, M.FAILURE_TYPE_OFF),
                       (M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_SLOW),
                       (M.FAILURE_UNIT_SYSTEM_SERVO, M.FAILURE_TYPE_GARBAGE),
                       (M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_TYPE_DELAYED),
                       (M.FAILURE_UNIT_SYSTEM_AVOIDANCE, M.FAILURE_TYPE_OFF)]:
        assert inject(m, unit, kind) == M.MAV_RESULT_UNSUPPORTED, (unit, kind)
    # Accepted means acted on: the fault state shows in the parameters and the health.
    assert inject(m, M.FAILURE_UNIT_SENSOR_BARO, M.FAILURE_TYPE_STUCK) == M.MAV_RESULT_ACCEPTED
    wait(m, "STATUSTEXT", lambda t: "baro stuck" in t.text, timeout=5)
    m.mav.param_request_read_send(1, 1, b"FAIL_BARO", -1)
    assert wait(m, "PARAM_VALUE", lambda p: p.param_id == "FAIL_BARO").param_value == M.FAILURE_TYPE_STUCK
    assert inject(m, M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_ACCEPTED
    wait(m, "SYS_STATUS", lambda s: not s.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_3D_MAG,
         timeout=5)
    assert inject(m, M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
    assert inject(m, M.FAILURE_UNIT_SENSOR_BARO, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
    wait(m, "STATUSTEXT", lambda t: t.text == "Faults cleared", timeout=5)


def test_the_mavlink_signal_failure_deafens_the_link_until_it_is_ended(gcs):
    m = gcs
    set_param(m, "SYS_FAILURE_EN", 1, M.MAV_PARAM_TYPE_INT8)
    assert inject(m, M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_ACCEPTED
    m.mav.param_request_read_send(1, 1, b"MAV_SYSID", -1)
    assert m.recv_match(type="PARAM_VALUE", blocking=True, timeout=2) is None, "a deaf link is answered"
    assert inject(m, M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
    m.mav.param_request_read_send(1, 1, b"MAV_SYSID", -1)
    assert wait(m, "PARAM_VALUE", lambda p: p.param_id == "MAV_SYSID", timeout=5).param_value == 1


def test_one_weak_rotor_yaws_the_coax(gcs):
    m = gcs
    take_off(m)
    yaw0 = wait(m, "ATTITUDE").yaw
    set_param(m, "SIM_ENGINE_MUL", 0.5)
    set_param(m, "SIM_ENGINE_FAIL", 1, M.MAV_PARAM_TYPE_INT32)  # the upper rotor
    turned, end = 0.0, time.time() + 10
    while time.time() < end and turned < math.radians(30):
        a = m.recv_match(type="ATTITUDE", blocking=True, timeout=1)
        if a is not None:
            turned = max(turned, abs((a.yaw - yaw0 + math.pi) % (2 * math.pi) - math.pi))
    assert turned >= math.radians(30), f"turned {math.degrees(turned):.1f} deg"


def test_the_accelerometer_noise_is_what_was_set(gcs):
    m = gcs
    set_param(m, "SIM_ACC_RND", 0.5)
    m.mav.command_long_send(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, M.MAVLINK_MSG_ID_HIGHRES_IMU,
                            20000, 0, 0, 0, 0, 0)
    time.sleep(0.5)
    samples, t0 = [], None
    while t0 is None or len(samples) < 1000:
        h = m.recv_match(type="HIGHRES_IMU", blocking=True, timeout=5)
        assert h is not None
        t0 = t0 or h.time_usec
        samples.append(h.xacc)
    span_s = (h.time_usec - t0) / 1e6
    sd = statistics.pstdev(samples)
    assert span_s >= 10.0, span_s
    assert abs(sd - 0.5) < 0.05, f"standard deviation {sd:.3f} m/s² over {span_s:.0f} s, set 0.5"
