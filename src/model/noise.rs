//! Gaussian samples for the seeded disturbances and synthetic recordings.

use rand_core::RngCore;

/// One standard normal sample by Box–Muller from two uniforms in (0, 1] and [0, 1).
pub fn standard_normal<R: RngCore>(rng: &mut R) -> f64 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
