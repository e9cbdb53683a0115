"""ArduPilot's parameter names: listed once each with stable indices, ArduPilot's units and
ranges, and they act (failsafe, guidance speed)."""
import time

from pymavlink import mavutil

from test_flight import wait

M = mavutil.mavlink


def download(m):
    """Every PARAM_VALUE of a PARAM_REQUEST_LIST, by name; each name once, at one index."""
    m.mav.param_request_list_send(m.target_system, m.target_component)
    got, count = {}, None
    end = time.time() + 15
    while time.time() < end and (count is None or len(got) < count):
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p:
            count = p.param_count
            got[p.param_index] = p
    assert count == len(got), (count, len(got))
    by_name = {p.param_id: p for p in got.values()}
    assert len(by_name) == count, "a name listed twice"
    return by_name


def read(m, name):
    m.mav.param_request_read_send(m.target_system, m.target_component, name.encode(), -1)
    return wait(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5)


def set_param(m, name, value):
    m.mav.param_set_send(m.target_system, m.target_component, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
    return wait(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5)


def test_names_are_listed_once_with_stable_indices(gcs):
    by_name = {name: p.param_index for name, p in download(gcs).items()}
    for name in ["MAV_SYSID", "FRAME_CLASS", "FS_GCS_ENABLE", "FS_GCS_TIMEOUT", "WPNAV_SPEED",
                 "LAND_SPEED", "RTL_ALT", "BATT_CAPACITY"]:
        assert name in by_name, name
        # Read by index gives the same name.
        gcs.mav.param_request_read_send(gcs.target_system, gcs.target_component, b"", by_name[name])
        p = wait(gcs, "PARAM_VALUE", lambda p: p.param_index == by_name[name], timeout=5)
        assert p.param_id == name
    assert read(gcs, "MAV_SYSID").param_value == 1
    assert read(gcs, "SYSID_THISMAV").param_value == 1, "ArduCopter 4.6's name answers too"
    assert "SYSID_THISMAV" not in by_name, "the list shows ArduCopter 4.7's name only"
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


# ArduCopter's storage type of every name coaxsim shares with it, read from ArduCopter's own
# declarations (ArduPilot master, 2025-26): ArduCopter/Parameters.h (FS_GCS_ENABLE AP_Int8,
# FS_GCS_TIMEOUT AP_Float, LAND_SPEED AP_Int16, RTL_ALT AP_Int32, FS_THR_* AP_Int8/AP_Int16,
# FLTMODE*, FLTMODE_CH, SIMPLE, SUPER_SIMPLE, FRAME_TYPE, FRAME_CLASS, FS_CRASH_CHECK AP_Int8,
# FS_OPTIONS AP_Int32); libraries/GCS_MAVLink (MAV_SYSID, MAV_GCS_SYSID AP_Int16);
# AC_WPNav and AC_PosControl (WPNAV_*, PSC_JERK_XY AP_Float); AC_Fence (FENCE_ENABLE, _TYPE,
# _ACTION AP_Int8; _RADIUS, _ALT_MAX AP_Float); AP_BattMonitor_Params (BATT_MONITOR and the
# FS_*_ACT AP_Int8, BATT_CAPACITY AP_Int32, the thresholds AP_Float); AP_Arming (ARMING_CHECK
# AP_Int32); AP_RCMapper (AP_Int8); RC_Channel (RCn_MIN/MAX/TRIM AP_Int16); AP_Compass (DEV_ID*
# and PRIO*_ID AP_Int32, USE* and PRIMARY AP_Int8, offsets AP_Vector3f, DEC AP_Float);
# AP_InertialSensor (INS_ACCOFFS AP_Vector3f); AP_Baro (n_DEVID AP_Int32, PRIMARY AP_Int8).
I8, I16, I32, F = M.MAV_PARAM_TYPE_INT8, M.MAV_PARAM_TYPE_INT16, M.MAV_PARAM_TYPE_INT32, M.MAV_PARAM_TYPE_REAL32
ARDUCOPTER_TYPES = {
    "MAV_SYSID": I16, "MAV_GCS_SYSID": I16, "FRAME_CLASS": I8, "FRAME_TYPE": I8,
    "FS_GCS_ENABLE": I8, "FS_GCS_TIMEOUT": F, "WPNAV_SPEED": F, "WPNAV_SPEED_UP": F, "WPNAV_SPEED_DN": F,
    "LAND_SPEED": I16, "WPNAV_ACCEL": F, "WPNAV_ACCEL_Z": F, "PSC_JERK_XY": F, "RTL_ALT": I32,
    "FENCE_RADIUS": F, "FENCE_ALT_MAX": F, "FS_CRASH_CHECK": I8, "BATT_MONITOR": I8, "BATT_CAPACITY": I32,
    "BATT_LOW_MAH": F, "BATT_CRT_MAH": F, "BATT_FS_LOW_ACT": I8, "BATT_FS_CRT_ACT": I8,
    "BATT_LOW_VOLT": F, "BATT_CRT_VOLT": F, "ARMING_CHECK": I32, "FENCE_ENABLE": I8, "FENCE_TYPE": I8,
    "FENCE_ACTION": I8, "FS_THR_ENABLE": I8, "FS_THR_VALUE": I16, "FS_OPTIONS": I32,
    "RCMAP_ROLL": I8, "RCMAP_PITCH": I8, "RCMAP_THROTTLE": I8, "RCMAP_YAW": I8, "FLTMODE_CH": I8,
    **{f"FLTMODE{i}": I8 for i in range(1, 7)},
    **{f"RC{i}_{e}": I16 for i in range(1, 9) for e in ("MIN", "MAX", "TRIM")},
    "SIMPLE": I8, "SUPER_SIMPLE": I8, "INS_ACCOFFS_X": F, "INS_ACCOFFS_Y": F, "INS_ACCOFFS_Z": F,
    "COMPASS_DEV_ID": I32, "COMPASS_DEV_ID2": I32, "COMPASS_DEV_ID3": I32,
    "COMPASS_USE": I8, "COMPASS_USE2": I8, "COMPASS_USE3": I8, "COMPASS_PRIMARY": I8,
    "COMPASS_PRIO1_ID": I32, "COMPASS_PRIO2_ID": I32, "COMPASS_PRIO3_ID": I32, "COMPASS_DEC": F,
    **{f"COMPASS_OFS{n}_{a}": F for n in ("", "2", "3") for a in "XYZ"},
    "BARO1_DEVID": I32, "BARO2_DEVID": I32, "BARO3_DEVID": I32, "BARO_PRIMARY": I8,
}


def test_every_shared_name_is_typed_as_arducopter_types_it(gcs):
    params = download(gcs)
    wrong = {n: (params[n].param_type, t) for n, t in ARDUCOPTER_TYPES.items()
             if n in params and params[n].param_type != t}
    assert not wrong, f"(served, ArduCopter's) types differ: {wrong}"
    missing = [n for n in ARDUCOPTER_TYPES if n not in params]
    assert not missing, missing
    ints = [n for n, t in ARDUCOPTER_TYPES.items() if t != F]
    assert len(ints) >= 60, len(ints)
    for n in ints:  # C-cast encoding: an integer's value is that integer as a float
        assert params[n].param_value == int(params[n].param_value), (n, params[n].param_value)
    # The vehicle's own physical parameters are REAL32, its counts and flags integers.
    assert params["VEH_MASS"].param_type == F
    assert params["BATT_CELLS"].param_type == I8


def set_typed(m, name, value, ptype):
    m.mav.param_set_send(m.target_system, m.target_component, name.encode(), value, ptype)
    return wait(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout=5)


def test_a_set_is_taken_as_arducopter_takes_it(gcs):
    m = gcs
    # A non-integer value for an integer parameter is stored as AP_Param::set_float stores it.
    p = set_typed(m, "FENCE_ACTION", 1.4, F)
    assert (p.param_value, p.param_type) == (1.0, I8)
    assert set_typed(m, "FENCE_ACTION", 1.995, F).param_value == 2.0
    p = set_typed(m, "LAND_SPEED", 55.7, F)
    assert (p.param_value, p.param_type) == (55.0, I16)
    assert read(m, "LAND_SPEED").param_value == 55.0, "stored, not only echoed"
    # ArduPilot does not read PARAM_SET's param_type: the parameter's own type decides.
    p = set_typed(m, "LAND_SPEED", 60.0, I32)
    assert (p.param_value, p.param_type) == (60.0, I16)
    p = set_typed(m, "WPNAV_SPEED", 250.0, I8)
    assert (p.param_value, p.param_type) == (250.0, F)
    # Out of range keeps today's refusal: the value in force echoed.
    assert set_typed(m, "LAND_SPEED", 5.0, I16).param_value == 60.0
    # The older name sets the same parameter and is answered under the name asked.
    p = set_typed(m, "SYSID_THISMAV", 7.0, I16)
    assert (p.param_id, p.param_value, p.param_type) == ("SYSID_THISMAV", 1.0, I16), "read-only"


def test_qgc_sensors_summary_reads_like_a_real_arducopter(gcs):
    # QGroundControl's APMSensorsComponentSummary.qml with APMSensorParams.qml (master, 2025):
    # a compass is "Not installed" unless COMPASS_DEV_IDn > 0; an installed one with non-zero
    # offsets is named by the first COMPASS_PRIOk_ID equal to its id ("Primary", "Secondary",
    # "Tertiary"), else "Unused"; the barometers row says "Not Supported(Over APM 4.1)" unless
    # BARO1_DEVID exists, and then decodes BARO1..3_DEVID (each must exist).
    p = {n: v.param_value for n, v in download(gcs).items()}
    prio = [p.get(f"COMPASS_PRIO{k}_ID") for k in (1, 2, 3)]

    def compass(n):
        dev = p[f"COMPASS_DEV_ID{n}"]
        ofs = [p[f"COMPASS_OFS{n}_{a}"] for a in "XYZ"]
        if not dev > 0:
            return "Not installed"
        if not all(o != 0.0 for o in ofs):
            return "Setup required"
        names = ["Primary", "Secondary", "Tertiary"]
        return next((names[k] for k in range(3) if prio[k] == dev), "Unused")

    assert [compass(n) for n in ("", "2", "3")] == ["Primary", "Not installed", "Not installed"]
    assert "BARO1_DEVID" in p and p["BARO1_DEVID"] > 0
    assert "BARO2_DEVID" in p and "BARO3_DEVID" in p and "BARO_PRIMARY" in p
