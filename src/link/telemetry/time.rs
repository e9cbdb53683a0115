//! The vehicle's simulated time as MAVLink's time fields carry it.

use crate::sim::port::Status;

/// Simulated time since start, ms (`time_boot_ms`).
pub fn ms(s: &Status) -> u32 {
    (s.snap.t * 1000.0) as u32
}

/// Simulated time since start, µs (`time_usec`).
pub fn us(s: &Status) -> u64 {
    (s.snap.t * 1e6) as u64
}
