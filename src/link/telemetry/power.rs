//! SYS_STATUS and BATTERY_STATUS: sensor health (with injected faults shown as unhealthy) and
//! the battery (voltage in mV, current in cA, remaining %) as ground stations read them.

use mavlink::dialects::ardupilotmega::*;

use crate::model::Params;
use crate::sim::port::Status;

/// SYS_STATUS; injected faults clear the health of what they affect (rotor or servo faults:
/// motor outputs; battery sag: battery).
pub fn sys_status(s: &Status, faults: &crate::model::params::Faults) -> SYS_STATUS_DATA {
    type F = MavSysStatusSensor;
    let sensors = F::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | F::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | F::MAV_SYS_STATUS_SENSOR_3D_MAG
        | F::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | F::MAV_SYS_STATUS_SENSOR_GPS
        | F::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
        | F::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
        | F::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
        | F::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
        | F::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        | F::MAV_SYS_STATUS_SENSOR_BATTERY
        | F::MAV_SYS_STATUS_AHRS
        | F::MAV_SYS_STATUS_PREARM_CHECK;
    let mut health = if s.finite {
        sensors | F::MAV_SYS_STATUS_GEOFENCE
    } else {
        F::empty()
    };
    if faults.rotor_upper_efficiency < 1.0
        || faults.rotor_lower_efficiency < 1.0
        || faults.servo_roll_stuck != 0
        || faults.servo_pitch_stuck != 0
    {
        health.remove(F::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS);
    }
    if faults.battery_sag_ohm > 0.0 {
        health.remove(F::MAV_SYS_STATUS_SENSOR_BATTERY);
    }
    // The sensors' own health (injected failures, a lost fix).
    use crate::sim::sensors::readout::*;
    let ok = s.sensed.healthy;
    for (bit, sensor) in [
        (GPS_OK, F::MAV_SYS_STATUS_SENSOR_GPS),
        (BARO_OK, F::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE),
        (MAG_OK, F::MAV_SYS_STATUS_SENSOR_3D_MAG),
        (GYRO_OK, F::MAV_SYS_STATUS_SENSOR_3D_GYRO),
        (ACCEL_OK, F::MAV_SYS_STATUS_SENSOR_3D_ACCEL),
        (BATT_OK, F::MAV_SYS_STATUS_SENSOR_BATTERY),
    ] {
        if ok & bit == 0 {
            health.remove(sensor);
        }
    }
    if s.sensed.ekf.flags & flags::POS_HORIZ_ABS == 0 {
        health.remove(F::MAV_SYS_STATUS_AHRS);
    }
    SYS_STATUS_DATA {
        onboard_control_sensors_present: sensors,
        onboard_control_sensors_enabled: sensors,
        onboard_control_sensors_health: health,
        load: 100,
        voltage_battery: millivolts(s),
        current_battery: (s.snap.batt_current * 100.0).round() as i16,
        drop_rate_comm: 0,
        errors_comm: 0,
        errors_count1: 0,
        errors_count2: 0,
        errors_count3: 0,
        errors_count4: 0,
        battery_remaining: s.snap.batt_remaining.round() as i8,
        onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
    }
}

/// The battery monitor's voltage, mV (`u16::MAX`: no reading).
fn millivolts(s: &Status) -> u16 {
    let v = s.sensed.batt_voltage;
    if v.is_finite() {
        (f64::from(v) * 1000.0).round() as u16
    } else {
        u16::MAX
    }
}

pub fn battery_status(s: &Status, p: &Params) -> BATTERY_STATUS_DATA {
    let cells = p.battery.cells.min(10) as usize;
    let mv = millivolts(s);
    let cell_mv = if mv == u16::MAX {
        u16::MAX
    } else {
        (f64::from(mv) / p.battery.cells as f64).round() as u16
    };
    let mut voltages = [u16::MAX; 10];
    for v in voltages.iter_mut().take(cells) {
        *v = cell_mv;
    }
    BATTERY_STATUS_DATA {
        current_consumed: s.snap.batt_consumed_mah.round() as i32,
        energy_consumed: -1,
        temperature: i16::MAX,
        voltages,
        current_battery: (s.snap.batt_current * 100.0).round() as i16,
        id: 0,
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
        battery_remaining: s.snap.batt_remaining.round() as i8,
        time_remaining: 0,
        charge_state: MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
        voltages_ext: [0; 4],
        mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
        fault_bitmask: MavBatteryFault::empty(),
    }
}
