//! A 3S LiPo battery drained by the momentum-theory power model (thesis section 4.3: 471 W at
//! peak thrust, 44 A at 10.7 V, Tattu 1300 mAh 3S).

use super::params::Params;
use super::thrust::electrical_power;

/// Battery state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryState {
    /// State of charge, 0..1.
    pub soc: f64,
    /// Terminal voltage, V.
    pub voltage: f64,
    /// Current drawn, A.
    pub current: f64,
    /// Charge consumed, mAh.
    pub consumed_mah: f64,
    /// Terminal voltage over what a healthy battery would give at this current (1 without
    /// sag); the rotors' top speed scales with it.
    pub supply_ratio: f64,
}

impl BatteryState {
    /// A full battery at rest.
    pub fn full(p: &Params) -> Self {
        BatteryState {
            soc: 1.0,
            voltage: p.battery.cells as f64 * cell_ocv(1.0),
            current: 0.0,
            consumed_mah: 0.0,
            supply_ratio: 1.0,
        }
    }

    /// Remaining charge, percent (0..100).
    pub fn remaining_pct(&self) -> f64 {
        100.0 * self.soc
    }

    /// Advances by `dt` s while the rotors deliver `thrust_n` N.
    #[inline]
    pub fn step(&self, p: &Params, thrust_n: f64, dt: f64) -> Self {
        let b = &p.battery;
        let power = electrical_power(p, thrust_n);
        let voc = b.cells as f64 * cell_ocv(self.soc);
        let r0 = b.internal_resistance;
        let r = r0 + p.faults.battery_sag_ohm;
        // P = (Voc − I R)·I  →  I = (Voc − sqrt(Voc² − 4RP)) / 2R (the smaller root).
        let current = if r > 0.0 {
            let disc = (voc * voc - 4.0 * r * power).max(0.0);
            (voc - disc.sqrt()) / (2.0 * r)
        } else {
            power / voc
        };
        let consumed = self.consumed_mah + current * dt / 3.6;
        BatteryState {
            soc: (1.0 - consumed / b.capacity_mah).max(0.0),
            voltage: voc - current * r,
            current,
            consumed_mah: consumed,
            supply_ratio: if r > r0 {
                ((voc - current * r) / (voc - current * r0)).clamp(0.0, 1.0)
            } else {
                1.0
            },
        }
    }
}

/// Open-circuit voltage of one LiPo cell, V, at state of charge `soc` (piecewise linear).
pub fn cell_ocv(soc: f64) -> f64 {
    const PTS: [(f64, f64); 6] = [
        (0.0, 3.3),
        (0.1, 3.6),
        (0.5, 3.8),
        (0.8, 3.95),
        (0.95, 4.1),
        (1.0, 4.2),
    ];
    let s = soc.clamp(0.0, 1.0);
    for w in PTS.windows(2) {
        let ((s0, v0), (s1, v1)) = (w[0], w[1]);
        if s <= s1 {
            return v0 + (v1 - v0) * (s - s0) / (s1 - s0);
        }
    }
    PTS[PTS.len() - 1].1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_draw_is_near_the_thesis_measurement() {
        let p = Params::default();
        let b = BatteryState::full(&p).step(&p, 18.0, 1e-3);
        // Thesis: 44 A at about 10.7 V (471 W).
        assert!((b.current - 44.0).abs() < 6.0, "current {}", b.current);
        assert!((b.voltage * b.current - 471.0).abs() < 1e-6);
    }

    #[test]
    fn sag_drops_the_voltage_and_the_supply_ratio() {
        let p = Params::default();
        let mut q = p.clone();
        q.faults.battery_sag_ohm = 0.2;
        let healthy = BatteryState::full(&p).step(&p, p.hover_thrust(), 1e-3);
        let sagging = BatteryState::full(&q).step(&q, q.hover_thrust(), 1e-3);
        assert_eq!(healthy.supply_ratio, 1.0);
        assert!(
            healthy.voltage - sagging.voltage > 1.5,
            "{} vs {}",
            healthy.voltage,
            sagging.voltage
        );
        assert!(
            sagging.current > healthy.current,
            "same power at a lower voltage"
        );
        let r = sagging.voltage / (sagging.voltage + sagging.current * 0.2);
        assert!((sagging.supply_ratio - r).abs() < 1e-12);
    }

    #[test]
    fn hover_drains_in_minutes() {
        let p = Params::default();
        let mut b = BatteryState::full(&p);
        let mut t = 0.0;
        while b.soc > 0.2 && t < 3600.0 {
            b = b.step(&p, p.hover_thrust(), 0.1);
            t += 0.1;
        }
        assert!(t > 120.0 && t < 900.0, "20 % left after {t} s");
        assert!(b.voltage < 12.6 && b.voltage > 9.0);
    }
}
