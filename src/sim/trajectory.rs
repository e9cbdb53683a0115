//! Jerk-limited trajectories: the reference the state feedback tracks in GUIDED, AUTO, RTL,
//! LOITER and LAND, shaped toward a goal point with limited speed, acceleration and jerk, in the
//! manner of ArduPilot's `shape_pos_vel_accel` (AC_PosControl, used by AC_WPNav): the distance
//! to the goal sets the highest speed that can still be stopped from (with the deceleration
//! reached at the jerk limit), the deceleration of following that curve is fed forward, the
//! speed error is corrected proportionally, and the acceleration moves toward the result at
//! most by the jerk limit per step. The shaping acts on the vector to the goal, so a move from
//! rest follows the straight line; a 10 m move overshoots by under 2 mm.
//!
//! The reference's position, velocity, acceleration and jerk go to the controller, which feeds
//! the acceleration forward (thrust and tilt) and feeds back the error around the reference.
//! Pure: the caller steps it with `dt`.

use nalgebra::Vector3;

/// Speed, acceleration and jerk limits of the reference (SI units; NED, so "up" is −z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Horizontal speed, m/s.
    pub horizontal: f64,
    /// Climb speed, m/s.
    pub up: f64,
    /// Descent speed, m/s.
    pub down: f64,
    /// Descent speed when landing below [`LAND_ALT_LOW_M`], m/s.
    pub land: f64,
    /// Horizontal acceleration, m/s².
    pub accel_h: f64,
    /// Vertical acceleration, m/s².
    pub accel_v: f64,
    /// Jerk, m/s³.
    pub jerk: f64,
}

/// Below this altitude a landing descends at [`Limits::land`], m.
pub const LAND_ALT_LOW_M: f64 = 3.0;

impl Default for Limits {
    /// 3 m/s horizontal, 1.5 m/s up, 1 m/s down, 0.5 m/s for the final descent of a landing;
    /// 2.5 m/s² horizontal and 1.5 m/s² vertical acceleration; 5 m/s³ jerk. At the default mass
    /// (0.9 kg) 2.5 m/s² needs a tilt of 14° and 9.2 N of thrust, inside what 18 N allows, so the
    /// feed-forward never saturates.
    fn default() -> Self {
        Limits {
            horizontal: 3.0,
            up: 1.5,
            down: 1.0,
            land: 0.5,
            accel_h: 2.5,
            accel_v: 1.5,
            jerk: 5.0,
        }
    }
}

/// The reference's kinematic state, NED.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Trajectory {
    /// Position, m.
    pub pos: Vector3<f64>,
    /// Velocity, m/s.
    pub vel: Vector3<f64>,
    /// Acceleration, m/s².
    pub acc: Vector3<f64>,
    /// Jerk over the last step, m/s³.
    pub jerk: Vector3<f64>,
}

/// The largest magnitude along unit direction `dir` within horizontal limit `h` and vertical
/// limits `up` (for −z) and `down` (for +z).
fn along(dir: &Vector3<f64>, h: f64, up: f64, down: f64) -> f64 {
    let dh = (dir.x * dir.x + dir.y * dir.y).sqrt();
    let dv = dir.z.abs();
    let v = if dir.z < 0.0 { up } else { down };
    let a = if dh > 1e-9 { h / dh } else { f64::INFINITY };
    let b = if dv > 1e-9 { v / dv } else { f64::INFINITY };
    a.min(b)
}

impl Trajectory {
    /// At rest at `pos`.
    pub fn at_rest(pos: Vector3<f64>) -> Self {
        Trajectory {
            pos,
            ..Default::default()
        }
    }

