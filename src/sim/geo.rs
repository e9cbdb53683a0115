//! Geodetic conversions around the home point: a flat-earth (local tangent plane) approximation,
//! accurate to centimetres within a few kilometres of home.

/// WGS-84 equatorial radius, m.
const R_EARTH: f64 = 6_378_137.0;

/// The home point: latitude and longitude in degrees, altitude AMSL in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Home {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_m: f64,
}

impl Home {
    /// The home point set in `params` (`[simulation] home_lat_deg`, `home_lon_deg`,
    /// `home_alt_m`): the one place it is read from them.
    pub fn of(params: &crate::model::Params) -> Home {
        let s = &params.simulation;
        Home {
            lat_deg: s.home_lat_deg,
            lon_deg: s.home_lon_deg,
            alt_m: s.home_alt_m,
        }
    }

    /// Latitude, longitude (degrees) and AMSL altitude (m) of a NED offset from home (m).
    pub fn to_global(&self, ned: [f64; 3]) -> (f64, f64, f64) {
        let lat = self.lat_deg + (ned[0] / R_EARTH).to_degrees();
        let lon =
            self.lon_deg + (ned[1] / (R_EARTH * self.lat_deg.to_radians().cos())).to_degrees();
        (lat, lon, self.alt_m - ned[2])
    }

    /// NED offset from home (m) of a latitude/longitude (degrees) and AMSL altitude (m).
    pub fn to_ned(&self, lat_deg: f64, lon_deg: f64, alt_amsl_m: f64) -> [f64; 3] {
        let n = (lat_deg - self.lat_deg).to_radians() * R_EARTH;
        let e = (lon_deg - self.lon_deg).to_radians() * R_EARTH * self.lat_deg.to_radians().cos();
        [n, e, self.alt_m - alt_amsl_m]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let h = Home {
            lat_deg: -35.363262,
            lon_deg: 149.165237,
            alt_m: 584.0,
        };
        let (la, lo, al) = h.to_global([100.0, -50.0, -10.0]);
        let back = h.to_ned(la, lo, al);
        assert!(
            (back[0] - 100.0).abs() < 1e-6
                && (back[1] + 50.0).abs() < 1e-6
                && (back[2] + 10.0).abs() < 1e-9
        );
        assert!((al - 594.0).abs() < 1e-12);
    }
}
