//! The pilot's inputs and their loss: the radio as ArduCopter maps it (`RCMAP_*`, `RCn_*`,
//! `FLTMODE*`: [`rc`]), manual input from MANUAL_CONTROL and RC_CHANNELS_OVERRIDE ([`manual`]),
//! the mode switch and throttle failsafe of the overrides ([`radio`]), and the ground-station
//! link-loss failsafe ([`failsafe`]).
//!
//! Imports: [`super::vehicle`] and `sim`. Called by the dispatcher; [`rc`]'s settings are
//! parameters, so [`super::params`] reads them too.

#[allow(deprecated)]
pub mod failsafe;
pub mod manual;
pub mod radio;
pub mod rc;
