//! ArduPilot SITL pairing: coaxsim as the physics behind ArduCopter's JSON backend
//! (`--model JSON`, CoaxCopter frame). Only this layer knows the JSON wire format.

pub mod lockstep;
pub mod mapping;
pub mod packet;
pub mod parm;
pub mod receive;
pub mod reply;
pub mod server;
pub mod tune;

pub use lockstep::{Lockstep, LockstepStats, StepSize};
pub use mapping::ChannelMap;
