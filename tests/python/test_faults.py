"""A pymavlink user injects a fault by parameter, sees it announced and in SYS_STATUS health, and
clears it."""
from pymavlink import mavutil

from test_flight import wait

mavlink = mavutil.mavlink
MOTORS = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS


def set_param(m, name, value):
    m.mav.param_set_send(m.target_system, m.target_component, name.encode(), value,
                         mavlink.MAV_PARAM_TYPE_REAL32)
    return wait(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5).param_value


def test_stuck_servo_is_announced_and_cleared(gcs):
    assert wait(gcs, "SYS_STATUS").onboard_control_sensors_health & MOTORS
    assert set_param(gcs, "FLT_SRV_P_STUCK", 1) == 1
    t = wait(gcs, "STATUSTEXT", lambda s: s.text.startswith("Fault"), timeout=5)
    assert t.text == "Fault injected: pitch servo stuck"
    assert t.severity == mavlink.MAV_SEVERITY_WARNING
    assert not wait(gcs, "SYS_STATUS", timeout=5).onboard_control_sensors_health & MOTORS
    assert set_param(gcs, "FLT_SRV_P_STUCK", 0) == 0
    wait(gcs, "STATUSTEXT", lambda s: s.text == "Faults cleared", timeout=5)
    assert wait(gcs, "SYS_STATUS", timeout=5).onboard_control_sensors_health & MOTORS


def test_out_of_range_fault_is_refused(gcs):
    assert set_param(gcs, "FLT_ROT_UP_EFF", 1.5) == 1.0
    t = wait(gcs, "STATUSTEXT", lambda s: "FLT_ROT_UP_EFF" in s.text, timeout=5)
    assert "refused" in t.text
