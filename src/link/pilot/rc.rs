//! The radio as ArduCopter describes it (`RCMAP_*`, `RCn_MIN/MAX/TRIM`, `FLTMODE1–6`,
//! `FLTMODE_CH`, `FS_THR_*`): which RC_CHANNELS_OVERRIDE channel carries roll, pitch, throttle
//! and yaw, how its PWM maps to a stick fraction, which channel's position picks the flight
//! mode, and when a low throttle PWM is a radio failsafe.

use mavlink::dialects::ardupilotmega::RC_CHANNELS_OVERRIDE_DATA;

use crate::sim::flight::ManualInput;
use crate::sim::Mode;

/// Channels described (RC1–RC8).
pub const CHANNELS: usize = 8;

/// PWM upper bounds of the six mode-switch positions but the last, µs (ArduCopter's
/// `read_mode_switch`).
const SWITCH_PWM: [u16; 5] = [1230, 1360, 1490, 1620, 1749];

/// One channel's calibration, µs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lowest PWM.
    pub min: f64,
    /// Highest PWM.
    pub max: f64,
    /// Centre (for throttle: its low end).
    pub trim: f64,
}

/// The radio settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radio {
    /// Channel numbers (1–8) of roll, pitch, throttle, yaw (`RCMAP_ROLL`, `_PITCH`,
    /// `_THROTTLE`, `_YAW`).
    pub map: [u8; 4],
    /// RC1–RC8 calibrations.
    pub range: [Range; CHANNELS],
    /// The mode-switch channel (`FLTMODE_CH`, 1–8; 0 = none).
    pub mode_channel: u8,
    /// The mode of each switch position (`FLTMODE1`–`FLTMODE6`, ArduCopter numbers).
    pub modes: [u32; 6],
    /// Throttle failsafe (`FS_THR_ENABLE`: 0 off, 1 RTL, 2 continue a mission else RTL,
    /// 3 land, 4/5 SmartRTL (RTL here) or land, 6 RTL).
    pub fs_thr_enable: u8,
    /// Throttle PWM below which the radio has failed, µs (`FS_THR_VALUE`).
    pub fs_thr_value: f64,
    /// `FS_OPTIONS` bits; bit 0 (1) keeps a mission in AUTO going on a radio failsafe.
    pub fs_options: u32,
}

impl Default for Radio {
    /// ArduCopter SITL's calibration (1000–2000 µs, trim 1500), the AETR-less ArduPilot
    /// mapping (1 roll, 2 pitch, 3 throttle, 4 yaw), modes on channel 5, throttle failsafe RTL
    /// below 975 µs.
    fn default() -> Self {
        Radio {
            map: [1, 2, 3, 4],
            range: [Range {
                min: 1000.0,
                max: 2000.0,
                trim: 1500.0,
            }; CHANNELS],
            mode_channel: 5,
            modes: [
                Mode::Stabilize as u32,
                Mode::Land as u32,
                Mode::Rtl as u32,
                Mode::Auto as u32,
                Mode::Loiter as u32,
                Mode::Guided as u32,
            ],
            fs_thr_enable: 1,
            fs_thr_value: 975.0,
            fs_options: 0,
        }
    }
}

/// An override of channels 1–8 for system 1, component 1 (0 = unused), as a ground station or
/// a test sends it.
pub fn override_of(ch: [u16; 8]) -> RC_CHANNELS_OVERRIDE_DATA {
    RC_CHANNELS_OVERRIDE_DATA {
        target_system: 1,
        target_component: 1,
        chan1_raw: ch[0],
        chan2_raw: ch[1],
        chan3_raw: ch[2],
        chan4_raw: ch[3],
        chan5_raw: ch[4],
        chan6_raw: ch[5],
        chan7_raw: ch[6],
        chan8_raw: ch[7],
        ..Default::default()
    }
}

/// The PWM of channel `n` (1–18) of an override; `None` when unused (0 or 65535).
pub fn channel(rc: &RC_CHANNELS_OVERRIDE_DATA, n: u8) -> Option<u16> {
    let v = match n {
        1 => rc.chan1_raw,
        2 => rc.chan2_raw,
        3 => rc.chan3_raw,
        4 => rc.chan4_raw,
        5 => rc.chan5_raw,
        6 => rc.chan6_raw,
        7 => rc.chan7_raw,
        8 => rc.chan8_raw,
        _ => return None,
    };
    (v != 0 && v != u16::MAX).then_some(v)
}

impl Radio {
    /// Why these settings cannot be (a channel mapped twice, a range the wrong way round or
    /// narrower than 100 µs, a mode coaxsim does not fly).
    pub fn check(&self) -> Result<(), String> {
        for (i, a) in self.map.iter().enumerate() {
            if self.map[i + 1..].contains(a) {
                return Err(format!("channel {a} is mapped to two controls"));
            }
        }
        for (i, r) in self.range.iter().enumerate() {
            if !(r.max - r.min >= 100.0 && r.trim >= r.min && r.trim <= r.max) {
                return Err(format!(
                    "RC{n}: needs MIN + 100 <= MAX and MIN <= TRIM <= MAX (MIN {}, TRIM {}, MAX {})",
                    r.min,
                    r.trim,
                    r.max,
                    n = i + 1
                ));
            }
        }
        if let Some(m) = self.modes.iter().find(|m| Mode::from_number(**m).is_none()) {
            return Err(format!(
                "mode {m} is not one coaxsim flies (0, 3, 4, 5, 6, 9)"
            ));
        }
        Ok(())
    }

