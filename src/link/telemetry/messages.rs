//! Telemetry: the vehicle's state as MAVLink messages, and the table of streamed messages with
//! their default rates (each changeable with SET_MESSAGE_INTERVAL or REQUEST_DATA_STREAM).

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use mavlink::dialects::ardupilotmega::*;

use super::power::{battery_status, sys_status};
use super::time::{ms, us};
use crate::link::vehicle::modes::{self, Identity};
use crate::model::Params;
use crate::sim::geo::Home;
use crate::sim::port::Status;
use crate::sim::{MissionState, Mode};

/// Streamed messages and their default rates, Hz (documented in the README).
pub const STREAMS: &[(u32, &str, f64)] = &[
    (0, "HEARTBEAT", 1.0),
    (1, "SYS_STATUS", 1.0),
    (2, "SYSTEM_TIME", 1.0),
    (24, "GPS_RAW_INT", 2.0),
    (27, "RAW_IMU", 2.0),
    (29, "SCALED_PRESSURE", 2.0),
    (30, "ATTITUDE", 10.0),
    (31, "ATTITUDE_QUATERNION", 10.0),
    (32, "LOCAL_POSITION_NED", 5.0),
    (33, "GLOBAL_POSITION_INT", 5.0),
    (36, "SERVO_OUTPUT_RAW", 2.0),
    (42, "MISSION_CURRENT", 1.0),
    (74, "VFR_HUD", 4.0),
    (105, "HIGHRES_IMU", 10.0),
    (141, "ALTITUDE", 2.0),
    (147, "BATTERY_STATUS", 1.0),
    (226, "RPM", 2.0),
    (242, "HOME_POSITION", 0.2),
    (193, "EKF_STATUS_REPORT", 1.0),
    (245, "EXTENDED_SYS_STATE", 1.0),
    (436, "CURRENT_MODE", 1.0),
    (11030, "ESC_TELEMETRY_1_TO_4", 2.0),
];

/// Message ids of a REQUEST_DATA_STREAM group (ArduPilot's grouping).
pub fn stream_group(id: MavDataStream) -> &'static [u32] {
    match id {
        MavDataStream::MAV_DATA_STREAM_ALL => &[
            1, 2, 24, 27, 29, 30, 31, 32, 33, 36, 42, 74, 105, 141, 147, 193, 226, 245, 11030,
        ],
        MavDataStream::MAV_DATA_STREAM_RAW_SENSORS => &[27, 29, 105],
        MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS => &[1, 24, 42],
        MavDataStream::MAV_DATA_STREAM_RC_CHANNELS => &[36],
        MavDataStream::MAV_DATA_STREAM_RAW_CONTROLLER => &[],
        MavDataStream::MAV_DATA_STREAM_POSITION => &[32, 33],
        MavDataStream::MAV_DATA_STREAM_EXTRA1 => &[30, 31],
        MavDataStream::MAV_DATA_STREAM_EXTRA2 => &[74],
        MavDataStream::MAV_DATA_STREAM_EXTRA3 => &[2, 141, 147, 193, 226, 245, 11030],
    }
}

/// Interval of a rate in Hz (None for 0 Hz: off).
pub fn interval_of(hz: f64) -> Option<Duration> {
    (hz > 0.0 && hz.is_finite()).then(|| Duration::from_secs_f64(1.0 / hz))
}

/// The answer to a TIMESYNC request (`tc1` = 0) from `peer`: our simulated time, ns, never 0
/// (a TIMESYNC with `tc1` = 0 is a request, and the physics may not have stepped yet).
pub fn timesync_answer(t: &TIMESYNC_DATA, s: &Status, peer: (u8, u8)) -> MavMessage {
    let now_ns = (s.snap.t * 1e9).max(1.0);
    MavMessage::TIMESYNC(TIMESYNC_DATA {
        tc1: now_ns as i64,
        ts1: t.ts1,
        target_system: peer.0,
        target_component: peer.1,
    })
}

/// Everything the builders need besides the status.
pub struct Context<'a> {
    /// System identity.
    pub id: &'a Identity,
    /// Parameters in force.
    pub params: &'a Params,
    /// Home.
    pub home: &'a Home,
}

fn pwm_servo(angle: f64, max: f64) -> u16 {
    (1500.0 + 400.0 * (angle / max).clamp(-1.0, 1.0)).round() as u16
}

/// The landed state as EXTENDED_SYS_STATE reports it.
pub fn landed_state(s: &Status) -> MavLandedState {
    if !s.armed || s.snap.landed {
        MavLandedState::MAV_LANDED_STATE_ON_GROUND
    } else if s.landing {
        MavLandedState::MAV_LANDED_STATE_LANDING
    } else if -s.snap.pos_n[2] < 0.5 && s.snap.vel_n[2] < -0.1 {
        MavLandedState::MAV_LANDED_STATE_TAKEOFF
    } else {
        MavLandedState::MAV_LANDED_STATE_IN_AIR
    }
}

