//! MAV_CMD_INJECT_FAILURE (param1 `FAILURE_UNIT`, param2 `FAILURE_TYPE`, param3 instance, 0
//! for all), as PX4 takes it and MAVSDK's Failure plugin sends it: refused (DENIED) unless
//! `SYS_FAILURE_EN` is 1; every combination is acted on or answered UNSUPPORTED, none ACCEPTED
//! and ignored. It writes the same fault state as the `SIM_*`, `FAIL_*` and `FLT_*`
//! parameters, so the parameter list shows what was injected and a PARAM_SET undoes it.
//!
//! | unit | types acted on | instances |
//! |---|---|---|
//! | GPS, barometer, compass | ok, off, stuck, garbage, wrong, slow, delayed, intermittent | 0, 1 |
//! | gyro, accelerometer | ok, off, stuck, garbage, wrong | 0, 1 |
//! | motor | ok, off | 0 both, 1 upper, 2 lower rotor |
//! | servo | ok, stuck | 0 both, 1 gimbal roll, 2 gimbal pitch |
//! | battery | ok, off, wrong (reads a cell short) | 0, 1 |
//! | RC signal | ok, off | 0, 1 |
//! | MAVLink signal | ok, off (the vehicle stops hearing the link the command came on) | 0, 1 |

use mavlink::dialects::ardupilotmega::MavResult;

use crate::model::Params;

/// MAVLink's `FAILURE_UNIT` numbers.
mod unit {
    pub const GYRO: u32 = 0;
    pub const ACCEL: u32 = 1;
    pub const MAG: u32 = 2;
    pub const BARO: u32 = 3;
    pub const GPS: u32 = 4;
    pub const BATTERY: u32 = 100;
    pub const MOTOR: u32 = 101;
    pub const SERVO: u32 = 102;
    pub const RC_SIGNAL: u32 = 104;
    pub const MAVLINK_SIGNAL: u32 = 105;
}

/// `FAILURE_TYPE`: ok, off, stuck, garbage, wrong, slow, delayed, intermittent.
const OK: u32 = 0;
const OFF: u32 = 1;
const STUCK: u32 = 2;
const WRONG: u32 = 4;

/// What an accepted injection changes.
#[derive(Debug, PartialEq)]
pub enum Injected {
    /// The vehicle's parameters (the fault state), to adopt.
    Params(Box<Params>),
    /// The link the command came on stops (`true`) or resumes (`false`) being heard.
    MavlinkSignal(bool),
}

/// Reads an integer parameter of the command (`None` for NaN, fractions and negatives).
fn whole(x: f32) -> Option<u32> {
    (x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= 65535.0).then_some(x as u32)
}

/// The verdict on MAV_CMD_INJECT_FAILURE with params `p` against the parameters in force.
pub fn inject(params: &Params, p: [f32; 3]) -> Result<Injected, MavResult> {
    use MavResult::*;
    if params.sim.failure_enable == 0 {
        return Err(MAV_RESULT_DENIED);
    }
    let (Some(u), Some(kind), Some(inst)) = (whole(p[0]), whole(p[1]), whole(p[2])) else {
        return Err(MAV_RESULT_DENIED);
    };
    let mut next = params.clone();
    let s = &mut next.sim;
    let f = &mut next.faults;
    let one = inst <= 1;
    match u {
        unit::GPS | unit::BARO | unit::MAG if one && kind <= 7 => {
            let slot = match u {
                unit::GPS => &mut s.fail_gps,
                unit::BARO => &mut s.fail_baro,
                _ => &mut s.fail_mag,
            };
            *slot = kind;
            if u == unit::GPS && kind == OK {
                s.gps_disable = 0;
            }
        }
        unit::GYRO | unit::ACCEL if one && kind <= WRONG => {
            *if u == unit::GYRO {
                &mut s.fail_gyro
            } else {
                &mut s.fail_accel
            } = kind;
        }
        unit::MOTOR if inst <= 2 && (kind == OK || kind == OFF) => {
            let e = if kind == OK { 1.0 } else { 0.0 };
            if inst != 2 {
                f.rotor_upper_efficiency = e;
            }
            if inst != 1 {
                f.rotor_lower_efficiency = e;
            }
        }
        unit::SERVO if inst <= 2 && (kind == OK || kind == STUCK) => {
            let stuck = u32::from(kind == STUCK);
            if inst != 2 {
                f.servo_roll_stuck = stuck;
            }
            if inst != 1 {
                f.servo_pitch_stuck = stuck;
            }
        }
        unit::BATTERY if one && matches!(kind, OK | OFF | WRONG) => s.fail_batt = kind,
        unit::RC_SIGNAL if one && (kind == OK || kind == OFF) => s.rc_fail = kind,
        unit::MAVLINK_SIGNAL if one && (kind == OK || kind == OFF) => {
            return Ok(Injected::MavlinkSignal(kind == OFF));
        }
        _ => return Err(MAV_RESULT_UNSUPPORTED),
    }
    next.validate().map_err(|_| MAV_RESULT_DENIED)?;
    Ok(Injected::Params(Box::new(next)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use MavResult::*;

    fn enabled() -> Params {
        let mut p = Params::default();
        p.sim.failure_enable = 1;
        p
    }

    #[test]
    fn disabled_it_is_denied_and_every_combination_is_acted_on_or_unsupported() {
        assert_eq!(
            inject(&Params::default(), [4.0, 1.0, 0.0]),
            Err(MAV_RESULT_DENIED)
        );
        let p = enabled();
        let units = [0, 1, 2, 3, 4, 5, 6, 7, 8, 100, 101, 102, 103, 104, 105];
        for u in units {
            for kind in 0..8 {
                for inst in 0..4 {
                    match inject(&p, [u as f32, kind as f32, inst as f32]) {
                        Ok(Injected::Params(next)) => {
                            let changed = *next != p || kind == 0;
                            assert!(changed, "unit {u} type {kind} accepted and ignored");
                        }
                        Ok(Injected::MavlinkSignal(_)) => assert_eq!(u, 105),
                        Err(r) => assert_eq!(r, MAV_RESULT_UNSUPPORTED, "{u} {kind} {inst}"),
                    }
                }
            }
        }
        let Ok(Injected::Params(next)) = inject(&p, [4.0, 1.0, 0.0]) else {
            panic!("GPS off")
        };
        assert_eq!(next.sim.fail_gps, 1);
        let Ok(Injected::Params(next)) = inject(&p, [101.0, 1.0, 2.0]) else {
            panic!("lower rotor off")
        };
        assert_eq!(
            (
                next.faults.rotor_upper_efficiency,
                next.faults.rotor_lower_efficiency
            ),
            (1.0, 0.0)
        );
        assert_eq!(inject(&p, [f32::NAN, 1.0, 0.0]), Err(MAV_RESULT_DENIED));
    }
}
