//! PWM → actuator commands with ArduCopter's CoaxCopter conventions (`AP_MotorsCoax`):
//! ch1 roll servo, ch2 pitch servo (1100–1900 µs, trim 1500; above trim asks for +roll = right,
//! +pitch = nose up), ch3/ch4 their mirrors (ignored), ch5 upper (CCW) motor and ch6 lower (CW)
//! motor (1000–2000 µs). Every channel, range and sign is configurable.

use crate::model::{Command, Params, Throttle};

/// The channel map (channels 1-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelMap {
    /// Roll servo channel.
    pub roll_ch: usize,
    /// Pitch servo channel.
    pub pitch_ch: usize,
    /// Upper (CCW) motor channel.
    pub upper_ch: usize,
    /// Lower (CW) motor channel.
    pub lower_ch: usize,
    /// Servo PWM at full negative deflection, µs.
    pub servo_min: u16,
    /// Servo PWM at centre, µs.
    pub servo_trim: u16,
    /// Servo PWM at full positive deflection, µs.
    pub servo_max: u16,
    /// Gimbal angle at full servo deflection, rad (default: the gimbal limit).
    pub gimbal_range: f64,
    /// +1 or −1 per servo (roll, pitch): −1 reverses the channel.
    pub servo_sign: [f64; 2],
    /// Motor PWM for stopped, µs.
    pub motor_min: u16,
    /// Motor PWM for full speed, µs.
    pub motor_max: u16,
    /// Rotor speed at full motor PWM, rpm (default: the rotor limit).
    pub rpm_max: f64,
}

impl ChannelMap {
    /// ArduCopter's coax defaults for a vehicle with parameters `p`.
    pub fn coax(p: &Params) -> Self {
        ChannelMap {
            roll_ch: 1,
            pitch_ch: 2,
            upper_ch: 5,
            lower_ch: 6,
            servo_min: 1100,
            servo_trim: 1500,
            servo_max: 1900,
            gimbal_range: p.gimbal_max_rad(),
            servo_sign: [1.0, 1.0],
            motor_min: 1000,
            motor_max: 2000,
            rpm_max: p.limits.rotor_rpm_max,
        }
    }

    fn servo(&self, pwm: u16) -> f64 {
        if pwm == 0 {
            return 0.0; // a channel without output
        }
        let (lo, mid, hi) = (
            self.servo_min as f64,
            self.servo_trim as f64,
            self.servo_max as f64,
        );
        let v = pwm as f64;
        let a = if v >= mid {
            (v - mid) / (hi - mid).max(1.0)
        } else {
            -(mid - v) / (mid - lo).max(1.0)
        };
        a.clamp(-1.0, 1.0)
    }

    fn motor(&self, pwm: u16) -> f64 {
        if pwm <= self.motor_min {
            return 0.0; // 0 (no output) or at/below minimum: stopped
        }
        ((pwm - self.motor_min) as f64
            / (self.motor_max.saturating_sub(self.motor_min)).max(1) as f64)
            .clamp(0.0, 1.0)
    }

    /// The actuator command for a PWM frame (`pwm[n-1]` is channel n).
    pub fn command(&self, pwm: &[u16; 32]) -> Command {
        let ch = |n: usize| pwm.get(n.wrapping_sub(1)).copied().unwrap_or(0);
        Command {
            throttle: Throttle::Rotors {
                rpm: [
                    self.motor(ch(self.upper_ch)) * self.rpm_max,
                    self.motor(ch(self.lower_ch)) * self.rpm_max,
                ],
            },
            gimbal_rad: [
                self.servo_sign[0] * self.servo(ch(self.roll_ch)) * self.gimbal_range,
                self.servo_sign[1] * self.servo(ch(self.pitch_ch)) * self.gimbal_range,
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coax_defaults() {
        let p = Params::default();
        let m = ChannelMap::coax(&p);
        let mut pwm = [0u16; 32];
        pwm[..6].copy_from_slice(&[1900, 1100, 1100, 1900, 1500, 1000]);
        let c = m.command(&pwm);
        let g = p.gimbal_max_rad();
        assert!((c.gimbal_rad[0] - g).abs() < 1e-12 && (c.gimbal_rad[1] + g).abs() < 1e-12);
        match c.throttle {
            Throttle::Rotors { rpm } => {
                assert!((rpm[0] - 0.5 * 4600.0).abs() < 1e-9 && rpm[1] == 0.0)
            }
            _ => panic!(),
        }
        // Unpowered channels (0) mean centred servos and stopped motors.
        let c = m.command(&[0u16; 32]);
        assert_eq!(c.gimbal_rad, [0.0, 0.0]);
    }
}
