//! ArduPilot SITL's wind variation (`SIM_WIND_TURB`): a gust with a 2 s correlation time (a
//! first-order Gauss–Markov process per axis), seeded like the sensors. The mean wind
//! (`SIM_WIND_SPD` from `SIM_WIND_DIR`) acts in the airframe itself (`model/vehicle.rs`).

use nalgebra::Vector3;
use rand_core::SeedableRng;

use crate::model::noise::standard_normal;
use crate::model::sim_params::SimParams;

/// Correlation time of the gust, s.
const TAU_S: f64 = 2.0;

/// The gust's state.
#[derive(Debug, Clone)]
pub struct Gust {
    rng: super::sensors::SensorRng,
    g: Vector3<f64>,
}

impl Gust {
    /// A calm gust seeded by `seed`.
    pub fn new(seed: u64) -> Gust {
        Gust {
            rng: super::sensors::SensorRng::seed_from_u64(seed ^ 0x0057_1d00),
            g: Vector3::zeros(),
        }
    }

    /// The gust to add over a step of `dt` s, NED, m/s.
    pub fn step(&mut self, p: &SimParams, dt: f64) -> Vector3<f64> {
        if p.wind_turb > 0.0 {
            let a = (-dt / TAU_S).exp();
            let b = p.wind_turb * (1.0 - a * a).sqrt();
            for i in 0..3 {
                self.g[i] = a * self.g[i] + b * standard_normal(&mut self.rng);
            }
        } else {
            self.g = Vector3::zeros();
        }
        self.g
    }
}

/// Whether `p` asks for a gust.
pub fn any(p: &SimParams) -> bool {
    p.wind_turb > 0.0
}
