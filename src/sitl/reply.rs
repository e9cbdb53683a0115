//! The JSON reply to SITL (`SIM_JSON.cpp` parser rules): one object framed by a leading and a
//! trailing newline, compact (no space after a colon: SITL reads vectors with
//! `sscanf("[%f, %f, %f]")` right after `"key":`), `no_time_sync` as the integer 1.

use crate::record::number::push_fixed;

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
        push_fixed::<6>(out, x); // as `{x:.6}` writes it
    }
    out.push(']');
}

/// The framed reply text (never empty), in place of what `o` held (its allocation reused).
pub fn format_into(o: &mut String, s: &SitlState, no_time_sync: bool) {
    o.clear();
    o.push_str("\n{\"timestamp\":");
    push_fixed::<9>(o, s.timestamp);
    o.push_str(",\"imu\":{\"gyro\":");
    vec(o, &s.gyro);
    o.push_str(",\"accel_body\":");
    vec(o, &s.accel_body);
    o.push_str("},\"position\":");
    vec(o, &s.position);
    o.push_str(",\"velocity\":");
    vec(o, &s.velocity);
    o.push_str(",\"quaternion\":");
    vec(o, &s.quaternion);
    o.push_str(",\"attitude\":");
    vec(o, &s.attitude);
    if no_time_sync {
        o.push_str(",\"no_time_sync\":1");
    }
    o.push_str("}\n");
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
        let mut t = String::new();
        format_into(&mut t, &s, true);
        assert!(
            t.starts_with("\n{\"timestamp\":0.001000000,\"imu\":{\"gyro\":[") && t.ends_with("}\n")
        );
        assert!(!t.contains(": ") && t.contains("\"no_time_sync\":1"));
        let v: serde_json::Value = serde_json::from_str(t.trim()).unwrap();
        assert_eq!(v["imu"]["accel_body"][2], -9.81);
    }

    #[test]
    fn numbers_are_written_as_format_writes_them_and_the_buffer_is_reused() {
        let s = SitlState {
            timestamp: 12.345_678_912_5,
            gyro: [1e-9, -1e-9, 0.5e-6],
            accel_body: [0.012_345_65, -0.0, -9.806_65],
            position: [1_234.567_890_5, -0.000_000_5, -7.0],
            velocity: [2.5e-6, -3.5e-6, 1e300],
            quaternion: [0.999_999_999_9, 1e-7, -0.25, 0.125],
            attitude: [f64::NAN, f64::INFINITY, std::f64::consts::PI],
        };
        let v = |a: &[f64]| {
            let t: Vec<String> = a
                .iter()
                .map(|x| format!("{:.6}", if x.is_finite() { *x } else { 0.0 }))
                .collect();
            format!("[{}]", t.join(","))
        };
        let expected = format!(
            "\n{{\"timestamp\":{:.9},\"imu\":{{\"gyro\":{},\"accel_body\":{}}},\"position\":{},\
             \"velocity\":{},\"quaternion\":{},\"attitude\":{}}}\n",
            s.timestamp,
            v(&s.gyro),
            v(&s.accel_body),
            v(&s.position),
            v(&s.velocity),
            v(&s.quaternion),
            v(&s.attitude)
        );
        let mut o = String::with_capacity(512);
        format_into(&mut o, &s, false);
        assert_eq!(o, expected);
        let cap = o.capacity();
        format_into(&mut o, &s, false);
        assert_eq!((o.as_str(), o.capacity()), (expected.as_str(), cap));
    }
}