    fn range_of(&self, ch: u8) -> Range {
        self.range[usize::from(ch.clamp(1, CHANNELS as u8)) - 1]
    }

    /// The sticks of an override, by the mapping and calibration: roll, pitch and yaw −1..1
    /// about trim, throttle 0..1 from MIN to MAX.
    pub fn input(&self, rc: &RC_CHANNELS_OVERRIDE_DATA) -> ManualInput {
        let centred = |ch: u8| {
            let r = self.range_of(ch);
            channel(rc, ch).map(|v| {
                let v = f64::from(v);
                if v >= r.trim {
                    (v - r.trim) / (r.max - r.trim).max(1.0)
                } else {
                    (v - r.trim) / (r.trim - r.min).max(1.0)
                }
            })
        };
        let [roll, pitch, throttle, yaw] = self.map;
        let r = self.range_of(throttle);
        ManualInput {
            roll: centred(roll),
            pitch: centred(pitch),
            thrust: channel(rc, throttle).map(|v| (f64::from(v) - r.min) / (r.max - r.min)),
            yaw: centred(yaw),
        }
    }

    /// The mode-switch position (1–6) an override shows, if it carries the mode channel.
    pub fn switch_position(&self, rc: &RC_CHANNELS_OVERRIDE_DATA) -> Option<usize> {
        let v = channel(rc, self.mode_channel)?;
        Some(SWITCH_PWM.iter().position(|t| v <= *t).map_or(6, |i| i + 1))
    }

    /// The mode of switch position `pos` (1–6).
    pub fn mode_at(&self, pos: usize) -> Option<Mode> {
        Mode::from_number(*self.modes.get(pos.checked_sub(1)?)?)
    }

    /// Whether an override's throttle is below `FS_THR_VALUE` with the failsafe enabled.
    pub fn throttle_failed(&self, rc: &RC_CHANNELS_OVERRIDE_DATA) -> bool {
        self.fs_thr_enable != 0
            && channel(rc, self.map[2]).is_some_and(|v| f64::from(v) < self.fs_thr_value)
    }

    /// What a radio failsafe does in `mode` (None: carry on).
    pub fn failsafe_mode(&self, mode: Mode) -> Option<Mode> {
        if mode == Mode::Land {
            return None;
        }
        match self.fs_thr_enable {
            0 => None,
            2 if mode == Mode::Auto => None,
            _ if mode == Mode::Auto && self.fs_options & 1 != 0 => None,
            3 | 5 => Some(Mode::Land),
            _ if mode.returns() => None,
            _ => Some(Mode::Rtl),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rc(ch: [u16; 8]) -> RC_CHANNELS_OVERRIDE_DATA {
        override_of(ch)
    }

    #[test]
    fn mapping_calibration_and_the_mode_switch() {
        let mut r = Radio::default();
        let i = r.input(&rc([2000, 1500, 1250, 1000, 0, 0, 0, 0]));
        assert_eq!(
            (i.roll, i.pitch, i.thrust, i.yaw),
            (Some(1.0), Some(0.0), Some(0.25), Some(-1.0))
        );
        // Throttle on channel 1, roll on channel 3.
        r.map = [3, 2, 1, 4];
        r.range[0] = Range {
            min: 1100.0,
            max: 1900.0,
            trim: 1100.0,
        };
        let i = r.input(&rc([1500, 1500, 2000, 1500, 0, 0, 0, 0]));
        assert_eq!((i.roll, i.thrust), (Some(1.0), Some(0.5)));
        assert!(r.check().is_ok());
        r.map = [1, 1, 3, 4];
        assert!(r.check().unwrap_err().contains("two controls"));
        let r = Radio::default();
        let pos = |pwm| r.switch_position(&rc([0, 0, 0, 0, pwm, 0, 0, 0]));
        assert_eq!(
            [
                pos(1000),
                pos(1300),
                pos(1400),
                pos(1550),
                pos(1700),
                pos(1900)
            ],
            [Some(1), Some(2), Some(3), Some(4), Some(5), Some(6)]
        );
        assert_eq!(pos(0), None, "unused channel");
        assert_eq!(r.mode_at(2), Some(Mode::Land));
        assert!(r.throttle_failed(&rc([0, 0, 950, 0, 0, 0, 0, 0])));
        assert!(!r.throttle_failed(&rc([0, 0, 1000, 0, 0, 0, 0, 0])));
        assert_eq!(r.failsafe_mode(Mode::Guided), Some(Mode::Rtl));
        assert_eq!(r.failsafe_mode(Mode::Land), None);
    }
}
