//! Missions: the stored items and their conversion into flyable entries ([`items`]), the
//! transfer handler for the mission, fence and rally points — upload with retries, download,
//! clear ([`transfer`], what it returns in [`outcome`]) — the fence and rally items read into
//! zones and points ([`plan_items`]), and the mission files users already have, QGroundControl
//! `.plan` and `QGC WPL 110` ([`mission_file`], with where a `.plan`'s items begin for its
//! messages: [`plan_lines`]).
//!
//! Imports: [`super::vehicle`] and `sim`. Called by the dispatcher, the commands handler
//! (MISSION_ACK of guided items), the daemon (`--mission`) and scenarios (mission files).

#[allow(deprecated)]
pub mod items;
pub mod mission_file;
pub mod outcome;
pub mod plan_items;
pub mod plan_lines;
pub mod retry;
#[allow(deprecated)]
pub mod transfer;
