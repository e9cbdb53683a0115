//! Progress through a mission: which entry is current, whether it has begun, how long the
//! vehicle has been at its position, DO_JUMP repeats left, and the mission's state as
//! MISSION_CURRENT reports it. The flight logic decides what each entry means; this decides
//! which entry comes next.

use super::flight_io::Refusal;
use super::nav::{self, MissionEntry, MissionState};

/// A mission and the progress through it.
#[derive(Debug, Clone, Default)]
pub struct Sequence {
    /// The entries (seq 1..).
    pub entries: Vec<MissionEntry>,
    /// Index into `entries` of the current one.
    pub current: usize,
    /// Progress.
    pub state: MissionState,
    /// Jumps still to make, per entry (DO_JUMP entries only).
    jumps_left: Vec<i32>,
    /// When the vehicle came within the current entry's radius, s of flight time.
    arrived_at: Option<f64>,
    /// Whether the current entry has begun.
    started: bool,
}

impl Sequence {
    /// Sequence number of the current entry (0 when there is none).
    pub fn current_seq(&self) -> u16 {
        self.entries.get(self.current).map(|e| e.seq).unwrap_or(0)
    }

    /// Replaces the mission: not started (or no mission), at its first entry.
    pub fn replace(&mut self, entries: Vec<MissionEntry>) {
        self.entries = entries;
        self.jumps_left = nav::jump_counts(&self.entries);
        self.current = 0;
        self.started = false;
        self.state = if self.entries.is_empty() {
            MissionState::NoMission
        } else {
            MissionState::NotStarted
        };
    }

    /// Makes the entry with sequence number `seq` current (to begin afresh); a completed
    /// mission becomes active again if `auto`, else not started.
    pub fn set_current(&mut self, seq: u16, auto: bool) -> Result<(), Refusal> {
        let i = self
            .entries
            .iter()
            .position(|e| e.seq == seq)
            .ok_or(Refusal::Denied)?;
        self.current = i;
        self.started = false;
        if self.state == MissionState::Complete {
            self.state = if auto {
                MissionState::Active
            } else {
                MissionState::NotStarted
            };
        }
        Ok(())
    }

    /// A completed mission starts over from its first entry with its jumps afresh.
    pub fn rewind_if_complete(&mut self) {
        if self.state == MissionState::Complete {
            self.current = 0;
            self.jumps_left = nav::jump_counts(&self.entries);
        }
    }

    /// Flies it (AUTO): the current entry begins afresh.
    pub fn activate(&mut self) {
        self.started = false;
        self.state = MissionState::Active;
    }

    /// Leaves AUTO: an active mission pauses.
    pub fn pause(&mut self) {
        if self.state == MissionState::Active {
            self.state = MissionState::Paused;
        }
    }

    /// The entry to fly, while active, and whether it begins now (once per entry).
    pub fn entry(&mut self) -> Option<(MissionEntry, bool)> {
        if self.state != MissionState::Active {
            return None;
        }
        let e = *self.entries.get(self.current)?;
        let begins = !self.started;
        if begins {
            self.started = true;
            self.arrived_at = None;
        }
        Some((e, begins))
    }

    /// Whether the vehicle, `within` the entry's radius now, has been there `hold` s at flight
    /// time `time` s.
    pub fn held(&mut self, within: bool, hold: f64, time: f64) -> bool {
        if !within {
            return false;
        }
        let t0 = *self.arrived_at.get_or_insert(time);
        time - t0 >= hold
    }

    /// The current entry was reached: moves to the next (a DO_JUMP with repeats left to its
    /// target) and returns its sequence number, or completes the mission (`None`; like
    /// ArduPilot, the vehicle then holds at the last entry's goal).
    pub fn advance(&mut self) -> Option<u16> {
        match nav::next_entry(&self.entries, self.current, &mut self.jumps_left) {
            Some(next) => {
                self.current = next;
                self.started = false;
                Some(self.current_seq())
            }
            None => {
                self.state = MissionState::Complete;
                None
            }
        }
    }

    /// Ends the mission at touchdown (its final LAND or RTL entry is reached then).
    pub fn complete(&mut self) {
        self.state = MissionState::Complete;
    }
}