fn mission_state(s: MissionState) -> mavlink::dialects::ardupilotmega::MissionState {
    use mavlink::dialects::ardupilotmega::MissionState as M;
    match s {
        MissionState::NoMission => M::MISSION_STATE_NO_MISSION,
        MissionState::NotStarted => M::MISSION_STATE_NOT_STARTED,
        MissionState::Active => M::MISSION_STATE_ACTIVE,
        MissionState::Paused => M::MISSION_STATE_PAUSED,
        MissionState::Complete => M::MISSION_STATE_COMPLETE,
    }
}

/// HOME_POSITION.
pub fn home_position(c: &Context, s: &Status) -> MavMessage {
    MavMessage::HOME_POSITION(HOME_POSITION_DATA {
        latitude: (c.home.lat_deg * 1e7).round() as i32,
        longitude: (c.home.lon_deg * 1e7).round() as i32,
        altitude: (c.home.alt_m * 1000.0).round() as i32,
        x: 0.0,
        y: 0.0,
        z: 0.0,
        q: [1.0, 0.0, 0.0, 0.0],
        approach_x: 0.0,
        approach_y: 0.0,
        approach_z: 0.0,
        time_usec: us(s),
    })
}

/// MISSION_CURRENT.
pub fn mission_current(s: &Status) -> MavMessage {
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: s.mission_seq,
        total: s.mission_len,
        mission_state: mission_state(s.mission_state),
        mission_mode: u8::from(s.mode == Mode::Auto),
        mission_id: 0,
        fence_id: 0,
        rally_points_id: 0,
    })
}

/// The message of stream `id` (`None` if `id` is not a stream). Figures that only some
/// messages carry (the global position, heading, ground speed) are computed for those.
pub fn build(id: u32, c: &Context, s: &Status) -> Option<MavMessage> {
    let sn = &s.snap;
    let se = &s.sensed;
    let p = c.params;
    // What ArduCopter reports from its EKF is the estimate (the exact state with SIM_TRUTH 1).
    let est_pos = se.est_pos_n.map(f64::from);
    let est_vel = se.est_vel_n.map(f64::from);
    // Latitude and longitude in 1e-7 degrees and the altitude (AMSL) in mm, as MAVLink's
    // integer position messages carry them.
    let global_of = |pos: [f64; 3]| {
        let (lat, lon, amsl) = c.home.to_global(pos);
        let e7 = |deg: f64| (deg * 1e7).round() as i32;
        (e7(lat), e7(lon), (amsl * 1000.0).round() as i32)
    };
    let global = || global_of(est_pos);
    let amsl = || c.home.to_global(est_pos).2;
    let rel = -est_pos[2];
    let yaw = f64::from(se.est_yaw);
    let hdg_deg = || yaw.to_degrees().rem_euclid(360.0);
    let ground_speed = || est_vel[0].hypot(est_vel[1]);
    let m = match id {
        0 => modes::heartbeat(c.id, s),
        1 => MavMessage::SYS_STATUS(sys_status(s, &c.params.faults)),
        2 => MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
            time_unix_usec: SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map(|d| d.as_micros() as u64)
                .unwrap_or(0),
            time_boot_ms: ms(s),
        }),
        24 => MavMessage::GPS_RAW_INT(gps_raw_int(s, global_of)),
        30 => MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: ms(s),
            roll: sn.euler[0] as f32,
            pitch: sn.euler[1] as f32,
            yaw: yaw as f32,
            rollspeed: sn.rates_b[0] as f32,
            pitchspeed: sn.rates_b[1] as f32,
            yawspeed: sn.rates_b[2] as f32,
        }),
        31 => MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
            time_boot_ms: ms(s),
            q1: sn.quat[0] as f32,
            q2: sn.quat[1] as f32,
            q3: sn.quat[2] as f32,
            q4: sn.quat[3] as f32,
            rollspeed: sn.rates_b[0] as f32,
            pitchspeed: sn.rates_b[1] as f32,
            yawspeed: sn.rates_b[2] as f32,
            repr_offset_q: [0.0; 4],
        }),
        32 => MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms: ms(s),
            x: se.est_pos_n[0],
            y: se.est_pos_n[1],
            z: se.est_pos_n[2],
            vx: se.est_vel_n[0],
            vy: se.est_vel_n[1],
            vz: se.est_vel_n[2],
        }),
        33 => {
            let (lat, lon, alt) = global();
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: ms(s),
                lat,
                lon,
                alt,
                relative_alt: (rel * 1000.0).round() as i32,
                vx: (est_vel[0] * 100.0).round() as i16,
                vy: (est_vel[1] * 100.0).round() as i16,
                vz: (est_vel[2] * 100.0).round() as i16,
                hdg: (hdg_deg() * 100.0).round() as u16 % 36000,
            })
        }
        36 => {
            let g = p.gimbal_max_rad();
            let motor = |rpm: f64| {
                (1000.0 + 1000.0 * (rpm / p.limits.rotor_rpm_max).clamp(0.0, 1.0)).round() as u16
            };
            MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                time_usec: us(s) as u32,
                servo1_raw: pwm_servo(sn.gimbal[0], g),
                servo2_raw: pwm_servo(sn.gimbal[1], g),
                servo3_raw: pwm_servo(-sn.gimbal[0], g),
                servo4_raw: pwm_servo(-sn.gimbal[1], g),
                servo5_raw: motor(sn.rpm[0]),
                servo6_raw: motor(sn.rpm[1]),
                servo7_raw: 0,
                servo8_raw: 0,
                port: 0,
                servo9_raw: 0,
                servo10_raw: 0,
                servo11_raw: 0,
                servo12_raw: 0,
                servo13_raw: 0,
                servo14_raw: 0,
                servo15_raw: 0,
                servo16_raw: 0,
            })
        }
        42 => mission_current(s),
        74 => MavMessage::VFR_HUD(VFR_HUD_DATA {
            airspeed: ground_speed() as f32,
            groundspeed: ground_speed() as f32,
            alt: amsl() as f32,
            climb: -se.est_vel_n[2],
            heading: hdg_deg().round() as i16 % 360,
            throttle: (100.0 * sn.thrust / p.limits.thrust_max)
                .round()
                .clamp(0.0, 100.0) as u16,
        }),
        27 => MavMessage::RAW_IMU(super::sensor_messages::raw_imu(s)),
        29 => MavMessage::SCALED_PRESSURE(super::sensor_messages::scaled_pressure(s)),
        105 => MavMessage::HIGHRES_IMU(super::sensor_messages::highres_imu(s)),
        193 => MavMessage::EKF_STATUS_REPORT(super::sensor_messages::ekf_status_report(s)),
        141 => MavMessage::ALTITUDE(ALTITUDE_DATA {
            time_usec: us(s),
            altitude_monotonic: amsl() as f32,
            altitude_amsl: amsl() as f32,
            altitude_local: rel as f32,
            altitude_relative: rel as f32,
            altitude_terrain: rel as f32,
            bottom_clearance: rel as f32,
        }),
        147 => MavMessage::BATTERY_STATUS(battery_status(s, p)),
        226 => MavMessage::RPM(RPM_DATA {
            rpm1: sn.rpm[0] as f32,
            rpm2: sn.rpm[1] as f32,
        }),
        242 => home_position(c, s),
        245 => MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
            landed_state: landed_state(s),
        }),
        436 if s.external => MavMessage::CURRENT_MODE(CURRENT_MODE_DATA {
            custom_mode: 0,
            intended_custom_mode: 0,
            standard_mode: MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD,
        }),
        436 => modes::current_mode(s.mode),
        11030 => {
            let cv = (sn.batt_voltage * 100.0).round() as u16;
            let ca = (sn.batt_current * 50.0).round() as u16; // half the pack current each, cA
            let mah = (sn.batt_consumed_mah * 0.5).round() as u16;
            MavMessage::ESC_TELEMETRY_1_TO_4(ESC_TELEMETRY_1_TO_4_DATA {
                voltage: [cv, cv, 0, 0],
                current: [ca, ca, 0, 0],
                totalcurrent: [mah, mah, 0, 0],
                rpm: [sn.rpm[0].round() as u16, sn.rpm[1].round() as u16, 0, 0],
                count: [0; 4],
                temperature: [35, 35, 0, 0],
            })
        }
        _ => return None,
    };
    Some(m)
}

