//! Swarm layout: how many vehicles fly together and where each one's home is, as a North–East
//! offset from vehicle 0's (flat earth, metres). Used by the daemon (`[swarm]` in the parameter
//! file, or `--vehicles`) and by swarm scenarios (`[swarm]` in the scenario file).

use serde::{Deserialize, Serialize};

/// Most vehicles one daemon or scenario flies.
pub const MAX_VEHICLES: usize = 5000;

/// Most vehicles on one set of endpoints (MAVLink system ids are 8 bits: 1..=254, and a ground
/// station's usual 255 stays free). A larger fleet is served in groups of this many, group `g`
/// on every endpoint's port + 10·g.
pub const GROUP_VEHICLES: usize = 250;

/// How the homes are arranged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// In a line toward East.
    #[default]
    Line,
    /// In rows of ⌈√N⌉ toward East, the rows toward North.
    Grid,
}

/// The `[swarm]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Swarm {
    /// Number of vehicles, 1..=5000 (groups of 250 per endpoint set in the daemon).
    #[serde(default = "one")]
    pub vehicles: usize,
    /// Distance between neighbouring homes, m.
    #[serde(default = "three")]
    pub spacing_m: f64,
    /// Arrangement of the homes.
    #[serde(default)]
    pub layout: Layout,
}

fn one() -> usize {
    1
}
fn three() -> f64 {
    3.0
}

impl Default for Swarm {
    fn default() -> Self {
        Swarm {
            vehicles: 1,
            spacing_m: 3.0,
            layout: Layout::Line,
        }
    }
}

impl Swarm {
    /// Why this section is unacceptable, naming the key, or `None`.
    pub fn problem(&self) -> Option<(&'static str, String)> {
        if !(1..=MAX_VEHICLES).contains(&self.vehicles) {
            return Some((
                "swarm.vehicles",
                format!("{} must be 1..={MAX_VEHICLES}", self.vehicles),
            ));
        }
        if !(self.spacing_m.is_finite() && (0.5..=1000.0).contains(&self.spacing_m)) {
            return Some((
                "swarm.spacing_m",
                format!("{} must be in [0.5, 1000] m", self.spacing_m),
            ));
        }
        None
    }

    /// Home of vehicle `i` relative to vehicle 0's, NED, m (down 0).
    ///
    /// ```
    /// use coaxsim::model::swarm::{Layout, Swarm};
    /// let s = Swarm { vehicles: 9, spacing_m: 2.0, layout: Layout::Grid };
    /// assert_eq!(s.offset(4), [2.0, 2.0, 0.0]);
    /// ```
    pub fn offset(&self, i: usize) -> [f64; 3] {
        let d = self.spacing_m;
        match self.layout {
            Layout::Line => [0.0, d * i as f64, 0.0],
            Layout::Grid => {
                let cols = (self.vehicles as f64).sqrt().ceil().max(1.0) as usize;
                [d * (i / cols) as f64, d * (i % cols) as f64, 0.0]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_keep_their_spacing() {
        let line = Swarm::default();
        assert_eq!(line.offset(0), [0.0; 3]);
        assert_eq!(line.offset(2), [0.0, 6.0, 0.0]);
        let grid = Swarm {
            vehicles: 10,
            spacing_m: 3.0,
            layout: Layout::Grid,
        };
        let pts: Vec<_> = (0..10).map(|i| grid.offset(i)).collect();
        for (i, a) in pts.iter().enumerate() {
            for b in &pts[i + 1..] {
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                assert!(d >= 3.0 - 1e-12);
            }
        }
        assert_eq!(grid.offset(4), [3.0, 0.0, 0.0], "4 columns");
    }

    #[test]
    fn bad_sections_name_their_key() {
        let s = Swarm {
            vehicles: 0,
            ..Default::default()
        };
        assert_eq!(s.problem().unwrap().0, "swarm.vehicles");
        let s = Swarm {
            spacing_m: f64::NAN,
            ..Default::default()
        };
        assert_eq!(s.problem().unwrap().0, "swarm.spacing_m");
        assert!(Swarm::default().problem().is_none());
    }
}
