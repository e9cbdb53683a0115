//! What RC_CHANNELS_OVERRIDE's mode switch and throttle ask, as ArduCopter reads them: a new
//! switch position selects its `FLTMODEn`; a throttle below `FS_THR_VALUE` while flying is a
//! radio failsafe (announced once, until the throttle is back).

use mavlink::dialects::ardupilotmega::*;

use super::rc::Radio;
use crate::link::vehicle::physics::Physics;
use crate::sim::port::Request;

/// The mode-switch position last seen, whether overrides have been seen at all, and whether a
/// radio failsafe is in force.
#[derive(Debug, Default)]
pub struct RadioSeen {
    switch: Option<usize>,
    seen: bool,
    failsafe: bool,
}

impl RadioSeen {
    /// Acts on one override under the radio's calibration `radio`: asks `physics` for the mode
    /// it selects; returns the STATUSTEXT every link is to be told, if any.
    pub async fn on_override(
        &mut self,
        rc: &RC_CHANNELS_OVERRIDE_DATA,
        radio: &Radio,
        physics: &Physics,
    ) -> Option<(MavSeverity, String)> {
        let s = physics.status();
        self.seen = true;
        if radio.throttle_failed(rc) {
            if self.failsafe || !s.armed || s.snap.landed {
                return None;
            }
            self.failsafe = true;
            if let Some(m) = radio.failsafe_mode(s.mode) {
                let _ = physics.ask(|r| Request::SetMode(m, r)).await;
            }
            return Some((MavSeverity::MAV_SEVERITY_CRITICAL, "Radio Failsafe".into()));
        }
        self.failsafe = false;
        let pos = radio.switch_position(rc)?;
        if self.switch == Some(pos) {
            return None;
        }
        self.switch = Some(pos);
        let m = radio.mode_at(pos)?;
        if physics.ask(|r| Request::SetMode(m, r)).await == MavResult::MAV_RESULT_ACCEPTED {
            return None;
        }
        let text = format!("Flight mode change failed: {}", m.name());
        Some((MavSeverity::MAV_SEVERITY_WARNING, text))
    }

    /// The radio's signal is lost (`SIM_RC_FAIL`, or an injected RC failure) while the
    /// vehicle is in state `s`: once a radio has been used, a flying vehicle's radio failsafe
    /// acts once, as for a throttle below `FS_THR_VALUE`. Returns the STATUSTEXT and the mode
    /// to change to.
    pub fn on_signal_lost(
        &mut self,
        radio: &Radio,
        s: &crate::sim::port::Status,
    ) -> Option<(&'static str, Option<crate::sim::Mode>)> {
        if self.failsafe || !self.seen || !s.armed || s.snap.landed {
            return None;
        }
        self.failsafe = true;
        Some(("Radio Failsafe", radio.failsafe_mode(s.mode)))
    }

    /// The signal is back: the failsafe may act again.
    pub fn on_signal_back(&mut self) {
        self.failsafe = false;
    }
}