/// GPS_RAW_INT from the receiver: its fix, satellites, dilution, and its (lagged, noisy)
/// position and velocity.
fn gps_raw_int(s: &Status, global_of: impl Fn([f64; 3]) -> (i32, i32, i32)) -> GPS_RAW_INT_DATA {
    let g = &s.sensed.gps;
    let (lat, lon, alt) = global_of(g.pos_n.map(f64::from));
    let (vn, ve) = (f64::from(g.vel_n[0]), f64::from(g.vel_n[1]));
    let fix = g.fix == 3;
    let dop = |d: f32| {
        if fix {
            (d * 100.0).round() as u16
        } else {
            u16::MAX
        }
    };
    GPS_RAW_INT_DATA {
        time_usec: us(s),
        lat: if fix { lat } else { 0 },
        lon: if fix { lon } else { 0 },
        alt: if fix { alt } else { 0 },
        eph: dop(g.hdop),
        epv: dop(g.vdop),
        vel: if fix {
            (vn.hypot(ve) * 100.0).round() as u16
        } else {
            0
        },
        cog: (ve.atan2(vn).to_degrees().rem_euclid(360.0) * 100.0) as u16,
        fix_type: if fix {
            GpsFixType::GPS_FIX_TYPE_3D_FIX
        } else {
            GpsFixType::GPS_FIX_TYPE_NO_FIX
        },
        satellites_visible: g.sats,
        alt_ellipsoid: alt,
        h_acc: if fix {
            (g.hdop * 375.0).round() as u32
        } else {
            0
        },
        v_acc: if fix {
            (g.vdop * 417.0).round() as u32
        } else {
            0
        },
        vel_acc: if fix { 100 } else { 0 },
        hdg_acc: 0,
        yaw: 0,
    }
}
