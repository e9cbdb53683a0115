//! The JSON reply to SITL (`SIM_JSON.cpp` parser rules): one object framed by a leading and a
//! trailing newline, compact (no space after a colon: SITL reads vectors with
//! `sscanf("[%f, %f, %f]")` right after `"key":`), `no_time_sync` as the integer 1.

use std::fmt::Write;

/// The state SITL needs, in its frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SitlState {
    /// Absolute simulated time, s (must increase).
    pub timestamp: f64,
    /// Body rates p, q, r (FRD), rad/s.
    pub gyro: [f64; 3],
    /// Specific force, body FRD, m/s² (−g on z at rest).
    pub accel_body: [f64; 3],
    /// Position, NED from home, m.
    pub position: [f64; 3],
    /// Velocity, NED, m/s.
    pub velocity: [f64; 3],
    /// Attitude quaternion body→NED (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Roll, pitch, yaw (ZYX), rad.
    pub attitude: [f64; 3],
}

fn vec(out: &mut String, v: &[f64]) {
    out.push('[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        // Non-finite numbers are not JSON; SITL would reject the frame. Never send them.
        let x = if x.is_finite() { *x } else { 0.0 };
        let _ = write!(out, "{x:.6}");
    }
    out.push(']');
}

/// The framed reply text.
pub fn format(s: &SitlState, no_time_sync: bool) -> String {
    let mut o = String::with_capacity(320);
    let _ = write!(
        o,
        "\n{{\"timestamp\":{:.9},\"imu\":{{\"gyro\":",
        s.timestamp
    );
    vec(&mut o, &s.gyro);
    o.push_str(",\"accel_body\":");
    vec(&mut o, &s.accel_body);
    o.push_str("},\"position\":");
    vec(&mut o, &s.position);
    o.push_str(",\"velocity\":");
    vec(&mut o, &s.velocity);
    o.push_str(",\"quaternion\":");
    vec(&mut o, &s.quaternion);
    o.push_str(",\"attitude\":");
    vec(&mut o, &s.attitude);
    if no_time_sync {
        o.push_str(",\"no_time_sync\":1");
    }
    o.push_str("}\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_framed_and_valid_json() {
        let s = SitlState {
            timestamp: 0.001,
            gyro: [0.0; 3],
            accel_body: [0.0, 0.0, -9.81],
            position: [0.0; 3],
            velocity: [0.0; 3],
            quaternion: [1.0, 0.0, 0.0, 0.0],
            attitude: [0.0; 3],
        };
        let t = format(&s, true);
        assert!(
            t.starts_with("\n{\"timestamp\":0.001000000,\"imu\":{\"gyro\":[") && t.ends_with("}\n")
        );
        assert!(!t.contains(": ") && t.contains("\"no_time_sync\":1"));
        let v: serde_json::Value = serde_json::from_str(t.trim()).unwrap();
        assert_eq!(v["imu"]["accel_body"][2], -9.81);
    }
}