    /// One step of `dt` s toward `goal` within `lim`.
    pub fn step(&mut self, goal: &Vector3<f64>, lim: &Limits, dt: f64) {
        let e = goal - self.pos;
        let d = e.norm();
        let j = lim.jerk;
        // The desired speed toward the goal: the fastest that can still be stopped from with
        // deceleration `A` reached at jerk `J`, d = v²/2A + vA/2J, so v = √(c² + 2Ad) − c with
        // c = A²/2J; and the deceleration that following that curve takes, A·v/(v_des + c), fed
        // forward so that the jerk-limited acceleration does not lag behind it.
        let (v_des, a_ff, amax) = if d > 1e-12 {
            let dir = e / d;
            let vmax = along(&dir, lim.horizontal, lim.up, lim.down);
            let amax = along(&dir, lim.accel_h, lim.accel_v, lim.accel_v);
            // 80 % of the limit: a margin for the jerk-limited acceleration to follow.
            let a = 0.8 * amax;
            let c = a * a / (2.0 * j);
            let f = ((c * c + 2.0 * a * d).sqrt() - c).min(vmax);
            let closing = self.vel.dot(&dir).max(0.0);
            let a_ff = if f < vmax {
                -dir * (a * closing / (f + c))
            } else {
                Vector3::zeros()
            };
            (dir * f, a_ff, amax)
        } else {
            (
                Vector3::zeros(),
                Vector3::zeros(),
                lim.accel_h.min(lim.accel_v),
            )
        };
        // The desired acceleration: the feed-forward plus a proportional correction of the
        // velocity error, within the acceleration limits.
        let mut a_des = a_ff + (v_des - self.vel) * (j / amax);
        // Within both limits, scaled as a whole so that the direction is kept.
        let ah = (a_des.x * a_des.x + a_des.y * a_des.y).sqrt();
        let scale = 1f64
            .min(if ah > lim.accel_h {
                lim.accel_h / ah
            } else {
                1.0
            })
            .min(if a_des.z.abs() > lim.accel_v {
                lim.accel_v / a_des.z.abs()
            } else {
                1.0
            });
        a_des *= scale;
        // The acceleration moves toward it at most by the jerk limit.
        let mut da = a_des - self.acc;
        let step = j * dt;
        let change = da.norm();
        if change > step {
            da *= step / change;
        }
        self.jerk = da / dt;
        let a0 = self.acc;
        self.acc += da;
        self.pos += self.vel * dt + (2.0 * a0 + self.acc) * (dt * dt / 6.0);
        self.vel += (a0 + self.acc) * (0.5 * dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs a trajectory from rest at 0 toward `goal` for `secs`; returns (overshoot beyond the
    /// goal along the move, m; time to within 1 cm, s; peak speed, m/s; peak |acc|, peak |jerk|).
    fn fly(goal: Vector3<f64>, secs: f64) -> (f64, f64, f64, f64, f64) {
        let lim = Limits::default();
        let mut t = Trajectory::at_rest(Vector3::zeros());
        let dir = goal.normalize();
        let (mut over, mut arrive, mut vmax, mut amax, mut jmax) =
            (0.0f64, f64::NAN, 0.0f64, 0.0f64, 0.0f64);
        let dt = 1e-3;
        for k in 0..(secs / dt) as usize {
            t.step(&goal, &lim, dt);
            over = over.max(t.pos.dot(&dir) - goal.norm());
            if arrive.is_nan() && (t.pos - goal).norm() < 0.01 {
                arrive = k as f64 * dt;
            }
            vmax = vmax.max(t.vel.norm());
            amax = amax.max(t.acc.norm());
            jmax = jmax.max(t.jerk.norm());
        }
        (over, arrive, vmax, amax, jmax)
    }

    #[test]
    fn a_ten_metre_move_is_straight_smooth_and_does_not_overshoot() {
        let (over, arrive, vmax, amax, jmax) = fly(Vector3::new(10.0, 0.0, 0.0), 15.0);
        assert!(over < 2e-3, "overshoot {over}");
        assert!(arrive < 7.0, "arrives after {arrive} s");
        assert!(vmax <= 3.0 + 1e-9 && vmax > 2.5, "peak speed {vmax}");
        assert!(amax <= 2.5 + 1e-9, "peak acceleration {amax}");
        assert!(jmax <= 5.0 + 1e-6, "peak jerk {jmax}");
    }

    #[test]
    fn the_feed_forward_thrust_stays_inside_the_default_vehicles_18_n() {
        // m·|a − g| for the largest acceleration the default limits allow, climbing.
        let p = crate::model::Params::default();
        let lim = Limits::default();
        let (m, g) = (p.vehicle.mass, p.vehicle.gravity);
        let worst = m * (lim.accel_h.powi(2) + (g + lim.accel_v).powi(2)).sqrt();
        assert!(worst < p.limits.thrust_max, "{worst} N");
        // And the tilt it asks for is that of 2.5 m/s²: about 14°.
        let tilt = (lim.accel_h / g).atan().to_degrees();
        assert!(tilt < 15.0, "{tilt}°");
    }

    #[test]
    fn climbs_and_descents_keep_their_own_limits() {
        let (over, _, vmax, amax, _) = fly(Vector3::new(0.0, 0.0, -5.0), 15.0);
        assert!(
            over < 1e-3 && vmax <= 1.5 + 1e-9 && amax <= 1.5 + 1e-9,
            "{over} {vmax} {amax}"
        );
        let (over, _, vmax, _, _) = fly(Vector3::new(0.0, 0.0, 5.0), 15.0);
        assert!(over < 1e-3 && vmax <= 1.0 + 1e-9, "{over} {vmax}");
        // A diagonal stays on its line.
        let goal = Vector3::new(6.0, 8.0, -2.0);
        let lim = Limits::default();
        let mut t = Trajectory::at_rest(Vector3::zeros());
        let dir = goal.normalize();
        for _ in 0..15_000 {
            t.step(&goal, &lim, 1e-3);
            let off = t.pos - dir * t.pos.dot(&dir);
            assert!(off.norm() < 1e-9, "off the line by {}", off.norm());
        }
        assert!((t.pos - goal).norm() < 1e-3);
    }
}
